"""Input system: input state -> the player's Intent (no movement here)."""

from __future__ import annotations

import esper
import numpy as np

from engine.components import Intent, Player
from engine.input import InputState


class InputSystem(esper.Processor):
    def __init__(self, state: InputState) -> None:
        self.state = state

    def process(self, dt: float = 0.0) -> None:
        s = self.state
        strafe = float(s.action("right")) - float(s.action("left")) + s.move_x
        forward = float(s.action("forward")) - float(s.action("back")) + s.move_y
        move = np.array([strafe, forward], np.float32)
        norm = float(np.linalg.norm(move))
        if norm > 1.0:
            move /= norm
        for _, (player, intent) in esper.get_components(Player, Intent):
            intent.move = move
            intent.run = s.action("run")
            intent.look = np.array(
                [
                    -s.mouse_dx * player.look_sensitivity - s.look_x * dt,
                    s.mouse_dy * player.look_sensitivity + s.look_y * dt,
                ],
                np.float32,
            )
