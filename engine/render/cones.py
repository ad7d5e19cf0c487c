"""Capture only the part of a cube that someone samples this frame.

A flat mirror without parallax correction shows, to a viewer at ``E``, the cube
along ``R = reflect(P - E, n)`` for the points ``P`` of the mirror: the
directions of the rays from the mirrored eye ``E'`` through the mirror's
rectangle. A cube texel in direction ``d`` shows what the ray from the capture
point ``C`` along ``d`` hits, and that whole ray lies in the cone with apex
``C`` spanned by those directions. So a capture clipped to that cone (four clip
planes through ``C``) gives the same image wherever the viewer looks, and only
its pixels are shaded; cube faces the cone misses are not rendered at all.

Who samples a cube: the main camera (when the mirror is in view and facing
it: only the part of the rectangle inside its frustum counts), each visible
planar mirror's mirrored camera, and every cube mirror that can see it. The
last sample the cube of the frame before (recursive mirrors), so their cones
are taken whole and independent of the camera: a cube always holds what the
other mirrors will read from it, however the camera moves. Per cube face,
each viewer's cone projected on the face's image plane is bounded by a window
(four planes through ``C``), merged with the face's other windows where that
costs less (engine/render/face_windows.py), so a face seen by mirrors far
apart gets a window for each instead of one box spanning the face.

A mirror corrected against a parallax box samples, for the reflected ray
from ``P``, the direction from ``C`` to where the ray leaves the box. Those
rays are the cone's (from ``E'`` through the rectangle), so the points they
leave by lie, on each face of the box, in the cone's shadow on that face's
plane: the convex polygon of its edges' hits (when every edge reaches the
plane going forward), clipped to the face. The directions from ``C`` to a
convex polygon off ``C``'s plane are the cone spanned by its corners, so
each box face the cone reaches gives the capture one more cone: the box of
its edges' hits on that face, widened by the filtering margin
(:func:`box_face_cones`).

Only mirrors captured again next frame are clipped (``update: "always"``, and
``auto`` ones still settling: :func:`cone_eligible`'s ``every_frame``): a cube
kept for later frames must hold every direction, because the camera moves.
Bumped, curved and depth-corrected mirrors (the march reads every direction
from the capture point to the box) sample other directions and keep their
front hemisphere's faces (within a bump's bend) or whole ones.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from engine.render.face_windows import (
    AXES,
    SIGNS,
    WINDOW_COST,
    XYZ,
    FaceWindows,
    merge_windows,
    pair_face_rects,
)
from engine.render.frame import CUBE_KINDS, MirrorTable, captures_every_frame

MARGIN_TEXELS = 2.0  # bilinear filtering reads a texel beyond the sampled direction
MIN_DISTANCE = 0.05  # a viewer this close to the plane: no useful pyramid
WIDE_COS = 0.35  # a cone with an edge this far from its mean (cosine) widens to the whole cube
SPLITS = 2  # box_face_cones: cut a rectangle too wide for that in four, at most this often
# A moving camera keeps its windows while it stays within WINDOW_HOLD metres of
# where they were made (and HOLD_SHARE of its distance to the mirrors: their
# cones then grow by at most asin(HOLD_SHARE), 5.7 degrees), looking anywhere.
# Made afresh each frame they cost a walking frame 4-5 ms of Python with two
# parallax mirrors in view (docs/performance.md).
WINDOW_HOLD = 0.25
HOLD_SHARE = 0.1
NO_PLANES = np.tile(np.array([0, 0, 0, 1], np.float32), (4, 1))  # four planes that clip nothing
_SIGNS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32)  # rectangle corners, in order
_NEXT = np.array([1, 2, 3, 0])  # each corner's neighbour along the rectangle
_PAIR_I, _PAIR_J = np.triu_indices(4, 1)  # the six pairs of four planes


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross over the last axis, without its axis shuffling (hot path)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def cone_eligible(m: MirrorTable, every_frame: np.ndarray | None = None) -> np.ndarray:
    """(M,) mirrors whose captures may be clipped to their sampled cones: the
    windows assume a flat rectangle (no bump, no curved shape) and, against a
    parallax box, one inside the box (its rays leave the box beyond it).
    ``every_frame`` (M,): the mirrors captured again next frame, whose cubes
    need hold only what is sampled now (default: ``update: "always"``; the
    render system adds ``auto`` mirrors that have not settled yet)."""
    flat = (m.bump[:, 0] <= 0) & (m.shape == 0)
    again = captures_every_frame(m) if every_frame is None else every_frame
    return (again & flat & ~m.depth & np.isin(m.kind, CUBE_KINDS)
            & (~m.box_enabled | inside_box(m)))  # fmt: skip


def inside_box(m: MirrorTable) -> np.ndarray:
    """(M,) whether each mirror's rectangle lies inside its parallax box (a mirror
    may poke through a wall: the wall hides that part, but its rays start outside)."""
    corners = (
        m.center[:, None, :]
        + _SIGNS[None, :, 0, None] * m.half_size[:, None, 0, None] * m.right[:, None, :]
        + _SIGNS[None, :, 1, None] * m.half_size[:, None, 1, None] * m.up[:, None, :]
    )  # (M,4,3)
    local = np.einsum("mkj,mja->mka", corners - m.box_center[:, None, :], m.box_rotation)
    return (np.abs(local) <= m.box_half[:, None, :] + 1e-4).all(axis=(1, 2))


def cone_inputs(m: MirrorTable) -> bytes:
    """What :func:`viewer_face_rects` reads of the mirrors, as bytes: a key for
    reusing its answer while the viewers and these stay the same."""
    arrays = (m.center, m.normal, m.right, m.up, m.half_size, m.resolution, m.box_enabled,
              m.box_center, m.box_half, m.box_rotation)  # fmt: skip
    return b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)


def mirrored_eyes(m: MirrorTable, pair_mirror: np.ndarray, pair_eye: np.ndarray) -> np.ndarray:
    """(P,3) each viewer's eye mirrored in its mirror's plane: the apex of the
    cone of directions it samples of that mirror's cube."""
    nrm = m.normal[pair_mirror]
    dist = np.einsum("pj,pj->p", pair_eye - m.center[pair_mirror], nrm)
    return pair_eye - 2.0 * dist[:, None] * nrm


