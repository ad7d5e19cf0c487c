"""GPU memory a level allocates: the one rule the allocation and the level check share.

Mirrors' images live in pools (engine/render/pools.py): one cube-map array per
cube kind (``dynamic``; ``recursive`` twice, front and back), each at the face
size of its *largest* mirror, with a depth layer per colour layer and, at
quality ``high``, a mip chain on the colour; planar mirrors share one 2-D array
at the screen's size. Material textures are resampled into one texture array
of ``TEXTURE_SIZE`` layers. The level check (engine/level/schema.py,
engine/level/loader.py) counts exactly this, at the worst case (mips on,
``PLANAR_BUDGET_SIZE``), before anything is loaded.
"""

from __future__ import annotations

from collections.abc import Iterable

MIRROR_BUDGET_BYTES = 1024**3
"""GPU memory all mirrors' pools may take together (1 GiB)."""
PLANAR_BUDGET_SIZE = (1920, 1080)
"""The screen size planar mirrors are budgeted at (their layers are the screen's size)."""
MIN_POOL_RESOLUTION = 16
"""A pool's face size when it holds no mirror."""
BYTES_PER_TEXEL = 4 + 4  # RGBA8 colour + 24-bit depth (stored in 32 bits)
CUBE_POOLS = {"dynamic": 1, "recursive": 2}  # kind -> pools of it (recursive: front and back)

TEXTURE_SIZE = 256
"""Material textures are resampled into one array of this size (engine/gl/images.py)."""
MAX_TEXTURE_LAYERS = 2048
"""Distinct material textures a level may use: OpenGL 4.5's least GL_MAX_ARRAY_TEXTURE_LAYERS."""
TEXTURE_SOURCE_BUDGET_BYTES = 1024**3
"""Decoded RGBA bytes of all a level's image files together (each is decoded once at
load before it is resampled): 16 images of 4096 x 4096, not 40 of 8192."""


def mip_levels(size: int) -> int:
    """Levels of a full mip chain down to 1x1."""
    return max(int(size).bit_length(), 1)


def pool_resolution(resolutions: Iterable[int]) -> int:
    """The face size a cube pool is allocated at: its largest mirror's."""
    return max((int(r) for r in resolutions), default=MIN_POOL_RESOLUTION)


def cube_mip_bytes(size: int, layers: int, mips: bool) -> int:
    """What a mip chain adds to a cube pool's colour (levels above 0)."""
    if not mips:
        return 0
    return sum(max(size >> k, 1) ** 2 for k in range(1, mip_levels(size))) * layers * 4


def cube_pool_bytes(size: int, count: int, mips: bool) -> int:
    """One cube pool of ``count`` mirrors at ``size`` px faces."""
    layers = count * 6
    return size * size * layers * BYTES_PER_TEXEL + cube_mip_bytes(size, layers, mips)


def planar_pool_bytes(size: tuple[int, int], count: int) -> int:
    """The planar array: one screen-sized layer per planar mirror."""
    return size[0] * size[1] * count * BYTES_PER_TEXEL


def mirror_bytes(
    mirrors: Iterable[tuple[str, int]],
    mips: bool = True,
    screen: tuple[int, int] = PLANAR_BUDGET_SIZE,
) -> int:
    """All pools for mirrors given as (reflection, resolution): what the GL backend allocates."""
    by_kind: dict[str, list[int]] = {"dynamic": [], "recursive": [], "planar": []}
    for kind, resolution in mirrors:
        if kind in by_kind:
            by_kind[kind].append(resolution)
    total = planar_pool_bytes(screen, len(by_kind["planar"]))
    for kind, pools in CUBE_POOLS.items():
        res = by_kind[kind]
        if res:
            total += pools * cube_pool_bytes(pool_resolution(res), len(res), mips)
    return total


def texture_array_bytes(layers: int) -> int:
    """The material texture array (one white layer when there is no texture)."""
    return max(layers, 1) * TEXTURE_SIZE * TEXTURE_SIZE * 4
