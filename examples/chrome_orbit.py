"""Chrome orbit: coloured balls circle a dynamic mirror, which shows them go round.

Space sends the balls the other way; +/- (= / -) make them faster or slower.
Walk and look as in the game.

    .venv/bin/python examples/chrome_orbit.py                       # in a window
    .venv/bin/python examples/chrome_orbit.py --headless orbit.png  # a PNG, no window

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
from engine.components import Material, Mesh, Mirror, Moving, Name, Transform  # noqa: E402
from engine.input import InputState  # noqa: E402
from engine.level.loader import load_level  # noqa: E402
from engine.math3d import rotation_ypr  # noqa: E402
from engine.paths import levels_dir  # noqa: E402

LEVEL = levels_dir() / "examples" / "empty_room.json"  # a room from -4 to 4, the player at z = 3
CENTRE = (0.0, 1.5, -1.0)  # the mirror's centre, which the balls circle
COLORS = ((0.95, 0.2, 0.2), (0.2, 0.9, 0.2), (0.2, 0.4, 0.95), (0.95, 0.85, 0.2), (0.9, 0.3, 0.9),
          (0.2, 0.9, 0.9))  # fmt: skip


@dataclass
class Orbit:
    """Circles ``centre`` at ``radius`` metres, ``speed`` degrees a second."""

    centre: tuple[float, float, float]
    radius: float
    speed: float
    angle: float = 0.0


class OrbitSystem(esper.Processor):
    """Moves every Orbit entity along its circle."""

    def process(self, dt: float) -> None:
        for _, (orbit, transform) in esper.get_components(Orbit, Transform):
            orbit.angle = (orbit.angle + orbit.speed * dt) % 360.0
            a = np.radians(orbit.angle)
            cx, cy, cz = orbit.centre
            transform.position[:] = (cx + orbit.radius * np.cos(a), cy, cz - orbit.radius * np.sin(a))


class SpeedKeys(esper.Processor):
    """Space reverses the orbits; = and - make them faster and slower."""

    def __init__(self, keys: InputState) -> None:
        self.keys = keys

    def process(self, dt: float) -> None:
        factor = -1.0 if "space" in self.keys.pressed else 1.0
        factor *= 1.25 if "equal" in self.keys.pressed else 1.0
        factor *= 0.8 if "minus" in self.keys.pressed else 1.0
        if factor != 1.0:
            for _, orbit in esper.get_component(Orbit):
                orbit.speed *= factor


def build(engine: Engine) -> None:
    """The orbit in the engine's world: the mirror, the balls, the systems."""
    engine.world.activate()
    esper.add_processor(OrbitSystem(), priority=25)
    esper.add_processor(SpeedKeys(engine.input), priority=26)
    esper.create_entity(
        Name("chrome"),
        Transform(np.float32(CENTRE), rotation_ypr([0, 0, 0])),  # facing +Z: the player
        Mirror(size=(1.6, 1.6), reflection="dynamic", resolution=256, parallax_mode="room"),
    )
    for i, color in enumerate(COLORS):
        esper.create_entity(
            Name(f"ball {i}"),
            Transform(np.float32(CENTRE), scale=np.float32([0.35, 0.35, 0.35])),
            Mesh("builtin:sphere"),
            Material(color=np.float32(color), specular=0.5),
            Orbit(centre=(CENTRE[0], 1.0 + 0.15 * i, CENTRE[2]), radius=1.6,
                  speed=40.0 + 8.0 * i, angle=60.0 * i),  # fmt: skip
            Moving(),
        )


class OrbitGame:
    """The window's hooks: the orbit on each engine the window makes."""

    def __init__(self, engine: Engine) -> None:
        build(engine)

    def on_key(self, key: str, ctrl: bool, shift: bool) -> str | None:
        return {"space": "the balls turned round", "equal": "faster", "minus": "slower"}.get(key)

    def hud_lines(self) -> list[str]:
        return ["chrome orbit: Space reverses, = / - faster / slower"]

    def outlines(self) -> list[np.ndarray]:
        return []


def render_png(path: str, size: tuple[int, int] = (640, 360), frames: int = 10) -> None:
    """A few frames from the player's eyes, headless, to a PNG."""
    from PIL import Image

    from engine.gl.backend import GLBackend

    backend = GLBackend()
    engine = Engine(backend, size=size)
    try:
        engine.load(load_level(LEVEL))
        build(engine)
        for _ in range(frames):
            engine.step()
        Image.fromarray(backend.read_frame()[..., :3]).save(path)
    finally:
        engine.close()
        backend.release()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--headless", metavar="OUT.png", help="render a PNG instead of a window")
    args = parser.parse_args(argv)
    if args.headless:
        render_png(args.headless)
        print(args.headless)
        return 0
    from engine.platform.window import run_window

    run_window(LEVEL, hooks=OrbitGame)
    return 0


if __name__ == "__main__":
    sys.exit(main())
