"""Game controllers (pyglet's controller API) -> the backend-neutral InputState.

Left stick walks, right stick looks, the left trigger (or pressing the left
stick) runs. Sticks get a radial dead zone, rescaled so motion starts smoothly
at its edge instead of jumping.
"""

from __future__ import annotations

import math
from typing import Any

from engine.input import InputState

DEAD_ZONE = 0.15
LOOK_SPEED = 120.0  # degrees per second at full deflection


def dead_zone(x: float, y: float, dead: float = DEAD_ZONE) -> tuple[float, float]:
    """Radial dead zone: zero inside ``dead``, then 0..1 across the rest."""
    m = math.hypot(x, y)
    if m <= dead:
        return 0.0, 0.0
    scale = min((m - dead) / (1.0 - dead), 1.0) / m
    return x * scale, y * scale


class GamepadInput:
    """Feeds one controller's sticks into an InputState every frame."""

    def __init__(self, state: InputState, controller: Any, dead: float = DEAD_ZONE) -> None:
        self.state = state
        self.controller = controller
        self.dead = dead

    def update(self) -> None:
        c = self.controller
        left, right = c.left_analog, c.right_analog  # y is up-positive (pyglet flips HID y)
        self.state.move_x, self.state.move_y = dead_zone(left.x, left.y, self.dead)
        lx, ly = dead_zone(right.x, right.y, self.dead)
        self.state.look_x, self.state.look_y = lx * LOOK_SPEED, ly * LOOK_SPEED
        running = getattr(c, "lefttrigger", 0.0) > 0.5 or bool(getattr(c, "leftstick", False))
        (self.state.held.add if running else self.state.held.discard)("gamepad_run")


def open_controller(window: Any = None) -> Any | None:
    """The first connected controller, opened; None when there is none."""
    try:
        import pyglet.input

        controllers = pyglet.input.get_controllers()
    except Exception:  # no controller support on this platform: play with keys
        return None
    if not controllers:
        return None
    controller = controllers[0]
    controller.open(window)
    return controller
