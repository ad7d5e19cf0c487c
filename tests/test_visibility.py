"""Which mirrors and cube faces a frame needs and which objects a cube face draws
(engine/render/visibility.py), checked on the numbers."""

from __future__ import annotations

import numpy as np

from engine.math3d import look_at, perspective
from engine.render.frame import MirrorTable, ObjectTable, Views
from engine.render.visibility import (
    MirrorFacts,
    _face_directions,
    cube_faces_visible,
    draw_list,
    mirror_sees,
    mirrors_in_view,
    mirrors_needed,
    needed_faces,
    sample_reach,
)

PLUS_Z = 4  # GL cube face order: +X, -X, +Y, -Y, +Z, -Z


def _mirrors(centers, normals=None, kind=2, spread=None, box=False, bump=0.0) -> MirrorTable:
    n = len(centers)
    c = np.float32(centers).reshape(n, 3)
    normal = np.tile(np.float32([0, 0, 1]), (n, 1)) if normals is None else np.float32(normals)
    z = np.zeros((n, 3), np.float32)
    bumps = np.zeros((n, 4), np.float32)
    bumps[:, 0] = bump
    return MirrorTable(
        entity=np.arange(1, n + 1), names=[f"m{i}" for i in range(n)], center=c, normal=normal,
        right=z, up=z, half_size=np.ones((n, 2), np.float32), kind=np.full(n, kind, np.int32),
        slot=np.arange(n, dtype=np.int32), resolution=np.full(n, 64, np.int32), box_center=c,
        box_rotation=np.tile(np.eye(3, dtype=np.float32), (n, 1, 1)), box_half=z + 1,
        box_enabled=np.full(n, box), bump=bumps, tint=np.ones((n, 4), np.float32),
        update=["always"] * n, spread=None if spread is None else np.float32(spread),
    )  # fmt: skip


def test_face_directions_cover_each_cube_face_on_a_grid_of_unit_vectors():
    d = _face_directions()
    assert d.shape == (6, 81, 3) and d.dtype == np.float32
    assert np.allclose(np.linalg.norm(d, axis=-1), 1.0)
    for face, (axis, sign) in enumerate([(0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)]):
        major = d[face, :, axis] * sign
        assert (major > 0).all() and (major[:, None] >= np.abs(d[face]) - 1e-6).all()
        assert np.isclose(major.min(), 1 / np.sqrt(3))  # the corners
        assert np.isclose(major.max(), 1.0)  # the middle
        # nine steps from edge to edge on each other axis
        for other in {0, 1, 2} - {axis}:
            assert np.allclose(
                np.unique(np.round(d[face, :, other] / major, 5)), np.linspace(-1, 1, 9)
            )
    assert _face_directions(3).shape == (6, 9, 3)


def test_a_bump_tilts_and_a_curved_surface_spreads_how_far_behind_its_plane_a_mirror_samples():
    # amplitude 0.1: the normal tilts by up to atan(0.1 sqrt 2) (sine 0.1400), the reflection
    # by twice that; plus the 0.05 filtering margin
    m = _mirrors(np.zeros((4, 3)), spread=[0, 0, np.pi / 6, np.pi / 6], bump=0.0)
    m.bump[1, 0] = 0.1
    m.bump[1, 1:3] = 7.0  # frequencies do not tilt more
    m.box_enabled[3] = True
    tilt = np.sin(np.arctan(0.1 * np.sqrt(2)))
    reach = sample_reach(m)
    assert np.allclose(reach, [0.05, np.sin(2 * np.arcsin(tilt)) + 0.05, 0.5 + 0.05, 1.05])
    assert np.allclose(sample_reach(m, 0.2), [0.2, np.sin(2 * np.arcsin(tilt)) + 0.2, 0.7, 1.2])
    # a flat mirror facing +z needs five faces; with a margin past 1/sqrt(3), all six
    flat = _mirrors([[0, 0, 0]])
    assert needed_faces(flat).tolist() == [[True, True, True, True, True, False]]
    assert needed_faces(flat, 0.6).all()


def test_a_curved_mirror_faces_an_eye_behind_its_plane_within_its_spread():
    # a cylinder of spread 30 degrees (slack sin 30 = 0.5) 4 m from the eye: 1.6 m
    # (0.4 x 4) behind its plane it still faces the eye, 2.4 m (0.6 x 4) behind it does
    # not. Two mirrors further off beside it.
    m = _mirrors([[0, 0, 0], [10, 0, 0], [0, 0, -100]], spread=[np.pi / 6, np.pi / 6, 0])
    for behind, facing in ((1.6, True), (2.4, False)):
        eye = np.array([np.sqrt(16 - behind**2), 0.0, -behind])
        view_proj = perspective(90.0, 1.0, 0.05, 500.0) @ look_at(eye, [0, 0, 0])
        assert mirrors_in_view(m, view_proj, eye)[0] == facing, behind
    assert mirrors_in_view(_mirrors(np.zeros((0, 3))), view_proj, eye).shape == (0,)


