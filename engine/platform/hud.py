"""The HUD image: lines of text and outlines drawn with Pillow into RGBA pixels.

Text is drawn on the CPU so the renderer needs no font code; the backend blends
the image over the frame. The image is rebuilt only when what it shows changes
(the window refreshes its numbers a few times a second), so a still HUD costs
one textured triangle per frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from PIL import Image, ImageDraw, ImageFont

TEXT = (240, 240, 240, 255)
ERROR = (255, 120, 110, 255)
PANEL = (0, 0, 0, 150)
OUTLINE = (255, 220, 40, 255)


def font_size(height: int) -> int:
    """Readable at 180 px high and not huge at 1440."""
    return int(np.clip(height // 32, 11, 22))


@dataclass
class Hud:
    """Builds (and caches) the overlay image for one screen size."""

    size: tuple[int, int] = (1280, 720)
    _key: tuple = ()
    _image: np.ndarray | None = None
    _fonts: dict[int, ImageFont.ImageFont | ImageFont.FreeTypeFont] = field(default_factory=dict)

    def font(self) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
        px = font_size(self.size[1])
        if px not in self._fonts:
            self._fonts[px] = ImageFont.load_default(size=px)
        return self._fonts[px]

    def image(
        self,
        lines: Sequence[str],
        errors: Sequence[str] = (),
        outlines: Sequence[np.ndarray] = (),
    ) -> np.ndarray | None:
        """The RGBA image (top row first), or None when there is nothing to show.

        ``outlines`` are closed polygons in pixel coordinates (x right, y down).
        The same array object comes back while nothing changed, which is how the
        backend knows it need not upload it again.
        """
        shapes = tuple(tuple(np.round(o).astype(int).ravel().tolist()) for o in outlines)
        key = (self.size, tuple(lines), tuple(errors), shapes)
        if key == self._key:
            return self._image
        self._key = key
        if not lines and not errors and not shapes:
            self._image = None
            return None
        w, h = self.size
        img = Image.new("RGBA", (w, h), (0, 0, 0, 0))
        draw = ImageDraw.Draw(img)
        for poly in shapes:
            pts = list(zip(poly[0::2], poly[1::2]))
            draw.line([*pts, pts[0]], fill=OUTLINE, width=max(2, h // 300))
        self._text(draw, [(t, TEXT) for t in lines] + [(t, ERROR) for t in errors])
        self._image = np.asarray(img)
        return self._image

    def _text(self, draw: ImageDraw.ImageDraw, rows: list[tuple[str, tuple]]) -> None:
        if not rows:
            return
        font = self.font()
        pad = max(4, font_size(self.size[1]) // 3)
        step = font_size(self.size[1]) + pad // 2
        width = max(draw.textlength(t, font=font) for t, _ in rows)
        width = min(width, self.size[0] - 2 * pad)
        draw.rectangle((0, 0, width + 2 * pad, pad + step * len(rows) + pad // 2), fill=PANEL)
        for i, (t, colour) in enumerate(rows):
            draw.text((pad, pad + i * step), t, font=font, fill=colour)


def project_outline(corners: np.ndarray, view_proj: np.ndarray, size: tuple[int, int]):
    """World corners (N, 3) -> pixel coordinates (N, 2), or None when any is behind the eye."""
    pts = np.hstack([np.asarray(corners, np.float64), np.ones((len(corners), 1))])
    clip = pts @ np.asarray(view_proj, np.float64).T
    if np.any(clip[:, 3] <= 1e-4):
        return None
    ndc = clip[:, :2] / clip[:, 3:4]
    w, h = size
    return np.stack([(ndc[:, 0] * 0.5 + 0.5) * w, (0.5 - ndc[:, 1] * 0.5) * h], axis=1)
