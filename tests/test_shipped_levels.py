"""Shipped levels, rendered from their player's start, show what they are for."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.paths import levels_dir
from game.cli import main


def render(name: str, tmp_path, size: str = "320x180") -> np.ndarray:
    out = tmp_path / f"{name}.png"
    assert main(["render", str(levels_dir() / "examples" / name), "-o", str(out), "--size", size,
                 "--frames", "3"]) == 0  # fmt: skip
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


@pytest.mark.gl  # `funhouse render`: OpenGL
def test_funhouse_bump_mirror_seen_in_a_mirror_is_not_black(tmp_path):
    image = render("funhouse_bump.json", tmp_path)
    h, w = image.shape[:2]
    # the "tall" mirror as the "wavy" one shows it: it samples the sky (black without one)
    nested = image[int(0.42 * h) : int(0.62 * h), int(0.28 * w) : int(0.33 * w)]
    assert (nested.max(axis=2) < 30).mean() < 0.2


def _every_level() -> list:
    folders = (levels_dir(), levels_dir() / "examples", levels_dir() / "figures")
    return sorted(p for f in folders for p in f.glob("*.json") if p.name != "level.schema.json")


def test_from_the_players_start_every_level_with_mirrors_shows_one():
    from engine.app import Engine
    from engine.level.loader import load_level
    from engine.render.null_backend import NullBackend

    blind = []
    for path in _every_level():
        engine = Engine(NullBackend((320, 180)), size=(320, 180))
        try:
            engine.load(load_level(path))
            if not engine.level.level.mirrors:
                continue
            engine.step()
            if not engine.render.report.visible:
                blind.append(path.name)
        finally:
            engine.close()
    assert blind == []


def _grid_lines(row: np.ndarray) -> int:
    """Dark dips in a row of pixels (soft grid lines): runs darker than the
    brightest pixel within 7 px by more than 5 levels."""
    window = np.lib.stride_tricks.sliding_window_view(np.pad(row, 7, mode="edge"), 15)
    dark = row < window.max(axis=1) - 5
    return int((dark[1:] & ~dark[:-1]).sum())


@pytest.mark.gl  # `funhouse render`: OpenGL
def test_open_ground_shows_its_grid_once_a_metre(tmp_path):
    import json

    from engine.level.loader import load_level

    shipped = levels_dir() / "examples" / "open_ground.json"
    ground = load_level(shipped).level.entities[0]
    assert ground.texture_repeat == ground.scale[0] == 40  # one grid cell a metre
    data = json.loads(shipped.read_text())
    del data["entities"][0]["texture_repeat"]  # what it was: the grid stretched over 40 m
    stretched = tmp_path / "stretched.json"
    stretched.write_text(json.dumps(data))
    lines = {}
    for name, path in (("shipped", shipped), ("stretched", stretched)):
        out = tmp_path / f"{name}.png"
        assert main(["render", str(path), "-o", str(out), "--size", "640x360"]) == 0
        image = np.asarray(Image.open(out).convert("RGB")).astype(int)
        lines[name] = sum(_grid_lines(image[y, :, 1]) for y in (300, 315, 330))
    assert lines["shipped"] >= 4 * max(lines["stretched"], 1), lines