def held_viewers(m: MirrorTable, pair_mirror: np.ndarray, pair_eye: np.ndarray, hold: float) -> np.ndarray:
    """(P,) the viewers whose windows may be held for eyes anywhere within
    ``hold`` of ``pair_eye``: of a parallax-corrected mirror, those whose
    mirrored eye lies more than ``hold`` from every plane of the box. A box
    face's windows count the rays going toward it from the mirrored eye; an
    eye that could cross a face's plane could send rays out by a face that the
    one given sends none to (the others keep whole faces)."""
    boxed = m.box_enabled[pair_mirror]
    if not boxed.any():
        return np.ones(len(pair_mirror), bool)
    apex = mirrored_eyes(m, pair_mirror, pair_eye)
    local = np.einsum("pj,pja->pa", apex - m.box_center[pair_mirror], m.box_rotation[pair_mirror])
    gap = np.abs(m.box_half[pair_mirror] - np.abs(local)).min(axis=1)
    return ~boxed | (gap > hold)


def hold_radius(m: MirrorTable, rows: np.ndarray, eye: np.ndarray, limit: float) -> float:
    """How far an eye may move while windows made for ``eye`` are kept: at most
    ``limit``, and at most HOLD_SHARE of its distance to the nearest plane of
    mirrors ``rows`` (so their cones grow by at most asin(HOLD_SHARE))."""
    if limit <= 0 or not len(rows):
        return max(float(limit), 0.0)
    dist = np.abs(np.einsum("pj,pj->p", eye - m.center[rows], m.normal[rows]))
    return float(min(limit, HOLD_SHARE * dist.min()))


class MirrorViewers(NamedTuple):
    """What cube mirrors that can see clipped mirrors sample of them: their
    windows, independent of the camera (:func:`mirror_viewer_rects`)."""

    owners: np.ndarray  # (Q,) the mirror each window row is of (viewers in front of it)
    rects: np.ndarray  # (Q,6,4) as viewer_face_rects gives them, in its order
    too_close: np.ndarray  # (M,) bool: a viewer on that mirror's plane (no useful cone)


