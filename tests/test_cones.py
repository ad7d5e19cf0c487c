"""cones.py: the windows of a cube face hold every direction a viewer can sample."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.math3d import frustum_planes, look_at, perspective, rotation_ypr
from engine.render.cones import MARGIN_TEXELS, NO_PLANES, clipped_cone
from engine.render.face_windows import (
    FACE_AXES,
    FACE_SIGN,
    pair_face_rects,
)
from engine.render.frame import KIND_CODES, MirrorTable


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
