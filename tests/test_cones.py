"""cones.py: the windows of a cube face hold every direction a viewer can sample."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.gl.packing import window_ndc
from engine.math3d import cube_face_views_batch, frustum_planes, look_at, perspective, rotation_ypr
from engine.render.cones import (
    EMPTY,
    FACE_AXES,
    FACE_SIGN,
    MARGIN_TEXELS,
    NO_PLANES,
    clipped_cone,
    merge_windows,
    pair_face_rects,
    window_planes,
    window_rects,
)
from engine.render.frame import CAPTURE_FAR, CAPTURE_NEAR, KIND_CODES, MirrorTable


def one_mirror(center, yaw, pitch, half) -> MirrorTable:
    rot = rotation_ypr([yaw, pitch, 0.0]).astype(np.float32)
    z = np.zeros((1, 3), np.float32)
    return MirrorTable(
        entity=np.array([1]), names=["m"], center=np.float32([center]),
        normal=rot[None, :, 2], right=rot[None, :, 0], up=rot[None, :, 1],
        half_size=np.float32([half]), kind=np.int32([KIND_CODES["recursive"]]),
        slot=np.int32([0]), resolution=np.int32([256]), box_center=z,
        box_rotation=np.eye(3, dtype=np.float32)[None], box_half=z + 1,
        box_enabled=np.array([False]), bump=np.zeros((1, 4), np.float32),
        tint=np.ones((1, 4), np.float32), update=["always"],
    )  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(
    yaw=st.floats(-180, 180), pitch=st.floats(-60, 60), dist=st.floats(0.5, 8),
    side=st.floats(-3, 3), lift=st.floats(-2, 2), look=st.floats(-40, 40),
    framed=st.booleans(), seed=st.integers(0, 2**16),
)  # fmt: skip
def test_every_sampled_direction_lies_in_its_face_window(
    yaw, pitch, dist, side, lift, look, framed, seed
):
    m = one_mirror([0.0, 1.6, 0.0], yaw, pitch, [1.0, 0.75])
    n, right, up = m.normal[0], m.right[0], m.up[0]
    eye = m.center[0] + dist * n + side * right + lift * up
    target = m.center[0] + look / 20 * right
    view_proj = perspective(50.0, 16 / 9, 0.1, 100.0) @ look_at(eye, target)
    planes = frustum_planes(view_proj)[0][:4] if framed else NO_PLANES
    dirs, valid = clipped_cone(m, np.array([0]), np.float32([eye]), planes[None])
    win = pair_face_rects(dirs, valid)[0]
    # Points of the mirror that the viewer sees (inside its frustum), and the
    # direction each samples: from the viewer mirrored in the plane, through it.
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-1, 1, (400, 2))
    pts = m.center[0] + uv[:, :1] * right * 1.0 + uv[:, 1:] * up * 0.75
    inside = (pts @ planes[:, :3].T + planes[:, 3] >= 0).all(axis=1)
    mirrored = eye - 2 * np.dot(eye - m.center[0], n) * n
    d = pts[inside] - mirrored
    if not len(d):
        return
    major = np.abs(d).argmax(axis=1)
    for k in range(len(d)):
        a = major[k]
        f = 2 * a + (d[k, a] < 0)
        assert FACE_SIGN[f] * d[k, FACE_AXES[f][0]] > 0
        u = d[k, FACE_AXES[f][1]] / abs(d[k, a])
        v = d[k, FACE_AXES[f][2]] / abs(d[k, a])
        # ... and so do the texels bilinear filtering reads beside it (within
        # the face; across an edge they are the next face's)
        lo_u, hi_u, lo_v, hi_v = win[f]
        du = MARGIN_TEXELS * 2.0 / m.resolution[0]
        assert lo_u - 1e-4 <= max(u - du, -1) and min(u + du, 1) <= hi_u + 1e-4, (f, u, win[f])
        assert lo_v - 1e-4 <= max(v - du, -1) and min(v + du, 1) <= hi_v + 1e-4, (f, v, win[f])


def test_a_viewer_framing_part_of_the_mirror_gets_a_smaller_window():
    m = one_mirror([0.0, 1.6, 0.0], 0.0, 0.0, [1.0, 0.75])
    eye = np.float32([0.0, 1.6, 3.0])
    whole, valid = clipped_cone(m, np.array([0]), eye[None], NO_PLANES[None])
    full = pair_face_rects(whole, valid)[0]
    # A narrow frustum looking at the mirror's right edge sees only part of it.
    view_proj = perspective(10.0, 1.0, 0.1, 100.0) @ look_at(eye, [0.9, 1.6, 0.0])
    part, pvalid = clipped_cone(m, np.array([0]), eye[None], frustum_planes(view_proj)[0][None, :4])
    some = pair_face_rects(part, pvalid)[0]
    face = 4  # +Z: the mirror faces +Z, so the camera behind it mirrored looks along +Z
    area = lambda w: (w[1] - w[0]) * (w[3] - w[2])  # noqa: E731
    assert 0 < area(some[face]) < 0.5 * area(full[face])


def rects_on_face(face: int, *windows) -> np.ndarray:
    """(P,6,4) viewers' windows, each on one face only."""
    out = np.tile(EMPTY, (len(windows), 6, 1))
    out[:, face] = windows
    return out