def mirror_viewer_rects(
    m: MirrorTable, ok: np.ndarray, sees: np.ndarray, reach: np.ndarray
) -> MirrorViewers:
    """The windows every cube mirror that can see a mirror of ``ok`` (M,) samples
    of it, through the part of it in front of that mirror (``reach`` (M,): how far
    behind its plane each samples; ``sees[j, i]``: i can appear in j). They
    depend only on the mirrors: a caller may keep them while the camera moves."""
    cube = np.isin(m.kind, CUBE_KINDS)
    j_idx, i_idx = np.nonzero(sees & cube[:, None] & ok[None, :])
    front = np.tile(NO_PLANES, (len(j_idx), 1, 1))
    if len(j_idx):  # what a capture at C_j can reach: its front, within its reach
        far = np.linalg.norm(m.center[i_idx] - m.center[j_idx], axis=1) + m.sphere_radius[i_idx]
        nj = m.normal[j_idx]
        front[:, 0, :3] = nj
        front[:, 0, 3] = reach[j_idx] * far - np.einsum("pj,pj->p", nj, m.center[j_idx])
    eyes = m.center[j_idx].astype(np.float32).reshape(-1, 3)
    dist = np.einsum("pj,pj->p", eyes - m.center[i_idx], m.normal[i_idx])
    too_close = np.zeros(len(m), bool)
    too_close[i_idx[(dist > 0) & (dist < MIN_DISTANCE)]] = True
    ahead = dist > 0
    owners, rects = viewer_face_rects(
        m, i_idx[ahead].astype(np.int64), eyes[ahead], front[ahead].astype(np.float32)
    )
    return MirrorViewers(owners, rects, too_close)


def sampled_windows(
    m: MirrorTable,
    rows: np.ndarray,
    in_view: np.ndarray,
    eye: np.ndarray,
    sees: np.ndarray,
    planar_eyes: dict[int, np.ndarray],
    camera_planes: np.ndarray | None = None,
    reach: np.ndarray | None = None,
    per_window: float = WINDOW_COST,
    mirror_viewers: Callable[[np.ndarray], MirrorViewers] | None = None,
    hold: float = 0.0,
    every_frame: np.ndarray | None = None,
) -> tuple[np.ndarray, FaceWindows]:
    """Which captured mirrors are clipped, and the windows of their faces.

    Returns ``(clipped (M,), windows)``: each face's viewers' windows, merged
    where one costs less than two (:func:`merge_windows`).
    Viewers of a clipped mirror: the camera when the mirror is in view (only
    the part of it inside ``camera_planes``, the frustum's four sides, counts),
    each visible planar mirror's mirrored camera, and every cube mirror that
    can see it, captured this frame or not, through the part of it in front
    of that mirror (``reach`` (M,): how far behind its plane each samples).

    The camera's and the planar cameras' cones change with the camera, but
    they sample this frame's capture. Another mirror samples the capture of
    the frame before (recursive mirrors) or may start to this frame: its cone
    is taken whole, independent of the camera, so the cube it reads always
    holds what it needs, however fast the camera moves. ``sees[j, i]``: i can
    appear in j. ``mirror_viewers``: those other mirrors' windows for the
    mirrors eligible (:func:`mirror_viewer_rects` of them, which a caller may
    keep while the mirrors stay put); computed here when not given.

    ``hold`` > 0: windows that hold what the camera samples from anywhere
    within ``hold`` metres of ``eye``, looking anywhere (a walking player's
    next frames: see :func:`held_viewers`); ``camera_planes`` is then unused.
    ``every_frame``: as :func:`cone_eligible` takes it.
    """
    n = len(m)
    ok = np.zeros(n, bool)
    ok[rows] = cone_eligible(m, every_frame)[rows]
    if not ok.any():  # nothing to clip (budget, bumped, depth mirrors): no windows
        return ok, merge_windows(np.zeros(0, np.int64), np.zeros((0, 6, 4), np.float32), per_window)
    reach = np.zeros(n, np.float32) if reach is None else reach
    pairs = (mirror_viewers or (lambda ok: mirror_viewer_rects(m, ok, sees, reach)))(ok.copy())
    cam = np.flatnonzero(ok & in_view)
    pm = [cam]
    pe = [np.broadcast_to(eye, (len(cam), 3))]
    cam_planes = NO_PLANES if camera_planes is None or hold > 0 else camera_planes[:4]
    pp = [np.broadcast_to(cam_planes, (len(cam), 4, 4))]
    for p, p_eye in planar_eyes.items():
        seen = np.flatnonzero(sees[p] & ok)
        pm.append(seen)
        pe.append(np.broadcast_to(p_eye, (len(seen), 3)))
        pp.append(np.broadcast_to(NO_PLANES, (len(seen), 4, 4)))
    new_m = np.concatenate(pm).astype(np.int64)
    new_e = np.concatenate(pe).astype(np.float32).reshape(-1, 3)
    new_p = np.concatenate(pp).astype(np.float32).reshape(-1, 4, 4)
    # A viewer behind a mirror sees its grey back; one on its plane has no
    # useful cone: that mirror keeps whole faces.
    dist = np.einsum("pj,pj->p", new_e - m.center[new_m], m.normal[new_m])
    ok[new_m[(dist > -hold) & (dist < MIN_DISTANCE + hold)]] = False
    if hold > 0:
        ok[new_m[~held_viewers(m, new_m, new_e, hold)]] = False
    ok &= ~pairs.too_close
    ahead = (dist > 0) & ok[new_m]
    owners, rects = viewer_face_rects(
        m, new_m[ahead], new_e[ahead], new_p[ahead], np.float32(hold) / dist[ahead]
    )  # (the angle a held eye turns a sampled direction by: at most asin of that)
    # The rows in viewer_face_rects' order for all viewers at once (the cameras'
    # then the mirrors', those without a box first): merge_windows breaks ties
    # by it.
    keep = ok[pairs.owners]
    p_own, p_rects = pairs.owners[keep], pairs.rects[keep]
    a_box, b_box = m.box_enabled[owners], m.box_enabled[p_own]
    owners = np.concatenate([owners[~a_box], p_own[~b_box], owners[a_box], p_own[b_box]])
    rects = np.concatenate([rects[~a_box], p_rects[~b_box], rects[a_box], p_rects[b_box]])
    return ok, merge_windows(owners, rects, per_window)