def test_mirrors_seen_through_others_are_needed_but_not_through_a_static_one():
    # 0 in view and static; 1 (not in view, recursive) sees 2; 0 sees 3 and 1
    m = _mirrors(np.zeros((4, 3)))
    m.kind[0] = 0
    sees = np.zeros((4, 4), bool)
    sees[1, 2] = sees[0, 3] = sees[0, 1] = True
    seen = np.array([True, False, False, False])
    assert mirrors_needed(m, seen, sees).tolist() == [True, False, False, False]
    m.kind[0] = 2  # a recursive one in view: what it shows, and what that shows
    assert mirrors_needed(m, seen, sees).tolist() == [True, True, True, True]
    # without ``sees``: worked out from the mirrors (two facing each other 4 m apart)
    pair = _mirrors([[0, 0, 0], [0, 0, 4]], normals=[[0, 0, 1], [0, 0, -1]])
    assert mirrors_needed(pair, np.array([True, False])).tolist() == [True, True]


def test_the_facts_of_no_mirrors_are_empty_tables():
    facts = MirrorFacts.of(_mirrors(np.zeros((0, 3))), np.eye(4, dtype=np.float32), np.zeros(3))
    shapes = [a.shape for a in (facts.in_view, facts.needed, facts.sees, facts.faces, facts.reach)]
    assert shapes == [(0,), (0,), (0, 0), (0, 6), (0,)]


def test_a_cube_face_draws_the_spheres_reaching_into_its_pyramid_and_in_front_of_the_mirror():
    # capture point at the origin, face +Z (|x|, |y| <= z). Spheres of radius 0.5 at z = 1:
    # x = 1.65 reaches in (0.65 beyond the 45-degree side, under 0.5 sqrt 2), x = 1.75 and
    # y = 1.75 do not; the centre does; z = -1 is behind the face
    spheres = np.float32([[1.65, 0, 1, 0.5], [1.75, 0, 1, 0.5], [0, 1.75, 1, 0.5],
                          [0, 1.65, 1, 0.5], [0, 0, 1, 0.5], [0, 0, -1, 0.5]])  # fmt: skip
    eyes = np.zeros((1, 3), np.float32)
    vis = cube_faces_visible(np.array([0]), eyes, np.array([PLUS_Z]), spheres)
    assert vis.tolist() == [[True, False, False, True, True, False]]
    # the capturing mirror's plane z >= 1.2 (normal +z through it) drops the spheres wholly
    # behind it: those at z = 1 reach 1.5, a sphere at z = 0.6 (up to 1.1) is dropped
    eyes = np.float32([[0, 0, 1.2]])
    near = np.float32([[0, 0, 1.9, 0.5], [0, 0, 1.1, 0.5], [0, 0, 0.6, 0.5], [3, 0, 1.9, 0.5]])
    normals = np.float32([[0, 0, 1]])
    vis = cube_faces_visible(np.array([0]), eyes, np.array([PLUS_Z]), near, normals)
    assert vis.tolist() == [[True, True, False, False]]  # the last: outside the face


def _views(eye, n: int = 1) -> Views:
    eye4 = np.tile(np.eye(4, dtype=np.float32), (n, 1, 1))
    return Views(eye4, eye4, np.tile(np.float32(eye), (n, 1)), np.zeros(n, np.int32),
                 np.full(n, -1, np.int32), np.full(n, -1, np.int64), np.zeros((n, 4), np.float32))  # fmt: skip


def test_a_draw_list_of_one_object_and_of_none():
    objects = ObjectTable.empty()
    objects.entity, objects.mesh = np.array([7]), np.zeros(1, np.int32)
    objects.sphere = np.float32([[0, 0, 0, 0.5]])
    objects.hidden_for = np.array([-1])
    views = _views([0, 0, 3])
    none = _mirrors(np.zeros((0, 3)))
    dl = draw_list(objects, none, views, np.zeros(0, np.int32))
    assert dl.instances.tolist() == [[0, 0]] and dl.commands.tolist() == [[0, 1, 0, -1]]
    empty = draw_list(ObjectTable.empty(), none, views, np.zeros(0, np.int32))
    assert empty.instances.shape == (0, 2) and empty.commands.shape == (0, 4)


def _objects(spheres, mesh, hidden=None) -> ObjectTable:
    t = ObjectTable.empty()
    n = len(spheres)
    t.entity, t.mesh = np.arange(10, 10 + n), np.int32(mesh)
    t.sphere = np.float32(spheres)
    t.hidden_for = np.full(n, -1) if hidden is None else np.array(hidden)
    return t


def _camera(n: int = 1) -> Views:
    """Views from the origin down -z, 90 degrees square."""
    vp = (perspective(90.0, 1.0, 0.1, 100.0) @ look_at([0, 0, 0], [0, 0, -1])).astype(np.float32)
    views = _views([0, 0, 0], n)
    views.view, views.proj = np.tile(vp, (n, 1, 1)), np.tile(np.eye(4, dtype=np.float32), (n, 1, 1))
    return views


def _drawn(dl) -> set:
    return {(int(i), int(v)) for i, v in dl.instances}


