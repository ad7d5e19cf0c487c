"""Render targets: the layered cube pools, the planar array and the frame.

A pool is one colour texture and one depth texture with ``layers`` layers
(cube-map arrays: 6 per mirror; planar: 1 per mirror), attached layered to one
framebuffer, plus one-layer framebuffers made on demand for the per-face
(naive / no ``gl_Layer``) path. See :mod:`engine.gl.rawgl` for why raw GL.
"""

from __future__ import annotations

import moderngl

from engine.gl import rawgl as gl
from engine.gpu_memory import cube_mip_bytes, cube_pool_bytes, mip_levels, planar_pool_bytes

__all__ = ["FrameTarget", "LayeredPool", "mip_levels"]


class LayeredPool:
    """``cube`` pools keep a mip chain on their colour (rebuilt on the GPU after
    each capture, :meth:`build_mips`), so a mirror far away or seen at a slant
    reads a filtered level instead of aliasing. Their depth texture is the
    capture's depth buffer and also what depth parallax reads (the distance
    with the colour, at no extra memory: see docs/architecture.md); it is read
    unfiltered, so a silhouette stays a jump the march can tell from a surface."""

    def __init__(self, cube: bool, size: tuple[int, int], count: int, mips: bool = True) -> None:
        self.cube = cube
        self.target = gl.GL_TEXTURE_CUBE_MAP_ARRAY if cube else gl.GL_TEXTURE_2D_ARRAY
        self.size = size
        self.count = count  # mirrors it holds
        self.layers = count * (6 if cube else 1)
        w, h = size
        self.levels = mip_levels(w) if cube and mips else 1
        self.color = gl.layered_texture(self.target, gl.GL_RGBA8, w, self.layers, h, self.levels)
        self.depth = gl.layered_texture(
            self.target, gl.GL_DEPTH_COMPONENT24, w, self.layers, h, filter=gl.GL_NEAREST
        )
        self.fbo = gl.framebuffer(self.color, self.depth)
        self._layer_fbos: dict[int, int] = {}

    def level_size(self, level: int) -> int:
        return max(self.size[0] >> level, 1)

    def build_mips(self) -> None:
        if self.levels > 1:
            gl.generate_mipmap(self.color)

    @property
    def mip_bytes(self) -> int:
        """The colour's levels above 0 (what the mip chain adds)."""
        return cube_mip_bytes(self.size[0], self.layers, self.levels > 1) if self.cube else 0

    @property
    def bytes(self) -> int:
        """RGBA8 + 24-bit depth (stored in 32 bits), plus the colour's mip chain:
        engine/gpu_memory.py's rule, which the level check counts."""
        if self.cube:
            return cube_pool_bytes(self.size[0], self.count, self.levels > 1)
        return planar_pool_bytes(self.size, self.count)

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
