"""cones.py: windows and cones no larger than what the viewers sample.

tests/test_cones.py checks that the windows hold every sampled direction;
a window grown too large, or a face kept whole, passes those. These tests pin
the sizes on worked cases and against brute-force references (directions
sampled densely, their tight bounding windows), so that a window made larger,
smaller or moved fails.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from engine.math3d import frustum_planes, look_at, perspective, rotation_ypr
from engine.render.cones import (
    MARGIN_TEXELS,
    NO_PLANES,
    WIDE_COS,
    clipped_cone,
    sampled_windows,
    viewer_face_rects,
    widen_cone,
)
from engine.render.face_windows import (
    EMPTY,
    FACE_AXES,
    FACE_SIGN,
    FaceWindows,
    hemisphere_windows,
    merge_windows,
    pair_face_rects,
    spheres_in_cones,
    window_planes,
    window_rects,
)
from engine.render.frame import KIND_CODES, MirrorTable


def _unit(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _frame(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An orthonormal (a, p, q) with a along ``axis``."""
    a = _unit(axis)
    p = _unit(np.cross(a, [0.3, 0.5, 0.7]))
    return a, p, np.cross(a, p)


def _ring(axis, theta: float, k: int = 4, lengths=None) -> np.ndarray:
    """(k,3) directions ``theta`` from ``axis``, evenly around it (lengths not 1)."""
    a, p, q = _frame(axis)
    phi = np.arange(k) * 2 * np.pi / k + 0.3
    d = np.cos(theta) * a + np.sin(theta) * (np.cos(phi)[:, None] * p + np.sin(phi)[:, None] * q)
    return (d * (np.ones(k) if lengths is None else np.asarray(lengths))[:, None]).astype(
        np.float32
    )


def _check_squares(out, valid, dirs, axis, grow):
    """``out`` (4K,3): for each valid generator ``dirs[k]``, the corners of a square of
    half-size ``grow`` around its point on the plane tangent at ``axis``."""
    a = _unit(axis)
    for k in np.flatnonzero(valid):
        t = _unit(dirs[k]) / np.dot(_unit(dirs[k]), a)  # where the generator meets the plane
        o = out[4 * k : 4 * k + 4].astype(np.float64) - t  # the offsets of its four corners
        assert np.allclose(o @ a, 0, atol=2e-5), "corners off the tangent plane"
        assert np.allclose(np.linalg.norm(o, axis=1), grow * np.sqrt(2), rtol=2e-4, atol=2e-6)
        # a square: opposite corners opposite, neighbouring ones at right angles
        assert np.allclose(o[0] + o[2], 0, atol=2e-5) and np.allclose(o[1] + o[3], 0, atol=2e-5)
        assert abs(np.dot(o[0], o[1])) <= 2e-4 * max(grow, 1e-3) ** 2 * 4 + 1e-9


@pytest.mark.parametrize(
    "axis", [[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, -1, 0], [1, 0, 1], [0.3, -0.8, 0.52], [-1, 0, 0]]
)
@pytest.mark.parametrize("theta_deg, angle", [(20.0, 0.01), (50.0, 0.05), (60.0, np.radians(24.5))])
def test_widen_cone_grows_each_generator_by_the_angle_on_the_tangent_plane(axis, theta_deg, angle):
    # A ring of generators theta from the axis meets the tangent plane at distance
    # tan(theta) from its centre; a turn by `angle` outward takes that to
    # tan(theta + angle): each becomes a square that much larger around it.
    theta = np.radians(theta_deg)
    dirs = _ring(axis, theta, lengths=[0.5, 3.0, 1.0, 0.25])  # (lengths play no part)
    out, valid = widen_cone(dirs, np.ones(4, bool), np.float32(angle))
    assert out.shape == (16, 3) and valid.tolist() == [True] * 16
    _check_squares(out, np.ones(4, bool), dirs, axis, np.tan(theta + angle) - np.tan(theta))


def test_widen_cone_ignores_missing_generators_and_keeps_them_missing():
    dirs = _ring([0, 0, 1], np.radians(30.0), k=5)
    dirs[2] = [0.0, 0.0, -1.0]  # not real: must neither move the axis nor widen the square
    valid = np.array([True, True, False, True, True])
    out, out_valid = widen_cone(dirs, valid, np.float32(0.02))
    assert out_valid.tolist() == np.repeat(valid, 4).tolist()
    # the four real ones are not symmetric about z: their mean is the axis
    axis = _unit(_unit(dirs[valid]).sum(axis=0))
    r = max(np.tan(np.arccos(np.dot(_unit(d), axis))) for d in dirs[valid])
    _check_squares(out, valid, dirs, axis, np.tan(np.arctan(r) + 0.02) - r)


def test_widen_cone_widens_each_row_of_a_batch_on_its_own():
    axes = [[0, 0, 1], [1, 0, 0], [0.3, -0.8, 0.52], [0, 1, 0], [1, 0, 1], [0, 0, -1]]
    thetas = [10.0, 25.0, 40.0, 55.0, 5.0, 33.0]
    angles = np.float32([0.01, 0.02, 0.05, 0.1, 0.3, 0.004]).reshape(2, 3)
    dirs = np.stack([_ring(a, np.radians(t)) for a, t in zip(axes, thetas)]).reshape(2, 3, 4, 3)
    valid = np.ones((2, 3, 4), bool)
    valid[1, 2, 1] = False
    out, out_valid = widen_cone(dirs, valid, angles)
    assert out.shape == (2, 3, 16, 3) and out_valid.shape == (2, 3, 16)
    for i in range(2):
        for j in range(3):
            one, one_valid = widen_cone(dirs[i, j], valid[i, j], angles[i, j])
            assert np.allclose(out[i, j], one, atol=1e-6)
            assert (
                out_valid[i, j].tolist() == one_valid.tolist() == np.repeat(valid[i, j], 4).tolist()
            )
    # (and each row is its own worked case)
    grow = np.tan(np.radians(thetas[0]) + 0.01) - np.tan(np.radians(thetas[0]))
    _check_squares(out[0, 0], out_valid[0, 0, ::4], dirs[0, 0], axes[0], grow)


def _is_whole_cube(out, valid):
    assert valid.sum() == 6 and valid[:6].all(), valid
    got = sorted(map(tuple, np.round(out[valid], 6).tolist()))
    want = sorted(map(tuple, np.concatenate([np.eye(3), -np.eye(3)]).tolist()))
    return got == want


