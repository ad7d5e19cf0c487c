"""Shipped levels, rendered from their player's start, show what they are for."""

from __future__ import annotations

import numpy as np
from PIL import Image

from engine.paths import levels_dir
from game.cli import main


def render(name: str, tmp_path, size: str = "320x180") -> np.ndarray:
    out = tmp_path / f"{name}.png"
    assert main(["render", str(levels_dir() / "examples" / name), "-o", str(out), "--size", size,
                 "--frames", "3"]) == 0  # fmt: skip
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def test_funhouse_bump_mirror_seen_in_a_mirror_is_not_black(tmp_path):
    image = render("funhouse_bump.json", tmp_path)
    h, w = image.shape[:2]
    # the "tall" mirror as the "wavy" one shows it: it samples the sky (black without one)
    nested = image[int(0.42 * h) : int(0.62 * h), int(0.28 * w) : int(0.33 * w)]
    assert (nested.max(axis=2) < 30).mean() < 0.2