def viewer_face_rects(
    m: MirrorTable, pair_mirror: np.ndarray, pair_eye: np.ndarray, planes: np.ndarray,
    held: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """What each viewer (a mirror row, an eye in front of it, its four planes)
    samples of that mirror's cube: ``(owners (Q,), rects (Q,6,4))``, windows
    per cube face as :func:`pair_face_rects` gives them. A viewer of a
    parallax-corrected mirror gives one row per face of the box
    (:func:`box_face_cones`), the others one row each. ``held`` (Q,): see
    :func:`clipped_cone` (viewers that :func:`held_viewers` allows)."""
    if not len(pair_mirror):  # (no viewer: the arithmetic below costs ~1 ms on nothing)
        return pair_mirror, np.zeros((0, 6, 4), np.float32)
    dirs, valid = _valid_first(*clipped_cone(m, pair_mirror, pair_eye, planes, held))
    boxed = m.box_enabled[pair_mirror]
    if not boxed.any():
        return pair_mirror, pair_face_rects(dirs, valid)
    src = np.flatnonzero(boxed)
    gen, gen_valid, row, face = box_face_cones(m, pair_mirror[src], pair_eye[src], dirs[src], valid[src])
    # The pieces of one box face, one window per cube face again: each piece's
    # cone fits a window where the whole's took the whole cube, and one row per
    # viewer and box face keeps merge_windows' work what it was.
    key = src[row] * 6 + face
    order = np.argsort(key, kind="stable")
    key, piece_rects = key[order], pair_face_rects(gen[order], gen_valid[order])
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if len(key) else np.zeros(0, np.int64)
    box_rects = np.zeros((len(starts), 6, 4), np.float32)
    if len(starts):
        box_rects[..., 0::2] = np.minimum.reduceat(piece_rects[..., 0::2], starts, axis=0)
        box_rects[..., 1::2] = np.maximum.reduceat(piece_rects[..., 1::2], starts, axis=0)
    rects = np.concatenate([pair_face_rects(dirs[~boxed], valid[~boxed]), box_rects])
    return np.concatenate([pair_mirror[~boxed], pair_mirror[key[starts] // 6]]), rects


def box_face_cones(
    m: MirrorTable, pair_mirror: np.ndarray, pair_eye: np.ndarray, dirs: np.ndarray,
    valid: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What each viewer of a parallax-corrected mirror samples of its box, as cones
    from the capture point: ``(dirs (R,16,3), valid (R,16), viewer (R,), face
    (R,))``, a row per face of the box its rays leave by (or per piece of one,
    see SPLITS), ``viewer`` the row's index in ``pair_mirror``.

    ``dirs``/``valid``: the viewer's cone from :func:`clipped_cone`, rays from
    the mirrored eye. Per box face (in the box's frame, outward normal ``s e_a``),
    a ray reaches the face's plane going forward when ``s d_a > 0``; a ray
    through the mirror (inside the box) that does leaves there, if at all,
    beyond the mirror. The part of the cone going that way is spanned by the
    edges that do and by the directions parallel to the plane where the cone
    crosses ``d_a = 0`` (between any edge that does and any that does not).
    Its hits on the plane are the convex polygon of the first ones' hits,
    stretched to infinity along the second ones: the bounding box of that,
    clipped to the face, holds every point a ray leaves by there (a stretch
    reaches along one axis only as far as where it leaves the face's span of
    the other: past it, those rays left by another face; but directions on both
    sides of the other axis mix into one along the axis alone, which reaches the
    face's edge). Nothing leaves where
    no edge goes that way. The rectangle is then widened by the filtering
    margin, angularly, around the capture point.
    """
    dirs, valid = _valid_first(dirs, valid)
    c = m.center[pair_mirror]
    apex = mirrored_eyes(m, pair_mirror, pair_eye)
    rot = m.box_rotation[pair_mirror]  # (P,3,3): the box's axes as columns
    half = m.box_half[pair_mirror]
    lp = np.einsum("pj,pja->pa", apex - m.box_center[pair_mirror], rot)  # box frame
    ld = np.einsum("pkj,pja->pka", dirs, rot)  # (P,K,3)
    # All six faces at once (P,6,...): face f's axis AXES[f, 0] with sign SIGNS[f],
    # its plane spanned by the other two (b, e).
    big = np.float32(np.inf)
    ldt = ld.transpose(0, 2, 1)  # (P,3,K)
    la, lb, le = ldt[:, AXES[:, 0]], ldt[:, AXES[:, 1]], ldt[:, AXES[:, 2]]  # (P,6,K)
    sa = SIGNS[None, :, None] * la
    toward = (sa > 1e-6) & valid[:, None, :]
    away = valid[:, None, :] & ~toward
    some = toward.any(axis=2)
    t = (SIGNS * half[:, AXES[:, 0]] - lp[:, AXES[:, 0]])[..., None] / np.where(toward, la, 1.0)
    pair = toward[..., :, None] & away[..., None, :]  # (P,6,K,K): the cone crosses d_a = 0
    # The hits, and the directions in the plane where the cone crosses it (each
    # a sum of a toward and an away edge): the region is their hits' hull
    # stretched along those directions. Along one axis of the face it reaches
    # no farther than where each stretch from each hit leaves the face's span
    # of the other axis (beyond, those rays left the box by another face);
    # only a stretch along the axis itself is unbounded.
    hits = [lp[:, AXES[:, k], None] + t * lk for k, lk in ((1, lb), (2, le))]  # (P,6,K) each
    pars = [lk[..., :, None] * -sa[..., None, :] + lk[..., None, :] * sa[..., :, None]
            for lk in (lb, le)]  # (P,6,K,K) each  # fmt: skip
    spans = [half[:, AXES[:, k]][:, :, None] for k in (1, 2)]  # (P,6,1): the face's half-size
    bounds = []
    for k in (0, 1):
        hit, par = hits[k], pars[k]
        o_hit, o_par, o_half = hits[1 - k], pars[1 - k], spans[1 - k]
        lo = np.where(toward, hit, big).min(axis=2)
        hi = np.where(toward, hit, -big).max(axis=2)
        # A stretch along crossing (i, j) from any hit, until the other axis leaves
        # the face's span: at most the largest such gap (hits beyond it: none)
        # times the crossing's slope, added to the hits' extreme (P,6,K,K).
        gaps = [np.where(toward, np.maximum(o_half - o_hit, 0.0), 0.0).max(axis=2),
                np.where(toward, np.maximum(o_hit + o_half, 0.0), 0.0).max(axis=2)]  # fmt: skip
        flat = np.abs(o_par) <= 1e-9
        gap = np.where(o_par > 0, gaps[0][..., None, None], gaps[1][..., None, None])
        slope = par / np.where(flat, 1.0, np.abs(o_par))
        use = pair & ~flat
        hi = np.maximum(hi, np.where(use, hi[..., None, None] + np.maximum(slope, 0.0) * gap, -big).max(axis=(2, 3)))
        lo = np.minimum(lo, np.where(use, lo[..., None, None] + np.minimum(slope, 0.0) * gap, big).min(axis=(2, 3)))
        lo = np.where((pair & flat & (par < -1e-9)).any(axis=(2, 3)), -big, lo)
        hi = np.where((pair & flat & (par > 1e-9)).any(axis=(2, 3)), big, hi)
        # Crossings on both sides of the other axis: a mix of two runs along this
        # axis alone (unbounded) when, in the face's (this, other) plane, the arc
        # between the nearest of each side passes through +this (or -this).
        ang = np.arctan2(o_par, par)  # (P,6,K,K): in (0, pi) above the axis, below it < 0
        above, below = pair & (o_par > 1e-9), pair & (o_par < -1e-9)
        both = above.any(axis=(2, 3)) & below.any(axis=(2, 3))
        lo_a = np.where(above, ang, np.inf).min(axis=(2, 3))
        hi_a = np.where(above, ang, -np.inf).max(axis=(2, 3))
        lo_b = np.where(below, ang, np.inf).min(axis=(2, 3))
        hi_b = np.where(below, ang, -np.inf).max(axis=(2, 3))
        hi = np.where(both & (lo_a - hi_b < np.pi), big, hi)
        lo = np.where(both & (hi_a - lo_b > np.pi), -big, lo)
        bounds += [np.maximum(lo, -spans[k][..., 0]), np.minimum(hi, spans[k][..., 0])]
    lo_b, hi_b, lo_e, hi_e = bounds
    real = some & (lo_b <= hi_b) & (lo_e <= hi_e)  # (P,6)
    pi, fi = np.nonzero(real)
    rect = np.stack([lo_b[pi, fi], hi_b[pi, fi], lo_e[pi, fi], hi_e[pi, fi]], 1)  # (R,4)
    to_c = (m.box_center[pair_mirror] - c).astype(np.float32)
    gen = _box_rect_corners(rot[pi], half[pi], to_c[pi], fi, rect)
    # A rectangle that spans a wide angle from the capture point (a floor seen
    # from just above it) is cut in four, at most SPLITS times: each piece's
    # cone is narrow enough to widen, where the whole would take the whole cube.
    for _ in range(SPLITS):
        unit = gen / np.maximum(np.linalg.norm(gen, axis=-1, keepdims=True), 1e-12)
        axis = unit.sum(axis=1)
        axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
        wide = (np.einsum("rkj,rj->rk", unit, axis) < WIDE_COS).any(axis=1)
        if not wide.any():
            break
        lo_u, hi_u, lo_v, hi_v = rect[wide].T
        mid_u, mid_v = (lo_u + hi_u) / 2, (lo_v + hi_v) / 2
        pieces = np.stack([np.stack([lo_u, mid_u, lo_v, mid_v], 1), np.stack([mid_u, hi_u, lo_v, mid_v], 1),
                           np.stack([lo_u, mid_u, mid_v, hi_v], 1), np.stack([mid_u, hi_u, mid_v, hi_v], 1)],
                          1).reshape(-1, 4)  # fmt: skip
        pi = np.concatenate([pi[~wide], np.repeat(pi[wide], 4)])
        fi = np.concatenate([fi[~wide], np.repeat(fi[wide], 4)])
        rect = np.concatenate([rect[~wide], pieces])
        gen = _box_rect_corners(rot[pi], half[pi], to_c[pi], fi, rect)
    res = np.maximum(m.resolution[pair_mirror[pi]], 1).astype(np.float32)
    out, out_valid = widen_cone(gen, np.ones(gen.shape[:2], bool), MARGIN_TEXELS * 2.0 / res)
    return out, out_valid, pi, fi


def _box_rect_corners(
    rot: np.ndarray, half: np.ndarray, to_c: np.ndarray, face: np.ndarray, rect: np.ndarray
) -> np.ndarray:
    """(R,4,3) the corners of rectangles ``rect`` (R,4: b0, b1, e0, e1 in the box
    frame) on box faces ``face`` (R,), as offsets from the capture point (``to_c``:
    the box centre's offset from it; ``rot``: the box's axes as columns)."""
    along = np.broadcast_to((SIGNS[face] * half[np.arange(len(face)), AXES[face, 0]])[:, None], (len(face), 4))
    by_face = np.stack([along, rect[:, [0, 1, 1, 0]], rect[:, [2, 2, 3, 3]]], -1)  # (R,4,3) a, b, e
    corners = np.take_along_axis(by_face, XYZ[face][:, None, :], axis=-1).astype(np.float32)
    return (np.einsum("rka,rja->rkj", corners, rot) + to_c[:, None, :]).astype(np.float32)


def _valid_first(dirs: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``dirs`` (P,K,3) with each row's valid ones first, cut to the most any row
    has: the same cone in fewer columns (what uses them takes minima, maxima
    and any over the valid ones, in no particular order)."""
    k = max(int(valid.sum(axis=1).max(initial=0)), 1)
    if k >= valid.shape[1]:
        return dirs, valid
    order = np.argsort(~valid, axis=1, kind="stable")[:, :k]
    return np.take_along_axis(dirs, order[..., None], axis=1), np.take_along_axis(valid, order, axis=1)


def widen_cone(
    dirs: np.ndarray, valid: np.ndarray, angle: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A cone holding every direction within ``angle`` (...,) of the convex cone
    spanned by ``dirs`` (...,K,3) where ``valid`` (...,K): ``(dirs (...,4K,3), valid)``.

    The generators go onto the plane tangent to the unit sphere at the cone's
    mean direction (``g / (g . axis)``), where each becomes the four corners of
    a square around it of half-size ``tan(atan(r) + a) - r`` (an angle ``a``
    moves a point at distance ``r`` from the tangent point by at most that
    much, about ``a (1 + r^2)`` for a small one; ``r`` the largest): their
    hull holds the cone grown by the angle on every side, also a long thin cone
    seen at a slant, and adds little more. A cone with an edge more than ~70
    degrees from its mean (WIDE_COS), or that the angle would take past 85, is
    replaced by the six axes (the
    whole cube); one with no generator stays empty.
    """
    unit = dirs / np.maximum(np.linalg.norm(dirs, axis=-1, keepdims=True), 1e-12)
    axis = np.where(valid[..., None], unit, 0.0).sum(axis=-2)
    axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
    cos = np.einsum("...kj,...j->...k", unit, axis)
    none = ~valid.any(axis=-1)  # a viewer that sees none of the mirror: still nothing
    wide = (np.where(valid, cos, 1.0) < WIDE_COS).any(axis=-1) & ~none
    x_axis, y_axis = np.array([1, 0, 0], np.float32), np.array([0, 1, 0], np.float32)
    helper = np.where(np.abs(axis[..., :1]) < 0.9, x_axis, y_axis)
    e1 = _cross(axis, helper)
    e1 /= np.maximum(np.linalg.norm(e1, axis=-1, keepdims=True), 1e-12)
    e2 = _cross(axis, e1)
    t = unit / np.where(np.abs(cos) > 1e-6, cos, 1e-6)[..., None]  # on the tangent plane
    r2 = np.where(valid, np.einsum("...kj,...kj->...k", t, t) - 1.0, 0.0).max(axis=-1)
    # A turn by ``angle`` moves a point at angle theta from the tangent point by
    # at most tan(theta + angle) - tan(theta) (outward; less any other way):
    # angle (1 + r^2) for a filtering margin, more for a bump's bend.
    theta = np.arctan(np.sqrt(np.maximum(r2, 0.0)))
    wide |= (theta + angle > np.radians(85.0)) & ~none
    reach = np.minimum(theta + angle, np.radians(85.0))
    grow = (np.tan(reach) - np.tan(theta))[..., None, None, None]
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32)
    offsets = square[:, 0, None] * e1[..., None, :] + square[:, 1, None] * e2[..., None, :]
    out = t[..., :, None, :] + grow * offsets[..., None, :, :]  # (...,K,4,3)
    out = out.reshape(*dirs.shape[:-2], 4 * dirs.shape[-2], 3).astype(np.float32)
    out_valid = np.repeat(valid, 4, axis=-1)
    k = out.shape[-2]
    axes = np.zeros((k, 3), np.float32)
    axes[:6] = np.concatenate([np.eye(3), -np.eye(3)])
    out[wide] = axes
    out_valid[wide] = np.arange(k) < 6
    out_valid[none] = False
    return out, out_valid


def clipped_cone(
    m: MirrorTable, pair_mirror: np.ndarray, pair_eye: np.ndarray, planes: np.ndarray,
    held: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(P,K,3) unit directions spanning each viewer's sampled cone, (P,K) which are real.

    The cone of a pair runs from the viewer mirrored in the mirror's plane
    through the part of the mirror's rectangle that the viewer can see: the
    rectangle (grown by a few texels' worth of angle, for filtering) clipped by
    the viewer's four planes (its frustum or window; ``NO_PLANE`` rows clip
    nothing), themselves moved out by the same margin. The clipped polygon's
    vertices are among the rectangle's corners inside every plane, its edges'
    crossings of the planes, and the planes' pairwise edges through the
    mirror's plane; all are computed, those outside a plane are dropped.

    ``held`` (P,): each viewer may stand anywhere within ``held`` times its
    distance from the mirror's plane (< 1). A point of the mirror at distance
    ``D`` >= that distance is then seen along a direction within ``asin(held)``
    of the one from the eye given, so the cone grows by that angle too: it
    holds every ray any of those eyes sees through the mirror (a ray from a
    point of the mirror along a direction of a convex cone, itself a direction
    of the cone from the apex, stays in the cone).
    """
    c, nrm = m.center[pair_mirror], m.normal[pair_mirror]
    right, up = m.right[pair_mirror], m.up[pair_mirror]
    apex = mirrored_eyes(m, pair_mirror, pair_eye)
    half = m.half_size[pair_mirror]
    res = np.maximum(m.resolution[pair_mirror], 1).astype(np.float32)
    far = np.linalg.norm(apex - c, axis=1) + np.linalg.norm(half, axis=1)
    grow = MARGIN_TEXELS * (np.pi / 2) / res * far + 0.02
    hw, hh = half[:, 0] + grow, half[:, 1] + grow
    corners = (
        c[:, None, :]
        + _SIGNS[None, :, 0, None] * hw[:, None, None] * right[:, None, :]
        + _SIGNS[None, :, 1, None] * hh[:, None, None] * up[:, None, :]
    )  # (P,4,3)
    pl = np.array(planes, np.float32)
    norm = np.linalg.norm(pl[..., :3], axis=-1, keepdims=True)
    real = norm[..., 0] > 0
    pl = np.where(norm > 0, pl / np.maximum(norm, 1e-12), pl)
    pl[..., 3] += np.where(real, grow[:, None], 0.0)

    def inside(points):  # (P,K,3) -> (P,K)
        dist = np.einsum("pkj,plj->pkl", points, pl[..., :3]) + pl[:, None, :, 3]
        return (dist >= -1e-5).all(axis=2)

    dist = np.einsum("pcj,plj->plc", corners, pl[..., :3]) + pl[:, :, None, 3]  # (P,4pl,4c)
    a, b = corners, corners[:, _NEXT]  # the rectangle's edges a -> b
    da, db = dist, dist[:, :, _NEXT]
    cross = (da * db) < 0
    t = np.where(cross, da / np.where(cross, da - db, 1.0), 0.0)  # (P,4pl,4e)
    edge_pts = a[:, None] + t[..., None] * (b - a)[:, None]  # (P,4pl,4e,3)
    edge_pts = edge_pts.reshape(len(c), 16, 3)
    # Two planes and the mirror's plane meet in one point (Cramer's rule).
    n1, n2 = pl[:, _PAIR_I, :3], pl[:, _PAIR_J, :3]  # (P,6,3)
    n3 = np.broadcast_to(nrm[:, None, :], n1.shape)
    w1, w2 = pl[:, _PAIR_I, 3:], pl[:, _PAIR_J, 3:]
    w3 = -np.einsum("pj,pj->p", nrm, c)[:, None, None]
    c23 = _cross(n2, n3)
    det = np.einsum("pkj,pkj->pk", n1, c23)
    pts = -(w1 * c23 + w2 * _cross(n3, n1) + w3 * _cross(n1, n2))
    meet = pts / np.where(np.abs(det) > 1e-6, det, 1.0)[..., None]
    rel = meet - c[:, None, :]
    on_rect = (np.abs(np.einsum("pkj,pj->pk", rel, right)) <= hw[:, None]) & (
        np.abs(np.einsum("pkj,pj->pk", rel, up)) <= hh[:, None]
    )
    points = np.concatenate([corners, edge_pts, meet], axis=1)  # (P,4+16+6,3)
    valid = inside(points)
    valid[:, 4:20] &= cross.reshape(len(c), 16)
    valid[:, 20:] &= (np.abs(det) > 1e-6) & on_rect
    v = points - apex[:, None, :]
    v /= np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)
    # Bilinear filtering reads a texel beyond the sampled direction: widen the
    # cone by that angle on every side (growing the rectangle in metres is not
    # enough where the viewer sees it at a slant).
    res = np.maximum(m.resolution[pair_mirror], 1).astype(np.float32)
    angle = MARGIN_TEXELS * 2.0 / res
    if held is not None:
        angle = angle + np.arcsin(np.clip(held, 0.0, 1.0))
    return widen_cone(v.astype(np.float32), valid, angle)
