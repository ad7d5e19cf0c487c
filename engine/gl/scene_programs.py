"""The scene program's variants a frame draws with (shaders/scene.vert, scene.frag).

One program per scene setup, its #defines chosen from the scene
(shaders/lighting.glsl): how many directional and point lights, whether
anything shines or is textured, and the light values themselves while they
hold still (engine/gl/lights.py). A CPU rasteriser runs every branch and every
loop a program has, taken or not, so beside it each pass picks, per draw:

* ``ONE_VIEW``, for a pass of one view (the main view, one planar mirror): it
  reads the view at a constant index, which llvmpipe loads once per batch of
  vertices; at an instance's index it gathers it vertex by vertex;
* ``SPECULAR 0`` (matte), for draws in which nothing shines at this quality
  (``Quality.shines``): no highlight code on their pixels;
* ``VERTEX_LIT``, for flat-shaded meshes where the scene has only directional
  lights and nothing shines: the light is the same over a flat triangle, so
  lighting its corners is lighting every pixel (0.95-0.98 of the bench room's
  frame on llvmpipe, the same pixels).

Each can be switched off to compare (``one_view``, ``matte``, ``vertex_lit``:
bench/ab_backend.py). Variants of lights that moved on are released.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from engine.gl.lights import KEEP as KEEP_BAKED
from engine.gl.lights import LightBaker
from engine.gl.programs import ProgramSet, set_uniform, uniform
from engine.level.schema import MAX_LIGHTS
from engine.render.frame import FrameScene

Defines = dict[str, int | str]


@dataclass
class LightRows:
    """The scene's lights as the programs get them: directional first, padded to
    MAX_LIGHTS rows (GL wants whole arrays); the mirrors' room fill reads them too."""

    count: int
    rows: dict[str, np.ndarray]  # u_light_vec, u_light_col


class ScenePrograms:
    def __init__(self, programs: ProgramSet) -> None:
        self.programs = programs
        self.one_view = True  # False: passes of one view use the program of many (to compare)
        self.matte = True  # False: one program for shiny and matte draws (to compare)
        self.vertex_lit = True  # False: every mesh lit per pixel (to compare)
        self.light_baker = LightBaker()  # the lights as constants while they hold still
        generic = programs["scene"]
        self.program: moderngl.Program = generic  # this scene's (choose)
        self.program_one: moderngl.Program = generic
        self.matte_program: moderngl.Program = generic  # the same as program where nothing shines
        self.matte_program_one: moderngl.Program = generic
        self.lit_program: moderngl.Program | None = None  # None where the scene does not qualify
        self.lit_program_one: moderngl.Program | None = None
        self.defines: Defines = {}
        self._baked: list[Defines] = []  # baked setups kept, oldest first
        self._light_key: tuple = ()  # the lights last set on the programs, and those programs

    def all(self) -> tuple[moderngl.Program | None, ...]:
        """This frame's programs (the draws' vertex arrays are made for these)."""
        return (self.program, self.program_one, self.matte_program, self.matte_program_one,
                self.lit_program, self.lit_program_one)  # fmt: skip

    def choose(self, scene: FrameScene, shiny: np.ndarray) -> LightRows:
        """This frame's programs for the scene's lights and materials (``shiny``:
        per object row, whether it shines at this quality), the lights set on them."""
        lt = scene.lights
        order = np.argsort(lt.vectors[:, 3] > 0.5, kind="stable")[:MAX_LIGHTS]  # directional first
        baked = self.light_baker.defines(lt.ambient, lt.vectors[order], lt.colors[order])
        point = lt.vectors[order, 3] > 0.5
        mat = scene.objects.material
        defines = self.defines = {
            "DIRECTIONAL_LIGHTS": int((~point).sum()),
            "POINT_LIGHTS": int(point.sum()),
            "SPECULAR": int(shiny.any()),
            "TEXTURED": int((mat[:, 2] >= 0).any()),
            **(baked or {}),
        }
        if baked:
            self._keep_baked(defines)
        matte = _matte(defines) if self.matte else defines
        self.program, self.program_one = self._with_one_view(defines)
        self.matte_program, self.matte_program_one = self._with_one_view(matte)
        self.lit_program = self.lit_program_one = None
        if self.vertex_lit and _lit_per_vertex(matte):
            self.lit_program, self.lit_program_one = self._with_one_view(_vertex_lit(matte))
        rows = {}
        for name, table in (("u_light_vec", lt.vectors), ("u_light_col", lt.colors)):
            rows[name] = np.zeros((MAX_LIGHTS, 4), np.float32)
            rows[name][: len(order)] = table[order]
        lights = LightRows(len(order), rows)
        self._set_lights(float(lt.ambient), lt.vectors.tobytes() + lt.colors.tobytes(), lights)
        return lights

    def _with_one_view(self, family: Defines) -> tuple[moderngl.Program, moderngl.Program]:
        """A family's program and its one-view variant (or itself, one_view off)."""
        full = self.programs.variant("scene", family)
        return full, self.programs.variant("scene", _one_view(family)) if self.one_view else full

    def _keep_baked(self, defines: Defines) -> None:
        """Keep the latest KEEP_BAKED baked setups; release the programs of older ones."""
        if defines in self._baked:
            self._baked.remove(defines)
        self._baked.append(defines)
        while len(self._baked) > KEEP_BAKED:  # lights that moved on
            gone = self._baked.pop(0)
            for family in (gone, _matte(gone), _vertex_lit(_matte(gone))):
                self.programs.drop_variant("scene", family)
                self.programs.drop_variant("scene", _one_view(family))

    def _set_lights(self, ambient: float, values: bytes, lights: LightRows) -> None:
        """The light uniforms, on programs that read them (no baked values), when
        the lights or the programs change."""
        progs = tuple(p for p in self.all() if p is not None)
        key = (ambient, values, progs)  # (the programs held by the key: compared by identity)
        if key == self._light_key:
            return
        self._light_key = key
        for p in set(progs):
            set_uniform(p, "u_ambient", ambient)
            set_uniform(p, "u_light_count", lights.count)
            for name, padded in lights.rows.items():
                if name in p:  # (as long as the variant uses: it may use fewer lights)
                    u = uniform(p, name)
                    u.write(padded[: u.array_length].tobytes())


def _one_view(defines: Defines) -> Defines:
    """The defines for a pass of one view (see scene.vert)."""
    return {**defines, "ONE_VIEW": 1}


def _matte(defines: Defines) -> Defines:
    """The defines for draws in which nothing shines."""
    return {**defines, "SPECULAR": 0}


def _vertex_lit(defines: Defines) -> Defines:
    """The defines for flat-shaded meshes lit per vertex (scene.vert)."""
    return {**defines, "VERTEX_LIT": 1}


def _lit_per_vertex(defines: Defines) -> bool:
    """Whether this scene's light is the same over a flat triangle: directional
    lights only and nothing shines (a point light or a highlight varies across it)."""
    return defines.get("POINT_LIGHTS") == 0 and defines.get("SPECULAR") == 0
