"""Windows on cube faces: the part of each face's image a capture renders.

A cone of directions from a capture point (engine/render/cones.py: what a
viewer of a mirror samples) reaches some of a cube's six faces, and on each a
rectangle of its image plane, ``[u0, u1, v0, v1]`` in -1..1
(:func:`pair_face_rects`). A face sampled by several viewers gets a window for
each, merged where one bounding box costs less than rendering two
(:func:`merge_windows`: a clear and the objects in both drawn twice, against
the pixels between them). A window becomes four clip planes through the
capture point (:func:`window_planes`), a rectangle of the face's target
(:func:`window_rects`) and a test of which objects it can show
(:func:`spheres_in_cones`). Windows may overlap: every window of a layer is
cleared before any is drawn, and the overlap is just drawn twice, the same.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# One more window on a face costs about this many faces' worth of pixels: its
# clear and the objects in it drawn again (measured on the bench room, see
# docs/performance.md).
WINDOW_COST = 0.02

# Cube face f looks along axis A[f][0] with sign S[f]; its image spans the other two.
FACE_AXES = ((0, 1, 2), (0, 1, 2), (1, 0, 2), (1, 0, 2), (2, 0, 1), (2, 0, 1))
FACE_SIGN = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
FULL = np.array([-1, 1, -1, 1], np.float32)
EMPTY = np.array([np.inf, -np.inf, np.inf, -np.inf], np.float32)


AXES = np.asarray(FACE_AXES)  # (6,3)
SIGNS = np.asarray(FACE_SIGN, np.float32)  # (6,)
XYZ = np.argsort(AXES, axis=1)  # (6,3): where x, y, z stand in a face's (axis, u, v) order
# Per face: its axis (with sign), then the two axes its image spans (u, v).
_BASIS = (
    np.eye(3, dtype=np.float32)[AXES] * np.stack([SIGNS, np.ones(6), np.ones(6)], 1)[..., None]
).astype(np.float32)


class FaceWindows(NamedTuple):
    """Windows of cube faces: several per face where its viewers' cones lie apart."""

    mirror: np.ndarray  # (W,) int64 mirror row
    face: np.ndarray  # (W,) int64 cube face
    bounds: np.ndarray  # (W,4) u0, u1, v0, v1 in the face's image plane, -1..1 (not a
    # Views.rect, which is x0, y0, x1, y1 in 0..1 of a target: window_rects converts)


