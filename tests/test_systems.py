"""Input, movement and animation systems on a world with no renderer at all."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.components import Collider, Intent, Player, RoomBounds, Spin, Transform
from engine.input import InputState
from engine.math3d import rotation_ypr
from engine.systems.animation import AnimationSystem
from engine.systems.input import InputSystem
from engine.systems.movement import MovementSystem


@pytest.fixture
def player(world):
    state = InputState()
    esper.add_processor(InputSystem(state), priority=2)
    esper.add_processor(MovementSystem(), priority=1)
    e = esper.create_entity(Player(speed=3.0, radius=0.3), Intent(), Transform())
    return e, state


def run(seconds: float, dt: float) -> None:
    for _ in range(round(seconds / dt)):
        esper.process(dt)


def position(e) -> np.ndarray:
    return esper.component_for_entity(e, Transform).position


def test_w_walks_toward_minus_z_at_speed(player):
    e, state = player
    state.press("w")
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [0, 0, -3.0], atol=1e-4)


def test_movement_does_not_depend_on_frame_rate(player):
    e, state = player
    state.press("w")
    state.press("d")
    run(1.0, 1 / 60)
    fast = position(e).copy()
    position(e)[:] = 0
    run(1.0, 1 / 7)
    np.testing.assert_allclose(position(e), fast, atol=1e-3)
    assert np.linalg.norm(fast) == pytest.approx(3.0, abs=1e-3)  # diagonal not faster


def test_shift_runs(player):
    e, state = player
    state.press("up")
    state.press("lshift")
    run(0.5, 1 / 60)
    assert position(e)[2] == pytest.approx(-3.0, abs=1e-3)


def test_yaw_turns_the_walking_direction(player):
    e, state = player
    esper.component_for_entity(e, Player).yaw = 90.0  # looks toward -X
    state.press("w")
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [-3.0, 0, 0], atol=1e-3)


def test_mouse_looks_and_pitch_is_clamped(player):
    e, state = player
    p = esper.component_for_entity(e, Player)
    state.mouse_dx = 100  # to the right: yaw decreases (yaw is counter-clockwise)
    state.mouse_dy = 10_000  # far up
    esper.process(1 / 60)
    assert p.yaw == pytest.approx(360 - 100 * p.look_sensitivity)
    assert p.pitch == 89.0


def test_walls_stop_the_player(player):
    e, state = player
    esper.create_entity(RoomBounds(np.float32([-2, 0, -2]), np.float32([2, 3, 2])))
    state.press("w")
    run(3.0, 1 / 60)
    assert position(e)[2] == pytest.approx(-2 + 0.3, abs=1e-3)


def test_player_slides_along_a_wall(player):
    e, state = player
    esper.create_entity(RoomBounds(np.float32([-2, 0, -2]), np.float32([2, 3, 2])))
    esper.component_for_entity(e, Player).yaw = 45.0  # toward -X and -Z
    state.press("w")
    run(3.0, 1 / 60)
    np.testing.assert_allclose(position(e)[[0, 2]], [-1.7, -1.7], atol=1e-3)


def test_colliding_entity_blocks_and_others_do_not(player):
    e, state = player
    esper.create_entity(Transform(np.float32([0, 0.5, -2])), Collider(np.float32([0.5, 0.5, 0.5])))
    state.press("w")
    run(2.0, 1 / 60)
    assert position(e)[2] == pytest.approx(-2 + 0.5 + 0.3, abs=0.02)


def test_long_frame_does_not_tunnel_through_a_thin_box(player):
    e, state = player
    esper.create_entity(Transform(np.float32([0, 0.5, -1])), Collider(np.float32([1.0, 0.5, 0.05])))
    state.press("w")
    esper.process(1.0)  # one 1-second frame: 3 m in one go
    assert position(e)[2] > -1.0


def test_spin_rotates_at_its_speed(world):
    esper.add_processor(AnimationSystem())
    e = esper.create_entity(Transform(), Spin(np.float32([0, 1, 0]), 90.0))
    run(1.0, 1 / 60)
    rot = esper.component_for_entity(e, Transform).rotation
    np.testing.assert_allclose(rot @ [1, 0, 0], [0, 0, -1], atol=1e-4)  # +X turned to -Z
    np.testing.assert_allclose(rot, rotation_ypr([90, 0, 0]), atol=1e-4)


def test_each_test_has_its_own_world(world):
    assert list(esper.get_component(Player)) == []


def test_spins_about_different_axes_each_turn_about_their_own(world):
    esper.add_processor(AnimationSystem())
    spins = {  # axis (not unit), degrees per second, where +Z is after one second
        "x": (np.float32([2, 0, 0]), 90.0, [0, -1, 0]),  # right-handed about +X
        "y": (np.float32([0, 1, 0]), -45.0, [-0.70711, 0, 0.70711]),
        "still": (np.float32([0, 0, 1]), 0.0, [0, 0, 1]),
    }
    ents = {k: esper.create_entity(Transform(), Spin(a, v)) for k, (a, v, _) in spins.items()}
    run(1.0, 1 / 60)
    for k, (_, _, want) in spins.items():
        got = esper.component_for_entity(ents[k], Transform).rotation
        np.testing.assert_allclose(got @ [0, 0, 1], want, atol=1e-4, err_msg=k)


def _extreme_levels() -> list[dict]:
    """Levels at the schema's bounds: each number as small or as large as it may be."""
    from engine.level.schema import MAX_MAGNITUDE as BIG
    from engine.level.schema import MAX_SPEED
    from engine.level.schema import MIN_POSITIVE as TINY

    room = {"min": [-BIG, -1, -BIG], "max": [BIG, 3, BIG]}
    thin = {"min": [0, 0, 0], "max": [TINY, TINY, TINY]}
    mirror = {"position": [0, 1, -2], "size": [TINY, TINY], "parallax": {"min": [-BIG] * 3,
              "max": [BIG] * 3}, "bump": {"amplitude": 0.5, "frequency": [BIG, BIG], "speed": BIG}}  # fmt: skip
    entity = {"mesh": "builtin:sphere", "scale": TINY, "position": [BIG, 0, -BIG],
              "rotation": [BIG, -BIG, BIG], "shininess": TINY, "spin": {"axis": [TINY, 0, 0],
              "speed": BIG}}  # fmt: skip
    big = {"mesh": "builtin:box", "scale": [BIG, TINY, BIG], "shininess": BIG, "collide": True}
    lights = [{"kind": "point", "position": [BIG, BIG, BIG], "intensity": BIG, "range": TINY},
              {"kind": "directional", "direction": [TINY, -TINY, TINY]}]  # fmt: skip
    player = {"speed": MAX_SPEED, "yaw": BIG, "eye_height": TINY, "radius": TINY,
              "position": [BIG, 0, BIG]}  # fmt: skip
    return [
        {"room": room, "mirrors": [mirror], "entities": [entity, big], "lights": lights,
         "player": player},
        {"room": thin, "mirrors": [{**mirror, "size": [BIG, BIG], "parallax": "room"}],
         "player": {**player, "radius": BIG, "eye_height": BIG}},
    ]  # fmt: skip


