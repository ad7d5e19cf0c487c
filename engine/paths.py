"""Where shipped data lives, in a clone and in an installed wheel.

In a clone the folders ``shaders/``, ``assets/`` and ``levels/`` sit beside
``engine/``; a wheel carries them as ``engine/_data/...`` (see pyproject.toml).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

_HERE = Path(__file__).resolve().parent


@cache
def data_root() -> Path:
    """The folder holding ``shaders/``, ``assets/`` and ``levels/``."""
    packaged = _HERE / "_data"
    if (packaged / "shaders").is_dir():
        return packaged
    return _HERE.parent


def shaders_dir() -> Path:
    return data_root() / "shaders"


def assets_dir() -> Path:
    return data_root() / "assets"


def levels_dir() -> Path:
    return data_root() / "levels"
