"""Mesh clusters: every triangle in one, and culling one only when nothing of it can show."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.assets.clusters import MAX_TRIANGLES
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
