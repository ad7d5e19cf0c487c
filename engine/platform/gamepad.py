"""Game controllers (pyglet's controller API) -> the backend-neutral InputState.

Left stick walks, right stick looks, the left trigger (or pressing the left
stick) runs; the d-pad walks like the arrow keys. Sticks get a radial dead
zone, rescaled so motion starts smoothly at its edge instead of jumping.
Buttons arrive as keys named ``gamepad_<button>`` (``gamepad_a``,
``gamepad_start``...), held and pressed exactly as keyboard keys are, so
systems and bindings treat them alike.

:class:`Gamepads` is the window's one controller: the first connected, opened,
replaced by the next one when it is unplugged, with a message for each change.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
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
        left, right = _stick(c, "left"), _stick(c, "right")  # y up-positive (pyglet flips HID y)
        self.state.move_x, self.state.move_y = dead_zone(left.x, left.y, self.dead)
        lx, ly = dead_zone(right.x, right.y, self.dead)
        self.state.look_x, self.state.look_y = lx * LOOK_SPEED, ly * LOOK_SPEED
        running = getattr(c, "lefttrigger", 0.0) > 0.5 or bool(getattr(c, "leftstick", False))
        (self.state.held.add if running else self.state.held.discard)("gamepad_run")


    def release(self) -> None:
        """Let go of everything this controller holds (it was unplugged)."""
        self.state.move_x = self.state.move_y = self.state.look_x = self.state.look_y = 0.0
        for key in [k for k in self.state.held if k.startswith(PREFIX)]:
            self.state.release(key)


PREFIX = "gamepad_"
DPAD = {(0, 1): "dpup", (0, -1): "dpdown", (-1, 0): "dpleft", (1, 0): "dpright"}


def _stick(controller: Any, side: str) -> Any:
    """A stick's (x, y). pyglet 2.1 creates ``leftanalog`` and then updates
    ``left_analog``: read whichever the controller has."""
    stick = getattr(controller, f"{side}_analog", None)
    return stick if stick is not None else getattr(controller, f"{side}analog")


class Gamepads:
    """The window's controller: the first one connected, opened on the window.

    ``manager`` is a pyglet ``ControllerManager`` (or anything with
    ``get_controllers()``; a test's fake). Hot-plugging is found two ways: the
    manager's ``on_connect`` / ``on_disconnect`` events where it dispatches them,
    and a look at ``get_controllers()`` every ``POLL_S`` (the window runs its own
    loop, which does not run the one that feeds pyglet's device events). Each
    change is returned once from :meth:`poll` as a message for the HUD.
    ``state`` gives the running engine's InputState (a level reload makes a new one).
    """

    POLL_S = 0.5

    def __init__(self, manager: Any, state: Callable[[], InputState], window: Any = None) -> None:
        self.manager = manager
        self.state = state
        self.window = window
        self.active: GamepadInput | None = None
        self.messages: list[str] = []
        self._since = self.POLL_S  # look at once
        if manager is not None and hasattr(manager, "push_handlers"):
            manager.push_handlers(on_connect=self.connect, on_disconnect=self.disconnect)

    @property
    def controller(self) -> Any | None:
        return self.active.controller if self.active is not None else None

    def connect(self, controller: Any) -> None:
        """A controller appeared: used if none is (the others wait their turn)."""
        if self.active is not None:
            return
        try:
            controller.open(self.window)
        except Exception as exc:  # busy, or no permission on /dev/input
            self.messages.append(f"gamepad {_name(controller)} cannot be opened: {exc}")
            return
        if hasattr(controller, "push_handlers"):
            controller.push_handlers(self)
        self.active = GamepadInput(self.state(), controller)
        self.messages.append(
            f"gamepad connected: {_name(controller)} (left stick walks, right stick looks)"
        )

    def disconnect(self, controller: Any) -> None:
        """A controller went away: if it was ours, let go of what it held and
        take the next connected one."""
        if self.active is None or controller is not self.active.controller:
            return
        self.active.state = self.state()
        self.active.release()
        self.active = None
        with contextlib.suppress(Exception):  # the device may be gone already
            if hasattr(controller, "remove_handlers"):
                controller.remove_handlers(self)
            controller.close()
        self.messages.append(f"gamepad disconnected: {_name(controller)}")
        for other in self._connected():
            if other is not controller:
                self.connect(other)
                break

    def poll(self, dt: float) -> list[str]:
        """Once a frame: hot-plug changes (every POLL_S), then the messages since
        the last call."""
        self._since += dt
        if self.manager is not None and self._since >= self.POLL_S:
            self._since = 0.0
            select = getattr(self.manager, "select", None)  # evdev: notice new device files
            if select is not None:
                with contextlib.suppress(Exception):  # the device may be gone already
                    select()
            connected = self._connected()
            if self.active is not None and self.active.controller not in connected:
                self.disconnect(self.active.controller)
            if self.active is None and connected:
                self.connect(connected[0])
        out, self.messages = self.messages, []
        return out

    def update(self) -> None:
        """The sticks into the engine's InputState, before the frame's steps."""
        if self.active is not None:
            self.active.state = self.state()
            self.active.update()

    def close(self) -> None:
        if self.active is not None:
            with contextlib.suppress(Exception):  # the device may be gone already
                self.active.controller.close()
            self.active = None

    def _connected(self) -> list[Any]:
        try:
            return list(self.manager.get_controllers())
        except Exception:  # the platform lost its controller support: keys still work
            return []

    # -- the active controller's events (pyglet Controller handlers) ------------
    def on_button_press(self, controller: Any, button: str) -> None:
        if controller is self.controller:
            self.state().press(PREFIX + button)

    def on_button_release(self, controller: Any, button: str) -> None:
        if controller is self.controller:
            self.state().release(PREFIX + button)

    def on_dpad_motion(self, controller: Any, vector: Any) -> None:
        """The d-pad as four keys (held while pushed), walking like the arrows."""
        if controller is not self.controller:
            return
        state = self.state()
        x, y = round(vector[0]), round(vector[1])
        for (dx, dy), name in DPAD.items():
            on = (dx != 0 and dx == x) or (dy != 0 and dy == y)
            if on and PREFIX + name not in state.held:
                state.press(PREFIX + name)
            elif not on:
                state.release(PREFIX + name)


def _name(controller: Any) -> str:
    return str(getattr(controller, "name", None) or "controller")


def controller_manager() -> Any | None:
    """pyglet's ControllerManager for this platform; None where there is none
    (then the game is played with keys and mouse)."""
    try:
        import pyglet.input

        return pyglet.input.ControllerManager()
    except Exception:
        return None
