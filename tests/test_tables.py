"""The ECS read into tables (engine/render/tables.py): each object's row as the
backends draw it, kept in step with what moves, and each mirror's."""

from __future__ import annotations

import esper
import numpy as np

from engine.components import (
    Bump,
    Material,
    Mesh,
    Mirror,
    Moving,
    Name,
    ParallaxBox,
    PlayerModel,
    Spin,
    Transform,
)
from engine.math3d import normal_matrices, rotation_ypr
from engine.render.frame import FULL_RECT, NO_PLANE, MirrorTable, ObjectTable, Views
from engine.render.tables import STRETCH_STEP, ObjectTables, mirror_table
from engine.resources import Resources
from engine.systems.animation import AnimationSystem

BOX_RADIUS = np.sqrt(3) / 2  # builtin:box is the unit cube about its origin
SPHERE_RADIUS = 0.5


def _object(mesh: str, at, texture: str | None = None, *extra, scale=(1, 1, 1), **material) -> int:
    t = Transform(position=np.float32(at), scale=np.float32(scale))
    return esper.create_entity(t, Mesh(mesh), Material(texture=texture, **material), *extra)


def test_each_object_is_a_row_grouped_by_mesh_with_its_material_and_texture_layer(world):
    player = esper.create_entity()
    a = _object("builtin:box", [1, 2, 3], color=np.float32([1, 0, 0]), specular=0.5,
                shininess=8.0, uv_scale=2.0, scale=(2, 1, 1))  # fmt: skip
    b = _object("builtin:sphere", [0, 1, 0], "wood.png", PlayerModel(player))
    c = _object("builtin:box", [0, 0, -4], "stone.png")
    d = _object("builtin:sphere", [5, 0, 0], "wood.png")
    table, meshes, textures, changed = ObjectTables(Resources()).objects()
    assert meshes == ["builtin:box", "builtin:sphere"] and textures == ["wood.png", "stone.png"]
    assert table.entity.tolist() == [a, c, b, d]  # by mesh, in the world's order within one
    assert table.mesh.tolist() == [0, 0, 1, 1]
    assert np.allclose(table.color, [[1, 0, 0, 1]] + [[0.8, 0.8, 0.8, 1]] * 3)
    # specular, shininess, texture layer (-1: none), uv scale
    assert np.allclose(table.material, [[0.5, 8, -1, 2], [0.2, 32, 1, 1], [0.2, 32, 0, 1],
                                        [0.2, 32, 0, 1]])  # fmt: skip
    assert table.hidden_for.tolist() == [-1, -1, player, -1]  # the body: not in its own view
    assert np.allclose(table.model[:, :3, 3], [[1, 2, 3], [0, 0, -4], [0, 1, 0], [5, 0, 0]])
    assert np.allclose(table.model[0, :3, :3], np.diag([2, 1, 1]))
    assert np.allclose(table.normal, normal_matrices(table.model))
    # world spheres: the largest stretch scales the radius (rounded up, by a step of
    # 2^-16 of it, so that rounding in a spinning rotation leaves it be)
    want = np.array([[1, 2, 3, 2 * BOX_RADIUS], [0, 0, -4, BOX_RADIUS],
                     [0, 1, 0, SPHERE_RADIUS], [5, 0, 0, SPHERE_RADIUS]], np.float32)  # fmt: skip
    assert np.array_equal(table.sphere[:, :3], want[:, :3])
    assert np.all(table.sphere[:, 3] >= want[:, 3])
    assert np.all(table.sphere[:, 3] <= want[:, 3] * (1 + 2 * STRETCH_STEP))
    assert changed.all()  # a new table: every row is new


def test_rows_keep_the_worlds_order_within_a_mesh_however_many_there_are(world):
    made = [_object("builtin:box" if i % 3 else "builtin:sphere", [i, 0, 0]) for i in range(60)]
    table = ObjectTables(Resources()).objects()[0]
    boxes = [e for i, e in enumerate(made) if i % 3]
    spheres = [e for i, e in enumerate(made) if not i % 3]
    assert table.entity.tolist() == spheres + boxes  # the sphere came first: mesh 0
    assert np.allclose(table.model[20:, 0, 3], [i for i in range(60) if i % 3])


def test_what_moves_is_read_again_every_frame_and_reported_changed(world):
    tables = ObjectTables(Resources())
    still = _object("builtin:box", [0, 0, 0])
    spun = _object("builtin:box", [1, 0, 0], None, Spin())
    moved = _object("builtin:box", [2, 0, 0], None, Moving())
    body = _object("builtin:box", [3, 0, 0], None, PlayerModel(esper.create_entity()))
    table = tables.objects()[0]
    assert table.entity.tolist() == [still, spun, moved, body]
    assert not tables.objects()[3].any()  # nothing moved since
    turn = rotation_ypr([90, 0, 0]).astype(np.float32)
    for e in (still, spun, moved, body):  # components edited in place, as the systems do
        t = esper.component_for_entity(e, Transform)
        t.position = t.position + np.float32([0, 5, 0])
        t.rotation = turn
    table, _, _, changed = tables.objects()
    assert changed.tolist() == [False, True, True, True]  # only marked movers are re-read
    assert np.allclose(table.model[1:, :3, 3], [[1, 5, 0], [2, 5, 0], [3, 5, 0]])
    assert np.allclose(table.model[0, :3, 3], [0, 0, 0])
    assert np.allclose(table.normal[1:], np.tile(turn, (3, 1, 1)), atol=1e-6)
    assert np.allclose(table.sphere[1:, :3], [[1, 5, 0], [2, 5, 0], [3, 5, 0]])
    assert not tables.objects()[3].any()


