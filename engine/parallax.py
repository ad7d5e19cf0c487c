"""Parallax correction, in numpy: the same math as shaders/parallax.glsl
(the box, and the march through a capture's depths).

A cube captured at ``capture`` is sampled along a direction that depends on
where the reflected ray ``p + t d`` leaves the (oriented) box: the ray goes
into the box's frame, the exit point is the nearest of the three far slab
planes, and it comes back out. Vectorised over rays; used to test the shader
and by tools.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

EPS = 1e-8


def box_exit(p: np.ndarray, d: np.ndarray, center, half_size, rotation=None) -> np.ndarray:
    """Where rays from ``p`` (inside, or slightly outside) along ``d`` leave the box.

    Shapes: ``p``, ``d`` (..., 3); ``rotation`` is 3x3 with the box axes as
    columns (identity for an AABB). Zero direction components never produce
    NaN or Inf: they are nudged to a tiny value, whose slab is then far away.
    """
    rot = np.eye(3) if rotation is None else np.asarray(rotation, np.float64)
    center = np.asarray(center, np.float64)
    half = np.asarray(half_size, np.float64)
    lp = (np.asarray(p, np.float64) - center) @ rot  # into the box frame
    ld = np.asarray(d, np.float64) @ rot
    safe = np.where(np.abs(ld) > EPS, ld, EPS)
    t_far = np.maximum((half - lp) / safe, (-half - lp) / safe)
    t = np.maximum(t_far.min(axis=-1, keepdims=True), 0.0)
    return center + (lp + ld * t) @ rot.T


def corrected_direction(p, d, capture, center, half_size, rotation=None) -> np.ndarray:
    """The cube lookup direction for reflected rays ``p + t d`` (parallax-corrected)."""
    hit = box_exit(p, d, center, half_size, rotation)
    out = hit - np.asarray(capture, np.float64)
    degenerate = np.einsum("...i,...i->...", out, out) <= 1e-12
    return np.where(degenerate[..., None], np.asarray(d, np.float64), out)


# -- depth parallax: the march through a capture's depths (shaders/parallax.glsl) --
DEPTH_STEPS = 12  # linear search steps from the mirror to the box
# Step i of N lands at t_end x (1 - CURVE + CURVE x), x = i / N: closer steps
# near the mirror, where the ray sweeps fastest across the capture's view (an
# object near the mirror is crossed in a short t), longer ones far away.
DEPTH_CURVE = 0.4
DEPTH_REFINE = 5  # bisection steps in the first bracket, then one secant step
# A bracket is a surface when the depth changes across it by less than
# ABS + REL * depth (metres): a jump larger than that is a silhouette, behind
# which the capture point saw nothing.
DEPTH_TOL_ABS = 0.05
DEPTH_TOL_REL = 0.05
# Less than THICK behind the silhouette (metres), the ray has met the object's
# hidden side; farther, it passed behind it, and the box is the answer.
DEPTH_THICK = 0.1
# Where the capture point cannot see the box point either: the nearest point of
# its wall that it saw, along the wall's axes at STEP, 2 STEP, ... (RINGS of them).
DEPTH_FILL_STEP = 0.2  # metres
DEPTH_FILL_RINGS = 6
DEPTH_FILL_OUT = 0.06  # metres: the point seen is returned this much farther out (off the edge)
DEPTH_REACH = 0.995  # search to this fraction of the box's distance; the box is the rest


def _shader_defines() -> dict[str, int | str]:
    return {
        "DEPTH_STEPS": DEPTH_STEPS, "DEPTH_REFINE": DEPTH_REFINE,
        "DEPTH_FILL_RINGS": DEPTH_FILL_RINGS,
        **{k: f"{v:.6f}" for k, v in (
            ("DEPTH_CURVE", DEPTH_CURVE), ("DEPTH_TOL_ABS", DEPTH_TOL_ABS),
            ("DEPTH_TOL_REL", DEPTH_TOL_REL), ("DEPTH_THICK", DEPTH_THICK),
            ("DEPTH_FILL_STEP", DEPTH_FILL_STEP), ("DEPTH_FILL_OUT", DEPTH_FILL_OUT), ("DEPTH_REACH", DEPTH_REACH))},
    }  # (the captures' near and far come with every shader: engine/gl/shaders.py)  # fmt: skip


DEPTH_SHADER_DEFINES = _shader_defines()
"""What the mirror program's depth variant is built with (#defines)."""


