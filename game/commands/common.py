"""Argument parsing helpers shared by the sub-commands (not a command itself)."""

from __future__ import annotations

import argparse
import math

from engine.level.schema import MAX_MAGNITUDE
from engine.paths import levels_dir
from engine.text import shown

SHOWCASE = "showcase.json"


def register(subs) -> None:  # not a command
    return None


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size {text!r} out of range (1..8192 each)")
    return w, h


def vec3(text: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z, got {shown(repr(text))}") from None
    if not all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in (x, y, z)):
        raise argparse.ArgumentTypeError(
            f"expected finite numbers of at most {MAX_MAGNITUDE:.0f}, got {shown(repr(text))}"
        )
    return x, y, z


def default_level() -> str:
    return str(levels_dir() / SHOWCASE)