@pytest.mark.parametrize("axis", [[0, 0, 1], [0.3, -0.8, 0.52]])
def test_a_cone_with_an_edge_past_wide_cos_widens_to_the_whole_cube(axis):
    edge = np.degrees(np.arccos(WIDE_COS))  # ~69.5 degrees from the mean
    for k in (2, 4):  # two generators (their mean is shorter than 1) or four
        near = _ring(axis, np.radians(edge - 0.5), k=k)
        out, valid = widen_cone(near, np.ones(k, bool), np.float32(0.001))
        assert valid.tolist() == [True] * 4 * k  # (0.5 degrees inside: a cone still)
        _check_squares(out, np.ones(k, bool), near, axis,
                       np.tan(np.radians(edge - 0.5) + 0.001) - np.tan(np.radians(edge - 0.5)))  # fmt: skip
        out, valid = widen_cone(
            _ring(axis, np.radians(edge + 0.5), k=k), np.ones(k, bool), np.float32(0.001)
        )
        assert _is_whole_cube(out, valid)


def test_a_cone_the_angle_takes_past_85_degrees_widens_to_the_whole_cube():
    dirs = _ring([0.3, -0.8, 0.52], np.radians(60.0))
    for past, whole in ((24.5, False), (25.5, True), (25.1, True)):
        out, valid = widen_cone(dirs, np.ones(4, bool), np.float32(np.radians(past)))
        assert _is_whole_cube(out, valid) if whole else valid.all(), past


def test_a_cone_without_generators_stays_empty_whatever_the_angle():
    dirs = np.stack([_ring([0, 0, 1], 0.3), _ring([1, 0, 0], 0.2)])
    valid = np.array([[False] * 4, [True] * 4])
    for angle in (0.01, np.pi / 2):
        out, out_valid = widen_cone(dirs, valid, np.float32([angle, 0.01]))
        assert not out_valid[0].any() and out_valid[1].all()


def test_a_batch_with_one_wide_cone_widens_only_that_one():
    dirs = np.stack([_ring([0, 0, 1], np.radians(20.0)), _ring([0, 0, 1], np.radians(75.0))])
    out, valid = widen_cone(dirs, np.ones((2, 4), bool), np.float32([0.01, 0.01]))
    assert valid[0].all() and _is_whole_cube(out[1], valid[1])
    _check_squares(out[0], valid[0, ::4], dirs[0], [0, 0, 1],
                   np.tan(np.radians(20.0) + 0.01) - np.tan(np.radians(20.0)))  # fmt: skip


# -- pair_face_rects against directions sampled from the cone ---------------------


def _sampled_cone(gens: np.ndarray) -> np.ndarray:
    """Directions of the convex cone spanned by ``gens`` (K,3): the generators, points
    along every pair's span, and, where a pair crosses a cube face's plane, points just
    past the crossing on either side (their projections run off towards infinity)."""
    gens = _unit(gens)
    lam = np.linspace(0.0, 1.0, 41)
    out = [gens]
    i, j = np.triu_indices(len(gens), 1)
    out.append((lam[:, None, None] * gens[i] + (1 - lam[:, None, None]) * gens[j]).reshape(-1, 3))
    for axis in range(3):
        a_i, a_j = gens[i, axis], gens[j, axis]
        crossing = a_i * a_j < 0
        lam0 = a_j[crossing] / (a_j[crossing] - a_i[crossing])  # where lam a_i + (1-lam) a_j = 0
        for eps in (-1e-7, 1e-7):
            lam1 = np.clip(lam0 + eps, 0, 1)[:, None]
            out.append(lam1 * gens[i][crossing] + (1 - lam1) * gens[j][crossing])
    return _unit(np.concatenate(out))


def _face_window(d: np.ndarray, face: int) -> np.ndarray | None:
    """The bounding box, clipped to the face, of directions ``d`` in front of cube face
    ``face`` projected on its image plane; None when none is in front."""
    a, b, c = FACE_AXES[face]
    major = FACE_SIGN[face] * d[:, a]
    front = major > 0
    if not front.any():
        return None
    u, v = d[front, b] / major[front], d[front, c] / major[front]
    return np.clip([u.min(), u.max(), v.min(), v.max()], -1, 1)


def _misses(gens: np.ndarray, face: int) -> bool:
    """The cone lies wholly outside one of the four side planes of the face's pyramid."""
    a, b, c = FACE_AXES[face]
    major = FACE_SIGN[face] * gens[:, a]
    return any((major < s * gens[:, k]).all() for k in (b, c) for s in (1, -1))


def _generic(gens: np.ndarray) -> bool:
    """No generator nearly on a face's plane or a side plane of a face's pyramid."""
    g = _unit(gens)
    on_side = [
        np.abs(np.abs(g[:, i]) - np.abs(g[:, j])) for i in range(3) for j in range(3) if i != j
    ]
    return bool(np.abs(g).min() > 2e-2 and np.min(on_side) > 2e-2)


@settings(max_examples=80, deadline=None)
@given(
    axis=st.tuples(*[st.floats(-1, 1)] * 3), spread=st.floats(0.05, 1.4), k=st.integers(1, 6),
    seed=st.integers(0, 2**16), invalid=st.integers(0, 3),
)  # fmt: skip
def test_a_viewers_face_windows_are_the_bounding_boxes_of_its_cone_on_each_face(
    axis, spread, k, seed, invalid
):
    # A cone of k generators around a random axis (and some slots not real, whose
    # values must play no part), in a batch of three viewers: on every face the
    # cone reaches, its window is the bounding box of the cone's directions in front
    # of the face, projected on its image plane and clipped to it; a side of the
    # window reaches the face's edge where the cone crosses the face's plane that
    # way. Faces the cone lies wholly beside are empty.
    assume(np.linalg.norm(axis) > 0.2)
    rng = np.random.default_rng(seed)
    gens = _unit(np.asarray(axis) + spread * rng.normal(size=(k, 3)))
    assume(_generic(gens))
    lengths = rng.uniform(0.3, 3.0, (k, 1))  # generators need not be unit
    rows = np.zeros((3, k + invalid, 3), np.float32)
    valid = np.zeros((3, k + invalid), bool)
    rows[1, :k], valid[1, :k] = gens * lengths, True
    rows[1, k:] = rng.normal(size=(invalid, 3))  # garbage in the missing slots
    rows[0, 0], valid[0, 0] = [0, 0, 1], True  # the others: one direction, and none
    rows[2] = rng.normal(size=(k + invalid, 3))
    got = pair_face_rects(rows, valid)
    assert got.shape == (3, 6, 4) and got.dtype == np.float32
    assert (got[2, :, 0] > got[2, :, 1]).all()  # no real direction: every face empty
    d = _sampled_cone(gens)
    for f in range(6):
        ref = _face_window(d, f)
        win = got[1, f]
        if _misses(gens, f):
            assert win[0] > win[1] and win[2] > win[3], (f, win)
            continue
        if ref is not None:  # (a cone wholly behind the plane, beside no one side: kept)
            assert np.allclose(win, ref, atol=2e-4), (f, win, ref)


# -- clipped_cone against the rectangle clipped polygon by polygon -----------------