def test_a_world_without_objects_gives_empty_tables(world):
    table, meshes, textures, changed = ObjectTables(Resources()).objects()
    assert (meshes, textures, len(changed)) == ([], [], 0)
    shapes = [a.shape for a in (table.entity, table.mesh, table.model, table.normal, table.color,
                                table.material, table.sphere, table.hidden_for)]  # fmt: skip
    assert shapes == [(0,), (0,), (0, 4, 4), (0, 3, 3), (0, 4), (0, 4), (0, 4), (0,)]


def test_a_turned_stretched_objects_sphere_grows_by_its_largest_scale(world):
    t = Transform(position=np.float32([0, 0, 0]), rotation=rotation_ypr([0, 45, 0]).astype(np.float32),
                  scale=np.float32([1, 1, 3]))  # fmt: skip
    esper.create_entity(t, Mesh("builtin:box"), Material())
    _object("builtin:box", [4, 0, 0])
    sphere = ObjectTables(Resources()).objects()[0].sphere
    assert np.allclose(sphere[:, 3], [3 * BOX_RADIUS, BOX_RADIUS], rtol=2 * STRETCH_STEP)


def _mirror(name: str | None, at=(0, 0, 0), scale=(1, 1, 1), rotation=None, **kw) -> int:
    t = Transform(position=np.float32(at), scale=np.float32(scale),
                  rotation=np.eye(3, dtype=np.float32) if rotation is None else rotation)  # fmt: skip
    parts = [t, Mirror(**kw)] + ([Name(name)] if name else [])
    return esper.create_entity(*parts)


def test_each_mirror_is_a_row_of_what_the_shaders_and_visibility_read(world):
    turn = rotation_ypr([90, 0, 0]).astype(np.float32)
    box = ParallaxBox(center=np.float32([1, 2, 3]), half_size=np.float32([4, 5, 6]), rotation=turn)
    west = _mirror("west", (1, 2, 3), (2, 0.5, 7), turn, size=(2.0, 3.0), reflection="recursive",
                   resolution=128, bump=Bump(0.02, (3.0, 5.0), 2.0), tint=np.float32([1, 0.5, 0.25]),
                   reflectance=0.8, update="budget", parallax_mode="room")  # fmt: skip
    plain = _mirror(None, bump=Bump(0.02, (3.0, 5.0), 2.0), bump_enabled=False,
                    parallax_mode="depth")  # fmt: skip
    boxed = _mirror("boxed", parallax=box, parallax_mode="box", reflection="static")
    unboxed = _mirror("unboxed", parallax=box, parallax_mode="none", reflection="planar")
    deep = _mirror("deep", parallax_mode="depth", reflection="recursive")
    m = mirror_table(1.5, (np.float32([-5, 0, -5]), np.float32([5, 4, 5])))
    assert m.entity.tolist() == [west, plain, boxed, unboxed, deep]
    assert m.names == ["west", f"mirror{plain}", "boxed", "unboxed", "deep"]
    assert np.allclose(m.center[0], [1, 2, 3])
    assert np.allclose([m.right[0], m.up[0], m.normal[0]], turn.T)  # the rotation's columns
    assert np.allclose(m.half_size, [[2, 0.75]] + [[1, 1.5]] * 4)  # size x scale / 2
    assert m.kind.tolist() == [2, 1, 0, 3, 2] and m.resolution.tolist() == [128] + [256] * 4
    assert m.slot.tolist() == [-1] * 5  # the render system's to assign
    # amplitude, frequencies, phase (speed x time); none when disabled
    assert np.allclose(m.bump, [[0.02, 3, 5, 3.0]] + [[0, 0, 0, 0]] * 4)
    assert np.allclose(m.tint, [[1, 0.5, 0.25, 0.8]] + [[1, 1, 1, 0.9]] * 4)
    assert m.update == ["budget"] + ["always"] * 4
    # room and depth parallax: the room's box; a box of its own; none: off
    assert m.box_enabled.tolist() == [True, True, True, False, True]
    assert np.allclose(m.box_center, [[0, 2, 0], [0, 2, 0], [1, 2, 3], [0, 0, 0], [0, 2, 0]])
    assert np.allclose(m.box_half, [[5, 2, 5], [5, 2, 5], [4, 5, 6], [1, 1, 1], [5, 2, 5]])
    assert np.allclose(m.box_rotation, [np.eye(3), np.eye(3), turn, np.eye(3), np.eye(3)])
    assert m.depth.tolist() == [
        False,
        True,
        False,
        False,
        True,
    ]  # depth: a cube's, dynamic or recursive
    assert m.shape.tolist() == [0] * 5 and m.geometry == [""] * 5
    assert np.allclose(m.bound, np.hypot(m.half_size[:, 0], m.half_size[:, 1]))


