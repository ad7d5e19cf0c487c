"""The depth march (engine/parallax.py): numpy against a brute-force intersection
of the ray with the captured depths, and the shader against numpy."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.parallax import (
    DEPTH_REACH,
    DEPTH_SHADER_DEFINES,
    DEPTH_STEPS,
    box_exit_t,
    cube_depths,
    depth_march,
    major,
)

CENTER, HALF = np.array([0.0, 1.4, 0.0]), np.array([3.0, 1.4, 3.0])
C = np.array([0.0, 1.4, -2.9])  # the capture point: a mirror on the -z wall


def scene_z(ball_c, ball_r):
    """The face depth a capture at C sees along q: a ball in the box (exact)."""

    def seen_z(q):
        u = q / np.linalg.norm(q, axis=-1, keepdims=True)
        t_wall = box_exit_t(np.broadcast_to(C, u.shape), u, CENTER, HALF)
        oc = C - ball_c
        b = np.einsum("...i,i->...", u, oc)
        disc = b * b - (oc @ oc - ball_r**2)
        t_ball = np.where(disc > 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
        t = np.where(t_ball > 0, np.minimum(t_ball, t_wall), t_wall)
        return t * major(u)

    return seen_z


def brute(p, d, t_box, seen_z, n=4000):
    """The first point of the ray behind the captured depths, sampled finely."""
    t = np.linspace(0, t_box * DEPTH_REACH, n)[1:]
    q = p - C + d * t[:, None]
    behind = major(q) - seen_z(q) >= 0
    return (q[np.argmax(behind)], t[np.argmax(behind)]) if behind.any() else (None, None)


@settings(max_examples=200, deadline=None)
@given(
    st.tuples(st.floats(-1.0, 1.0), st.floats(0.6, 2.2)),  # point on the mirror
    st.tuples(st.floats(-0.8, 0.8), st.floats(-0.6, 0.6)),  # ray's slant
    st.tuples(st.floats(-2, 2), st.floats(0.4, 2.4), st.floats(-2.2, 2.0)),  # ball
    st.floats(0.15, 0.6),
)
def test_march_finds_what_brute_force_finds(at, slant, ball, radius):
    p = np.array([at[0], at[1], C[2]])
    d = np.array([slant[0], slant[1], 1.0])
    d /= np.linalg.norm(d)
    ball = np.array(ball)
    seen_z = scene_z(ball, radius)
    t_box = box_exit_t(p, d, CENTER, HALF)
    got, hit = depth_march(p[None], d[None], C, np.array([t_box]), seen_z)
    want, t_want = brute(p, d, t_box, seen_z)
    if want is None:  # nothing in the way: the box
        np.testing.assert_allclose(got[0], p - C + d * t_box, atol=1e-9)
        assert not hit[0]
        return
    # Compare where the ray really meets the ball seen from C (a continuous
    # crossing) and the linear search brackets that crossing (no thinner miss).
    dt = t_box * DEPTH_REACH / DEPTH_STEPS
    q = p - C + d * (dt * np.arange(1, DEPTH_STEPS + 1))[:, None]
    first = np.argmax(major(q) - seen_z(q) >= 0)
    eps = 1e-3
    before = major(want - d * eps) - seen_z((want - d * eps)[None])[0]
    if hit[0] and before > -0.2 and abs(dt * (first + 1) - t_want) < dt:
        np.testing.assert_allclose(got[0], want, atol=dt / 2**4)


def test_march_on_an_example_hits_the_ball_front():
    ball, r = np.array([0.0, 1.4, -1.0]), 0.3
    p, d = np.array([[0.0, 1.4, C[2]]]), np.array([[0.0, 0.0, 1.0]])
    got, hit = depth_march(p, d, C, box_exit_t(p, d, CENTER, HALF), scene_z(ball, r))
    assert hit[0]
    np.testing.assert_allclose(got[0], ball - [0, 0, r] - C, atol=1e-3)


def test_shader_matches_numpy(gl_context):
    """depth_direction in parallax.glsl, on a cube of depths, against depth_march."""
    from engine.gl import rawgl as gl
    from engine.gl.shaders import load_source
    from engine.render.planner import CAPTURE_FAR as f
    from engine.render.planner import CAPTURE_NEAR as n

    size = 64
    seen = scene_z(np.array([0.5, 1.2, -1.0]), 0.4)
    # Texel centres' directions, GL's face orientation (sc, tc per face).
    s = (np.arange(size) + 0.5) / size * 2 - 1
    tc, sc = np.meshgrid(s, s, indexing="ij")
    one = np.ones_like(sc)
    faces = [(one, -tc, -sc), (-one, -tc, sc), (sc, one, tc), (sc, -one, -tc),
             (sc, -tc, one), (-sc, -tc, -one)]  # fmt: skip
    dirs = np.stack([np.stack(fc, -1) for fc in faces])  # (6, size, size, 3)
    z = seen(dirs)
    depth = ((f - n * f / z) / (f - n)).astype(np.float32)  # what a depth buffer holds
    tex = gl.layered_texture(gl.GL_TEXTURE_CUBE_MAP_ARRAY, 0x822E, size, 6, filter=gl.GL_NEAREST)
    gl.write_layers(tex, size, size, 6, 0x1903, 0x1406, depth.tobytes())  # GL_RED, GL_FLOAT

    rng = np.random.default_rng(3)
    m = 512
    p = np.column_stack([rng.uniform(-1, 1, m), rng.uniform(0.6, 2.2, m), np.full(m, C[2])])
    d = np.column_stack([rng.uniform(-0.8, 0.8, m), rng.uniform(-0.6, 0.6, m), np.ones(m)])
    t_box = box_exit_t(p, d, CENTER, HALF)
    want, _ = depth_march(p, d, C, t_box, cube_depths(z))
    want /= np.linalg.norm(want, axis=1, keepdims=True)

    inc = load_source("parallax.glsl", defines=DEPTH_SHADER_DEFINES).text.split("\n", 1)[1]
    prog = gl_context.compute_shader(
        "#version 450\n"
        + "\n".join(f"#define {k} {v}" for k, v in DEPTH_SHADER_DEFINES.items())
        + """
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer In { vec4 rays[]; };
layout(std430, binding = 1) writeonly buffer Out { vec4 dirs[]; };
layout(binding = 0) uniform samplerCubeArray depth;
uniform vec3 capture;
"""
        + inc.replace("#version 450", "")
        + """