def mirrors(rows) -> MirrorTable:
    """A table of flat mirrors re-captured every frame: ``rows`` of (centre, yaw,
    pitch, half size, resolution)."""
    rot = np.stack([rotation_ypr([yaw, pitch, 0.0]) for _, yaw, pitch, _, _ in rows]).astype(
        np.float32
    )
    n = len(rows)
    z = np.zeros((n, 3), np.float32)
    return MirrorTable(
        entity=np.arange(1, n + 1), names=[f"m{i}" for i in range(n)],
        center=np.float32([r[0] for r in rows]), normal=rot[:, :, 2], right=rot[:, :, 0],
        up=rot[:, :, 1], half_size=np.float32([r[3] for r in rows]),
        kind=np.int32([KIND_CODES["recursive"]] * n), slot=np.arange(n, dtype=np.int32),
        resolution=np.int32([r[4] for r in rows]), box_center=z.copy(),
        box_rotation=np.tile(np.eye(3, dtype=np.float32), (n, 1, 1)), box_half=z + 1,
        box_enabled=np.zeros(n, bool), bump=np.zeros((n, 4), np.float32),
        tint=np.ones((n, 4), np.float32), update=["always"] * n,
    )  # fmt: skip


def _clip_polygon(poly: list, a: float, b: float, w: float) -> list:
    """Sutherland-Hodgman: the part of polygon ``poly`` (2-D points) where a s + b t + w >= 0."""
    out = []
    for p, q in zip(poly, poly[1:] + poly[:1]):
        dp, dq = a * p[0] + b * p[1] + w, a * q[0] + b * q[1] + w
        if dp >= 0:
            out.append(p)
        if dp * dq < 0:
            out.append(p + dp / (dp - dq) * (q - p))
    return out


def _reference_cone(m: MirrorTable, i: int, eye, planes) -> tuple[np.ndarray, np.ndarray]:
    """What clipped_cone's docstring describes, computed another way: from the viewer
    mirrored in the plane, through the mirror's rectangle grown by two texels' angle
    at its farthest point (a texel of a face spans pi/2 / resolution) plus 2 cm,
    clipped by the viewer's planes moved out as much (unit normals), widened by
    two texels (2 / resolution of the face's image plane)."""
    c, n, right, up = (np.float64(a[i]) for a in (m.center, m.normal, m.right, m.up))
    apex = eye - 2 * np.dot(eye - c, n) * n
    half, res = np.float64(m.half_size[i]), float(m.resolution[i])
    grow = (
        MARGIN_TEXELS * (np.pi / 2) / res * (np.linalg.norm(apex - c) + np.linalg.norm(half)) + 0.02
    )
    hw, hh = half + grow
    poly = [np.array(p, float) for p in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))]
    for pl in planes:
        norm = np.linalg.norm(pl[:3])
        if norm == 0:
            continue  # (0, 0, 0, 1): clips nothing
        nn, w = pl[:3] / norm, pl[3] / norm + grow
        poly = _clip_polygon(poly, np.dot(nn, right), np.dot(nn, up), np.dot(nn, c) + w)
    if not poly:
        return np.zeros((1, 3), np.float32), np.zeros(1, bool)
    pts = np.array([c + s * right + t * up for s, t in poly])
    dirs = (pts - apex).astype(np.float32)
    return widen_cone(dirs, np.ones(len(dirs), bool), np.float32(MARGIN_TEXELS * 2 / res))


@settings(max_examples=80, deadline=None)
@given(
    yaw=st.floats(-180, 180), pitch=st.floats(-60, 60), dist=st.floats(0.3, 8),
    side=st.floats(-3, 3), lift=st.floats(-2, 2), res=st.sampled_from([16, 64, 256, 1024]),
    n_planes=st.integers(0, 4), seed=st.integers(0, 2**16),
)  # fmt: skip
def test_a_viewers_cone_runs_through_the_part_of_the_grown_mirror_inside_its_planes(
    yaw, pitch, dist, side, lift, res, n_planes, seed
):
    rng = np.random.default_rng(seed)
    m = mirrors(
        [
            ([0.0, 1.6, 0.0], yaw, pitch, [1.0, 0.6], res),
            ([2.0, 1.0, -1.0], 30.0, 10.0, [0.4, 0.8], 128),
        ]
    )
    c, n, right, up = m.center[0], m.normal[0], m.right[0], m.up[0]
    eye = (c + dist * n + side * right + lift * up).astype(np.float32)
    planes = np.array(NO_PLANES)
    for k in range(n_planes):  # planes cutting the rectangle, normals of any length
        normal = rng.normal(size=3) * rng.uniform(0.5, 3.0)
        through = c + rng.uniform(-1.2, 1.2) * right + rng.uniform(-0.8, 0.8) * up
        planes[k] = [*normal, -np.dot(normal, through)]
    rng.shuffle(planes)
    # the same viewer in a batch, between viewers of the other mirror
    other = np.float32([[2.5, 1.2, 2.0], [1.0, 0.5, 1.5]])
    got_dirs, got_valid = clipped_cone(
        m,
        np.array([1, 0, 1]),
        np.stack([other[0], eye, other[1]]),
        np.stack([NO_PLANES, planes, NO_PLANES]).astype(np.float32),
    )
    got = pair_face_rects(got_dirs, got_valid)
    ref_dirs, ref_valid = _reference_cone(m, 0, eye.astype(np.float64), planes)
    want = pair_face_rects(ref_dirs[None], ref_valid[None])[0]
    assume(ref_valid.any() == got_valid[1].any())  # (a polygon within 1e-5 of empty)
    assert np.allclose(got[1], want, atol=3e-4), (got[1], want)
    for j, e in ((0, other[0]), (2, other[1])):
        ref_dirs, ref_valid = _reference_cone(m, 1, e.astype(np.float64), NO_PLANES)
        assert np.allclose(got[j], pair_face_rects(ref_dirs[None], ref_valid[None])[0], atol=3e-4)


def rects_on_face(face: int, *windows) -> np.ndarray:
    """(P,6,4) viewers' windows, each on one face only."""
    out = np.tile(EMPTY, (len(windows), 6, 1))
    out[:, face] = windows
    return out


# -- merging, hemispheres, planes and rectangles of windows ------------------------


def test_two_windows_merge_exactly_when_their_box_costs_less_than_both():
    # A window costs its area in faces (a face is 2 x 2) plus per_window: two
    # 0.2 x 0.2 windows cost 2 (0.01 + 0.1); one box 1.0 x h of them, h / 4 + 0.1.
    # They merge when that is less: h < 0.48.
    for h, merged in ((0.5, False), (0.46, True)):
        a = [-0.5, -0.3, -h / 2, -h / 2 + 0.2]
        b = [0.3, 0.5, h / 2 - 0.2, h / 2]
        got = merge_windows(np.array([3, 3]), rects_on_face(1, a, b), per_window=0.1)
        assert got.mirror.tolist() == [3] * (1 if merged else 2) and set(got.face.tolist()) == {1}
        want = [[-0.5, 0.5, -h / 2, h / 2]] if merged else [a, b]
        assert np.allclose(sorted(got.bounds.tolist()), sorted(want), atol=1e-6), (h, got.bounds)


