"""Whether a view can see the sky at all, so a pass draws it only where it may.

The sky is drawn last, one full-screen triangle at the far plane that the depth
test keeps only where nothing else was drawn. Inside a closed room nothing is
left for it, but a software rasteriser still runs that triangle's depth test on
every pixel: on llvmpipe that was 5-6 % of the showcase's frame at 1280x720
(docs/performance.md). A view whose whole near rectangle lies inside the level's
closed room box, with all of the box in front of its far plane, meets a wall on
every ray before anything could show the sky: the room's walls cover the box's
boundary, facing inward.
"""

from __future__ import annotations

import numpy as np

from engine.render.frame import FrameScene, RoomShade, Views

MARGIN = 1e-3  # m: the near rectangle this far inside the walls, the box this far before far

_NEAR = np.array([[x, y, -1.0, 1.0] for x in (-1, 1) for y in (-1, 1)])  # NDC corners


def sky_hidden(room: RoomShade | None, view_proj: np.ndarray) -> np.ndarray:
    """(V,) bool for views ``view_proj`` (V,4,4): True where a closed room hides
    the sky from the whole view (see the module's docstring)."""
    vp = np.asarray(view_proj, np.float64).reshape(-1, 4, 4)
    if room is None or not room.ceiling or not len(vp):
        return np.zeros(len(vp), bool)
    lo, hi = np.asarray(room.min, np.float64), np.asarray(room.max, np.float64)
    near = np.linalg.inv(vp) @ _NEAR.T  # (V,4,4): the near corners in the columns
    near = near[:, :3] / near[:, 3:]
    inside = ((near > lo[:, None] + MARGIN) & (near < hi[:, None] - MARGIN)).all(axis=(1, 2))
    # The far plane in world space (clip w - z >= 0 before it, the eye's side):
    # all eight corners of the box before it.
    far = vp[:, 3] - vp[:, 2]
    far = far / np.linalg.norm(far[:, :3], axis=1, keepdims=True)
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])  # fmt: skip
    before_far = (far @ corners.T > MARGIN).all(axis=1)
    return inside & before_far


def draws_sky(scene: FrameScene, views: Views) -> bool:
    """Whether a pass of ``views`` draws the sky: the scene has one and some
    view may see it."""
    return scene.sky is not None and not sky_hidden(scene.room, views.view_proj).all()


def sky_key(scene: FrameScene) -> tuple:
    """What :func:`draws_sky` reads of the scene besides the views: a part of
    every plan key whose passes say whether they draw the sky."""
    room = scene.room
    if scene.sky is None or room is None:
        return (scene.sky is not None,)
    return True, np.asarray(room.min).tobytes(), np.asarray(room.max).tobytes(), room.ceiling
