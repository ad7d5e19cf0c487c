"""The scene's lights compiled into its program as constants, while they hold still.

llvmpipe (a CPU rasteriser) fetches every uniform a fragment shader reads
afresh for each block of pixels it shades: in the bench room one vec3 uniform
more in the lighting measured 5-25 % of a full-screen frame, the same value as
a constant nothing (constants fold into the arithmetic). So the scene program
gets the light values as ``#define``s (shaders/lighting.glsl, BAKED_LIGHTS),
one program per light setup, built when the lights change.

A level's lights rarely move, but a game may animate them, and compiling a
program every frame would cost far more than the uniforms. So: a change of the
lights compiles at once (a level loads or an editor edit gives the same first
frame either way), but a second change within ``SETTLE_FRAMES`` frames of the
last falls back to the uniform program (the defines without BAKED_LIGHTS) until
the lights have held still that long. At most ``KEEP`` baked programs are
kept (engine/gl/programs.py drops the older ones).
"""

from __future__ import annotations

import numpy as np

SETTLE_FRAMES = 30  # frames the lights must hold still before they are baked again
KEEP = 4  # baked scene programs kept; older ones are released


def glsl_float(x: float) -> str:
    """A float32 as a GLSL literal that reads back as the same float32 (9
    significant digits round-trip any float32; the level format bounds them)."""
    text = f"{float(np.float32(x)):.9g}"
    return text if any(c in text for c in ".e") else text + ".0"


def _vec4_array(rows: np.ndarray) -> str:
    items = ", ".join("vec4(" + ", ".join(glsl_float(v) for v in row) + ")" for row in rows)
    return f"vec4[]({items})"


def baked_defines(ambient: float, vectors: np.ndarray, colors: np.ndarray) -> dict[str, str]:
    """The BAKED_* defines of lights already in the shader's order (directional
    first) and cut to what the program uses."""
    defines = {"BAKED_LIGHTS": "1", "BAKED_AMBIENT": glsl_float(ambient)}
    if len(vectors):
        defines["BAKED_LIGHT_VEC"] = _vec4_array(vectors)
        defines["BAKED_LIGHT_COL"] = _vec4_array(colors)
    return defines


class LightBaker:
    """Decides, frame by frame, whether the scene program bakes the lights."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._key: bytes | None = None
        self._baked_defines: dict[str, str] = {}  # of the lights of _key
        self._changed_at = -SETTLE_FRAMES  # frame of the last change of the lights
        self._frame = 0
        self.baked = False  # whether the last frame's program had them baked

    def defines(self, ambient: float, vectors: np.ndarray, colors: np.ndarray) -> dict[str, str]:
        """The extra defines for this frame's scene program ({}: the uniforms)."""
        self._frame += 1
        key = b"".join(np.asarray(a, np.float32).tobytes() for a in (ambient, vectors, colors))
        if key != self._key:
            recent = self._frame - self._changed_at < SETTLE_FRAMES
            self._key, self._changed_at = key, self._frame
            self._baked_defines = baked_defines(ambient, vectors, colors)
            self.baked = self.enabled and not recent
        elif not self.baked and self._frame - self._changed_at >= SETTLE_FRAMES:
            self.baked = self.enabled
        return self._baked_defines if self.baked else {}