def test_merging_nothing_gives_no_windows_and_inf_one_box_per_face():
    got = merge_windows(np.zeros(0, np.int64), np.zeros((0, 6, 4), np.float32), 0.02)
    assert got.mirror.shape == got.face.shape == (0,) and got.bounds.shape == (0, 4)
    three = rects_on_face(5, [-0.9, -0.8, 0.0, 0.1], [0.7, 0.8, -0.9, -0.8], [0.0, 0.1, 0.8, 0.9])
    got = merge_windows(np.array([2, 2, 2]), three, np.inf)
    assert got.mirror.tolist() == [2] and got.face.tolist() == [5]
    assert np.allclose(got.bounds, [[-0.9, 0.8, -0.9, 0.9]])


def _face_dirs(face: int, u, v) -> np.ndarray:
    """Directions through points (u, v) of a cube face's image plane."""
    a, b, c = FACE_AXES[face]
    d = np.zeros((*np.shape(u), 3))
    d[..., a], d[..., b], d[..., c] = FACE_SIGN[face], u, v
    return d


def test_a_hemisphere_window_is_the_grid_box_of_the_directions_it_reaches():
    # By hand: a mirror facing +z reaches all of the +z face, none of -z, and of
    # the +x face the half with z > 0 (its v > 0: grid rows 0.25 .. 1, less a step).
    n = np.float32([[0, 0, 1]] * 3)
    got = hemisphere_windows(n, np.array([4, 5, 0]), np.float32([0, 0, 0]))
    assert np.allclose(got[0], [-1, 1, -1, 1]) and np.allclose(got[2], [-1, 1, 0, 1])
    assert got[1].tolist() == [np.inf, -np.inf, np.inf, -np.inf]
    # Any normal and reach: the 9 x 9 grid of the face's directions (-1 .. 1 in
    # steps of 0.25) with d . n > -reach, its box grown by a step, within the face.
    rng = np.random.default_rng(5)
    normal = _unit(rng.normal(size=(40, 3))).astype(np.float32)
    face = rng.integers(0, 6, 40)
    reach = rng.uniform(-0.3, 0.6, 40).astype(np.float32)
    got = hemisphere_windows(normal, face, reach)
    g = np.linspace(-1, 1, 9)
    uu, vv = np.meshgrid(g, g)
    for k in range(40):
        d = _unit(_face_dirs(int(face[k]), uu, vv))
        ok = d @ normal[k] > -reach[k]
        if not ok.any():
            assert got[k][0] > got[k][1] and got[k][2] > got[k][3], got[k]
            continue
        want = np.clip(
            [uu[ok].min() - 0.25, uu[ok].max() + 0.25, vv[ok].min() - 0.25, vv[ok].max() + 0.25],
            -1,
            1,
        )
        assert np.allclose(got[k], want, atol=1e-6), (k, got[k], want)


def test_window_planes_hold_exactly_the_directions_through_the_window():
    rng = np.random.default_rng(9)
    v = 30
    face = rng.integers(0, 6, v)
    lo = rng.uniform(-1, 0.5, (v, 2))
    win = np.stack(
        [
            lo[:, 0],
            lo[:, 0] + rng.uniform(0.1, 0.5, v),
            lo[:, 1],
            lo[:, 1] + rng.uniform(0.1, 0.5, v),
        ],
        1,
    )
    win[::7] = [-1, 1, -1, 1]  # whole faces: planes that clip nothing
    win = win.astype(np.float32)
    center = rng.uniform(-3, 3, (v, 3)).astype(np.float32)
    planes = window_planes(center, face, win)
    assert planes.shape == (v, 4, 4)
    d = _unit(rng.normal(size=(2000, 3)))
    for k in range(v):
        p = center[k] + d * rng.uniform(0.5, 20.0, (2000, 1))  # world points that way
        held = (p @ planes[k, :, :3].T + planes[k, :, 3] >= 0).all(axis=1)
        if k % 7 == 0:
            assert held.all() and np.allclose(planes[k], NO_PLANES)
            continue
        a, b, c = FACE_AXES[face[k]]
        major = FACE_SIGN[face[k]] * d[:, a]
        u, w = d[:, b] / np.where(major > 0, major, 1), d[:, c] / np.where(major > 0, major, 1)
        inside = (
            (major > 0) & (u >= win[k, 0]) & (u <= win[k, 1]) & (w >= win[k, 2]) & (w <= win[k, 3])
        )
        near = (np.abs(u[:, None] - win[k, :2]) < 1e-4).any(1) | (
            np.abs(w[:, None] - win[k, 2:]) < 1e-4
        ).any(1)
        assert (held == inside)[~near].all(), k


def test_a_window_covers_the_rectangle_of_its_directions_in_the_face_cameras_image():
    from engine.math3d import cube_face_views_batch

    rng = np.random.default_rng(3)
    v = 24
    face = np.arange(v) % 6
    center = rng.uniform(-3, 3, (v, 3)).astype(np.float32)
    lo = rng.uniform(-1, 0.4, (v, 2))
    win = np.stack(
        [
            lo[:, 0],
            lo[:, 0] + rng.uniform(0.1, 0.6, v),
            lo[:, 1],
            lo[:, 1] + rng.uniform(0.1, 0.6, v),
        ],
        1,
    ).astype(np.float32)
    views = cube_face_views_batch(center)[np.arange(v), face]
    # a homogeneous matrix means the same camera at any scale
    view_proj = (perspective(90.0, 1.0, 0.05, 100.0) @ views) * rng.uniform(0.5, 3.0, (v, 1, 1))
    got = window_rects(view_proj.astype(np.float32), center, face, win)
    g = np.linspace(0, 1, 7)
    for k in range(v):
        u = win[k, 0] + g[:, None] * (win[k, 1] - win[k, 0])
        w = win[k, 2] + g[None, :] * (win[k, 3] - win[k, 2])
        p = center[k] + _face_dirs(int(face[k]), *np.broadcast_arrays(u, w)).reshape(-1, 3)
        clip = np.c_[p, np.ones(len(p))] @ view_proj[k].T
        xy = (clip[:, :2] / clip[:, 3:] + 1) / 2
        assert np.allclose(got[k], [*xy.min(0), *xy.max(0)], atol=1e-5), (k, got[k])
        # the face camera shows the window at its size: a 2 x 2 face fills the image
        assert np.isclose(
            np.prod(got[k, 2:] - got[k, :2]), np.prod(win[k, 1::2] - win[k, 0::2]) / 4, rtol=1e-4
        )


def test_spheres_are_culled_only_when_wholly_outside_a_plane_of_any_length():
    planes = np.array([NO_PLANES, NO_PLANES])
    planes[0, 0] = [0.0, 0.0, 3.0, -3.0]  # z >= 1, its normal 3 long
    planes[0, 2] = [0.5, 0.0, 0.0, 1.0]  # x >= -2, its normal half a metre long
    spheres = np.float32(
        [[0, 0, 0.6, 0.5], [0, 0, 0.4, 0.5], [-2.4, 0, 5, 0.5], [-2.6, 0, 5, 0.5], [9, 9, 9, 0.1]]
    )
    got = spheres_in_cones(planes.astype(np.float32), spheres)
    assert got.tolist() == [[True, False, True, False, True], [True] * 5]


