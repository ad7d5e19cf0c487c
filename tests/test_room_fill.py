"""What a depth mirror's room fill is given (shaders/room.glsl): the room mesh's
texture axes per face, and the frame's RoomShade from a level. No GL."""

from __future__ import annotations

from dataclasses import replace

import esper
import numpy as np
import pytest

from engine.assets import room_box, room_faces
from engine.bench.room import build_bench_room
from engine.components import Material, RoomBounds
from engine.render.null_backend import NullBackend
from engine.resources import Resources
from engine.systems.render import RenderSystem
from tests.helpers import engine_for

COLORS = {"floor": (0.1, 0.2, 0.3), "ceiling": (0.4, 0.5, 0.6), "-x": (0.7, 0.1, 0.1),
          "+x": (0.1, 0.7, 0.1), "-z": (0.1, 0.1, 0.7), "+z": (0.9, 0.8, 0.7)}  # fmt: skip


@pytest.mark.parametrize(
    "lo, hi", [((-3, 0, -3), (3, 2.8, 3)), ((-1.5, -0.5, 2.0), (4.25, 3, 9.5))]
)
def test_each_face_of_the_room_mesh_is_textured_along_the_axes_room_faces_gives(lo, hi):
    """Every vertex of the room mesh: its face found from where it lies (as the
    shader finds it, 2 * axis + max side) has its colour, its inward normal, and
    uv = (p . u, p . v) with that face's axes."""
    mesh = room_box(lo, hi, COLORS)
    keys, us, vs = room_faces()
    assert sorted(keys) == sorted(COLORS)
    lo_, hi_ = np.asarray(lo, float), np.asarray(hi, float)
    p = mesh.positions.astype(float)
    # A vertex lies on its face's plane, at its corner on the other two axes too:
    # the face is the one its normal points away from.
    axis = np.abs(mesh.normals).argmax(axis=1)
    top = mesh.normals[np.arange(len(p)), axis] < 0  # inward from the max side
    face = 2 * axis + top
    on_plane = np.where(top, hi_[axis], lo_[axis])
    np.testing.assert_allclose(p[np.arange(len(p)), axis], on_plane, atol=1e-5)
    for f in range(6):
        sel = face == f
        assert sel.any(), keys[f]
        np.testing.assert_allclose(
            mesh.colors[sel], np.tile(COLORS[keys[f]], (sel.sum(), 1)), atol=1e-6
        )
        uv = np.column_stack([p[sel] @ us[f], p[sel] @ vs[f]])
        np.testing.assert_allclose(mesh.uvs[sel], uv, atol=1e-4)


def test_a_levels_room_is_in_the_frame_as_its_object_draws_it(tmp_path):
    """The frame's RoomShade: the box, each wall's colour (room_faces order) times
    the room object's, its material row; none for a room whose walls are unknown."""
    level = {
        "room": {"min": [-2, 0, -3], "max": [2, 3, 3], "texture": "builtin:grid", "ceiling": False,
                 "colors": {k: list(v) for k, v in COLORS.items()}},
        "mirrors": [{"name": "m", "position": [0, 1.5, -2.98], "size": [1, 1],
                     "reflection": "dynamic", "parallax": "depth"}],
    }  # fmt: skip
    e = engine_for(tmp_path, level, NullBackend())
    try:
        scene = e.render.build_scene()
        room = scene.room
        assert room is not None
        np.testing.assert_allclose(room.min, [-2, 0, -3])
        np.testing.assert_allclose(room.max, [2, 3, 3])
        np.testing.assert_allclose(room.colors, [COLORS[k] for k in room_faces()[0]], atol=1e-6)
        assert room.ceiling is False
        ((entity, _),) = esper.get_component(RoomBounds)
        row = int(np.flatnonzero(scene.objects.entity == entity)[0])
        np.testing.assert_array_equal(room.material, scene.objects.material[row])
        assert room.material[2] >= 0  # textured: the grid's layer
        assert scene.textures[int(room.material[2])] == "builtin:grid"
        # The room's own colour tints every wall, as it tints the mesh's vertices
        # (a new component: the tables are rebuilt when the world's structure changes).
        material = esper.component_for_entity(entity, Material)
        esper.add_component(entity, replace(material, color=np.float32([0.5, 1.0, 2.0])))
        tinted = e.render.build_scene().room
        assert tinted is not None
        want = np.array([COLORS[k] for k in room_faces()[0]]) * [0.5, 1.0, 2.0]
        np.testing.assert_allclose(tinted.colors, want, atol=1e-6)
    finally:
        e.close()


def test_the_bench_rooms_tiled_floor_is_not_a_room_to_shade():
    esper.switch_world("room-fill-bench")
    try:
        resources = Resources()
        build_bench_room(2, resources=resources, parallax="depth")
        render = RenderSystem(NullBackend(), resources)
        assert render.build_scene().room is None
    finally:
        esper.switch_world("default")
        esper.delete_world("room-fill-bench")
