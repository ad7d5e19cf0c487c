"""The level's images on the GPU: its sky cube and its material textures.

Material textures are resampled into one texture array, a layer each, so one
draw's objects can each have their own (``ObjectTable.material``'s layer); the
array is filtered as the quality preset says (engine/render/quality.py). Both
are uploaded again only when the level names other images.
"""

from __future__ import annotations

import moderngl
import numpy as np
from PIL import Image

from engine.gl.bindings import Unit
from engine.gpu_memory import TEXTURE_SIZE
from engine.render.frame import FrameScene
from engine.render.quality import Quality
from engine.resources import Resources


class LevelImages:
    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self.sky: moderngl.TextureCube | None = None
        self.textures: moderngl.TextureArray | None = None
        self._sky_ref: object = ()  # what they were made from
        self._texture_refs: list[str] | None = None

    def ensure(self, scene: FrameScene, resources: Resources, quality: Quality) -> None:
        """Upload the scene's sky and textures if they are not those already held."""
        if scene.sky != self._sky_ref:
            self._upload_sky(scene, resources)
        if scene.textures != self._texture_refs:
            self._upload_textures(scene, resources, quality)

    def _upload_sky(self, scene: FrameScene, resources: Resources) -> None:
        if self.sky is not None:
            self.sky.release()
        if scene.sky is None:
            self.sky = self.ctx.texture_cube((1, 1), 4, bytes(24))
        else:
            sky = resources.sky(scene.sky)
            data = b"".join(f.pixels.tobytes() for f in sky.faces)
            self.sky = self.ctx.texture_cube((sky.size, sky.size), 4, data)
        self.sky.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._sky_ref = scene.sky

    def _upload_textures(self, scene: FrameScene, resources: Resources, quality: Quality) -> None:
        layers = []
        for ref in scene.textures or []:
            img = Image.fromarray(resources.texture(ref).pixels, "RGBA")
            img = img.resize((TEXTURE_SIZE, TEXTURE_SIZE), Image.Resampling.BILINEAR)
            layers.append(np.asarray(img)[::-1])  # GL's first row is v = 0 (the bottom)
        if not layers:
            layers = [np.full((TEXTURE_SIZE, TEXTURE_SIZE, 4), 255, np.uint8)]
        if self.textures is not None:
            self.textures.release()
        data = np.ascontiguousarray(np.stack(layers)).tobytes()
        self.textures = self.ctx.texture_array((TEXTURE_SIZE, TEXTURE_SIZE, len(layers)), 4, data)
        if scene.textures:
            self.textures.build_mipmaps()
            self.filter(quality)
        else:  # a placeholder nothing samples; but a CPU rasteriser (llvmpipe) runs the
            # masked-off fetch for every fragment, so keep it as cheap as possible
            self.textures.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._texture_refs = list(scene.textures)

    def filter(self, quality: Quality) -> None:
        """The textures' sampler state at ``quality`` (see engine.render.quality)."""
        mip = moderngl.LINEAR_MIPMAP_LINEAR if quality.trilinear else moderngl.NEAREST_MIPMAP_NEAREST
        assert self.textures is not None  # (ensure made them)
        self.textures.filter = (mip, moderngl.LINEAR)
        self.textures.anisotropy = quality.anisotropy

    def bind(self) -> None:
        """Both at their units (engine/gl/bindings.py)."""
        assert self.sky is not None and self.textures is not None  # (loaded with the level)
        self.sky.use(Unit.SKY)
        self.textures.use(Unit.TEXTURES)

    def release(self) -> None:
        for t in (self.sky, self.textures):
            if t is not None:
                t.release()
        self.sky = self.textures = None
        self._sky_ref, self._texture_refs = (), None