def test_viewers_far_apart_on_a_face_get_a_window_each_and_close_ones_share_one():
    apart = rects_on_face(2, [-0.9, -0.6, -0.9, -0.6], [0.6, 0.9, 0.6, 0.9])
    got = merge_windows(np.array([0, 0]), apart, per_window=0.02)
    assert got.face.tolist() == [2, 2] and got.mirror.tolist() == [0, 0]
    assert np.allclose(sorted(got.bounds.tolist()), sorted(apart[:, 2].tolist()))
    # One box for both would cost 0.81 of the face; two windows 2 x 0.0225 + 2 x 0.02.
    # Overlapping most of each other: 2 x (0.16 + 0.02) for two, 0.25 + 0.02 for one.
    close = rects_on_face(2, [-0.5, 0.3, -0.5, 0.3], [-0.3, 0.5, -0.3, 0.5])
    got = merge_windows(np.array([0, 0]), close, per_window=0.02)
    assert got.bounds.tolist() == [[-0.5, 0.5, -0.5, 0.5]]
    # inf: one window per face, whatever it costs; other mirrors' faces stay apart.
    got = merge_windows(np.array([0, 0, 1]), np.concatenate([apart, apart[:1]]), np.inf)
    assert got.mirror.tolist() == [0, 1] and got.face.tolist() == [2, 2]
    assert np.allclose(got.bounds[0], [-0.9, 0.9, -0.9, 0.9])


@settings(max_examples=60, deadline=None)
@given(
    boxes=st.lists(
        st.tuples(st.integers(0, 2), st.integers(0, 5), st.floats(-1, 1), st.floats(-1, 1),
                  st.floats(0, 1), st.floats(0, 1)),
        min_size=1, max_size=12,
    ),
    cost=st.sampled_from([0.0, 0.01, 0.05, 1.0, np.inf]),
)  # fmt: skip
def test_merged_windows_hold_every_viewers_window(boxes, cost):
    mirror = np.array([b[0] for b in boxes])
    rects = np.tile(EMPTY, (len(boxes), 6, 1))
    for p, (_, face, u, v, w, h) in enumerate(boxes):
        rects[p, face] = [u, min(u + w, 1.0), v, min(v + h, 1.0)]
    got = merge_windows(mirror, rects, cost)
    for p, (m, face, *_) in enumerate(boxes):
        r = rects[p, face]
        mine = got.bounds[(got.mirror == m) & (got.face == face)]
        held = ((mine[:, [0, 2]] <= r[[0, 2]]) & (mine[:, [1, 3]] >= r[[1, 3]])).all(axis=1)
        assert held.any(), (r, mine)
    # Never more windows than viewers, and one per face when a window costs too much.
    pairs = {(b[0], b[1]) for b in boxes}
    assert len(got.bounds) <= len(boxes)
    if cost == np.inf:
        assert len(got.bounds) == len(pairs)


def boxed_mirror(center, yaw, half, box_center, box_half) -> MirrorTable:
    m = one_mirror(center, yaw, 0.0, half)
    m.box_enabled[:] = True
    m.box_center[:] = box_center
    m.box_half[:] = box_half
    return m