void main() {
    uint i = gl_GlobalInvocationID.x;
    vec3 dir = depth_direction(depth, 0.0, rays[2 * i].xyz, rays[2 * i + 1].xyz, capture,
                               rays[2 * i].w);
    dirs[i] = vec4(normalize(dir), 0.0);
}"""
    )
    prog["capture"].value = tuple(float(v) for v in C)
    rays = np.zeros((m, 2, 4), "f4")
    rays[:, 0, :3], rays[:, 0, 3], rays[:, 1, :3] = p, t_box, d
    src, out = gl_context.buffer(rays.tobytes()), gl_context.buffer(reserve=m * 16)
    src.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    gl.bind_texture(0, gl.GL_TEXTURE_CUBE_MAP_ARRAY, tex)
    prog.run(group_x=m // 64)
    got = np.frombuffer(out.read(), "f4").reshape(m, 4)[:, :3]
    gl.bind_texture(0, gl.GL_TEXTURE_CUBE_MAP_ARRAY, 0)
    gl.delete_texture(tex)
    for obj in (src, out, prog):
        obj.release()
    close = np.linalg.norm(got - want, axis=1) < 2e-3
    assert close.mean() >= 0.97, f"{1 - close.mean():.3f} of the rays differ"  # texel ties
    assert gl_context.error == "GL_NO_ERROR"
