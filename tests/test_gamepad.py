"""A (fake) game controller walks and looks through the same systems as the keyboard."""

from __future__ import annotations

from dataclasses import dataclass

import esper
import numpy as np
import pytest

from engine.components import Intent, Player, Transform
from engine.input import InputState
from engine.platform.gamepad import LOOK_SPEED, GamepadInput, dead_zone
from engine.systems.input import InputSystem
from engine.systems.movement import MovementSystem


@dataclass
class Stick:
    x: float = 0.0
    y: float = 0.0


@dataclass
class FakeController:
    left_analog: Stick
    right_analog: Stick
    lefttrigger: float = 0.0


@pytest.fixture
def rig(world):
    state = InputState()
    pad = FakeController(Stick(), Stick())
    esper.add_processor(InputSystem(state), priority=2)
    esper.add_processor(MovementSystem(), priority=1)
    player = esper.create_entity(Player(speed=3.0), Intent(), Transform())
    return state, pad, GamepadInput(state, pad), player


def frames(gamepad: GamepadInput, n: int, dt: float = 1 / 60) -> None:
    for _ in range(n):
        gamepad.update()
        esper.process(dt)


def test_dead_zone_ignores_drift_and_is_continuous():
    assert dead_zone(0.1, 0.05) == (0.0, 0.0)
    x, _ = dead_zone(0.16, 0.0)
    assert 0 < x < 0.02
    assert dead_zone(1.0, 0.0) == pytest.approx((1.0, 0.0))


def test_left_stick_forward_walks_forward(rig):
    state, pad, gamepad, player = rig
    pad.left_analog.y = 1.0
    frames(gamepad, 60)
    np.testing.assert_allclose(
        esper.component_for_entity(player, Transform).position, [0, 0, -3], atol=1e-3
    )


def test_stick_drift_does_not_move(rig):
    state, pad, gamepad, player = rig
    pad.left_analog.x, pad.left_analog.y = 0.08, -0.1
    pad.right_analog.x = 0.1
    frames(gamepad, 60)
    assert np.all(esper.component_for_entity(player, Transform).position == 0)
    assert esper.component_for_entity(player, Player).yaw == 0


def test_right_stick_turns_and_trigger_runs(rig):
    state, pad, gamepad, player = rig
    pad.right_analog.x = 1.0  # full right for one second
    frames(gamepad, 60)
    yaw = esper.component_for_entity(player, Player).yaw
    assert yaw == pytest.approx(360 - LOOK_SPEED, abs=1e-3)
    pad.right_analog.x = 0.0
    pad.left_analog.y = 1.0
    pad.lefttrigger = 1.0
    frames(gamepad, 30)
    moved = np.linalg.norm(esper.component_for_entity(player, Transform).position)
    assert moved == pytest.approx(3.0, abs=1e-2)  # half a second at twice the speed
