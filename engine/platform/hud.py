"""The HUD image: lines of text and outlines drawn with Pillow into RGBA pixels.

Text is drawn on the CPU so the renderer needs no font code; the backend blends
the image over the frame. The image is rebuilt only when what it shows changes
(the window refreshes its numbers a few times a second), and ``rect`` bounds
what it drew: the backend blends only those pixels (blending the whole window
cost llvmpipe about 3 ms a frame at 1280x720).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from PIL import Image, ImageDraw, ImageFont

TEXT = (240, 240, 240, 255)
ERROR = (255, 120, 110, 255)
PANEL = (0, 0, 0, 150)
OUTLINE = (255, 220, 40, 255)
PASS_LINES = 3  # at most this many HUD lines of pass times (the naive method has dozens)
INDENT = "  "  # continuation lines of the pass times


def font_size(height: int) -> int:
    """Readable at 180 px high and not huge at 1440."""
    return int(np.clip(height // 32, 11, 22))


@dataclass
class Hud:
    """Builds (and caches) the overlay image for one screen size."""

    size: tuple[int, int] = (1280, 720)
    text: tuple[str, ...] = ()  # the lines, then the errors, of the image last built
    # what the image last built has drawn: (x0, y0, x1, y1) in pixels, top left
    # origin, x1 and y1 excluded; None: nothing
    rect: tuple[int, int, int, int] | None = None
    _key: tuple = ()
    _image: np.ndarray | None = None
    _fonts: dict[int, ImageFont.ImageFont | ImageFont.FreeTypeFont] = field(default_factory=dict)
    _ruler: ImageDraw.ImageDraw | None = None  # measures text for fits()
    # (font size, text) -> the line's coverage mask ("L"), its margin and width: most
    # lines are the same from one image to the next, and FreeType's rendering
    # was most of an image's cost (~0.5 ms a line at 1280x720).
    _masks: dict[tuple[int, str], tuple[Image.Image, int, float]] = field(default_factory=dict)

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
        self.text = tuple(lines) + tuple(errors)
        if not lines and not errors and not shapes:
            self._image, self.rect = None, None
            return None
        w, h = self.size
        img = Image.new("RGBA", (w, h), (0, 0, 0, 0))
        draw = ImageDraw.Draw(img)
        boxes = []
        width = max(2, h // 300)
        for poly in shapes:
            pts = list(zip(poly[0::2], poly[1::2]))
            draw.line([*pts, pts[0]], fill=OUTLINE, width=width)
            xs, ys = poly[0::2], poly[1::2]
            boxes.append((min(xs) - width, min(ys) - width, max(xs) + width + 1, max(ys) + width + 1))
        panel = self._text(img, draw, [(t, TEXT) for t in lines] + [(t, ERROR) for t in errors])
        if panel is not None:
            boxes.append(panel)
        x0, y0 = (max(0, min(b[k] for b in boxes)) for k in (0, 1))
        x1, y1 = min(w, max(b[2] for b in boxes)), min(h, max(b[3] for b in boxes))
        self.rect = (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None
        self._image = np.asarray(img)
        return self._image

    def _pad(self) -> int:
        return max(4, font_size(self.size[1]) // 3)

    def fits(self, text: str) -> bool:
        """Whether one line of ``text`` fits across the HUD at this size."""
        if self._ruler is None:
            self._ruler = ImageDraw.Draw(Image.new("L", (1, 1)))
        return self._ruler.textlength(text, font=self.font()) <= self.size[0] - 2 * self._pad()

    def _text(
        self, image: Image.Image, draw: ImageDraw.ImageDraw, rows: list[tuple[str, tuple]]
    ) -> tuple[int, int, int, int] | None:
        """Draw the rows on their panel; the panel's box (x0, y0, x1, y1), x1 and y1 excluded."""
        if not rows:
            return None
        pad = self._pad()
        step = font_size(self.size[1]) + pad // 2
        width = max(self._mask(t)[2] for t, _ in rows)
        width = min(width, self.size[0] - 2 * pad)
        right, bottom = int(np.ceil(width + 2 * pad)), pad + step * len(rows) + pad // 2
        draw.rectangle((0, 0, right, bottom), fill=PANEL)
        for i, (t, colour) in enumerate(rows):
            mask, margin, _ = self._mask(t)
            image.paste(colour, (pad - margin, pad + i * step - margin), mask)
        return 0, 0, right + 1, bottom + 1

    def _mask(self, text: str) -> tuple[Image.Image, int, float]:
        """``text``'s coverage as an "L" image, drawn ``margin`` px in from its
        corner (glyphs may reach left of or above their origin), and its advance
        width. Pasting a colour through the mask blends exactly as drawing the
        text in that colour does (the same fill through the same mask)."""
        key = (font_size(self.size[1]), text)
        got = self._masks.get(key)
        if got is None:
            if len(self._masks) > 256:  # (numbers change every refresh)
                self._masks.clear()
            font = self.font()
            margin = self._pad()
            right, bottom = (int(np.ceil(v)) for v in font.getbbox(text)[2:])
            mask = Image.new("L", (max(right, 0) + 2 * margin + 1, max(bottom, 0) + 2 * margin + 1))
            ImageDraw.Draw(mask).text((margin, margin), text, font=font, fill=255)
            got = self._masks[key] = (mask, margin, font.getlength(text))
        return got


