"""Builtin textures (made with numpy) and image files (read with Pillow).

Images are RGBA8, first row at the top, as files store them; the pixel values
are what the file holds (sRGB-encoded for ordinary images).
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from ..errors import AssetError
from ..files import ReadRefused, confine, read_regular
from ..text import shown
from .data import ImageData

SIZE = 256
MAX_IMAGE_PIXELS = 8192 * 8192  # refuse decompression bombs
MAX_IMAGE_BYTES = 64 * 1024 * 1024  # checked before reading


def _rgba(gray: np.ndarray) -> np.ndarray:
    g = np.clip(gray, 0, 255).astype(np.uint8)
    return np.dstack([g, g, g, np.full_like(g, 255)])


def grid(size: int = SIZE) -> ImageData:
    """Light grey tiles with dark edge lines and faint quarter lines; one tile per metre.

    The edge line is split across both borders so the texture tiles seamlessly.
    """
    x = (np.arange(size) + 0.5) / size
    frac = np.minimum(x, 1 - x)  # distance to the tile edge, in tiles
    quarter = np.abs((x * 4) - np.round(x * 4)) / 4
    line = np.where(frac < 0.008, 1.0, np.where(quarter < 0.003, 0.35, 0.0))
    strength = np.maximum(line[:, None], line[None, :])
    return ImageData("grid", _rgba(205 - 115 * strength))


def checker(size: int = SIZE, cells: int = 8) -> ImageData:
    """An ``cells`` x ``cells`` checkerboard of light and dark grey."""
    cell = (np.arange(size) * cells) // size
    odd = (cell[:, None] + cell[None, :]) % 2
    return ImageData("checker", _rgba(np.where(odd, 60, 200)))


def white(size: int = 4) -> ImageData:
    """Plain white: the texture for untextured surfaces, so colours pass through."""
    return ImageData("white", np.full((size, size, 4), 255, dtype=np.uint8))


BUILTIN_TEXTURES: dict[str, Callable[[], ImageData]] = {
    "grid": grid,
    "checker": checker,
    "white": white,
}


IMAGE_FORMATS = ("PNG", "JPEG")
"""The only image formats read (checked by content): Pillow's other plugins parse
far more than a texture needs, and its EPS plugin runs Ghostscript."""
_MAGIC = {"PNG": b"\x89PNG\r\n\x1a\n", "JPEG": b"\xff\xd8\xff"}


def image_format(data: bytes) -> str | None:
    """``PNG`` or ``JPEG`` when ``data`` starts as one does, else None."""
    for name, magic in _MAGIC.items():
        if data.startswith(magic):
            return name
    return None


def load_image(path: Path | str, roots: Sequence[Path] | None = None) -> ImageData:
    """Read a PNG or JPEG file as RGBA8; every failure is an :class:`AssetError`.

    With ``roots`` the file's real path must lie in one of them (a symlink may
    not lead out of the level's folder).
    """
    path = Path(path)
    try:
        real = confine(path, roots, "image") if roots is not None else path
        data = read_regular(real, MAX_IMAGE_BYTES)
    except ReadRefused as exc:  # named as the caller named it, not by its real path
        raise AssetError(f"{shown(str(path))}: {exc.reason}") from None
    if image_format(data) is None:
        raise AssetError(
            f"{shown(str(path))}: cannot read image (not a PNG or JPEG file, checked by content)"
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data), formats=IMAGE_FORMATS) as im:
                if im.width * im.height > MAX_IMAGE_PIXELS:
                    raise AssetError(
                        f"{shown(str(path))}: image too large ({im.width}x{im.height})"
                    )
                pixels = np.asarray(im.convert("RGBA"), dtype=np.uint8)
    except AssetError:
        raise
    except Exception as exc:  # Pillow raises many types for broken files
        reason = "not an image or unreadable" if isinstance(exc, OSError) else str(exc)
        raise AssetError(f"{shown(str(path))}: cannot read image ({shown(reason)})") from None
    return ImageData(path.name, np.ascontiguousarray(pixels))


def image_size(path: Path | str, roots: Sequence[Path] | None = None) -> tuple[int, int] | None:
    """(width, height) from an image file's header, without decoding it (the
    level check sums what decoding would take before anything is decoded);
    None when it is not a readable PNG or JPEG (:func:`load_image` says why)."""
    try:
        real = confine(Path(path), roots, "image") if roots is not None else Path(path)
        data = read_regular(real, MAX_IMAGE_BYTES)
        if image_format(data) is None:
            return None
        with Image.open(io.BytesIO(data), formats=IMAGE_FORMATS) as im:
            return im.width, im.height
    except Exception:  # reported with its reason when the file is loaded
        return None