def test_a_mirrors_shape_sets_its_size_reach_and_mesh(world):
    _mirror("cylinder", size=(2.0, 3.0), shape="cylinder", curvature=0.5, axis="vertical")
    _mirror("unbent", size=(2.0, 3.0), shape="cylinder", curvature=0.0)
    _mirror("ball", size=(1.2, 3.0), shape="ball")
    _mirror(
        "mesh",
        shape="mesh",
        mesh="builtin:box",
        mesh_extent=(0.4, 0.7, 0.9),
        mesh_scale=np.float32([2, 1, 1]),
    )
    m = mirror_table(0.0, None)
    assert m.shape.tolist() == [1, 0, 3, 4]  # a cylinder of curvature 0 is drawn flat
    # the cylinder bends its 1 m half width at curvature 0.5 by asin(0.5) and leaves
    # its plane by (1 - cos 30 degrees) / 0.5 = 0.268 m
    sag = (1 - np.sqrt(0.75)) / 0.5
    assert np.allclose(m.half_size, [[1, 1.5], [1, 1.5], [0.6, 0.6], [0.4, 0.7]])
    assert np.allclose(m.bound, [np.hypot(np.hypot(1, 1.5), sag), np.hypot(1, 1.5), 0.6, 0.9])
    assert np.allclose(m.spread, [np.pi / 6, 0, np.pi, np.pi])
    assert m.geometry == [
        "cylinder:vertical:0.5:1.0:1.5",
        "",
        "ball:0.6",
        "mesh:2.0,1.0,1.0:builtin:box",
    ]
    assert np.allclose(m.facing_slack, [0.5, 0, 1, 1])


def test_an_empty_object_table_has_every_column_in_its_shape_and_type():
    t = ObjectTable.empty()
    got = [(a.shape, a.dtype) for a in (t.entity, t.mesh, t.model, t.normal, t.color, t.material,
                                         t.sphere, t.hidden_for)]  # fmt: skip
    f32, i32, i64 = np.dtype(np.float32), np.dtype(np.int32), np.dtype(np.int64)
    assert got == [((0,), i64), ((0,), i32), ((0, 4, 4), f32), ((0, 3, 3), f32), ((0, 4), f32),
                   ((0, 4), f32), ((0, 4), f32), ((0,), i64)]  # fmt: skip
    assert len(t) == 0


def test_a_mirrors_row_is_found_by_its_entity(world):
    made = [_mirror(f"m{i}") for i in range(3)]
    m = mirror_table(0.0, None)
    assert [m.row(e) for e in made] == [0, 1, 2]


def test_a_mirror_table_without_the_surface_columns_is_flat_and_views_clip_nothing():
    z = np.zeros((2, 3), np.float32)
    m = MirrorTable(
        entity=np.array([1, 2]), names=["a", "b"], center=z, normal=z, right=z, up=z,
        half_size=np.ones((2, 2), np.float32), kind=np.full(2, 2, np.int32), slot=np.zeros(2, np.int32),
        resolution=np.full(2, 64, np.int32), box_center=z, box_rotation=np.tile(np.eye(3), (2, 1, 1)),
        box_half=z, box_enabled=np.zeros(2, bool), bump=np.zeros((2, 4)), tint=np.ones((2, 4)),
        update=["always"] * 2,
    )  # fmt: skip
    assert m.depth.tolist() == [False, False] and m.shape.tolist() == [0, 0]
    assert m.spread.tolist() == [0, 0] and m.bound.tolist() == [0, 0] and m.geometry == ["", ""]
    eye4 = np.tile(np.eye(4, dtype=np.float32), (3, 1, 1))
    v = Views(eye4, eye4, np.zeros((3, 3)), np.zeros(3, np.int32), np.full(3, -1, np.int32),
              np.full(3, -1), np.zeros((3, 4)))  # fmt: skip
    assert np.array_equal(v.cone, np.tile(NO_PLANE, (3, 4, 1)))  # four planes that cut nothing
    assert np.array_equal(v.rect, np.tile(FULL_RECT, (3, 1)))  # the whole target


def test_a_box_turning_keeps_its_sphere_bit_for_bit(world):
    # the rounding of a turning rotation must not move the sphere: every plan that
    # culls by spheres would be made again for it, frame after frame
    tables = ObjectTables(Resources())
    _object("builtin:box", [1, 0, 0], None, Spin(axis=np.float32([0.3, 1, 0.2]), speed=45.0))
    first = tables.objects()[0].sphere.copy()
    spin = AnimationSystem()
    radii = set()
    for _ in range(120):  # two seconds, turned a step at a time (rounding piles up)
        spin.process(1 / 60)
        radii.add(float(tables.objects()[0].sphere[0, 3]))
    assert radii == {float(first[0, 3])}
