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
_SIGNS = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])  # the corners in NDC


def sky_hidden(room: RoomShade | None, views: Views) -> np.ndarray:
    """(V,) bool: True where a closed room hides the sky from the whole view
    (see the module's docstring). Perspective views only (the engine's)."""
    if room is None or not room.ceiling or not len(views):
        return np.zeros(len(views), bool)
    p, view = views.proj, views.view
    lo, hi = np.asarray(room.min, np.float32), np.asarray(room.max, np.float32)
    # The near rectangle's corners: for a GL perspective matrix the near plane
    # is at p23 / (p22 - 1), the corners at view x = near * (+-1 + p02) / p00
    # (y likewise), taken to the world by the view's inverse (a rotation, or a
    # planar mirror's reflection: its transpose).
    perspective = (p[:, 3, 2] == -1) & (p[:, 3, 3] == 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        near = p[:, 2, 3] / (p[:, 2, 2] - 1)
        corner = np.empty((len(p), 4, 3), np.float32)
        corner[:, :, 0] = near[:, None] * (_SIGNS[:, 0] + p[:, 0, 2, None]) / p[:, 0, 0, None]
        corner[:, :, 1] = near[:, None] * (_SIGNS[:, 1] + p[:, 1, 2, None]) / p[:, 1, 1, None]
        corner[:, :, 2] = -near[:, None]
    world = np.einsum("vji,vcj->vci", view[:, :3, :3], corner - view[:, None, :3, 3])
    inside = ((world > lo + MARGIN) & (world < hi - MARGIN)).all(axis=(1, 2))
    # The far plane in world space (clip w - z >= 0 before it, the eye's side):
    # the box's corner nearest to it, per axis the smaller of lo and hi, before it.
    vp = np.matmul(p[:, 2:4], view)  # (V,2,4): clip z and w rows
    plane = vp[:, 1] - vp[:, 0]
    nearest = np.minimum(plane[:, :3] * lo, plane[:, :3] * hi).sum(axis=1) + plane[:, 3]
    before_far = nearest > MARGIN * np.linalg.norm(plane[:, :3], axis=1)
    return perspective & np.isfinite(near) & inside & before_far


def draws_sky(scene: FrameScene, views: Views, hidden: np.ndarray | None = None) -> bool:
    """Whether a pass of ``views`` draws the sky: the scene has one and some
    view may see it (``hidden``: :func:`sky_hidden` of the views, if known)."""
    if scene.sky is None:
        return False
    return not (sky_hidden(scene.room, views) if hidden is None else hidden).all()


def sky_key(scene: FrameScene) -> tuple:
    """What :func:`draws_sky` reads of the scene besides the views: a part of
    every plan key whose passes say whether they draw the sky."""
    room = scene.room
    if scene.sky is None or room is None:
        return (scene.sky is not None,)
    return True, np.asarray(room.min).tobytes(), np.asarray(room.max).tobytes(), room.ceiling