@pytest.mark.parametrize("index", [0, 1])
def test_levels_at_the_schemas_bounds_run_without_warnings(tmp_path, index):
    import time
    import warnings

    from engine.render.null_backend import NullBackend
    from tests.helpers import engine_for

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        engine = engine_for(tmp_path, _extreme_levels()[index], NullBackend())
        try:
            for _, intent in esper.get_component(Intent):
                intent.move = np.float32([1.0, 1.0])
                intent.run = True
            start = time.perf_counter()
            for _ in range(3):
                engine.step(0.25)
            assert time.perf_counter() - start < 5.0  # capped sub-steps
        finally:
            engine.close()


def test_a_fast_player_costs_a_bounded_number_of_sub_steps(player, monkeypatch):
    from engine.systems import movement

    e, state = player
    esper.component_for_entity(e, Player).speed = 1e6
    esper.create_entity(RoomBounds(np.float32([-2, 0, -2]), np.float32([2, 3, 2])))
    calls = []
    real = movement._slide
    monkeypatch.setattr(movement, "_slide", lambda *a: calls.append(1) or real(*a))
    state.press("w")
    run(1 / 60, 1 / 60)
    assert 0 < len(calls) <= movement.MAX_SUBSTEPS
    assert position(e)[2] == pytest.approx(-2 + 0.3, abs=1e-3)  # still stopped by the wall
