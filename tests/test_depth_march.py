"""The depth march (engine/parallax.py): numpy against a brute-force intersection
of the ray with the captured depths, and the shader against numpy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.parallax import (
    DEPTH_FILL_STEP,
    DEPTH_REACH,
    DEPTH_SHADER_DEFINES,
    box_exit_t,
    cube_depths,
    depth_march,
    depth_steps,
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
    got, hit, _ = depth_march(p[None], d[None], C, np.array([t_box]), seen_z)
    want, t_want = brute(p, d, t_box, seen_z)
    if want is None:  # nothing in the way: the box
        np.testing.assert_allclose(got[0], p - C + d * t_box, atol=1e-9)
        assert not hit[0]
        return
    # Compare where the ray really meets the ball seen from C (a continuous
    # crossing) and the linear search brackets that crossing (no thinner miss).
    steps = depth_steps(t_box)
    q = p - C + d * steps[:, None]
    first = np.argmax(major(q) - seen_z(q) >= 0)
    lo = steps[first - 1] if first else 0.0
    eps = 1e-3
    before = major(want - d * eps) - seen_z((want - d * eps)[None])[0]
    if hit[0] and before > -0.2 and lo <= t_want <= steps[first]:
        np.testing.assert_allclose(got[0], want, atol=(steps[first] - lo) / 2**4)


def test_march_on_an_example_hits_the_ball_front():
    ball, r = np.array([0.0, 1.4, -1.0]), 0.3
    p, d = np.array([[0.0, 1.4, C[2]]]), np.array([[0.0, 0.0, 1.0]])
    got, hit, _ = depth_march(p, d, C, box_exit_t(p, d, CENTER, HALF), scene_z(ball, r))
    assert hit[0]
    np.testing.assert_allclose(got[0], ball - [0, 0, r] - C, atol=1e-3)


def test_march_meets_a_hidden_side_and_guesses_behind_an_object():
    """A ray just behind a ball's silhouette (less than DEPTH_THICK) has met its
    side the capture point cannot see; one far behind it, whose box point the
    ball hides too, gets a point of the same wall that the capture saw."""
    ball, r = np.array([0.0, 1.4, -1.5]), 0.4
    seen_z = scene_z(ball, r)
    box = (CENTER, HALF, None)
    # Seen at a slant, into its flank that C does not see (met at (0.39, 1.4, -1.6)).
    p = np.array([[1.3, 1.4, C[2]]])
    d = np.array([[-0.7, 0.0, 1.0]]) / np.linalg.norm([-0.7, 0.0, 1.0])
    got, hit, _ = depth_march(p, d, C, box_exit_t(p, d, CENTER, HALF), seen_z, box)
    assert hit[0]
    np.testing.assert_allclose(got[0] + C, [0.39, 1.4, -1.6], atol=0.03)
    # Past the ball (0.36 m beside it) into its shadow: the far wall there is
    # hidden from C; the guess is on that wall and seen from C.
    p = np.array([[-0.9, 1.4, C[2]]])
    d = np.array([[0.1, 0.0, 1.0]]) / np.linalg.norm([0.1, 0.0, 1.0])
    t_box = box_exit_t(p, d, CENTER, HALF)
    at_box = p - C + d * t_box[:, None]
    assert major(at_box)[0] - seen_z(at_box)[0] > 1.0  # the ball hides it
    got, hit, _ = depth_march(p, d, C, t_box, seen_z, box)
    assert not hit[0]
    wall = got[0] + C
    assert abs(wall[2] - (CENTER[2] + HALF[2])) < 1e-9  # the same wall
    assert abs(major(got) - seen_z(got))[0] < 0.1  # which C saw
    assert np.linalg.norm(wall - (at_box[0] + C)) <= 2 ** 6 * DEPTH_FILL_STEP


def test_in_a_room_a_ray_behind_an_object_keeps_its_hidden_box_point_to_be_shaded():
    """With ``room`` (the level's room box, shaded by the mirror), a ray that passed
    behind the ball to a wall point the ball hides from C too keeps that point,
    flagged unseen, instead of a guess elsewhere; a ray past the ball to a wall
    point C saw, or one onto the ball, is not unseen; without ``room`` none is."""
    ball, r = np.array([0.0, 1.4, -1.5]), 0.4
    seen_z = scene_z(ball, r)
    box = (CENTER, HALF, None)
    p = np.array([[-0.9, 1.4, C[2]], [-0.9, 1.4, C[2]], [0.0, 1.4, C[2]]])
    d = np.array([[0.1, 0.0, 1.0], [-0.4, 0.0, 1.0], [0.0, 0.0, 1.0]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t_box = box_exit_t(p, d, CENTER, HALF)
    at_box = p - C + d * t_box[:, None]
    hidden = major(at_box) - seen_z(at_box) > 1.0
    assert hidden.tolist() == [True, False, True]  # the third's box point: behind the ball
    got, hit, unseen = depth_march(p, d, C, t_box, seen_z, box, room=True)
    assert unseen.tolist() == [True, False, False]  # the third meets the ball
    assert hit.tolist() == [False, False, True]
    np.testing.assert_allclose(got[:2], at_box[:2])
    guess, _, none = depth_march(p, d, C, t_box, seen_z, box)
    assert not none.any()
    assert np.linalg.norm(guess[0] - at_box[0]) > 0.1  # the guess: another point of the wall
    np.testing.assert_allclose(guess[1:], got[1:])


@pytest.mark.parametrize("room", [False, True])
def test_shader_matches_numpy(gl_context, room):
    """depth_direction in parallax.glsl, on a cube of depths, against depth_march
    (``room``: its ROOM_FILL variant, and which rays it leaves unseen)."""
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
    want, _, want_unseen = depth_march(
        p, d, C, t_box, cube_depths(z), (CENTER, HALF, None), room=room
    )
    want /= np.linalg.norm(want, axis=1, keepdims=True)

    defines = {**DEPTH_SHADER_DEFINES, **({"ROOM_FILL": 1} if room else {})}
    inc = load_source("parallax.glsl", defines=defines).text.split("\n", 1)[1]
    prog = gl_context.compute_shader(
        "#version 450\n"
        + "\n".join(f"#define {k} {v}" for k, v in defines.items())
        + """
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer In { vec4 rays[]; };
layout(std430, binding = 1) writeonly buffer Out { vec4 dirs[]; };
layout(binding = 0) uniform samplerCubeArray depth;
uniform vec3 capture;
uniform vec3 center;
uniform vec3 half_size;
"""
        + inc.replace("#version 450", "")
        + """
void main() {
    uint i = gl_GlobalInvocationID.x;
    bool unseen;
    vec3 dir = depth_direction(depth, 0.0, rays[2 * i].xyz, rays[2 * i + 1].xyz, capture,
                               rays[2 * i].w, center, half_size, vec3(1, 0, 0),
                               vec3(0, 1, 0), vec3(0, 0, 1), unseen);
    dirs[i] = vec4(normalize(dir), unseen ? 1.0 : 0.0);
}"""
    )
    for name, value in (("capture", C), ("center", CENTER), ("half_size", HALF)):
        if name in prog:  # (the box's centre and size only for depth_fill's guess)
            prog[name].value = tuple(float(v) for v in value)
    rays = np.zeros((m, 2, 4), "f4")
    rays[:, 0, :3], rays[:, 0, 3], rays[:, 1, :3] = p, t_box, d
    src, out = gl_context.buffer(rays.tobytes()), gl_context.buffer(reserve=m * 16)
    src.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    gl.bind_texture(0, gl.GL_TEXTURE_CUBE_MAP_ARRAY, tex)
    prog.run(group_x=m // 64)
    got4 = np.frombuffer(out.read(), "f4").reshape(m, 4)
    got, got_unseen = got4[:, :3], got4[:, 3] > 0.5
    gl.bind_texture(0, gl.GL_TEXTURE_CUBE_MAP_ARRAY, 0)
    gl.delete_texture(tex)
    for obj in (src, out, prog):
        obj.release()
    close = np.linalg.norm(got - want, axis=1) < 2e-3
    assert close.mean() >= 0.97, f"{1 - close.mean():.3f} of the rays differ"  # texel ties
    assert (got_unseen == want_unseen).mean() >= 0.97
    assert want_unseen.any() == room  # (some rays do pass behind the ball)
    assert gl_context.error == "GL_NO_ERROR"
