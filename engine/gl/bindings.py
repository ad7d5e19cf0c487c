"""Texture units and storage-buffer bindings: the one table the backend binds
by and the shaders declare by.

The GLSL never writes a binding number: ``layout(binding = UNIT_SKY)`` and
``layout(std430, binding = SSBO_VIEWS)`` name these, #defined into every
shader by engine/gl/shaders.py, so a unit moved here moves on both sides.
"""

from __future__ import annotations

from enum import IntEnum


class Unit(IntEnum):
    """Texture units (0 is left to moderngl's own binds)."""

    DYNAMIC = 1  # the dynamic mirrors' cube-map array
    REC0 = 2  # the recursive mirrors' two cube-map arrays, front and back by turns
    REC1 = 3
    PLANAR = 4  # the planar mirrors' 2-D array
    SKY = 5  # the level's sky cube
    TEXTURES = 6  # the level's material textures, one layer each
    OVERLAY = 7  # the image drawn onto the window (the frame, the HUD)
    DYNAMIC_DEPTH = 8  # the cube arrays' depths (depth parallax)
    REC0_DEPTH = 9
    REC1_DEPTH = 10


class Storage(IntEnum):
    """Shader storage-buffer bindings (shaders/common.glsl)."""

    VIEWS = 1
    MIRRORS = 2


UNITS: dict[str, int] = {u.name.lower(): int(u) for u in Unit}
"""Units by the backend's names: a pool's (``dynamic``, ``rec0_depth``...) or ``sky``."""


def binding_defines() -> dict[str, int]:
    """``UNIT_*`` and ``SSBO_*`` for the shaders."""
    return {
        **{f"UNIT_{u.name}": int(u) for u in Unit},
        **{f"SSBO_{s.name}": int(s) for s in Storage},
    }
