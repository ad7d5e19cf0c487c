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
it), every cube mirror that can see it (their captures draw it), and each
visible planar mirror's mirrored camera (for clipped mirrors, only those other
mirrors inside their windows count). Per cube face, the viewers' cones
projected on the face's image plane are bounded by one window (four planes
through ``C``), so a mirror still renders each face it needs once.

Only mirrors re-captured every frame (``update: "always"``) are clipped: a cube
kept for later frames must hold every direction, because the camera moves.
Bumped mirrors and parallax-corrected ones sample other directions and keep
whole faces.
"""

from __future__ import annotations

import numpy as np

from engine.render.frame import KIND_CODES, MirrorTable

CUBE_KINDS = (KIND_CODES["dynamic"], KIND_CODES["recursive"])
MARGIN_TEXELS = 3.0  # bilinear filtering reads a texel beyond the sampled direction
MIN_DISTANCE = 0.05  # a viewer this close to the plane: no useful pyramid


def cone_eligible(m: MirrorTable) -> np.ndarray:
    """(M,) mirrors whose captures may be clipped to their sampled cones."""
    always = np.array([u == "always" for u in m.update], bool)
    flat = m.bump[:, 0] <= 0
    return always & flat & ~m.box_enabled & np.isin(m.kind, CUBE_KINDS)


def sampled_windows(
    m: MirrorTable,
    rows: np.ndarray,
    in_view: np.ndarray,
    eye: np.ndarray,
    sees: np.ndarray,
    planar_eyes: dict[int, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Which captured mirrors are clipped, and the window of each of their faces.

    Returns ``(clipped (M,), windows (M,6,4))`` (see :func:`face_windows`).
    Viewers: the camera for mirrors in view, each visible planar mirror's
    mirrored camera, every cube mirror that keeps whole faces (it may sample
    whatever it faces), and a clipped mirror's capture point for the mirrors
    inside its own windows, found by iterating to a fixed point. A clipped
    mirror nobody samples renders nothing. ``sees[j, i]``: i can appear in j.
    """
    n = len(m)
    ok = np.zeros(n, bool)
    ok[rows] = cone_eligible(m)[rows]
    cube = np.isin(m.kind, CUBE_KINDS)
    spheres = np.hstack([m.center, m.sphere_radius[:, None]]).astype(np.float32)
    win = _empty_windows(n)
    for _ in range(n + 1):  # restarts when a mirror turns out to need whole faces
        full = cube & ~ok  # whole faces: they may sample anything they face
        pm = [np.flatnonzero(ok & in_view)]
        pe = [np.broadcast_to(eye, (len(pm[0]), 3))]
        for p, p_eye in planar_eyes.items():
            seen = np.flatnonzero(sees[p] & ok)
            pm.append(seen)
            pe.append(np.broadcast_to(p_eye, (len(seen), 3)))
        j_idx, i_idx = np.nonzero(sees & full[:, None] & ok[None, :])
        pm.append(i_idx)
        pe.append(m.center[j_idx])
        new_m = np.concatenate(pm).astype(np.int64)
        new_e = np.concatenate(pe).astype(np.float32).reshape(-1, 3)
        win = _empty_windows(n)
        through = np.zeros((n, n), bool)  # through[j, i]: i lies in a window of clipped j
        while len(new_m):  # windows only grow: add the new viewers' cones
            # A viewer on (or behind) the plane has no cone: that mirror keeps whole faces.
            dist = np.einsum("pj,pj->p", new_e - m.center[new_m], m.normal[new_m])
            bad = new_m[dist < MIN_DISTANCE]
            if len(bad):
                ok[bad] = False
                break
            win = face_windows(n, new_m, cone_edges(m, new_m, new_e), into=win)
            grown = np.zeros(n, bool)
            grown[new_m] = True
            open_ = (win[..., 0] <= win[..., 1]) & (win[..., 2] <= win[..., 3])
            j_f = np.argwhere(grown[:, None] & open_)
            now = np.zeros((n, n), bool)
            planes = window_planes(m.center[j_f[:, 0]], j_f[:, 1], win[j_f[:, 0], j_f[:, 1]])
            np.logical_or.at(now, j_f[:, 0], spheres_in_cones(planes, spheres))
            now &= sees & ok[:, None] & ok[None, :] & ~through
            np.fill_diagonal(now, False)
            through |= now
            j_idx, new_m = np.nonzero(now)
            new_e = m.center[j_idx].astype(np.float32)
        else:
            return ok, win
    return ok, win


def _empty_windows(n: int) -> np.ndarray:
    return np.tile(np.float32([np.inf, -np.inf, np.inf, -np.inf]), (n, 6, 1))