def major(q: np.ndarray) -> np.ndarray:
    """The largest absolute component: a cube face's depth of a point."""
    return np.abs(q).max(axis=-1)


def depth_steps(t_box) -> np.ndarray:
    """The linear search's step positions, (..., DEPTH_STEPS) for ``t_box`` (...)."""
    x = np.arange(1, DEPTH_STEPS + 1) / DEPTH_STEPS
    w = x * (1.0 - DEPTH_CURVE + DEPTH_CURVE * x)
    return np.asarray(t_box, np.float64)[..., None] * DEPTH_REACH * w


def _tol(q: np.ndarray) -> np.ndarray:
    return DEPTH_TOL_ABS + DEPTH_TOL_REL * major(q)


class March(NamedTuple):
    """What :func:`depth_march` found for each ray."""

    direction: np.ndarray  # (..., 3) the cube lookup direction from the capture point
    hit: np.ndarray  # (...,) a surface or an object's hidden side was found
    unseen: np.ndarray  # (...,) ``room``: it passed behind an object to a box point hidden too


def depth_march(p, d, capture, t_box, seen_z, box=None, room: bool = False) -> March:
    """The cube lookup directions of rays ``p + t d`` marched through depths.

    ``seen_z(q)`` (vectorised over (..., 3)) is the face depth (:func:`major`)
    of what the capture saw in direction ``q``; ``t_box`` (...,) where each
    ray leaves the box; ``box`` (center, half_size, rotation or None) the room
    box, for the guess where the capture saw neither the ray's hit nor its box
    point (without it, the last step's direction in front of the silhouette).
    ``room``: the box is the level's room, which the mirror shades itself
    where the capture saw neither (shaders/room.glsl): those rays keep their
    box point, flagged ``unseen``, instead of the guess. Where nothing was hit
    the direction is the box's. The same steps as ``depth_direction`` in
    shaders/parallax.glsl (``room``: its ROOM_FILL variant).
    """
    o = np.asarray(p, np.float64) - np.asarray(capture, np.float64)
    d = np.asarray(d, np.float64)
    t_box = np.asarray(t_box, np.float64)

    def behind(t):
        q = o + d * t[..., None]
        return major(q) - seen_z(q)

    steps = depth_steps(t_box)
    a, fa = np.zeros_like(t_box), np.full(t_box.shape, -1.0)
    b, fb = np.zeros_like(t_box), np.zeros_like(t_box)
    found = np.zeros(t_box.shape, bool)
    for i in range(DEPTH_STEPS):
        t = steps[..., i]
        f = behind(t)
        new = ~found & (f >= 0)
        b, fb = np.where(new, t, b), np.where(new, f, fb)
        stay = ~found & ~new
        a, fa = np.where(stay, t, a), np.where(stay, f, fa)
        found |= new
    a0 = a  # the last step in front: the guess of last resort (see the shader)
    for _ in range(DEPTH_REFINE):
        m = 0.5 * (a + b)
        f = behind(m)
        up = f >= 0
        b, fb = np.where(up, m, b), np.where(up, f, fb)
        a, fa = np.where(up, a, m), np.where(up, fa, f)
    t = a + (b - a) * (-fa) / np.maximum(fb - fa, 1e-6)
    q = o + d * t[..., None]
    surface = found & (fb - fa < _tol(q)) & (np.einsum("...i,...i->...", q, q) > 1e-12)
    hidden_side = found & ~surface & (fb < DEPTH_THICK)
    at_box = o + d * t_box[..., None]
    behind_object = found & ~surface & ~hidden_side
    if room:
        unseen = behind_object & (np.abs(major(at_box) - seen_z(at_box)) >= _tol(at_box))
        guess = at_box
    else:
        unseen = np.zeros(t_box.shape, bool)
        guess = depth_fill(at_box, o + d * a0[..., None], capture, seen_z, box)
    out = np.where(behind_object[..., None], guess, at_box)
    out = np.where(hidden_side[..., None], o + d * b[..., None], out)
    return March(np.where(surface[..., None], q, out), surface | hidden_side, unseen)


