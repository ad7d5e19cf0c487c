"""Backend-neutral input state and the key bindings table.

The platform layer (pyglet) translates its events into :class:`InputState`;
systems only ever see action names, so the bindings live in one table and
tests drive input without a window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# action -> keys (pyglet-style lower-case key names)
BINDINGS: dict[str, tuple[str, ...]] = {
    "forward": ("w", "up", "gamepad_dpup"),
    "back": ("s", "down", "gamepad_dpdown"),
    "left": ("a", "left", "gamepad_dpleft"),
    "right": ("d", "right", "gamepad_dpright"),
    "run": ("lshift", "rshift", "gamepad_run"),
}


@dataclass
class InputState:
    """Keys held, keys pressed since the last frame, and mouse motion."""

    held: set[str] = field(default_factory=set)
    pressed: set[str] = field(default_factory=set)
    mouse_dx: float = 0.0
    mouse_dy: float = 0.0
    look_x: float = 0.0  # analogue look (gamepad), degrees per second, right positive
    look_y: float = 0.0
    move_x: float = 0.0  # analogue move (gamepad) in [-1, 1]
    move_y: float = 0.0

    def press(self, key: str) -> None:
        self.held.add(key)
        self.pressed.add(key)

    def release(self, key: str) -> None:
        self.held.discard(key)

    def action(self, name: str) -> bool:
        return any(k in self.held for k in BINDINGS[name])

    def end_frame(self) -> None:
        """Forget per-frame events (pressed keys and mouse motion)."""
        self.pressed.clear()
        self.mouse_dx = self.mouse_dy = 0.0
