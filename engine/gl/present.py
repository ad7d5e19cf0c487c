"""The frame onto the window: the rendered frame target, then the HUD over it.

The frame fills the window, filtered: one rendered at a fraction of the
window's size (``funhouse play --scale``) is upscaled. The overlay (the HUD)
is drawn at the window's own size, so its text stays sharp at any scale.
Both are one full-screen triangle of a texture, not a blit: a blit would also
copy depth, which must match the window's depth format exactly.
"""

from __future__ import annotations

import moderngl
import numpy as np

from engine.gl.bindings import Unit
from engine.gl.programs import ProgramSet, set_uniform
from engine.gl.targets import FrameTarget


class Presenter:
    def __init__(self, ctx: moderngl.Context, programs: ProgramSet) -> None:
        self.ctx = ctx
        self.programs = programs
        self._overlay: tuple[moderngl.Texture, np.ndarray] | None = None  # (texture, its image)
        self._vao: tuple[int, moderngl.VertexArray] | None = None  # (programs' generation, vao)

    def present(
        self,
        frame: FrameTarget,
        screen_size: tuple[int, int],
        overlay: np.ndarray | None = None,
        overlay_rect: tuple[int, int, int, int] | None = None,
    ) -> None:
        """Draw ``frame`` onto the window's default framebuffer, then ``overlay``.

        The overlay, an (H, W, 4) uint8 image top row first at the window's
        size, is alpha-blended over the frame; it is re-uploaded only when a
        different array is passed. ``overlay_rect`` (x0, y0, x1, y1: pixels,
        top left origin, x1 and y1 excluded) bounds what it shows: only those
        pixels are blended (a scissor; the whole window's cost a CPU
        rasteriser ~3 ms at 1280x720).
        """
        self.ctx.screen.use()
        # One texel a pixel (scale 1): nearest, the same picture as filtering it
        # (every sample at a texel's centre) and ~1.3 ms less a frame on llvmpipe
        # at 1280x720; scaled (play --scale), bilinear.
        same = tuple(frame.size) == tuple(screen_size)
        frame.color.filter = (moderngl.NEAREST,) * 2 if same else (moderngl.LINEAR,) * 2
        self._draw_image(frame.color, screen_size, top_first=False, blend=False)
        if overlay is not None and overlay.shape[1::-1] == tuple(screen_size):
            x0, y0, x1, y1 = overlay_rect or (0, 0, *screen_size)
            self._draw_image(self._overlay_texture(overlay), screen_size, top_first=True,
                             blend=True, scissor=(x0, screen_size[1] - y1, x1 - x0, y1 - y0))  # fmt: skip
        frame.fbo.use()

    def _overlay_texture(self, rgba: np.ndarray) -> moderngl.Texture:
        """The overlay's texture, uploaded again only for a new array."""
        h, w = rgba.shape[:2]
        if self._overlay is None or self._overlay[1] is not rgba:
            tex = self._overlay[0] if self._overlay else None
            if tex is None or tex.size != (w, h):
                if tex is not None:
                    tex.release()
                tex = self.ctx.texture((w, h), 4)
                tex.filter = (moderngl.NEAREST, moderngl.NEAREST)  # (at the window's size: 1:1)
            tex.write(np.ascontiguousarray(rgba, np.uint8).tobytes())
            self._overlay = (tex, rgba)
        return self._overlay[0]

    def _draw_image(
        self,
        tex: moderngl.Texture,
        size: tuple[int, int],
        top_first: bool,
        blend: bool,
        scissor: tuple[int, int, int, int] | None = None,
    ) -> None:
        """One full-screen triangle of ``tex`` into the bound framebuffer, only
        inside ``scissor`` (x, y from the bottom left, w, h) if given."""
        gen = self.programs.generation
        if self._vao is None or self._vao[0] != gen:  # (shaders reloaded: a new program)
            if self._vao is not None:
                self._vao[1].release()
            self._vao = (gen, self.ctx.vertex_array(self.programs["overlay"], []))
        ctx = self.ctx
        ctx.viewport = (0, 0, *size)
        ctx.scissor = scissor
        set_uniform(self.programs["overlay"], "u_top_first", top_first)
        tex.use(Unit.OVERLAY)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        if blend:
            ctx.enable(moderngl.BLEND)
            ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._vao[1].render(moderngl.TRIANGLES, vertices=3)
        ctx.disable(moderngl.BLEND)
        ctx.scissor = None

    def release(self) -> None:
        if self._vao is not None:
            self._vao[1].release()
        if self._overlay is not None:
            self._overlay[0].release()
        self._overlay = self._vao = None