# -- who samples a clipped capture ---------------------------------------------------


def _room() -> MirrorTable:
    """Four mirrors: 0 (facing +z, 8 m wide: the planes of 1 and 2 cut it) and 1
    (facing -x) recursive, re-captured every frame; 2 recursive but captured once;
    3 planar."""
    m = mirrors([
        ([0.0, 1.5, -3.0], 0.0, 0.0, [4.0, 0.7], 64), ([3.0, 1.5, 0.0], -90.0, 0.0, [0.8, 0.6], 128),
        ([-3.0, 1.5, 0.0], 90.0, 0.0, [0.5, 0.5], 64), ([0.0, 1.5, 3.0], 180.0, 0.0, [1.0, 1.0], 64),
    ])  # fmt: skip
    m.update[2] = "once"
    m.kind[3] = KIND_CODES["planar"]
    return m


def _expected(m, viewers, per_window):
    """The merged windows of ``viewers`` (mirror, eye, planes), each as viewer_face_rects
    gives them: what sampled_windows must hand back."""
    if not viewers:
        return merge_windows(np.zeros(0, np.int64), np.zeros((0, 6, 4), np.float32), per_window)
    pm = np.array([v[0] for v in viewers])
    pe = np.float32([v[1] for v in viewers])
    pp = np.float32([v[2] for v in viewers])
    return merge_windows(*viewer_face_rects(m, pm, pe, pp), per_window)


def _same(got: FaceWindows, want: FaceWindows):
    key = lambda w: sorted(zip(w.mirror.tolist(), w.face.tolist(), np.round(w.bounds, 5).tolist()))  # noqa: E731
    assert key(got) == key(want)


@pytest.mark.parametrize("per_window", [0.02, np.inf])
def test_a_clipped_capture_has_the_windows_of_exactly_its_viewers(per_window):
    m = _room()
    eye = np.float32([0.5, 1.7, 1.0])
    in_view = np.array([True, False, True, True])
    sees = np.zeros((4, 4), bool)
    sees[1, 0] = sees[0, 1] = True  # the two recursive mirrors see each other
    sees[3, 1] = sees[3, 2] = True  # the planar mirror shows 1 and 2
    sees[2, 0] = True  # the one captured once sees 0 (a cube too: a viewer)
    planar_eye = np.float32([0.5, 1.7, 5.0])
    view_proj = perspective(20.0, 1.5, 0.1, 50.0) @ look_at(eye, [0.0, 1.5, -3.0])
    frustum = frustum_planes(view_proj)[0]  # (a part of mirror 0)
    reach = np.float32([0.1, 0.03, 0.0, 0.0])  # (mirror 1 reaches 25 cm past its plane)
    ok, got = sampled_windows(
        m, np.arange(4), in_view, eye, sees, {3: planar_eye}, frustum, reach, per_window
    )
    assert ok.tolist() == [True, True, False, False]  # once-captured and planar: whole faces

    def front(j, i):  # what a capture at C_j reaches: its front, within its reach
        far = np.linalg.norm(m.center[i] - m.center[j]) + np.linalg.norm(m.half_size[i])
        return np.array(
            [[*m.normal[j], reach[j] * far - m.normal[j] @ m.center[j]], *NO_PLANES[1:]]
        )

    want = _expected(m, [
        (0, eye, frustum[:4]),  # the camera, through its frustum
        (1, planar_eye, NO_PLANES),  # the planar mirror's camera, whole
        (0, m.center[1], front(1, 0)), (1, m.center[0], front(0, 1)), (0, m.center[2], front(2, 0)),
    ], per_window)  # fmt: skip
    _same(got, want)
    # Without planes or reach: the camera's cone whole, and the cube viewers' fronts
    # cut at their planes.
    reach0 = np.zeros(4, np.float32)
    ok, got = sampled_windows(
        m, np.arange(4), in_view, eye, sees, {3: planar_eye}, per_window=per_window
    )
    reach, frustum = reach0, np.array(NO_PLANES)
    want = _expected(m, [
        (0, eye, NO_PLANES), (1, planar_eye, NO_PLANES),
        (0, m.center[1], front(1, 0)), (1, m.center[0], front(0, 1)), (0, m.center[2], front(2, 0)),
    ], per_window)  # fmt: skip
    _same(got, want)
    # Only the rows asked for are clipped: mirror 1's viewers are not looked at.
    ok, got = sampled_windows(
        m, np.array([0, 2]), in_view, eye, sees, {3: planar_eye}, per_window=per_window
    )
    assert ok.tolist() == [True, False, False, False]
    _same(
        got,
        _expected(
            m,
            [(0, eye, NO_PLANES), (0, m.center[1], front(1, 0)), (0, m.center[2], front(2, 0))],
            per_window,
        ),
    )


def test_a_viewer_too_close_to_a_mirror_keeps_its_faces_whole_and_one_behind_sees_nothing():
    m = _room()
    sees = np.zeros((4, 4), bool)
    in_view = np.array([True, True, False, False])
    # the camera 3 cm in front of mirror 0 (MIN_DISTANCE is 5): mirror 0 keeps whole
    # faces; mirror 1, seen from in front, gets windows
    eye = np.float32([0.0, 1.5, -2.97])
    ok, got = sampled_windows(m, np.arange(4), in_view, eye, sees, {})
    assert ok.tolist() == [False, True, False, False]
    _same(got, _expected(m, [(1, eye, NO_PLANES)], 0.02))
    # behind mirror 1 (its grey back): clipped, to nothing
    ok, got = sampled_windows(m, np.arange(4), in_view, np.float32([3.5, 1.5, 0.0]), sees, {})
    assert ok.tolist() == [True, True, False, False] and set(got.mirror.tolist()) == {0}
    eye = np.float32([0.0, 1.5, -2.94])  # 6 cm: a cone
    ok, got = sampled_windows(m, np.arange(4), in_view, eye, sees, {})
    assert ok.tolist() == [True, True, False, False]
    _same(got, _expected(m, [(0, eye, NO_PLANES), (1, eye, NO_PLANES)], 0.02))
    # nothing to clip: no windows
    ok, got = sampled_windows(m, np.array([2, 3]), in_view, eye, sees, {})
    assert not ok.any() and got.bounds.shape == (0, 4) and len(got.mirror) == len(got.face) == 0


# -- parallax boxes ------------------------------------------------------------------


def _boxed(rows, box_center, box_half) -> MirrorTable:
    m = mirrors(rows)
    m.box_enabled[:] = True
    m.box_center[:] = box_center
    m.box_half[:] = box_half
    return m