def depth_fill(at_box, edge, capture, seen_z, box=None) -> np.ndarray:
    """Where rays that went behind an object meet the box ``at_box`` (relative
    to the capture point): that point if the capture saw it, else the nearest
    point of the same wall it saw (along the wall's axes at DEPTH_FILL_STEP,
    twice that, ...; returned DEPTH_FILL_OUT farther, off the occluder's edge),
    else ``edge``. ``box``: (center, half_size, rotation)."""
    at_box = np.asarray(at_box, np.float64)
    out = np.where(np.einsum("...i,...i->...", edge, edge)[..., None] > 1e-12, edge, at_box)
    todo = np.abs(major(at_box) - seen_z(at_box)) >= _tol(at_box)
    out = np.where(todo[..., None], out, at_box)
    if box is None:
        return out
    center, half, rot = box
    rot = np.eye(3) if rot is None else np.asarray(rot, np.float64)
    center, half = np.asarray(center, np.float64), np.asarray(half, np.float64)
    lb = (at_box + np.asarray(capture, np.float64) - center) @ rot  # the box's frame
    r = np.abs(lb) / half
    wall = r.argmax(axis=-1)  # ties: x before y before z, as the shader
    e1 = np.where((wall == 0)[..., None], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    e2 = np.where((wall == 2)[..., None], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    reach = DEPTH_FILL_STEP
    for _ in range(DEPTH_FILL_RINGS):
        for e in (e1 * reach, -e1 * reach, e2 * reach, -e2 * reach):
            c = np.clip(lb + e, -half, half) @ rot.T + center - capture
            seen = np.abs(major(c) - seen_z(c)) < _tol(c)
            use = todo & seen
            off = np.clip(lb + e * (1.0 + DEPTH_FILL_OUT / reach), -half, half)
            out = np.where(use[..., None], off @ rot.T + center - capture, out)
            todo &= ~use
        reach *= 2.0
    return out


def box_exit_t(p, d, center, half_size, rotation=None) -> np.ndarray:
    """The ``t`` at which rays ``p + t d`` leave the box (see :func:`box_exit`)."""
    rot = np.eye(3) if rotation is None else np.asarray(rotation, np.float64)
    lp = (np.asarray(p, np.float64) - np.asarray(center, np.float64)) @ rot
    ld = np.asarray(d, np.float64) @ rot
    half = np.asarray(half_size, np.float64)
    safe = np.where(np.abs(ld) > EPS, ld, EPS)
    t_far = np.maximum((half - lp) / safe, (-half - lp) / safe)
    return np.maximum(t_far.min(axis=-1), 0.0)


def cube_texel(q: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(face, row, column) of the texel a cube lookup along ``q`` reads, nearest
    (GL's face selection and orientation; rows as GL stores them)."""
    q = np.asarray(q, np.float64)
    x, y, z = q[..., 0], q[..., 1], q[..., 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    xm = (ax >= ay) & (ax >= az)
    ym = ~xm & (ay >= az)
    face = np.where(xm, np.where(x > 0, 0, 1), np.where(ym, np.where(y > 0, 2, 3),
                                                        np.where(z > 0, 4, 5)))  # fmt: skip
    sc = np.choose(face, [-z, z, x, x, x, -x])
    tc = np.choose(face, [-y, -y, z, -z, -y, -y])
    ma = np.maximum(np.choose(face, [ax, ax, ay, ay, az, az]), 1e-30)
    col = np.clip(((sc / ma + 1) / 2 * size).astype(np.int64), 0, size - 1)
    row = np.clip(((tc / ma + 1) / 2 * size).astype(np.int64), 0, size - 1)
    return face, row, col


def depth_to_z(depth: np.ndarray) -> np.ndarray:
    """A capture's depth-buffer values (0..1) as face depths in metres."""
    from engine.render.frame import CAPTURE_FAR as f
    from engine.render.frame import CAPTURE_NEAR as n

    return n * f / (f - np.asarray(depth, np.float64) * (f - n))


def cube_depths(faces_z: np.ndarray):
    """``seen_z`` for :func:`depth_march` from (6, H, W) face depths (nearest)."""

    def seen_z(q: np.ndarray) -> np.ndarray:
        face, row, col = cube_texel(q, faces_z.shape[1])
        return faces_z[face, row, col]

    return seen_z
