"""Mirror maze: turn the mirror until the target behind you shows in it.

The target (a magenta panel) hangs on the wall behind you, where you cannot see it.
T turns the mirror in front of you 7.5 degrees one way, G the other; when its
reflection lands on the target the HUD says so. Walk and look as in the game.

    .venv/bin/python examples/mirror_maze.py                      # in a window
    .venv/bin/python examples/mirror_maze.py --headless maze.png  # a PNG, no window
    .venv/bin/python examples/mirror_maze.py --headless maze.png --solve

Written with only what docs/guide.md shows.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import esper
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a clone

from engine.app import Engine  # noqa: E402
from engine.components import Material, Mesh, Mirror, Name, Transform  # noqa: E402
from engine.input import InputState  # noqa: E402
from engine.level.loader import load_level  # noqa: E402
from engine.math3d import rotation_ypr  # noqa: E402
from engine.paths import levels_dir  # noqa: E402

LEVEL = levels_dir() / "examples" / "empty_room.json"  # a room from -4 to 4, the player at z = 3
STEP_DEG = 7.5
START_DEG, SOLVED_DEG = -30.0, 7.5  # the mirror's yaw at the start and when it shows the target
MIRROR_AT = (0.0, 1.6, -3.0)
TARGET_COLOR = (1.0, 0.0, 1.0)


@dataclass
class Turnable:
    """A mirror the player turns with keys; ``yaw`` in degrees (0 faces +Z)."""

    yaw: float
    solved_yaw: float


class TurnSystem(esper.Processor):
    """T / G turn every Turnable mirror; ``solved`` says whether all show their target."""

    def __init__(self, keys: InputState) -> None:
        self.keys = keys
        self.solved = False

    def process(self, dt: float) -> None:
        turn = STEP_DEG * (("t" in self.keys.pressed) - ("g" in self.keys.pressed))
        solved = True
        for _, (turnable, transform) in esper.get_components(Turnable, Transform):
            turnable.yaw = float(np.clip(turnable.yaw + turn, -60.0, 60.0))
            transform.rotation[:] = rotation_ypr([turnable.yaw, 0, 0])
            solved &= abs(turnable.yaw - turnable.solved_yaw) < 1e-3
        self.solved = solved


def target_position() -> np.ndarray:
    """Where the player's central ray lands after the mirror at SOLVED_DEG: on the
    back wall (z = 3.9), behind the player."""
    direction = np.array([np.sin(np.radians(2 * SOLVED_DEG)), 0.0, np.cos(np.radians(2 * SOLVED_DEG))])
    mirror = np.array(MIRROR_AT)
    t = (3.9 - mirror[2]) / direction[2]
    return (mirror + t * direction).astype(np.float32)


def build(engine: Engine, yaw: float = START_DEG) -> TurnSystem:
    """The maze in the engine's world: the level, the mirror, the target, the system."""
    engine.world.activate()
    turn = TurnSystem(engine.input)
    esper.add_processor(turn, priority=25)
    esper.create_entity(
        Name("maze mirror"),
        Transform(np.float32(MIRROR_AT), rotation_ypr([yaw, 0, 0])),
        Mirror(size=(2.0, 2.0), reflection="dynamic", resolution=256, parallax_mode="room"),
        Turnable(yaw=yaw, solved_yaw=SOLVED_DEG),
    )
    esper.create_entity(
        Name("target"),
        Transform(target_position(), scale=np.float32([1.2, 1.2, 0.1])),
        Mesh("builtin:box"),
        Material(color=np.float32(TARGET_COLOR), specular=0.0),
    )
    return turn


class MazeGame:
    """The window's hooks: the maze on each engine the window makes."""

    def __init__(self, engine: Engine) -> None:
        self.turn = build(engine)

    def on_key(self, key: str, ctrl: bool, shift: bool) -> str | None:
        if key in ("t", "g"):
            return "turning the mirror"
        return None

    def hud_lines(self) -> list[str]:
        if self.turn.solved:
            return ["maze: solved - the target shows in the mirror"]
        return ["maze: T / G turn the mirror until the magenta target shows in it"]

    def outlines(self) -> list[np.ndarray]:
        return []


def render_png(path: str, solve: bool, size: tuple[int, int] = (640, 360), frames: int = 3) -> None:
    """A few frames from the player's eyes, headless, to a PNG."""
    from PIL import Image

    from engine.gl.backend import GLBackend

    backend = GLBackend()
    engine = Engine(backend, size=size)
    try:
        engine.load(load_level(LEVEL))
        build(engine, SOLVED_DEG if solve else START_DEG)
        for _ in range(frames):
            engine.step()
        Image.fromarray(backend.read_frame()[..., :3]).save(path)
    finally:
        engine.close()
        backend.release()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--headless", metavar="OUT.png", help="render a PNG instead of a window")
    parser.add_argument("--solve", action="store_true", help="with --headless: the mirror turned right")
    args = parser.parse_args(argv)
    if args.headless:
        render_png(args.headless, args.solve)
        print(args.headless)
        return 0
    from engine.platform.window import run_window

    run_window(LEVEL, hooks=MazeGame)
    return 0


if __name__ == "__main__":
    sys.exit(main())