@dataclass
class PassTimes:
    """GPU milliseconds per render pass, averaged and shown at a readable pace.

    ``add`` takes one measured frame: its pass names as executed and the GPU ms
    of each (grouped by name, as the GL backend's ``last_pass_ms`` has them).
    ``shown`` is (names, ms) of the last frame of the last finished interval,
    each pass's time averaged over the frames of that interval that ran it; the
    first frame after a ``reset`` is shown at once.
    """

    refresh_s: float = 0.25
    shown: tuple[list[str], dict[str, float]] | None = None
    _sums: dict[str, list[float]] = field(default_factory=dict)  # name -> [sum, frames]
    _since: float = 0.0

    def reset(self) -> None:
        self.shown, self._sums, self._since = None, {}, 0.0

    def add(self, names: Sequence[str], ms: Mapping[str, float], dt: float) -> None:
        for name in dict.fromkeys(names):
            if name in ms:
                acc = self._sums.setdefault(name, [0.0, 0])
                acc[0] += float(ms[name])
                acc[1] += 1
        self._since += max(dt, 0.0)
        if self.shown is None or self._since >= self.refresh_s:
            means = {n: s / k for n, (s, k) in self._sums.items() if k and n in names}
            self.shown = (list(names), means)
            self._sums, self._since = {}, 0.0


def pass_lines(
    names: Sequence[str],
    ms: Mapping[str, float] | None,
    fits: Callable[[str], bool] = lambda text: True,
    max_lines: int = PASS_LINES,
) -> list[str]:
    """The HUD's lines for a frame's passes, in the order they ran, e.g.
    ``passes 3 (GPU 13.9 ms): capture:dynamic 4.1 ms, main 9.8 ms, swap:recursive 0.0 ms``.

    ``ms`` is GPU milliseconds per pass name (None: not measured yet). A line that
    would not ``fit`` wraps onto indented lines; past ``max_lines`` the rest is
    summed up as ``+N more (X ms)``. A pass name that runs several times in a
    frame is listed once, with its total.
    """
    if not names:
        return []
    order = list(dict.fromkeys(names))
    if ms is None:
        return [f"passes {len(names)}: GPU times from the next frame"]
    total = sum(ms.get(n, 0.0) for n in order)
    head = f"passes {len(names)} (GPU {total:.1f} ms): "
    items = [f"{n} {ms[n]:.1f} ms" if n in ms else f"{n} - ms" for n in order]

    def text(row: list[str], first: bool) -> str:
        return (head if first else INDENT) + ", ".join(row)

    rows: list[list[str]] = [[]]
    for item in items:
        if rows[-1] and not fits(text([*rows[-1], item], len(rows) == 1)):
            rows.append([])
        rows[-1].append(item)
    if len(rows) > max_lines:
        rows = rows[:max_lines]
        last = rows[-1]
        while True:
            shown = sum(len(r) for r in rows)
            rest = sum(ms.get(n, 0.0) for n in order[shown:])
            more = f"+{len(order) - shown} more ({rest:.1f} ms)"
            if not last or fits(text([*last, more], len(rows) == 1)):
                last.append(more)
                break
            last.pop()
    return [text(row, i == 0) for i, row in enumerate(rows)]


def project_outline(corners: np.ndarray, view_proj: np.ndarray, size: tuple[int, int]):
    """World corners (N, 3) -> pixel coordinates (N, 2), or None when any is behind the eye."""
    pts = np.hstack([np.asarray(corners, np.float64), np.ones((len(corners), 1))])
    clip = pts @ np.asarray(view_proj, np.float64).T
    if np.any(clip[:, 3] <= 1e-4):
        return None
    ndc = clip[:, :2] / clip[:, 3:4]
    w, h = size
    return np.stack([(ndc[:, 0] * 0.5 + 0.5) * w, (0.5 - ndc[:, 1] * 0.5) * h], axis=1)


def wrap(text: str, fits: Callable[[str], bool], indent: str = "  ") -> list[str]:
    """``text`` as HUD lines that each ``fits``: broken at spaces, a word too long
    for a line cut where it must be; continuation lines indented."""
    lines: list[str] = []
    line = ""
    for word in text.split(" "):
        trial = f"{line} {word}" if line else word
        if fits(trial) or not line.strip():
            line = trial
        else:
            lines.append(line)
            line = indent + word
        while not fits(line) and len(line) > len(indent) + 1:  # one word wider than the HUD
            lo, hi = len(indent) + 1, len(line) - 1  # the longest head that fits: in lo..hi
            while lo < hi:
                mid = (lo + hi + 1) // 2
                lo, hi = (mid, hi) if fits(line[:mid]) else (lo, mid - 1)
            lines.append(line[:lo])
            line = indent + line[lo:]
    if line.strip() or not lines:
        lines.append(line)
    return lines