def cone_edges(m: MirrorTable, pair_mirror: np.ndarray, pair_eye: np.ndarray) -> np.ndarray:
    """(P,4,3) unit edge directions of each viewer's sampled cone.

    The directions from the mirrored eye through the mirror's corners, the
    rectangle grown by a few texels' worth of angle (filtering reads neighbours).
    """
    c, n = m.center[pair_mirror], m.normal[pair_mirror]
    right, up = m.right[pair_mirror], m.up[pair_mirror]
    d = np.einsum("pj,pj->p", pair_eye - c, n)
    apex = pair_eye - 2.0 * d[:, None] * n  # the viewer mirrored in the plane
    half = m.half_size[pair_mirror]
    res = np.maximum(m.resolution[pair_mirror], 1).astype(np.float32)
    far = np.linalg.norm(apex - c, axis=1) + np.linalg.norm(half, axis=1)
    grow = MARGIN_TEXELS * (np.pi / 2) / res * far + 0.02
    hw, hh = half[:, 0] + grow, half[:, 1] + grow
    signs = np.float32([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    corners = (
        c[:, None, :]
        + signs[None, :, 0, None] * hw[:, None, None] * right[:, None, :]
        + signs[None, :, 1, None] * hh[:, None, None] * up[:, None, :]
    )  # (P,4,3)
    a = corners - apex[:, None, :]
    return (a / np.linalg.norm(a, axis=-1, keepdims=True)).astype(np.float32)


# Cube face f looks along axis A[f][0] with sign S[f]; its image spans the other two.
FACE_AXES = ((0, 1, 2), (0, 1, 2), (1, 0, 2), (1, 0, 2), (2, 0, 1), (2, 0, 1))
FACE_SIGN = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
FULL = np.float32([-1, 1, -1, 1])


_A = np.asarray(FACE_AXES)  # (6,3)
_S = np.asarray(FACE_SIGN, np.float32)  # (6,)


def face_windows(
    n_mirrors: int, pair_mirror: np.ndarray, edges: np.ndarray, into: np.ndarray | None = None
) -> np.ndarray:
    """(M,6,4) per mirror and face, the window ``[u0, u1, v0, v1]`` (in the
    face's image plane, -1..1) that holds every viewer's cone; empty windows
    (u0 > u1) mark faces no viewer samples.

    A cone whose edges all lie in front of a face projects onto its image plane
    as the convex polygon of the projected edges, so their bounding box holds
    it; a cone reaching behind the face's plane takes the whole face. All
    pairs and faces at once: (P,6,4 edges) arrays. ``into``: windows to grow.
    """
    win = _empty_windows(n_mirrors) if into is None else into
    if len(pair_mirror) == 0:
        return win
    major = _S[None, :, None] * np.take(edges, _A[:, 0], axis=2).transpose(0, 2, 1)  # (P,6,4)
    eb = np.take(edges, _A[:, 1], axis=2).transpose(0, 2, 1)  # (P,6,4)
    ec = np.take(edges, _A[:, 2], axis=2).transpose(0, 2, 1)
    # Wholly outside one side of the face: the cone misses it.
    miss = np.zeros(major.shape[:2], bool)
    for other in (eb, -eb, ec, -ec):
        miss |= (major < other).all(axis=2)
    front = (major > 1e-3).all(axis=2)  # (P,6)
    safe = np.where(front[..., None], major, 1.0)
    u, v = eb / safe, ec / safe
    r = np.stack([u.min(2), u.max(2), v.min(2), v.max(2)], axis=2)  # (P,6,4)
    r[~front] = FULL
    r = np.clip(r, -1.0, 1.0)
    r[miss] = (np.inf, -np.inf, np.inf, -np.inf)
    faces = np.broadcast_to(np.arange(6), major.shape[:2])
    rows = np.broadcast_to(pair_mirror[:, None], major.shape[:2])
    np.minimum.at(win[..., 0], (rows, faces), r[..., 0])
    np.maximum.at(win[..., 1], (rows, faces), r[..., 1])
    np.minimum.at(win[..., 2], (rows, faces), r[..., 2])
    np.maximum.at(win[..., 3], (rows, faces), r[..., 3])
    return win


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
    """(V,N) spheres not wholly outside any of the four planes of each view."""
    norm = np.linalg.norm(planes[..., :3], axis=-1, keepdims=True)  # (V,4,1)
    dist = np.einsum("pkj,nj->pkn", planes[..., :3], spheres[:, :3]) + planes[..., 3:4]
    return (dist > -spheres[None, None, :, 3] * norm).all(axis=1)
