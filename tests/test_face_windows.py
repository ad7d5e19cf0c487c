"""face_windows.py: a face's windows merged where that pays, and the two ways
a window cuts (planes for the CPU, NDC numbers for the GPU) agreeing."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.gl.packing import window_ndc
from engine.math3d import cube_face_views_batch, perspective
from engine.render.face_windows import EMPTY, merge_windows, window_planes, window_rects
from engine.render.frame import CAPTURE_FAR, CAPTURE_NEAR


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
    by_ndc = (
        (x - ndc[0] * w >= 0)
        & (ndc[2] * w - x >= 0)
        & (y - ndc[1] * w >= 0)
        & (ndc[3] * w - y >= 0)
    )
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