# Most draws put a ray past the far wall's edge and are thrown away (the
# assumes below); Hypothesis's health check then fails the test on some seeds
# (it did in CI on 2026-12-25), though the draws kept are as good as any.
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    yaw=st.floats(-12, 12), pitch=st.floats(-8, 8), dist=st.floats(3.0, 8.0),
    side=st.floats(-1.0, 1.0), lift=st.floats(-0.4, 0.4), res=st.sampled_from([32, 256]),
)  # fmt: skip
def test_a_box_mirrors_window_is_the_box_of_its_rays_hits_on_the_far_wall(
    yaw, pitch, dist, side, lift, res
):
    # A small mirror on the near wall of a box room: every ray of a viewer's cone
    # (from the mirrored eye) leaves by the far wall. There the capture samples
    # the bounding box of the rays' hits, seen from the capture point, widened by
    # two texels: one row, one window per cube face.
    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    m = _boxed(
        [([0.3, 1.6, -4.6], yaw, pitch, [0.3, 0.15], res), ([0, 1, 0], 0, 0, [1, 1], 64)],
        box_center,
        box_half,
    )
    c, n = m.center[0], m.normal[0]
    eye = (c + dist * n + side * m.right[0] + lift * m.up[0]).astype(np.float32)
    dirs, valid = clipped_cone(m, np.array([0]), eye[None], NO_PLANES[None])
    apex = eye - 2 * np.dot(eye - c, n) * n
    d = dirs[0][valid[0]].astype(np.float64)
    assume((d[:, 2] > 0).all())
    hits = apex + (box_half[2] + box_center[2] - apex[2]) / d[:, 2:3] * d  # on the plane z = 5
    lo, hi = hits.min(0), hits.max(0)
    assume(
        (lo[:2] > box_center[:2] - box_half[:2] + 0.01).all()
        and (hi[:2] < box_center[:2] + box_half[:2] - 0.01).all()
    )
    corners = np.array(
        [
            [x, y, hits[0, 2]]
            for x, y in ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]))
        ]
    )
    gen, gen_valid = widen_cone(
        (corners - c).astype(np.float32), np.ones(4, bool), np.float32(MARGIN_TEXELS * 2 / res)
    )
    want = pair_face_rects(gen[None], gen_valid[None])
    owners, got = viewer_face_rects(m, np.array([0]), eye[None], NO_PLANES[None])
    assert owners.tolist() == [0]
    assert np.allclose(got, want, atol=2e-4), (got, want)


def test_viewers_in_a_batch_get_what_each_gets_alone():
    # Boxed and unboxed mirrors' viewers mixed: each viewer's rows, one per box
    # face its rays leave by, are what it gets alone, and name its own mirror.
    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    m = _boxed([
        ([0.0, 1.6, -4.6], 0.0, 0.0, [1.5, 0.6], 128), ([4.6, 1.2, 1.0], -90.0, 0.0, [0.8, 0.8], 64),
        ([-2.0, 1.5, 2.0], 135.0, 10.0, [0.5, 0.7], 64), ([0.0, 0.01, 0.0], 0.0, -90.0, [2.0, 2.0], 32),
    ], box_center, box_half)  # fmt: skip
    m.box_enabled[2] = False
    viewers = [(0, [0.5, 1.7, 2.0]), (1, [-1.0, 1.7, 0.0]), (2, [-3.0, 1.0, 0.5]), (0, [-2.0, 0.5, -1.0]),
               (3, [0.5, 1.7, 0.5]), (2, [-1.0, 2.0, 0.0]), (1, [2.0, 3.0, 4.0])]  # fmt: skip
    pm = np.array([v[0] for v in viewers])
    pe = np.float32([v[1] for v in viewers])
    pp = np.tile(NO_PLANES, (len(viewers), 1, 1))
    owners, rects = viewer_face_rects(m, pm, pe, pp)
    alone = [
        viewer_face_rects(m, pm[k : k + 1], pe[k : k + 1], pp[k : k + 1])
        for k in range(len(viewers))
    ]
    key = lambda o, r: sorted(zip(o.tolist(), np.round(r, 4).reshape(len(o), -1).tolist()))  # noqa: E731
    assert key(owners, rects) == key(
        np.concatenate([a[0] for a in alone]), np.concatenate([a[1] for a in alone])
    )
    # a boxed viewer: a row per box face reached (more than one here), none empty
    assert [len(a[0]) for a in alone][1] > 1 and all(
        (r[:, :, 0] <= r[:, :, 1]).any() for _, r in alone
    )
    owners, rects = viewer_face_rects(m, pm[:0], pe[:0], pp[:0])
    assert owners.shape == (0,) and rects.shape == (0, 6, 4)


def test_a_bumped_mirror_is_not_clipped_by_its_amplitude_not_its_frequency():
    from engine.render.cones import cone_eligible

    m = mirrors([([0, 1, 0], 0, 0, [1, 1], 64)] * 3)
    m.bump[0] = [0.0, 8.0, 8.0, 0.0]  # a frequency without an amplitude: flat
    m.bump[1] = [0.02, 0.0, 0.0, 0.0]  # an amplitude: bumped
    assert cone_eligible(m).tolist() == [True, False, True]


def test_the_cone_key_changes_with_every_input_of_the_windows():
    from engine.render.cones import cone_inputs

    base = cone_inputs(mirrors([([0, 1, 0], 0, 0, [1, 1], 64)]))
    assert cone_inputs(mirrors([([0, 1, 0], 0, 0, [1, 1], 64)])) == base
    for edit in (
        lambda m: m.center.__setitem__((0, 1), 2.0), lambda m: m.half_size.__setitem__((0, 0), 0.5),
        lambda m: m.resolution.__setitem__(0, 128), lambda m: m.box_enabled.__setitem__(0, True),
        lambda m: m.box_half.__setitem__((0, 2), 3.0),
    ):  # fmt: skip
        m = mirrors([([0, 1, 0], 0, 0, [1, 1], 64)])
        edit(m)
        assert cone_inputs(m) != base
    turned = mirrors([([0, 1, 0], 30, 0, [1, 1], 64)])
    assert cone_inputs(turned) != base


