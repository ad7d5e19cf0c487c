"""Quality presets: what a renderer may spend on filtering, cube size and highlights.

One table owns the presets; the GL backend maps them to sampler state, the
render system scales each mirror's cube resolution by ``cube_scale``, and the
command line offers the same names. ``auto`` picks by renderer: a setting that
is free on a GPU can cost a software rasteriser many times over. Measured on
llvmpipe (2 cores, 1280x720, the showcase level): 8x anisotropic filtering of
the level's textures made a frame about 5 times slower than no anisotropy
(docs/performance.md), because llvmpipe takes up to 8 trilinear samples per
textured pixel; a GPU's texture units do that for next to nothing. Even
trilinear filtering alone (two mip levels blended) cost llvmpipe 9-15 % of a
textured level's frame against bilinear in the nearest level, and that another
5-6 % against the nearest texel of the nearest level, so below ``high`` a
minified texture is point-sampled from the mip level that fits it (bilinear
only where magnified, up close). The same
holds for the cubes' mip chains: rebuilt after every capture, they cost
llvmpipe about half of the showcase's frame (glGenerateMipmap runs a blit per
layer and level on the CPU), so only ``high`` keeps them. Likewise the march
of depth-parallax mirrors seen inside another mirror's capture: on llvmpipe it
made the bench room's 8 recursive depth mirrors ~1.45 times as slow as ``room``
(docs/performance.md); below ``high`` those bounces use the box. And highlights: a draw with any
shiny object in it runs the highlight code on every pixel (llvmpipe runs both
sides of a branch), and the room, with its faint 0.05 sheen, covers most of a
frame; below ``high`` a highlight that faint is not drawn, so the room's draws
take the matte program (the shipped levels' frames 0.80-0.92 of their time,
the pictures within a few levels: docs/performance.md).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from engine.level.schema import MIN_CUBE_RESOLUTION


@dataclass(frozen=True)
class Quality:
    """A resolved quality setting (what the HUD and the bench report)."""

    name: str  # the preset: low, medium, high
    anisotropy: float  # most samples along a texture's footprint (1 = none)
    # minified textures: two mip levels blended, else the nearest texel of the nearest
    # level (magnified ones are bilinear either way)
    trilinear: bool
    cube_scale: float  # fraction of each mirror's authored cube resolution
    cube_mips: bool  # a mip chain on every cube, rebuilt after each capture
    capture_march: bool = True  # depth mirrors march inside captures too (else: the box)
    # highlights fainter than this (a material's specular) are not drawn: those
    # materials are matte, and draws of matte objects only skip the highlight code
    min_specular: float = 0.0
    requested: str = ""  # what was asked for: a preset's name or "auto"
    renderer: str = ""  # the GL_RENDERER the choice was made for

    @property
    def label(self) -> str:
        """``high`` or ``auto: medium (llvmpipe ...)``: what the HUD shows."""
        if self.requested == "auto":
            return f"auto: {self.name} ({self.renderer})" if self.renderer else f"auto: {self.name}"
        return self.name

    def shines(self, specular: np.ndarray) -> np.ndarray:
        """Which materials (their specular) get highlights at this quality."""
        specular = np.asarray(specular)
        return (specular > 0) & (specular >= self.min_specular)

    def cube_sizes(self, resolution: np.ndarray) -> np.ndarray:
        """Mirrors' cube face sizes at this quality (never below the schema's least)."""
        if self.cube_scale == 1.0:
            return resolution
        scaled = np.rint(np.asarray(resolution, np.float64) * self.cube_scale)
        return np.maximum(scaled, MIN_CUBE_RESOLUTION).astype(np.int32)


# Below high, a highlight this faint is not drawn (the room's own sheen, 0.05):
# the highlight code ran on every pixel of a draw with any shiny object in it,
# and the room covers most of a frame.
FAINT_SPECULAR = 0.1
# fmt: off
PRESETS: dict[str, Quality] = {
    "low": Quality("low", anisotropy=1.0, trilinear=False, cube_scale=0.5, cube_mips=False,
                   capture_march=False, min_specular=FAINT_SPECULAR),
    "medium": Quality("medium", anisotropy=1.0, trilinear=False, cube_scale=1.0, cube_mips=False,
                      capture_march=False, min_specular=FAINT_SPECULAR),
    "high": Quality("high", anisotropy=8.0, trilinear=True, cube_scale=1.0, cube_mips=True),
}
# fmt: on
CHOICES = ("auto", *PRESETS)

# GL_RENDERER substrings of rasterisers that run on the CPU (lower case).
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "swiftshader", "software", "lavapipe")


def is_software(renderer: str) -> bool:
    """Whether a GL_RENDERER string names a CPU rasteriser."""
    low = renderer.lower()
    return any(name in low for name in SOFTWARE_RENDERERS)


def choose(requested: str, renderer: str) -> Quality:
    """The preset for ``requested`` (a name of PRESETS or ``auto``) on ``renderer``.

    ``auto`` is ``high`` on a GPU and ``medium`` on a software rasteriser: the
    authored cube sizes, without the anisotropic filtering that costs the CPU.
    """
    if requested not in CHOICES:
        raise ValueError(f"unknown quality {requested!r} (use {', '.join(CHOICES)})")
    name = requested if requested != "auto" else ("medium" if is_software(renderer) else "high")
    short = renderer.split(" (")[0] if renderer else ""
    return replace(PRESETS[name], requested=requested, renderer=short)
