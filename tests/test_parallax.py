"""Parallax correction: numpy against brute force, and the shader against numpy."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.math3d import rotation_ypr
from engine.parallax import box_exit, corrected_direction

coord = st.floats(-0.999, 0.999)
direction = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda d: np.linalg.norm(d) > 1e-3
)
half = st.tuples(*[st.floats(0.2, 8.0)] * 3)
angles = st.tuples(st.floats(-180, 180), st.floats(-89, 89), st.floats(-180, 180))


def brute_exit(p, d, center, half_size, rotation):
    """March along the ray until it leaves the box (slow, obviously right)."""
    d = d / np.linalg.norm(d)
    local = lambda q: np.abs((q - center) @ rotation) <= half_size + 1e-9  # noqa: E731
    lo, hi = 0.0, 4 * np.linalg.norm(half_size) + 1
    for _ in range(80):  # bisection on "still inside"
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if local(p + d * mid).all() else (lo, mid)
    return p + d * lo


@settings(max_examples=300, deadline=None)
@given(st.tuples(coord, coord, coord), direction, half, angles, st.tuples(*[st.floats(-5, 5)] * 3))
def test_exit_point_matches_brute_force(frac, d, half_size, ypr, center):
    rot = rotation_ypr(ypr).astype(np.float64)
    h = np.array(half_size)
    c = np.array(center)
    p = c + rot @ (np.array(frac) * h)  # a point inside the oriented box
    d = np.array(d)
    got = box_exit(p, d, c, h, rot)
    want = brute_exit(p, d, c, h, rot)
    np.testing.assert_allclose(got, want, atol=1e-5 * max(1.0, h.max()))


@settings(max_examples=200, deadline=None)
@given(direction, half)
def test_zero_components_and_surface_points_give_finite_directions(d, half_size):
    h = np.array(half_size)
    d = np.array(d)
    d[np.abs(d) < 0.3] = 0.0  # axis-aligned and diagonal rays
    if not np.any(d):
        d = np.array([0.0, 0.0, 1.0])
    for p in (np.zeros(3), h.copy(), -h, h * [1, -1, 0.5], h * 1.001):  # inside, corners, outside
        out = corrected_direction(p, d, np.zeros(3), np.zeros(3), h)
        assert np.all(np.isfinite(out))
        assert np.linalg.norm(out) > 0


def test_box_exit_on_an_axis_aligned_example():
    hit = box_exit(np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), [0, 2, 0], [6, 2, 6])
    np.testing.assert_allclose(hit, [6, 1, 0])


def test_shader_matches_numpy(gl_context):
    """Run parallax.glsl on the GPU for many rays and compare with engine.parallax."""
    from engine.gl.shaders import load_source

    rng = np.random.default_rng(7)
    n = 256
    rot = rotation_ypr([30, 10, -20]).astype(np.float64)
    center, h = np.array([0.5, 2.0, -1.0]), np.array([6.0, 2.0, 4.0])
    p = center + (rng.uniform(-1, 1, (n, 3)) * h) @ rot.T
    d = rng.normal(size=(n, 3))
    d[::7, 0] = 0.0  # exact zeros too
    capture = np.array([1.0, 1.5, 0.0])
    want = corrected_direction(p, d, capture, center, h, rot)
    want /= np.linalg.norm(want, axis=1, keepdims=True)

    inc = load_source("parallax.glsl").text
    prog = gl_context.compute_shader(
        """#version 450
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer In { vec4 rays[]; };
layout(std430, binding = 1) writeonly buffer Out { vec4 dirs[]; };
uniform vec3 capture, center, half_size, ax, ay, az;
"""
        + inc
        + """
void main() {
    uint i = gl_GlobalInvocationID.x;
    vec3 dir = parallax_direction(rays[2 * i].xyz, rays[2 * i + 1].xyz, capture, center,
                                  half_size, ax, ay, az);
    dirs[i] = vec4(normalize(dir), 0.0);
}"""
    )
    for name, value in (("capture", capture), ("center", center), ("half_size", h),
                        ("ax", rot[:, 0]), ("ay", rot[:, 1]), ("az", rot[:, 2])):  # fmt: skip
        prog[name].value = tuple(float(v) for v in value)
    rays = np.zeros((n, 2, 4), "f4")
    rays[:, 0, :3], rays[:, 1, :3] = p, d
    src = gl_context.buffer(rays.tobytes())
    out = gl_context.buffer(reserve=n * 16)
    src.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    prog.run(group_x=n // 64)
    got = np.frombuffer(out.read(), "f4").reshape(n, 4)[:, :3]
    for obj in (src, out, prog):
        obj.release()
    np.testing.assert_allclose(got, want, atol=2e-3)
    assert gl_context.error == "GL_NO_ERROR"