@pytest.mark.parametrize("boxed_viewer", [False, True])
def test_a_viewer_with_a_corner_of_the_cone_left_is_not_widened_by_its_neighbours(boxed_viewer):
    # A batch where one viewer's plane cuts its mirror down to a corner (a triangle:
    # fewer real directions than the whole rectangle of the viewer beside it): its
    # windows are those of the triangle alone (clipped polygon by polygon), not
    # widened by the corners its plane cut off; with a boxed mirror's viewer in the
    # batch too.
    m = _boxed(
        [([0.0, 1.6, 0.0], 0.0, 0.0, [1.0, 1.0], 64), ([0.0, 1.6, -4.6], 0.0, 0.0, [0.5, 0.5], 64)],
        np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5]),
    )  # fmt: skip
    m.box_enabled[0] = False
    c = m.center[0]
    eye = np.float32([0.2, 1.7, 2.0])
    cut = np.array(NO_PLANES)  # keep x + y <= -0.8 about the centre: the (-1, -1) corner
    cut[1] = [-1.0, -1.0, 0.0, c[0] + c[1] - 0.8]
    viewers = [(0, eye, cut), (0, eye, NO_PLANES)]
    viewers += [(1, [0.3, 1.5, -1.0], NO_PLANES)] * boxed_viewer
    pm = np.array([v[0] for v in viewers])
    pe = np.float32([v[1] for v in viewers])
    pp = np.stack([v[2] for v in viewers]).astype(np.float32)
    owners, rects = viewer_face_rects(m, pm, pe, pp)
    assert owners.tolist()[:2] == [0, 0] and (1 in owners) == boxed_viewer
    for k in (0, 1):
        ref_dirs, ref_valid = _reference_cone(m, 0, eye.astype(np.float64), pp[k])
        want = pair_face_rects(ref_dirs[None], ref_valid[None])[0]
        assert np.allclose(rects[k], want, atol=3e-4), (k, rects[k], want)
    # on the +Z face (the cone runs from the mirrored eye behind the mirror through
    # it, along +z) the triangle's window stops short of the rectangle's on both axes
    tri, whole = rects[0, 4], rects[1, 4]
    assert tri[1] < whole[1] - 0.1 and tri[3] < whole[3] - 0.1