def pair_face_rects(edges: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """(P,6,4) per viewer and cube face, the window ``[u0, u1, v0, v1]`` (in
    the face's image plane, -1..1) holding that viewer's cone; empty windows
    (u0 > u1) mark faces it misses.

    A cone whose edges all lie in front of a face projects onto its image plane
    as the convex polygon of the projected edges, so their bounding box holds
    it. A cone reaching behind the face's plane is cut by it: its part in
    front projects as the polygon of the edges in front, stretched to infinity
    along the directions where the cone crosses the plane (a sum of an edge in
    front and one behind), so each side of the window reaches the face's edge
    where a crossing points that way, and stays at the polygon elsewhere. All
    viewers and faces at once: (P,6,K edges) arrays. ``valid`` (P,K): which
    edges are real (a viewer with none misses every face).
    """
    edges = edges / np.maximum(np.linalg.norm(edges, axis=-1, keepdims=True), 1e-12)
    none = np.zeros(len(edges), bool)
    if valid is not None:  # missing edges repeat one the viewer has
        none = np.logical_not(valid.any(axis=1))
        first = edges[np.arange(len(edges)), valid.argmax(axis=1)]
        edges = np.where(valid[..., None], edges, first[:, None, :])
    major = SIGNS[None, :, None] * np.take(edges, AXES[:, 0], axis=2).transpose(0, 2, 1)  # (P,6,K)
    eb = np.take(edges, AXES[:, 1], axis=2).transpose(0, 2, 1)  # (P,6,K)
    ec = np.take(edges, AXES[:, 2], axis=2).transpose(0, 2, 1)
    # Wholly outside one side of the face: the cone misses it.
    miss = np.zeros(major.shape[:2], bool)
    for other in (eb, -eb, ec, -ec):
        miss |= (major < other).all(axis=2)
    ahead = major > 1e-3  # (P,6,K): edges in front of the face's plane
    safe = np.where(ahead, major, 1.0)
    u, v = eb / safe, ec / safe
    big = np.float32(np.inf)
    r = np.stack([np.where(ahead, u, big).min(2), np.where(ahead, u, -big).max(2),
                  np.where(ahead, v, big).min(2), np.where(ahead, v, -big).max(2)], axis=2)  # fmt: skip
    cp, cf = np.nonzero(ahead.any(axis=2) & ~ahead.all(axis=2))  # faces whose plane cuts the cone
    if len(cp):
        # crossings: front edge i, behind edge j, (C,K,K) components along u and v
        maj, front = major[cp, cf], ahead[cp, cf]
        m_i, m_j = maj[:, :, None], maj[:, None, :]
        cross = front[:, :, None] & ~front[:, None, :]
        for k, e in ((0, eb), (2, ec)):
            ek = e[cp, cf]
            comp = ek[:, :, None] * -m_j + ek[:, None, :] * m_i
            r[cp, cf, k] = np.where((cross & (comp < -1e-9)).any(axis=(1, 2)), -big, r[cp, cf, k])
            r[cp, cf, k + 1] = np.where(
                (cross & (comp > 1e-9)).any(axis=(1, 2)), big, r[cp, cf, k + 1]
            )
    r[~ahead.any(axis=2)] = FULL  # (a cone along the plane: the face unless it misses)
    r = np.clip(r, -1.0, 1.0).astype(np.float32)
    r[miss | none[:, None]] = EMPTY
    return r


def _cost(rects: np.ndarray, per_window: float) -> np.ndarray:
    """What rendering each window costs, in faces' worth of pixels (empty: 0)."""
    w = np.maximum(rects[..., 1] - rects[..., 0], 0.0)
    h = np.maximum(rects[..., 3] - rects[..., 2], 0.0)
    return np.where(rects[..., 0] <= rects[..., 1], w * h / 4 + per_window, 0.0)


def merge_windows(pair_mirror: np.ndarray, rects: np.ndarray, per_window: float) -> FaceWindows:
    """The windows of each mirror's faces: its viewers' windows (``rects``
    (P,6,4) from :func:`pair_face_rects`), merged where that is cheaper.

    One bounding box for all of a face's viewers can cover most of the face
    while their cones cover a third of it (eight mirrors seeing one another);
    a window per viewer renders each pixel it needs, but every window costs a
    clear and the objects inside it drawn again. So, per face, the pair of
    windows whose bounding box costs least over the two is merged while that
    saves something (``per_window``: a window's cost in faces' worth of
    pixels; ``inf`` gives one window per face), and then all of a face's
    windows become one where that one costs less than they do together. All
    faces at once: (G,K,K) arrays, at most K - 1 rounds for K viewers.
    """
    p_idx, f_idx = np.nonzero(rects[..., 0] <= rects[..., 1])
    key = pair_mirror[p_idx].astype(np.int64) * 6 + f_idx
    order = np.argsort(key, kind="stable")
    key, r = key[order], rects[p_idx[order], f_idx[order]]
    groups, start, counts = np.unique(key, return_index=True, return_counts=True)
    if not len(groups):
        none = np.zeros(0, np.int64)
        return FaceWindows(none, none, np.zeros((0, 4), np.float32))
    g_of = np.repeat(np.arange(len(groups)), counts)
    k = int(counts.max())
    win = np.tile(EMPTY, (len(groups), k, 1))
    win[g_of, np.arange(len(key)) - start[g_of]] = r
    pairs = np.triu(np.ones((k, k), bool), 1)
    rows = np.arange(len(groups))
    flip = np.array([-1, 1, -1, 1], np.float32)  # lower bounds negated: a merge is a maximum
    if not np.isfinite(per_window):  # one bounding box per face
        win = (win * flip).max(axis=1, keepdims=True) * flip
        k = 1
    for _ in range(k - 1):
        merged = np.maximum((win * flip)[:, :, None], (win * flip)[:, None, :]) * flip
        cost = _cost(win, per_window)
        gain = cost[:, :, None] + cost[:, None, :] - _cost(merged, per_window)
        real = cost > 0
        gain = np.where(pairs & real[:, :, None] & real[:, None, :], gain, -np.inf)
        best = gain.reshape(len(groups), -1).argmax(axis=1)
        a, b = np.divmod(best, k)
        do = gain[rows, a, b] > 0
        if not do.any():
            break
        win[rows[do], a[do]] = merged[rows[do], a[do], b[do]]
        win[rows[do], b[do]] = EMPTY
    # Windows around a face's middle (the walls of a parallax box, seen past a
    # mirror: a ring of four strips that overlap at its corners) gain nothing
    # merged two at a time, but together their overlaps and clears cost more
    # than their one box: 1.3-1.4 faces against 1 on the recursive pair's.
    whole = (win * flip).max(axis=1) * flip
    cheaper = _cost(whole, per_window) < _cost(win, per_window).sum(axis=1) - 1e-6
    if k > 1 and cheaper.any():
        win[cheaper] = EMPTY
        win[cheaper, 0] = whole[cheaper]
    g, slot = np.nonzero(win[..., 0] <= win[..., 1])
    return FaceWindows(groups[g] // 6, groups[g] % 6, win[g, slot])


def window_planes(center: np.ndarray, face: np.ndarray, win: np.ndarray) -> np.ndarray:
    """(V,4,4) planes through each capture point bounding a face's window (the
    whole face: planes that clip nothing)."""
    v = len(face)
    out = np.zeros((v, 4, 4), np.float32)
    axes = np.asarray(FACE_AXES)[face]  # (V,3)
    sign = np.asarray(FACE_SIGN, np.float32)[face]
    rows = np.arange(v)
    for k, (axis, lo) in enumerate(((1, True), (1, False), (2, True), (2, False))):
        bound = win[:, k]
        out[rows, k, axes[:, axis]] = 1.0 if lo else -1.0
        out[rows, k, axes[:, 0]] = -bound * sign if lo else bound * sign
    out[..., 3] = -np.einsum("vkj,vj->vk", out[..., :3], center)
    out[(np.abs(win - FULL) < 1e-6).all(axis=1)] = (0, 0, 0, 1)
    return out


def spheres_in_cones(planes: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """(V,N) spheres not wholly outside any of the four planes of each view
    (fused multiply-adds in float32, as math3d.spheres_visible)."""
    p = planes.astype(np.float32, copy=False)
    p = p / np.maximum(np.linalg.norm(p[..., :3], axis=-1, keepdims=True), 1e-30)
    p = p[..., None]  # (V,4,4,1); planes (0, 0, 0, 1) stay as they are: cut nothing
    s = spheres.astype(np.float32, copy=False)
    d = p[:, :, 0] * s[:, 0] + p[:, :, 1] * s[:, 1] + p[:, :, 2] * s[:, 2] + p[:, :, 3]
    return (d > -s[:, 3]).all(axis=1)


def hemisphere_windows(normal: np.ndarray, face: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """(V,4) the window of each face holding the directions ``d`` with
    ``d . n > -reach`` (what a flat mirror, or a bumped one within its tilt,
    can sample): the bounding box of a 9x9 grid of the face's directions that
    qualify, grown by one grid step. An empty window where none does."""
    grid = np.linspace(-1.0, 1.0, 9, dtype=np.float32)
    u, v = (g.ravel() for g in np.meshgrid(grid, grid))
    basis = _BASIS[face]  # (V,3,3)
    d = (
        basis[:, None, 0]
        + u[None, :, None] * basis[:, None, 1]
        + v[None, :, None] * basis[:, None, 2]
    )
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    ok = np.einsum("vkj,vj->vk", d, normal) > -reach[:, None]
    step = np.float32(grid[1] - grid[0])
    big = np.float32(np.inf)
    out = np.stack(
        [
            np.where(ok, u, big).min(1) - step, np.where(ok, u, -big).max(1) + step,
            np.where(ok, v, big).min(1) - step, np.where(ok, v, -big).max(1) + step,
        ],
        axis=1,
    )  # fmt: skip
    return np.where(np.isfinite(out), np.clip(out, -1.0, 1.0), out)


def window_rects(view_proj: np.ndarray, center: np.ndarray, face: np.ndarray, win: np.ndarray):
    """(V,4) ``x0, y0, x1, y1`` in 0..1 of each face's image: the rectangle its
    window covers there, found by projecting the window's corner directions
    through the face camera (so it follows whatever orientation the faces use).
    """
    basis = _BASIS[face]  # (V,3,3)
    u, v = win[:, [0, 1, 1, 0]], win[:, [2, 2, 3, 3]]  # (V,4)
    corners = (
        basis[:, None, 0] + u[..., None] * basis[:, None, 1] + v[..., None] * basis[:, None, 2]
    )
    p = np.concatenate([corners + center[:, None, :], np.ones((len(face), 4, 1), np.float32)], 2)
    clip = np.einsum("vij,vkj->vki", view_proj, p)
    ndc = clip[..., :2] / clip[..., 3:4]
    lo, hi = (ndc.min(1) + 1) / 2, (ndc.max(1) + 1) / 2
    return np.clip(np.hstack([lo, hi]), 0.0, 1.0).astype(np.float32)