@settings(max_examples=60, deadline=None)
@given(
    yaw=st.floats(-40, 40), dist=st.floats(1.0, 9.0), side=st.floats(-3, 3),
    lift=st.floats(-1.4, 1.4), low=st.floats(0.3, 2.0), framed=st.booleans(),
    look=st.floats(-30, 30), seed=st.integers(0, 2**16),
    boxed=st.booleans(),
)  # fmt: skip
def test_every_box_point_a_viewer_samples_lies_in_its_face_window(
    yaw, dist, side, lift, low, framed, look, seed, boxed
):
    # A mirror before the -z wall of a box room, corrected against the room: a pixel
    # of the mirror samples the cube toward where its reflected ray leaves the
    # box, seen from the capture point. Every such direction (and the texels
    # filtering reads beside it) must lie in the windows of its face. Without
    # the box (``boxed`` False) the cube is sampled along the ray itself.
    from engine.parallax import box_exit
    from engine.render.cones import inside_box, viewer_face_rects

    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    m = boxed_mirror([0.0, low + 0.6, -3.9], yaw, [1.5, 0.6], box_center, box_half)
    m.box_enabled[:] = boxed
    assert inside_box(m)[0]  # (one poking through the wall keeps whole faces)
    n, right, up, c = m.normal[0], m.right[0], m.up[0], m.center[0]
    eye = c + dist * n + side * right + lift * up
    eye[1] = np.clip(eye[1], 0.2, 3.3)
    eye = np.clip(eye, -box_half + box_center + 0.1, box_half + box_center - 0.1)
    if np.dot(eye - c, n) < 0.5:
        return
    view_proj = perspective(60.0, 16 / 9, 0.1, 100.0) @ look_at(eye, c + look / 20 * right)
    planes = frustum_planes(view_proj)[0][:4] if framed else NO_PLANES
    dirs, valid = clipped_cone(m, np.array([0]), np.float32([eye]), planes[None])
    _, wins = viewer_face_rects(m, np.array([0]), np.float32([eye]), planes[None])
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-1, 1, (600, 2))
    pts = c + uv[:, :1] * right * 1.5 + uv[:, 1:] * up * 0.6
    inside = (pts @ planes[:, :3].T + planes[:, 3] >= 0).all(axis=1)
    mirrored = eye - 2 * np.dot(eye - c, n) * n
    rays = pts[inside] - mirrored
    if not len(rays):
        return
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    d = box_exit(pts[inside], rays, box_center, box_half) - c if boxed else rays
    du = MARGIN_TEXELS * 2.0 / m.resolution[0]
    for k in range(len(d)):
        a = int(np.abs(d[k]).argmax())
        f = 2 * a + (d[k, a] < 0)
        u = d[k, FACE_AXES[f][1]] / abs(d[k, a])
        v = d[k, FACE_AXES[f][2]] / abs(d[k, a])
        # the texels filtering reads around it, in one window or the next (the
        # windows of two box faces meet where the ray leaves by a box edge)
        for pu, pv in ((u, v), (u - du, v - du), (u + du, v - du), (u - du, v + du), (u + du, v + du)):
            pu, pv = np.clip(pu, -1, 1), np.clip(pv, -1, 1)
            ok = [lo_u - 1e-4 <= pu <= hi_u + 1e-4 and lo_v - 1e-4 <= pv <= hi_v + 1e-4
                  for lo_u, hi_u, lo_v, hi_v in wins[:, f]]  # fmt: skip
            assert any(ok), (f, u, v, pu, pv, wins[:, f])


def test_a_mirror_poking_through_its_parallax_box_keeps_whole_faces():
    # Its rays start outside the box there (the wall hides that part of it, the
    # windows assume rays that leave the box beyond the mirror): not clipped.
    from engine.render.cones import cone_eligible, inside_box

    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    flush = boxed_mirror([0.0, 1.6, -4.93], 0.0, [1.5, 0.6], box_center, box_half)
    turned = boxed_mirror([0.0, 1.6, -4.93], 30.0, [1.5, 0.6], box_center, box_half)
    assert inside_box(flush)[0] and cone_eligible(flush)[0]
    assert not inside_box(turned)[0] and not cone_eligible(turned)[0]
    turned.box_enabled[:] = False  # without a box its rays need none
    assert cone_eligible(turned)[0]


