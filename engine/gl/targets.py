"""Render targets: the layered cube pools, the planar array and the frame.

A pool is one colour texture and one depth texture with ``layers`` layers
(cube-map arrays: 6 per mirror; planar: 1 per mirror), attached layered to one
framebuffer, plus one-layer framebuffers made on demand for the per-face
(naive / no ``gl_Layer``) path. See :mod:`engine.gl.rawgl` for why raw GL.
"""

from __future__ import annotations

import moderngl

from engine.gl import rawgl as gl


class LayeredPool:
    def __init__(self, cube: bool, size: tuple[int, int], count: int) -> None:
        self.cube = cube
        self.target = gl.GL_TEXTURE_CUBE_MAP_ARRAY if cube else gl.GL_TEXTURE_2D_ARRAY
        self.size = size
        self.count = count  # mirrors it holds
        self.layers = count * (6 if cube else 1)
        w, h = size
        self.color = gl.layered_texture(self.target, gl.GL_RGBA8, w, self.layers, h)
        self.depth = gl.layered_texture(self.target, gl.GL_DEPTH_COMPONENT24, w, self.layers, h)
        self.fbo = gl.framebuffer(self.color, self.depth)
        self._layer_fbos: dict[int, int] = {}
        self.cleared = False

    @property
    def bytes(self) -> int:
        w, h = self.size
        return w * h * self.layers * (4 + 4)  # RGBA8 + 24-bit depth (stored in 32 bits)

    def layer_fbo(self, layer: int) -> int:
        if layer not in self._layer_fbos:
            self._layer_fbos[layer] = gl.framebuffer(self.color, self.depth, layer)
        return self._layer_fbos[layer]

    def release(self) -> None:
        for f in self._layer_fbos.values():
            gl.delete_framebuffer(f)
        gl.delete_framebuffer(self.fbo)
        gl.delete_texture(self.color)
        gl.delete_texture(self.depth)


class FrameTarget:
    """The offscreen main view (what `render` writes and the window shows)."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]) -> None:
        self.size = size
        self.color = ctx.texture(size, 4)
        self.depth = ctx.depth_renderbuffer(size)
        self.fbo = ctx.framebuffer([self.color], self.depth)

    @property
    def bytes(self) -> int:
        return self.size[0] * self.size[1] * 8

    def release(self) -> None:
        self.fbo.release()
        self.color.release()
        self.depth.release()