def test_a_draw_list_keeps_what_is_in_view_and_allowed_grouped_by_mesh():
    spheres = [[0, 0, -5, 0.5], [0, 0, 5, 0.5], [20, 0, -5, 0.5], [1, 1, -4, 0.3]]
    objects = _objects(spheres, [0, 0, 1, 1], hidden=[-1, -1, -1, 99])
    none, src = _mirrors(np.zeros((0, 3))), np.zeros(0, np.int32)
    dl = draw_list(objects, none, _camera(), src)
    assert _drawn(dl) == {(0, 0), (3, 0)} and dl.commands.tolist() == [
        [1, 1, 0, -1],
        [0, 1, 0, -1],
    ]  # nearest first
    keep = np.array([[True, True, True, False]])  # a view's cone: within what is in view
    assert _drawn(draw_list(objects, none, _camera(), src, keep=keep)) == {(0, 0)}
    views = _camera()
    views.hide_for[:] = 99  # the player's own view: not its body
    assert _drawn(draw_list(objects, none, views, src)) == {(0, 0)}
    # two meshes of two instances each: one command a mesh, nearest mesh first
    pairs = _objects(
        [[0, 0, -9, 0.5], [0, 0, -8, 0.5], [0, 1, -3, 0.5], [0, 1, -4, 0.5]], [0, 0, 1, 1]
    )
    dl = draw_list(pairs, none, _camera(), src)
    assert dl.commands.tolist() == [[1, 2, 0, -1], [0, 2, 0, -1]]
    assert dl.instances[:, 0].tolist() == [2, 3, 1, 0]  # near first within a mesh too


def test_a_draw_list_drops_what_lies_wholly_behind_the_plane_it_is_given():
    rng = np.random.default_rng(7)
    z = rng.uniform(-20, -2, 60)
    centres = np.c_[rng.uniform(-0.5, 0.5, (60, 2)) * -z[:, None], z]
    r = rng.uniform(0.1, 0.7, 60)
    # all well inside the view, and one in front of the plane but behind the camera
    objects = _objects(np.r_[np.c_[centres, r], [[30, 30, 5, 0.5]]], np.zeros(61, np.int32))
    plane = np.float32([[1 / 3, 2 / 3, -2 / 3, -6.0]])
    kept = centres @ plane[0, :3] + plane[0, 3] > -r
    assert 10 < kept.sum() < 50 and (np.float32([30, 30, 5]) @ plane[0, :3] + plane[0, 3]) > 0
    dl = draw_list(objects, _mirrors(np.zeros((0, 3))), _camera(), np.zeros(0, np.int32), plane)
    assert {i for i, _ in _drawn(dl)} == set(np.flatnonzero(kept).tolist())


def test_a_cube_face_view_drops_what_lies_behind_its_mirror():
    # +X face from the origin, the mirror's plane through it facing -z
    objects = _objects([[5, 0, -2, 0.5], [5, 0, 2, 0.5]], [0, 0])
    views = _views([0, 0, 0])
    views.exclude_mirror[:] = 0
    plane = np.float32([[0, 0, -1, 0]])
    dl = draw_list(objects, _mirrors(np.zeros((0, 3))), views, np.zeros(0, np.int32), plane,
                   cube_faces=np.array([0]))  # fmt: skip
    assert _drawn(dl) == {(0, 0)}


def test_mirrors_are_drawn_in_view_but_not_into_their_own_capture_nor_outside_a_window():
    m = _mirrors([[0, 0, -5], [20, 0, -5], [-1, 0, -5]])
    m.half_size[:] = 0.1
    views = _camera(2)
    views.exclude_mirror[0] = 0  # view 0 captures mirror 0
    views.cone[1, 0] = [1, 0, 0, 0.2]  # view 1's window: x >= -0.2
    dl = draw_list(_objects(np.zeros((0, 4)), []), m, views, np.array([3, 4, 5], np.int32))
    assert dl.mirrors.tolist() == [[2, 0, 5], [0, 1, 3]]  # (mirror, view, its source)


def test_a_mirror_sees_another_whose_front_reaches_it_within_its_spread():
    # A at the origin facing +z. F 4 m up, turned so that A lies 0.1 m behind F's plane
    # (A's sphere, 0.14, reaches in front of it): seen. G 4 m up, curved (slack 0.5): A
    # 1.6 m behind its plane, within 0.5 x 4 + 0.14: seen; H 8 m up: 4.8 m behind, past
    # 0.5 x 8 + 0.14: not.
    def turned(z):  # a unit normal whose z part is ``z``, the rest along +x
        return [np.sqrt(1 - z * z), 0.0, z]

    m = _mirrors([[0, 0, 0], [0, 0, 4], [0, 0, 4], [0, 0, 8]],
                 normals=[[0, 0, 1], turned(0.025), turned(0.4), turned(0.6)],
                 spread=[0, 0, np.pi / 6, np.pi / 6])  # fmt: skip
    m.half_size[:] = 0.1
    sees = mirror_sees(m)
    assert sees[0].tolist() == [False, True, True, False]
    assert sees[:, 0].tolist() == [False, True, True, False]
