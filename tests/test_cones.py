"""cones.py: the windows of a cube face hold every direction a viewer can sample."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.math3d import frustum_planes, look_at, perspective, rotation_ypr
from engine.render.cones import FACE_AXES, FACE_SIGN, NO_PLANES, clipped_cone, face_windows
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
    win = face_windows(1, np.array([0]), dirs, valid)[0]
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
        lo_u, hi_u, lo_v, hi_v = win[f]
        assert lo_u - 1e-4 <= u <= hi_u + 1e-4 and lo_v - 1e-4 <= v <= hi_v + 1e-4, (
            f,
            u,
            v,
            win[f],
        )


def test_a_viewer_framing_part_of_the_mirror_gets_a_smaller_window():
    m = one_mirror([0.0, 1.6, 0.0], 0.0, 0.0, [1.0, 0.75])
    eye = np.float32([0.0, 1.6, 3.0])
    whole, valid = clipped_cone(m, np.array([0]), eye[None], NO_PLANES[None])
    full = face_windows(1, np.array([0]), whole, valid)[0]
    # A narrow frustum looking at the mirror's right edge sees only part of it.
    view_proj = perspective(10.0, 1.0, 0.1, 100.0) @ look_at(eye, [0.9, 1.6, 0.0])
    part, pvalid = clipped_cone(m, np.array([0]), eye[None], frustum_planes(view_proj)[0][None, :4])
    some = face_windows(1, np.array([0]), part, pvalid)[0]
    face = 4  # +Z: the mirror faces +Z, so the camera behind it mirrored looks along +Z
    area = lambda w: (w[1] - w[0]) * (w[3] - w[2])  # noqa: E731
    assert 0 < area(some[face]) < 0.5 * area(full[face])