@settings(max_examples=60, deadline=None)
@given(
    u=st.lists(st.floats(-1, 1), min_size=2, max_size=2),
    v=st.lists(st.floats(-1, 1), min_size=2, max_size=2),
    face=st.integers(0, 5), seed=st.integers(0, 2**16),
)  # fmt: skip
def test_a_windows_ndc_numbers_cut_the_points_its_planes_cut(u, v, face, seed):
    """The GPU clips a capture's geometry by its window as four numbers in NDC
    (packing.window_ndc, common.glsl window_distances); the CPU culls by the
    window's planes through the capture point (Views.cone). The two keep the
    same points of the face's view."""
    center = np.float32([[0.5, 1.5, -2.0]])
    win = np.float32([[min(u), max(u), min(v), max(v)]])
    f = np.array([face])
    view_proj = (perspective(90.0, 1.0, CAPTURE_NEAR, CAPTURE_FAR)
                 @ cube_face_views_batch(center)[0, face])  # fmt: skip
    planes = window_planes(center, f, win)[0]
    ndc = window_ndc(window_rects(view_proj[None], center, f, win))[0]
    rng = np.random.default_rng(seed)
    p = np.hstack([center + rng.normal(size=(400, 3)) * 3.0, np.ones((400, 1))])
    clip = p @ view_proj.T.astype(np.float64)
    front = clip[:, 3] > CAPTURE_NEAR
    by_planes = (p @ planes.T.astype(np.float64) >= 0).all(axis=1)
    x, y, w = clip[:, 0], clip[:, 1], clip[:, 3]
    by_ndc = (x - ndc[0] * w >= 0) & (ndc[2] * w - x >= 0) & (y - ndc[1] * w >= 0) & (ndc[3] * w - y >= 0)
    on_screen = (np.abs(x) <= w) & (np.abs(y) <= w)  # what the frustum keeps anyway
    margin = np.minimum.reduce([x - ndc[0] * w, ndc[2] * w - x, y - ndc[1] * w, ndc[3] * w - y])
    clear = np.abs(margin) > 1e-4 * w  # not on a window's edge, where rounding decides
    keep = front & on_screen & clear
    np.testing.assert_array_equal(by_ndc[keep], by_planes[keep])


def test_a_ring_of_windows_round_a_face_becomes_one():
    # What a parallax box's walls give a face seen past a mirror: four strips
    # round its middle and the middle itself. Merged two at a time no box pays
    # (each pair's box is mostly empty), but the five together cost 1.33 faces
    # plus five clears against one face and one clear.
    ring = rects_on_face(
        3,
        [-0.4, 0.4, -0.2, 0.2],  # the far wall, in the middle
        [-1.0, 1.0, -1.0, -0.17],  # floor
        [-1.0, 1.0, 0.17, 1.0],  # ceiling
        [0.36, 1.0, -0.65, 0.65],  # right wall
        [-1.0, -0.36, -0.65, 0.65],  # left wall
    )
    got = merge_windows(np.zeros(5, np.int64), ring, per_window=0.02)
    assert got.face.tolist() == [3]
    assert got.bounds.tolist() == [[-1.0, 1.0, -1.0, 1.0]]
    # Strips that do not meet stay apart: their box would be mostly empty.
    corners = rects_on_face(3, [-1.0, -0.1, -1.0, -0.45], [-1.0, -0.1, 0.45, 1.0],
                            [-1.0, -0.8, -0.6, 0.6])  # fmt: skip
    got = merge_windows(np.zeros(3, np.int64), corners, per_window=0.02)
    assert len(got.face) == 3


