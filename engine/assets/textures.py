"""Builtin textures (made with numpy) and image files (read with Pillow).

Images are RGBA8, first row at the top, as files store them; the pixel values
are what the file holds (sRGB-encoded for ordinary images).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image

from ..errors import AssetError
from .data import ImageData

SIZE = 256
MAX_IMAGE_PIXELS = 8192 * 8192  # refuse decompression bombs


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


def load_image(path: Path | str) -> ImageData:
    """Read any image Pillow knows as RGBA8; every failure is an :class:`AssetError`."""
    path = Path(path)
    if not path.is_file():
        raise AssetError(f"{path}: image file not found")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                if im.width * im.height > MAX_IMAGE_PIXELS:
                    raise AssetError(f"{path}: image too large ({im.width}x{im.height})")
                pixels = np.asarray(im.convert("RGBA"), dtype=np.uint8)
    except AssetError:
        raise
    except Exception as exc:  # Pillow raises many types for broken files
        reason = "not an image or unreadable" if isinstance(exc, OSError) else str(exc)
        raise AssetError(f"{path}: cannot read image ({reason})") from None
    return ImageData(path.name, np.ascontiguousarray(pixels))
