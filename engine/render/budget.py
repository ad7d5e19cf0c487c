"""The capture budget: which cube faces of ``update: "budget"`` mirrors to
re-render this frame, within the level's ``capture_budget_ms``.

Engines leave time slicing to the user (re-render a face or two a frame, in a
fixed order); Funhouse chooses by what a face is worth now:

* how much of the screen its mirror covers (a mirror seen only inside another
  counts a share of that one's coverage);
* how much of the face the camera samples now (the window the camera's
  reflected rays reach on it, :func:`engine.render.cones.viewer_face_rects`),
  plus a floor for the faces it may turn to;
* how long since the face was rendered (its worth grows with the square of its
  age, so every face that is out of date is rendered in the end, and one that
  covers a hundredth of what another does is rendered about a tenth as often);

and only faces that are out of date are candidates at all. A face rendered
after the last time anything moved in front of its mirror (the ``auto``
policy's test, engine/systems/render.py) still holds the right image, unless
its mirror shows another live cube: then each bounce between them needs one
more render, so such a face stays out of date until it has been rendered
enough times since the change for the bounces still missing to be darker
than half a level (:func:`bounces_to_settle`). The
worthiest faces per unit of cost are taken until the budget is spent (always
at least one), in rounds: no face gets its next render since the last change
before every stale face has had as many. A face's cost is its pixels times ``ms_per_mpixel``, a figure
per renderer (measured, see docs/performance.md). Faces not chosen keep their
last image: a recursive mirror's are carried into the buffer that becomes
front (engine/render/planner.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.math3d import frustum_planes
from engine.render.cones import NO_PLANES, viewer_face_rects
from engine.render.frame import MirrorTable

# Capture milliseconds per million cube-face pixels, measured with the bench
# room's captures (docs/performance.md): llvmpipe on 2 cores, and a GPU.
MS_PER_MPIXEL = {"software": 20.0, "gpu": 0.5}
FACE_FLOOR = 0.05  # the worth of a face the camera does not sample now (it may turn)
INDIRECT = 0.25  # a mirror seen only inside another: this share of that one's coverage
AGE_FRAMES = 8.0  # a face's worth grows as (1 + age / AGE_FRAMES) squared
NEVER = -(10**9)  # rendered_at of a face never rendered


def bounces_to_settle(reflectance: np.ndarray) -> np.ndarray:
    """(M,) renders a face of a mirror showing live cubes needs after a change:
    the bounces until what light is left (``reflectance ** n``) is under half a
    level of 8-bit colour, 1 to 64."""
    r = np.clip(np.asarray(reflectance, np.float64), 1e-3, 0.999)
    return np.clip(np.ceil(np.log(0.5 / 255.0) / np.log(r)), 1, 64).astype(np.int64)


def screen_coverage(
    m: MirrorTable, proj: np.ndarray, eye: np.ndarray, direct: np.ndarray, sees: np.ndarray
) -> np.ndarray:
    """(M,) about what share of the screen each mirror covers.

    A mirror in view: its area, foreshortened, over its squared distance, in
    the projection's units (``proj[0,0] * proj[1,1]`` per steradian-ish, over
    the 4 units of the screen), at most 1. A mirror seen only inside others:
    ``INDIRECT`` of the most such a viewer covers, repeated for deeper nesting.
    """
    cov = np.zeros(len(m), np.float64)
    if not len(m):
        return cov
    to_eye = eye[None, :] - m.center
    d2 = np.maximum(np.einsum("mj,mj->m", to_eye, to_eye), 1e-6)
    cos = np.abs(np.einsum("mj,mj->m", to_eye, m.normal)) / np.sqrt(d2)
    cos = np.maximum(cos, m.facing_slack)  # a curved surface turns toward the eye
    area = 4.0 * m.half_size[:, 0] * m.half_size[:, 1]
    cov[direct] = np.minimum(area * cos * proj[0, 0] * proj[1, 1] / (4.0 * d2), 1.0)[direct]
    for _ in range(len(m)):
        shown = INDIRECT * np.where(sees, cov[:, None], 0.0).max(axis=0)
        grown = np.maximum(cov, shown)
        if np.array_equal(grown, cov):  # exactly: a tiny share is still a share
            break
        cov = grown
    return cov


def camera_face_share(
    m: MirrorTable, rows: np.ndarray, eye: np.ndarray, camera_planes: np.ndarray | None
) -> np.ndarray:
    """(M,6) what share of each face of the mirrors ``rows`` the camera samples
    now (the area of its window there, 0..1; 0 for other rows and for a mirror
    the camera is behind)."""
    share = np.zeros((len(m), 6), np.float64)
    if not len(rows):
        return share
    ahead = rows[np.einsum("rj,rj->r", eye[None, :] - m.center[rows], m.normal[rows]) > 0]
    if not len(ahead):
        return share
    planes = NO_PLANES if camera_planes is None else camera_planes[:4]
    eyes = np.broadcast_to(eye, (len(ahead), 3)).astype(np.float32)
    owners, rects = viewer_face_rects(
        m, ahead, eyes, np.broadcast_to(planes, (len(ahead), 4, 4)).astype(np.float32)
    )
    w = np.maximum(rects[..., 1] - rects[..., 0], 0.0)
    h = np.maximum(rects[..., 3] - rects[..., 2], 0.0)
    np.add.at(share, owners, w * h / 4.0)
    return np.minimum(share, 1.0)


# The camera's face shares are computed again once the camera has moved this far
# (metres) or turned this far (degrees) since they were: a face's worth weighs
# its share, and shares a few degrees old rank the faces as the exact ones would
# to within a few per cent of a face (while a player walks and turns, the
# windows cost about as much Python as the rest of the frame's plan).
SHARE_MOVE_M = 0.25
SHARE_TURN_DEG = 5.0


class CameraShare:
    """:func:`camera_face_share`, kept while the mirrors, the rows and the
    projection stay the same and the camera stays within SHARE_MOVE_M and
    SHARE_TURN_DEG of where it was computed for."""

    def __init__(self) -> None:
        self._key: bytes | None = None
        self._eye = np.zeros(3)
        self._rotation = np.eye(3)
        self._share = np.zeros((0, 6))
        self.computed = 0  # how many times it was computed (tests, profiles)

    def get(
        self, m: MirrorTable, rows: np.ndarray, eye: np.ndarray, view: np.ndarray,
        proj: np.ndarray, key: bytes,
    ) -> np.ndarray:  # fmt: skip
        """(M,6) the shares for the camera at ``eye`` with ``view`` and ``proj``;
        ``key``: what else they depend on (the mirrors' cone inputs), as bytes."""
        rot = np.asarray(view, np.float64)[:3, :3]
        key = key + np.ascontiguousarray(rows).tobytes() + np.ascontiguousarray(proj).tobytes()
        turned = np.einsum("ij,ij->i", rot, self._rotation).min()  # cos of each axis' turn
        if (
            key != self._key
            or np.linalg.norm(np.asarray(eye, np.float64) - self._eye) > SHARE_MOVE_M
            or turned < np.cos(np.radians(SHARE_TURN_DEG))
        ):
            planes = frustum_planes(np.asarray(proj) @ np.asarray(view))[0]
            self._share = camera_face_share(m, rows, eye, planes)
            self._key, self._eye, self._rotation = key, np.asarray(eye, np.float64), rot
            self.computed += 1
        return self._share


@dataclass
class CaptureBudget:
    """Per face of every budget mirror: when it was last rendered, and how often
    since its mirror last changed. Chooses each frame's faces."""

    ms_per_mpixel: float = MS_PER_MPIXEL["software"]
    rendered_at: dict[int, np.ndarray] = field(default_factory=dict)  # entity -> (6,) frames
    renders: dict[int, np.ndarray] = field(default_factory=dict)  # (6,) renders since a change
    spent_ms: float = 0.0  # what the last frame's choice was estimated to cost

    def ages(self, entities: np.ndarray, frame: int) -> np.ndarray:
        """(M,6) frames since each face of these mirrors was rendered."""
        at = np.array([self.rendered_at.get(int(e), np.full(6, NEVER)) for e in entities])
        return frame - at.reshape(-1, 6)

    def choose(
        self,
        m: MirrorTable,
        frame: int,
        candidates: np.ndarray,
        faces: np.ndarray,
        unsettled: np.ndarray,
        coverage: np.ndarray,
        share: np.ndarray,
        budget_ms: float,
        bounces: np.ndarray | None = None,
    ) -> np.ndarray:
        """(M,6) the faces to render this frame.

        ``candidates`` (M,): budget mirrors someone sees; ``faces`` (M,6): the
        faces each can sample; ``unsettled`` (M,): something in front of it is
        moving or settling now; ``coverage`` (M,) and ``share`` (M,6) as
        :func:`screen_coverage` and :func:`camera_face_share` give them;
        ``bounces`` (M,): renders a face needs after a change (default 1).
        """
        ents = [int(e) for e in m.entity]
        for i in np.flatnonzero(unsettled):
            self.renders[ents[i]] = np.zeros(6, np.int64)
        at = np.array(
            [self.rendered_at.get(e, np.full(6, NEVER)) for e in ents], np.int64
        ).reshape(-1, 6)
        done = np.array([self.renders.get(e, np.zeros(6)) for e in ents], np.int64).reshape(-1, 6)
        need = np.ones(len(m), np.int64) if bounces is None else bounces
        stale = (done < need[:, None]) & faces & candidates[:, None]
        age = np.minimum(frame - at, 10**6).astype(np.float64)
        worth = coverage[:, None] * (FACE_FLOOR + share) * (1.0 + age / AGE_FRAMES) ** 2
        cost = self.ms_per_mpixel * (m.resolution.astype(np.float64) ** 2 / 1e6)
        cost = np.broadcast_to(cost[:, None], (len(m), 6))
        r_idx, f_idx = np.nonzero(stale)
        chosen = np.zeros((len(m), 6), bool)
        self.spent_ms = 0.0
        if len(r_idx):
            # In rounds: every stale face gets its k-th render since the change
            # before any gets its (k+1)-th, so facing mirrors gain a bounce a
            # round together; within a round, the worthiest per unit of cost.
            value = worth[r_idx, f_idx] / np.maximum(cost[r_idx, f_idx], 1e-9)
            order = np.lexsort((-value, done[r_idx, f_idx]))
            spent = np.cumsum(cost[r_idx[order], f_idx[order]])
            take = order[(spent <= budget_ms) | (np.arange(len(order)) == 0)]
            chosen[r_idx[take], f_idx[take]] = True
            self.spent_ms = float(cost[r_idx[take], f_idx[take]].sum())
        for i in np.flatnonzero(chosen.any(axis=1)):
            self.rendered_at.setdefault(ents[i], np.full(6, NEVER, np.int64))[chosen[i]] = frame
            self.renders.setdefault(ents[i], np.zeros(6, np.int64))[chosen[i]] += 1
        alive = set(ents)
        for d in (self.rendered_at, self.renders):
            for e in [e for e in d if e not in alive]:
                del d[e]
        return chosen
