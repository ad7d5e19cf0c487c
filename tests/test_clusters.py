"""Mesh clusters: every triangle in one, and culling one only when nothing of it can show."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.assets.clusters import MAX_TRIANGLES, MeshClusters
from engine.assets.data import MeshData
from engine.assets.primitives import box, player, sphere
from engine.bench.room import room_mesh
from engine.math3d import frustum_planes, look_at, normal_matrices, perspective, rotation_ypr, trs
from engine.render.cluster_culling import cluster_commands, cluster_visible, view_planes
from engine.render.frame import ObjectTable, Views


def test_clusters_hold_every_triangle_once_in_contiguous_ranges():
    for mesh in (room_mesh(), sphere(0.5, 32, 16)):
        cl = mesh.clusters()
        assert len(cl) >= 2 and (cl.count <= 3 * MAX_TRIANGLES).all()
        assert (cl.first == np.concatenate([[0], np.cumsum(cl.count)[:-1]])).all()
        assert sorted(map(tuple, cl.indices)) == sorted(map(tuple, mesh.indices))
        for k in range(len(cl)):
            tri = cl.indices[cl.first[k] // 3 : (cl.first[k] + cl.count[k]) // 3]
            pts = mesh.positions[tri].reshape(-1, 3)
            assert (np.linalg.norm(pts - cl.sphere[k, :3], axis=1) <= cl.sphere[k, 3] + 1e-5).all()
            p = mesh.positions[tri]
            n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            n = n[np.linalg.norm(n, axis=1) > 0]
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            assert (n @ cl.cone[k, :3] >= cl.cone[k, 3] - 1e-5).all()
    assert len(box().clusters()) == 1  # small meshes stay whole


def one_object(model: np.ndarray) -> ObjectTable:
    t = ObjectTable.empty()
    t.entity, t.mesh = np.array([1]), np.int32([0])
    t.model = model[None].astype(np.float32)
    t.normal = np.linalg.inv(model[:3, :3]).T[None].astype(np.float32)
    return t


def one_view(eye, target, fov=60.0) -> Views:
    view = look_at(np.float32(eye), np.float32(target))
    return Views(
        view=view[None], proj=perspective(fov, 1.0, 0.05, 100.0)[None], eye=np.float32([eye]),
        layer=np.int32([0]), exclude_mirror=np.int32([-1]), hide_for=np.int64([-1]),
        clip=np.float32([[0, 0, 0, 1]]),
    )  # fmt: skip


@settings(max_examples=80, deadline=None)
@given(
    yaw=st.floats(-180, 180), pitch=st.floats(-80, 80), dist=st.floats(0.6, 6),
    look_yaw=st.floats(-60, 60), look_pitch=st.floats(-40, 40), fov=st.floats(20, 100),
    scale=st.floats(0.3, 3), turn=st.floats(-180, 180),
)  # fmt: skip
def test_a_cluster_is_culled_only_when_none_of_its_triangles_can_show(
    yaw, pitch, dist, look_yaw, look_pitch, fov, scale, turn
):
    mesh = sphere(0.5, 32, 16)
    cl = mesh.clusters()
    model = trs(
        np.float32([[1, 2, 3]]), rotation_ypr([turn, 0, 0])[None], np.float32([[scale] * 3])
    )[0]
    eye = model[:3, 3] + dist * scale * rotation_ypr([yaw, pitch, 0])[:, 2]
    ahead = rotation_ypr([yaw + look_yaw, pitch + look_pitch, 0])[:, 2]
    views = one_view(eye, eye - ahead, fov)
    vis = cluster_visible(
        one_object(model), views, view_planes(views), np.array([0]), np.array([0]), cl
    )[0]
    # Every triangle facing the eye with a point inside the frustum is in a kept cluster.
    tri = mesh.positions[cl.indices] @ model[:3, :3].T + model[:3, 3]  # (T,3,3) world
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    facing = np.einsum("tj,tj->t", normal, eye - tri[:, 0]) > 1e-9
    planes = frustum_planes(views.view_proj)[0]
    pts = np.concatenate([tri, tri.mean(axis=1, keepdims=True)], axis=1)  # corners, centroid
    inside = ((pts @ planes[:, :3].T + planes[:, 3]) >= 0).all(axis=2).any(axis=1)
    cluster_of = np.repeat(np.arange(len(cl)), cl.count // 3)
    shown = facing & inside
    assert vis[cluster_of[shown]].all()
    # ... and culling does something: the sphere's far side is dropped.
    assert not vis.all() or shown.mean() > 0.4


def test_cluster_runs_become_draw_records_of_the_mesh_ranges_seen():
    mesh = room_mesh()
    cl = mesh.clusters()
    objects = one_object(np.eye(4))
    # Standing in the room looking down at a corner of the floor: a few clusters.
    views = one_view([4.0, 1.0, 4.0], [5.5, 0.0, 5.5], 40.0)
    planes = view_planes(views)
    inst, cmds = cluster_commands(
        objects, views, planes, np.array([0]), np.array([0]), np.array([0]), np.array([1]), [cl]
    )
    vis = cluster_visible(objects, views, planes, np.array([0]), np.array([0]), cl)[0]
    assert 0 < vis.sum() < len(cl) // 2
    drawn = np.zeros(len(mesh.indices) * 3, bool)
    for mesh_id, count, first, n_indices in cmds:
        assert mesh_id == 0 and count == 1
        drawn[first : first + n_indices] = True
    want = np.repeat(vis, cl.count)  # exactly the visible clusters' indices
    assert (drawn == want).all() and len(cmds) <= vis.sum()
    assert (inst == [[0, 0]] * len(cmds)).all()


def _bowl() -> MeshData:
    """A hemispherical shell, open at the top: concave inside, convex outside."""
    import trimesh

    t = np.linspace(0, np.pi / 2, 9)
    outer = np.c_[np.sin(t), -np.cos(t)]
    shell = trimesh.creation.revolve(np.vstack([outer, 0.85 * outer[::-1]]), sections=32)
    n = len(shell.vertices)
    return MeshData(
        name="bowl", positions=np.float32(shell.vertices), normals=np.float32(shell.vertex_normals),
        uvs=np.zeros((n, 2), np.float32), colors=np.ones((n, 3), np.float32),
        indices=np.uint32(shell.faces),
    )  # fmt: skip


HARD_MESHES = {"sphere": sphere(0.5, 32, 16), "player": player(), "bowl": _bowl()}


@settings(max_examples=120, deadline=None)
@given(
    name=st.sampled_from(sorted(HARD_MESHES)), yaw=st.floats(-180, 180), pitch=st.floats(-80, 80),
    dist=st.floats(0.05, 5), look_yaw=st.floats(-60, 60), look_pitch=st.floats(-40, 40),
    fov=st.floats(20, 100), scale=st.tuples(*[st.floats(0.2, 3)] * 3), turn=st.floats(-180, 180),
    tilt=st.floats(-90, 90), mirrored=st.booleans(),
)  # fmt: skip
def test_no_triangle_facing_the_eye_is_culled_on_stretched_or_concave_meshes(
    name, yaw, pitch, dist, look_yaw, look_pitch, fov, scale, turn, tilt, mirrored
):
    """Non-uniform scale (0.2-3 per axis, mirrored or not) bends normals out of
    a cluster's cone; a concave mesh (the player, a bowl) has triangles facing
    every way near each other; an eye inside the bowl sees its inside. GL
    culls by the winding of the transformed triangle, which this checks."""
    mesh = HARD_MESHES[name]
    cl = mesh.clusters()
    stretch = np.float32(scale) * np.float32([-1 if mirrored else 1, 1, 1])
    model = trs(np.float32([[1, 2, 3]]), rotation_ypr([turn, tilt, 0])[None], stretch[None])[0]
    centre, radius = mesh.bounding_sphere()
    middle = model[:3, :3] @ centre + model[:3, 3]
    eye = middle + dist * radius * max(scale) * rotation_ypr([yaw, pitch, 0])[:, 2]
    ahead = rotation_ypr([yaw + look_yaw, pitch + look_pitch, 0])[:, 2]
    views = one_view(eye, eye - ahead, fov)
    objects = one_object(model)
    objects.normal = normal_matrices(model[None])  # as engine/render/tables.py builds it
    vis = cluster_visible(objects, views, view_planes(views), np.array([0]), np.array([0]), cl)[0]
    tri = mesh.positions[cl.indices] @ model[:3, :3].T + model[:3, 3]  # (T,3,3) world
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    facing = np.einsum("tj,tj->t", normal, eye - tri[:, 0]) > 1e-9
    planes = frustum_planes(views.view_proj)[0]
    pts = np.concatenate([tri, tri.mean(axis=1, keepdims=True)], axis=1)
    inside = ((pts @ planes[:, :3].T + planes[:, 3]) >= 0).all(axis=2).any(axis=1)
    cluster_of = np.repeat(np.arange(len(cl)), cl.count // 3)
    shown = facing & inside
    lost = np.flatnonzero(shown & ~vis[cluster_of])
    assert not len(lost), f"{len(lost)} triangles facing the eye in view culled"


def test_clusters_of_an_evenly_scaled_concave_mesh_seen_from_outside_are_culled():
    # The bowl from below: its inside faces away from the eye, so culling has work.
    mesh = HARD_MESHES["bowl"]
    cl = mesh.clusters()
    model = trs(np.float32([[0, 0, 0]]), rotation_ypr([0, 0, 0])[None], np.float32([[2] * 3]))[0]
    views = one_view([0.0, -8.0, 0.01], [0.0, 0.0, 0.0], 40.0)
    objects = one_object(model)
    vis = cluster_visible(objects, views, view_planes(views), np.array([0]), np.array([0]), cl)[0]
    assert vis.mean() < 0.9, vis.mean()  # measured: 0.8


# -- found by mutation testing (docs/testing.md): the culling's numbers --------


def _clusters(cones: list, radius: float = 0.1) -> MeshClusters:
    """One triangle a cluster, each a sphere of ``radius`` about the mesh's origin
    with the cone of normals ``(axis, cos)`` given."""
    n = len(cones)
    return MeshClusters(
        indices=np.zeros((n, 3), np.uint32), first=np.arange(n) * 3, count=np.full(n, 3),
        sphere=np.tile(np.float32([0, 0, 0, radius]), (n, 1)), cone=np.float32(cones),
    )  # fmt: skip


def _objects(models: list) -> ObjectTable:
    t = ObjectTable.empty()
    model = np.float32(models)
    t.entity, t.mesh = np.arange(1, len(models) + 1), np.zeros(len(models), np.int32)
    t.model, t.normal = model, normal_matrices(model)
    return t


def _away(phi: float) -> list:
    """A cone of half-angle acos(0.9) whose axis is ``phi`` degrees from the
    direction away from an eye on +z."""
    a = np.radians(phi)
    return [np.sin(a), 0.0, -np.cos(a), 0.9]


def test_a_cluster_is_culled_when_its_normals_all_turn_from_the_eye_by_the_cone_test():
    # eye 5 m up +z: a cluster (radius 0.1) turned away is dropped while
    # 5 cos(phi + acos 0.9) >= 0.1, i.e. up to phi = 63.7 degrees off straight away
    cl = _clusters([[0, 0, 1, 0.9], _away(0), _away(60), _away(65), [0, 0, -1, -1.0]])
    views = one_view([0.0, 0.0, 5.0], [0.0, 0.0, 0.0])
    vis = cluster_visible(_objects([np.eye(4)]), views, view_planes(views), np.array([0]),
                          np.array([0]), cl)[0]  # fmt: skip
    assert vis.tolist() == [True, False, False, True, True]  # the last: no cone, never culled


def test_culling_by_facing_needs_an_even_scale_and_measures_in_world_units():
    # Four instances of a cluster turned away from the eye (0.3 m above the first):
    # scaled 2 (radius 0.2, 0.9 x 0.3 >= 0.2: dropped); stretched (1, 1, 1.5)
    # (normals bent: kept); scaled (10, 10, 10.0005), even within 1e-4 (dropped);
    # (10, 10, 10.02) (kept).
    cl = _clusters([_away(0)])
    models = [np.diag([2.0, 2.0, 2.0, 1.0]), np.diag([1.0, 1.0, 1.5, 1.0]),
              np.diag([10.0, 10.0, 10.0005, 1.0]), np.diag([10.0, 10.0, 10.02, 1.0])]  # fmt: skip
    for m in models[2:]:
        m[2, 3] = -5.0  # 5 m further down the view
    views = one_view([0.0, 0.0, 0.3], [0.0, 0.0, 0.0], 90.0)
    n = np.arange(4)
    vis = cluster_visible(_objects(models), views, view_planes(views), n, np.zeros(4, int), cl)
    assert vis[:, 0].tolist() == [False, True, False, True]
    # nearer than 0.2 / 0.9 = 0.22 m the sphere may hold the eye's side: kept
    views = one_view([0.0, 0.0, 0.2], [0.0, 0.0, 0.0], 90.0)
    assert cluster_visible(_objects(models[:1]), views, view_planes(views), n[:1], n[:1], cl)[0, 0]


def test_a_turned_stretched_mesh_is_culled_by_its_largest_stretch():
    # Turned 45 degrees about x, scaled (1, 1, 3): the cluster's sphere (0.1) grows
    # to 0.3; 0.25 m beyond the window's plane x <= 9.5 it still reaches into it.
    cl = _clusters([[0, 0, 1, -1.0]])
    model = trs(np.float32([[9.75, 0, 0]]), rotation_ypr([0, 45, 0])[None],
                np.float32([[1, 1, 3]]))[0]  # fmt: skip
    views = one_view([9.75, 0.0, 5.0], [9.75, 0.0, 0.0])
    views.cone = np.tile(np.float32([0, 0, 0, 1]), (1, 4, 1))
    views.cone[0, 0] = [-1, 0, 0, 9.5]
    planes = view_planes(views)
    vis = cluster_visible(_objects([model]), views, planes, np.array([0]), np.array([0]), cl)
    assert vis[0, 0]
    views.cone[0, 0] = [-1, 0, 0, 9.4]  # 0.35 m beyond it: out
    vis = cluster_visible(_objects([model]), views, view_planes(views), np.array([0]),
                          np.array([0]), cl)  # fmt: skip
    assert not vis[0, 0]


def test_view_planes_are_the_frustum_the_window_and_the_mirror_plane_made_unit():
    views = one_view([0.0, 0.0, 5.0], [0.0, 0.0, 0.0])
    views.cone = np.float32([[[0, 0, 2, 4], [0, 0, 0, 1], [0.5, 0, 0, 0.25], [0, 0, 0, 1]]])
    planes = view_planes(views, np.float32([[0, 3, 0, 3]]))
    assert planes.shape == (1, 11, 4)
    assert np.allclose(planes[0, :6], frustum_planes(views.view_proj)[0], atol=1e-6)
    want = [[0, 0, 1, 2], [0, 0, 0, 1], [1, 0, 0, 0.5], [0, 0, 0, 1], [0, 1, 0, 1]]
    assert np.allclose(planes[0, 6:], want, atol=1e-6)  # a (0, 0, 0, 1) plane cuts nothing


def test_meshes_without_clusters_or_with_one_are_drawn_whole_and_two_are_culled():
    objects = _objects([np.eye(4)] * 3)
    views = one_view([0.0, 0.0, 5.0], [0.0, 0.0, 0.0])
    planes = view_planes(views)
    two = _clusters([[0, 0, 1, 0.9], _away(0)])  # the second faces away from the eye
    n, v = np.array([0, 1, 2]), np.zeros(3, int)
    inst, cmds = cluster_commands(objects, views, planes, n, v, np.array([0, 1, 2]),
                                  np.array([1, 1, 1]), [None, _clusters([_away(0)]), two])  # fmt: skip
    # mesh 0: no clusters; mesh 1: one (drawn whole even turned away); mesh 2: the
    # first cluster's 3 indices
    assert cmds.tolist() == [[0, 1, 0, -1], [1, 1, 0, -1], [2, 1, 0, 3]]
    assert inst.tolist() == [[0, 0], [1, 0], [2, 0]]
    # no cluster list at all (the naive method): every mesh whole
    meshes, counts = np.array([0, 1]), np.array([2, 1])
    inst, cmds = cluster_commands(objects, views, planes, n, v, meshes, counts, [])
    assert cmds.tolist() == [[0, 2, 0, -1], [1, 1, 0, -1]]
    assert inst.tolist() == [[0, 0], [1, 0], [2, 0]]
    # nothing to draw: empty int32 tables, no stray instance
    inst, cmds = cluster_commands(objects, views, planes, n[:0], v[:0], n[:0], n[:0], [two])
    assert (inst.shape, inst.dtype, cmds.shape, cmds.dtype) == ((0, 2), np.int32, (0, 4), np.int32)
