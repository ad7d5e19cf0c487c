"""The part of the screen a planar mirror's mirrored pass has to draw.

The main pass samples a planar mirror's image at its own pixels (screen space),
so the mirrored pass is needed only inside the mirror's rectangle on screen;
drawn whole, a mirror covering a tenth of the screen cost as much as the main
pass. The rectangle (the quad's corners projected, padded for filtering)
becomes the views' ``rect`` and four ``cone`` planes in world space, which
clip the mirrored pass's geometry on the GPU (and its objects on the CPU), as
a capture's windows do (cones.py). A bumped planar mirror samples beside its
pixels by the bump's shift, so it keeps the whole screen.
"""

from __future__ import annotations

import numpy as np

from engine.render.frame import FULL_RECT, NO_PLANE

MARGIN_PX = 2.0  # padding, in pixels: bilinear taps and the quad's rasterised edge


def planar_windows(
    corners: np.ndarray, main_view_proj: np.ndarray, view_proj: np.ndarray,
    size: tuple[int, int], whole: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``corners`` (V,4,3) of each planar mirror, the main camera's
    ``main_view_proj`` (4,4) and each mirrored view's ``view_proj`` (V,4,4):
    the views' cone planes (V,4,4; a point p is drawn where ``dot((p, 1),
    plane) >= 0`` for all four) and rects (V,4: x0, y0, x1, y1 in 0..1).
    ``whole`` (V,): views that keep the whole screen (NO_PLANE, FULL_RECT), as
    do mirrors with a corner behind the camera (their projection is unbounded)."""
    n = len(corners)
    clip = np.concatenate([corners, np.ones((n, 4, 1), np.float32)], axis=2) @ main_view_proj.T
    w = clip[..., 3]
    whole = np.asarray(whole, bool) | (w <= 1e-6).any(axis=1)
    ndc = clip[..., :2] / np.where(w > 1e-6, w, 1.0)[..., None]
    pad = 2.0 * MARGIN_PX / np.asarray(size, np.float32)  # pixels in NDC units
    lo = np.clip(ndc.min(axis=1) - pad, -1.0, 1.0)
    hi = np.clip(ndc.max(axis=1) + pad, -1.0, 1.0)
    # The mirrored view shows each point where the main view shows its mirror
    # image, so the rect is the same in its clip space: x >= x0 w is the plane
    # row0 - x0 row3 of its view_proj, in world coordinates.
    r = view_proj.astype(np.float32)
    cone = np.stack([
        r[:, 0] - lo[:, 0, None] * r[:, 3], hi[:, 0, None] * r[:, 3] - r[:, 0],
        r[:, 1] - lo[:, 1, None] * r[:, 3], hi[:, 1, None] * r[:, 3] - r[:, 1],
    ], axis=1)  # fmt: skip
    rect = np.concatenate([(lo + 1.0) * 0.5, (hi + 1.0) * 0.5], axis=1)
    cone[whole] = NO_PLANE
    rect[whole] = FULL_RECT
    return cone.astype(np.float32), rect.astype(np.float32)
