"""The example games run as their docstrings say: headless they write a PNG that shows
what the game is about; their systems and keys work on the null backend."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import esper
import numpy as np
import pytest
from PIL import Image

from engine.app import Engine
from engine.level.loader import load_level
from engine.render.null_backend import NullBackend

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CENTRE = (slice(int(0.40 * 360), int(0.62 * 360)), slice(int(0.44 * 640), int(0.56 * 640)))


def example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def headless(name: str, tmp_path: Path, *extra: str) -> np.ndarray:
    out = tmp_path / f"{name}.png"
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / f"{name}.py"), "--headless", str(out), *extra],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert image.shape == (360, 640, 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200  # a lit room, not blank
    return image


def share(region: np.ndarray, rgb: tuple[float, float, float], tol: int = 60) -> float:
    """The fraction of ``region`` within ``tol`` of a fully lit ``rgb``'s hue."""
    target = np.array(rgb) / max(rgb)
    lum = region.max(axis=2, keepdims=True).clip(1)
    return float((np.abs(region / lum - target) * 255 < tol).all(axis=2).mean())


@pytest.mark.slow
def test_the_maze_shows_the_target_in_the_mirror_only_when_solved(tmp_path):
    start = headless("mirror_maze", tmp_path)
    solved = headless("mirror_maze", tmp_path, "--solve")
    wall = start[int(0.45 * 360), int(0.3 * 640)]  # the red back wall beside the mirror
    for image in (start, solved):  # the mirror shows something else than the wall it hangs on
        assert np.abs(image[CENTRE] - wall).max(axis=2).mean() > 40
    assert share(start[CENTRE], (1, 0, 1)) < 0.01
    assert share(solved[CENTRE], (1, 0, 1)) > 0.1  # the magenta target, in the mirror


@pytest.mark.slow
def test_the_orbit_shows_the_balls_and_the_mirror_shows_the_room(tmp_path):
    orbit = example("chrome_orbit")
    image = headless("chrome_orbit", tmp_path)
    wall = image[int(0.45 * 360), int(0.3 * 640)]
    assert np.abs(image[CENTRE] - wall).max(axis=2).mean() > 40  # the mirror is not the wall
    seen = [c for c in orbit.COLORS if share(image, c, tol=40) > 0.002]
    assert len(seen) >= 4, seen  # most balls are in view (the rest behind the mirror)


def test_the_maze_is_solved_by_turning_with_t(world):
    maze = example("mirror_maze")
    engine = Engine(NullBackend(), size=(320, 180))
    try:
        engine.load(load_level(maze.LEVEL))
        game = maze.MazeGame(engine)
        engine.step()
        assert not game.turn.solved and "T / G" in game.hud_lines()[0]
        presses = round((maze.SOLVED_DEG - maze.START_DEG) / maze.STEP_DEG)
        for _ in range(presses):
            engine.input.press("t")
            engine.step()
            engine.input.release("t")
        assert game.turn.solved and "solved" in game.hud_lines()[0]
        engine.input.press("g")
        engine.step()
        assert not game.turn.solved
    finally:
        engine.close()


def test_the_orbit_reverses_with_space(world):
    orbit = example("chrome_orbit")
    engine = Engine(NullBackend(), size=(320, 180))
    try:
        engine.load(load_level(orbit.LEVEL))
        orbit.OrbitGame(engine)
        engine.step()
        speeds = [o.speed for _, o in esper.get_component(orbit.Orbit)]
        engine.input.press("space")
        engine.step()
        assert [o.speed for _, o in esper.get_component(orbit.Orbit)] == [-s for s in speeds]
        passes = [p.name for p in engine.render.backend.last]
        assert passes == ["capture:dynamic", "main"]
    finally:
        engine.close()