@settings(max_examples=60, deadline=None)
@given(
    yaw=st.floats(-40, 40), dist=st.floats(0.6, 9.0), side=st.floats(-3, 3),
    lift=st.floats(-1.4, 1.4), low=st.floats(0.3, 2.0), boxed=st.booleans(),
    hold=st.floats(0.05, 0.6), seed=st.integers(0, 2**16),
)  # fmt: skip
def test_held_windows_hold_what_every_eye_near_theirs_samples(
    yaw, dist, side, lift, low, boxed, hold, seed
):
    # A walking camera keeps the windows made where it stood (planner.py): they
    # must hold every direction sampled from anywhere within the hold radius,
    # looking anywhere, or the mirror shows texels nobody rendered.
    from engine.parallax import box_exit
    from engine.render.cones import hold_radius, sampled_windows

    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    m = boxed_mirror([0.0, low + 0.6, -3.9], yaw, [1.5, 0.6], box_center, box_half)
    m.box_enabled[:] = boxed
    n, right, up, c = m.normal[0], m.right[0], m.up[0], m.center[0]
    eye = c + dist * n + side * right + lift * up
    eye[1] = np.clip(eye[1], 0.2, 3.3)
    eye = np.clip(eye, -box_half + box_center + 0.1, box_half + box_center - 0.1)
    r = hold_radius(m, np.array([0]), eye, hold)
    assert 0 < r <= hold
    ok, wins = sampled_windows(m, np.array([0]), np.array([True]), eye, np.zeros((1, 1), bool),
                               {}, None, None, 0.02, hold=r)  # fmt: skip
    if not ok[0]:
        return  # whole faces: nothing to miss
    rng = np.random.default_rng(seed)
    toward = rng.normal(size=(6, 3))
    eyes = eye + r * toward / np.linalg.norm(toward, axis=1, keepdims=True)  # on the ball's edge
    uv = rng.uniform(-1, 1, (300, 2))
    pts = c + uv[:, :1] * right * 1.5 + uv[:, 1:] * up * 0.6
    du = MARGIN_TEXELS * 2.0 / m.resolution[0]
    for e in eyes:
        if np.dot(e - c, n) <= 0:
            continue  # behind the mirror: it sees the grey back
        mirrored = e - 2 * np.dot(e - c, n) * n
        rays = pts - mirrored
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        d = box_exit(pts, rays, box_center, box_half) - c if boxed else rays
        for k in range(len(d)):
            a = int(np.abs(d[k]).argmax())
            f = 2 * a + (d[k, a] < 0)
            u = d[k, FACE_AXES[f][1]] / abs(d[k, a])
            v = d[k, FACE_AXES[f][2]] / abs(d[k, a])
            mine = wins.bounds[wins.face == f]
            for pu, pv in ((u, v), (u - du, v - du), (u + du, v - du), (u - du, v + du), (u + du, v + du)):
                pu, pv = np.clip(pu, -1, 1), np.clip(pv, -1, 1)
                inside = [b[0] - 1e-4 <= pu <= b[1] + 1e-4 and b[2] - 1e-4 <= pv <= b[3] + 1e-4
                          for b in mine]  # fmt: skip
                assert any(inside), (f, u, v, pu, pv, mine)


def test_an_eye_that_could_cross_a_box_plane_keeps_whole_faces_when_held():
    # The box's windows count rays toward each face from the mirrored eye; one
    # that may cross a face's plane within the hold could send rays out by a face
    # the eye given sends none to. The mirror is then not clipped while held.
    from engine.render.cones import held_viewers, sampled_windows

    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    m = boxed_mirror([0.0, 1.6, -3.9], 0.0, [1.5, 0.6], box_center, box_half)
    near_wall = np.float32([4.85, 1.6, 0.0])  # 0.15 m from the +x wall (mirrored: too)
    middle = np.float32([0.0, 1.6, 0.0])
    assert held_viewers(m, np.array([0, 0]), np.stack([near_wall, middle]), 0.25).tolist() == [
        False, True,
    ]  # fmt: skip
    args = (m, np.array([0]), np.array([True]))
    for eye, clipped in ((near_wall, False), (middle, True)):
        ok, _ = sampled_windows(*args, eye, np.zeros((1, 1), bool), {}, None, None, 0.02, hold=0.25)
        assert ok[0] == clipped
        ok, _ = sampled_windows(*args, eye, np.zeros((1, 1), bool), {}, None, None, 0.02)
        assert ok[0]  # (exact: clipped either way)