@pytest.mark.parametrize("offset, inside", [(0.01, True), (0.0, True), (-0.01, False)])
def test_a_mirror_is_inside_its_box_while_every_corner_is(offset, inside):
    # A 1.6 x 0.5 m mirror turned both ways, against each of the six walls of a box in
    # turn: the wall `offset` beyond the mirror's farthest corner that way (flush:
    # inside), the other walls far. Which corner is farthest depends on the wall.
    from engine.render.cones import inside_box

    m = _boxed([([0.5, 1.5, -0.5], 30.0, 20.0, [0.8, 0.25], 64)], [0, 0, 0], [4, 4, 4])
    c, right, up = (a[0].astype(np.float64) for a in (m.center, m.right, m.up))
    corners = np.array(
        [c + s * 0.8 * right + t * 0.25 * up for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    )
    far = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            wall = (sign * corners[:, axis]).max() + offset  # the wall, along sign * axis
            m.box_center[0] = c
            m.box_center[0, axis] = sign * (wall - 4.0)
            far.append(int((sign * corners[:, axis]).argmax()))
            assert inside_box(m).tolist() == [inside], (axis, sign)
    assert len(set(far)) > 2  # not only the two corners of one diagonal


def test_a_cone_crossing_a_faces_plane_reaches_the_edge_its_crossing_points_to():
    # Two generators in the xz plane, one in front of the +Z face (u = x / z = 0.75),
    # one behind it: the cone between them crosses z = 0 along -m_j g_i + m_i g_j =
    # (0.6 * 0.85 - 0.8 * 0.527, 0, 0), +x. So on the +Z face the window runs from the
    # front generator to the face's edge at u = 1; v stays 0 (the crossing has no y).
    front = np.array([0.6, 0.0, 0.8])
    behind = np.array([-np.sqrt(1 - 0.85**2), 0.0, -0.85])
    for flip in (1.0, -1.0):  # and mirrored in x: to the edge at u = -1
        gens = np.float32([front, behind]) * [flip, 1.0, 1.0]
        got = pair_face_rects(gens[None], np.ones((1, 2), bool))[0, 4]
        want = [0.75, 1.0, 0.0, 0.0] if flip > 0 else [-1.0, -0.75, 0.0, 0.0]
        assert np.allclose(got, want, atol=1e-5), (flip, got)
        # the same in v: the generators turned into the yz plane
        got = pair_face_rects(gens[None, :, [1, 0, 2]], np.ones((1, 2), bool))[0, 4]
        assert np.allclose(got, [0.0, 0.0, *want[:2]], atol=1e-5), (flip, got)


def test_a_boxed_viewer_whose_planes_cut_its_mirror_away_gets_no_rows():
    # The plane keeps only what lies 5 m to the mirror's left: nothing of it. Beside it
    # in the batch, another viewer of the same mirror sees it whole.
    m = _boxed([([0.0, 1.6, -4.6], 0.0, 0.0, [0.5, 0.5], 64)], [0, 1.75, 0], [5, 1.75, 5])
    away = np.array(NO_PLANES)
    away[0] = [-1.0, 0.0, 0.0, -5.0]  # -x - 5 >= 0: x <= -5
    eye = np.float32([0.2, 1.7, 0.0])
    owners, rects = viewer_face_rects(m, np.array([0]), eye[None], away[None])
    assert owners.shape == (0,) and rects.shape == (0, 6, 4)
    owners, rects = viewer_face_rects(
        m, np.array([0, 0]), np.stack([eye, eye]), np.stack([away, NO_PLANES]).astype(np.float32)
    )
    alone = viewer_face_rects(m, np.array([0]), eye[None], NO_PLANES[None])
    assert owners.tolist() == alone[0].tolist() and np.allclose(rects, alone[1])


def _box_wall_rects(m: MirrorTable, eye) -> tuple[dict, int]:
    """The rectangle box_face_cones gives each box face (b0, b1, e0, e1 in the box
    frame, its pieces' union), read back from its cones: each corner's four widened
    generators average to the corner's direction from the capture point, which meets
    the face's plane at the corner. And how many rows viewer_face_rects gives."""
    from engine.render.cones import box_face_cones

    eye = np.float32(eye)
    dirs, valid = clipped_cone(m, np.array([0]), eye[None], NO_PLANES[None])
    gen, gen_valid, _, face = box_face_cones(m, np.array([0]), eye[None], dirs, valid)
    c, bc, bh = (a[0].astype(np.float64) for a in (m.center, m.box_center, m.box_half))
    out: dict = {}
    for g, ok, f in zip(gen, gen_valid, face.tolist()):
        assert ok.all(), f  # (no piece wide enough to take the whole cube here)
        t = g.reshape(4, 4, 3).mean(axis=1).astype(np.float64)
        a, b, e = FACE_AXES[f]
        p = c + (bc[a] + FACE_SIGN[f] * bh[a] - c[a]) / t[:, a : a + 1] * t - bc
        r = np.array([p[:, b].min(), p[:, b].max(), p[:, e].min(), p[:, e].max()])
        q = out.get(f, r)
        out[f] = np.r_[np.minimum(q, r)[0::2], np.maximum(q, r)[1::2]][[0, 2, 1, 3]]
    owners, _ = viewer_face_rects(m, np.array([0]), eye[None], NO_PLANES[None])
    return out, len(owners)


@pytest.mark.parametrize(
    "center, yaw, half, eye, slack",
    [
        # A: a low mirror on the near wall, 1.5 m off the left one; the eye 1.5 m in front,
        # 0.2 m above its centre: the cone crosses the floor's plane. On the floor the
        # rays run across x (from -0.2 to +0.9 m per metre forward) and forward in z,
        # toward the far wall 9 m away, while their hits lie 1.2 m from the near wall.
        ([-3.0, 1.0, -4.5], 0.0, [0.8, 0.6], [-3.5, 1.2, -3.0], 1.0),
        # B: a wide strip 0.8 m under the ceiling, 2.2 m from the far wall, turned 30
        # degrees; the eye 0.6 m above it: the cone crosses the planes of the +x wall
        # (the rays the eye sees through the strip's left part run along it) and the floor.
        ([0.6, 2.7, 2.8], 30.0, [1.0, 0.3], [1.0, 3.3, 3.0], 4.0),
        # C: a mirror 1.6 m right of the middle of the near wall, the eye 0.7 m in front
        # and 0.8 m to its left: the cone crosses the +x wall's plane in directions that
        # all run forward (+z) but up and down (y from -2.3 to +2.5 per metre): mixed,
        # two of them run straight along z, so the rectangle reaches the wall's far end.
        ([1.6, 1.9, -3.6], 0.0, [1.0, 0.8], [0.8, 2.0, -2.9], 10.0),
        # D: C turned half a turn about the vertical, on the far wall: its crossings of
        # the -x wall's plane run toward -z, the rectangle reaches the wall's near end.
        ([-1.6, 1.9, 3.6], 180.0, [1.0, 0.8], [-0.8, 2.0, 2.9], 10.0),
        # E: a low mirror 2 m from the +x wall, turned 24 degrees toward it, the eye 1 m
        # in front and 0.3 m below its centre: its crossings of the +x wall's plane run
        # forward, up and down, those running down short (their components 0.47 to 0.65:
        # a crossing is the sum of two edges, each scaled by how steeply the other meets
        # the plane), so the rectangle reaches the wall's far end on their count too.
        # F: E upside down (about the box's middle, y = 1.75): the short ones run up.
        ([2.96, 0.89, -3.35], 24.4, [0.7, 0.59], [3.07, 0.62, -2.39], 10.0),
        ([2.96, 2.61, -3.35], 24.4, [0.7, 0.59], [3.07, 2.88, -2.39], 10.0),
    ],
)  # fmt: skip
def test_a_box_face_the_cone_crosses_gets_the_rectangle_its_rays_leave_by(
    center, yaw, half, eye, slack
):
    # Off centre, a box face's rectangle stretches along the crossing only as far as
    # the other axis' far edge allows: the gap toward the edge the crossing points
    # to, here a few times the one toward the other edge. Reference: the rays from
    # the mirrored eye through a 300 x 300 grid of the mirror, where box_exit says
    # each leaves the box. Every box face they leave by has a rectangle holding their
    # exits there, at most `slack` metres larger on any side (the stretch is a bound:
    # the largest gap times the steepest crossing, from the hits' extreme); each
    # exit's direction from the capture point (and the texels filtering reads around
    # it) lies in a window of its cube face; one row per box face.
    from engine.parallax import box_exit

    box_center, box_half = np.float32([0, 1.75, 0]), np.float32([5, 1.75, 5])
    m = _boxed([(center, yaw, 0.0, half, 1024)], box_center, box_half)
    c, n, right, up = (a[0].astype(np.float64) for a in (m.center, m.normal, m.right, m.up))
    eye = np.float64(eye)
    s, t = (g.reshape(-1, 1) for g in np.meshgrid(np.linspace(-1, 1, 300), np.linspace(-1, 1, 300)))
    pts = c + s * half[0] * right + t * half[1] * up
    rays = pts - (eye - 2 * np.dot(eye - c, n) * n)
    exits = box_exit(pts, rays / np.linalg.norm(rays, axis=1, keepdims=True), box_center, box_half)
    rects, rows = _box_wall_rects(m, eye)
    walls = set()
    for f in range(6):
        a, b, e = FACE_AXES[f]
        on = np.abs(exits[:, a] - (box_center[a] + FACE_SIGN[f] * box_half[a])) < 1e-6
        if not on.any():
            continue
        walls.add(f)
        p = exits[on] - box_center
        ref = np.array([p[:, b].min(), p[:, b].max(), p[:, e].min(), p[:, e].max()])
        r, why = rects[f], (f, rects[f], ref)
        assert (r[0::2] <= ref[0::2] + 1e-3).all() and (r[1::2] >= ref[1::2] - 1e-3).all(), why
        assert (r[0::2] >= ref[0::2] - slack).all() and (r[1::2] <= ref[1::2] + slack).all(), why
    assert walls <= set(rects) and len(walls) >= 3
    assert rows == len(rects)  # the pieces of a face merged into one row each
    _, wins = viewer_face_rects(m, np.array([0]), np.float32(eye)[None], NO_PLANES[None])
    d = exits - c
    major = np.abs(d).argmax(axis=1)
    face = 2 * major + (d[np.arange(len(d)), major] < 0)
    du = MARGIN_TEXELS * 2.0 / m.resolution[0]
    for f in np.unique(face):
        a, b, e = FACE_AXES[f]
        sel = face == f
        u, v = (d[sel, k] / np.abs(d[sel, a]) for k in (b, e))
        held = np.zeros(len(u), bool)
        for lo_u, hi_u, lo_v, hi_v in wins[:, f]:
            held |= ((lo_u - 1e-4 <= np.maximum(u - du, -1)) & (np.minimum(u + du, 1) <= hi_u + 1e-4)
                     & (lo_v - 1e-4 <= np.maximum(v - du, -1)) & (np.minimum(v + du, 1) <= hi_v + 1e-4))  # fmt: skip
        assert held.all(), (f, int((~held).sum()), u[~held][:3], v[~held][:3], wins[:, f])


def test_the_recursive_pairs_capture_draws_no_face_more_than_once_over():
    # Each mirror of the shipped pair sees the other past the room's walls:
    # those walls' windows ring the face that looks across. Drawn as a ring
    # they covered 1.3-1.4 faces there (corners twice); one box covers 1.
    from engine.app import Engine
    from engine.level.loader import load_level
    from engine.render.null_backend import NullBackend

    path = Path(__file__).resolve().parent.parent / "levels/examples/recursive_pair.json"
    engine = Engine(NullBackend((320, 180)), size=(320, 180))
    try:
        engine.load(load_level(path))
        engine.step()
        (cap,) = [p for p in engine.render.backend.last if p.name == "capture:recursive"]
        layers = np.asarray(cap.layers)
        area = (cap.rects[:, 2] - cap.rects[:, 0]) * (cap.rects[:, 3] - cap.rects[:, 1])
        per_face = np.bincount(layers, weights=area)[np.unique(layers)]
        assert len(per_face) == 10  # five faces of each: not the one behind it
        assert per_face.max() <= 1.0 + 1e-6, per_face
        assert (per_face > 0.99).sum() == 2  # the two faces that look across, whole
    finally:
        engine.close()
