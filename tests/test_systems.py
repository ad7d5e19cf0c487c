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


# -- values a player feels: speeds, look rates, collision margins --------------


def test_left_and_back_walk_at_speed_too(player):
    e, state = player
    state.press("a")
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [-3.0, 0, 0], atol=1e-4)
    state.release("a")
    state.press("s")
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [-3.0, 0, 3.0], atol=1e-4)


def test_the_gamepad_stick_walks_at_its_deflection_and_never_faster_than_speed(player):
    e, state = player
    state.move_x, state.move_y = 0.5, 0.0  # half right: 1.5 m/s toward +X
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [1.5, 0, 0], atol=1e-4)
    position(e)[:] = 0
    state.move_x, state.move_y = 0.0, -0.25  # a quarter back: 0.75 m/s toward +Z
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [0, 0, 0.75], atol=1e-4)
    position(e)[:] = 0
    state.move_x, state.move_y = 1.0, 1.0  # a corner of the stick's square: still 3 m/s
    run(1.0, 1 / 60)
    np.testing.assert_allclose(position(e), [3 / np.sqrt(2), 0, -3 / np.sqrt(2)], atol=1e-3)


def test_walking_stays_on_the_floor_whatever_the_yaw(player):
    e, state = player
    esper.component_for_entity(e, Player).yaw = 30.0
    state.press("w")
    state.press("d")
    run(1.0, 1 / 60)
    assert position(e)[1] == 0.0
    yaw = np.radians(30.0)  # forward (-sin, 0, -cos), right (cos, 0, -sin): 3 m/s diagonal
    want = (np.array([-np.sin(yaw), 0, -np.cos(yaw)]) + [np.cos(yaw), 0, -np.sin(yaw)]) * 3 / np.sqrt(2)  # fmt: skip
    np.testing.assert_allclose(position(e), want, atol=1e-3)


def test_the_gamepad_looks_at_its_rate_in_degrees_per_second(player):
    e, state = player
    p = esper.component_for_entity(e, Player)
    state.look_x, state.look_y = 90.0, 30.0  # right and up, degrees per second
    run(0.5, 1 / 60)
    assert p.yaw == pytest.approx(360 - 45.0, abs=1e-3)  # turning right: yaw decreases
    assert p.pitch == pytest.approx(15.0, abs=1e-3)
    state.look_x, state.look_y = -40.0, 0.0
    run(1.0, 1 / 10)  # the same turn at any frame rate
    assert p.yaw == pytest.approx(360 - 45.0 + 40.0, abs=1e-3)


def test_the_mouse_looks_by_its_sensitivity_per_count_and_pitch_clamps_both_ways(player):
    e, state = player
    p = esper.component_for_entity(e, Player)
    state.mouse_dx, state.mouse_dy = -20, 40  # left and up: 0.15 degrees a count
    esper.process(1 / 60)
    state.end_frame()
    assert p.yaw == pytest.approx(20 * p.look_sensitivity)
    assert p.pitch == pytest.approx(40 * p.look_sensitivity)
    esper.process(1 / 60)  # no motion since: the look is spent, not applied again
    assert p.pitch == pytest.approx(40 * p.look_sensitivity)
    state.mouse_dy = -10_000  # far down
    esper.process(1 / 60)
    assert p.pitch == -89.0


def test_the_players_body_stays_upright_turned_by_yaw_only(player):
    e, state = player
    p = esper.component_for_entity(e, Player)
    p.yaw, p.pitch = 0.0, 0.0
    state.mouse_dx, state.mouse_dy = -200, 300  # turn 30 degrees left, look up 45
    esper.process(1 / 60)
    rot = esper.component_for_entity(e, Transform).rotation
    np.testing.assert_allclose(rot, rotation_ypr([30.0, 0, 0]), atol=1e-5)


def test_every_wall_of_the_room_stops_the_player_at_their_radius(player):
    e, state = player
    esper.create_entity(RoomBounds(np.float32([-2, 0, -3]), np.float32([1, 3, 2])))
    for key, axis, want in (("s", 2, 2 - 0.3), ("d", 0, 1 - 0.3), ("a", 0, -2 + 0.3)):
        state.press(key)
        run(3.0, 1 / 60)
        state.release(key)
        assert position(e)[axis] == pytest.approx(want, abs=1e-4), key


def test_a_room_narrower_than_the_player_holds_them_where_they_are_on_that_axis(player):
    e, state = player
    # 0.4 m wide along X (the player is 0.6 across), roomy along Z
    esper.create_entity(RoomBounds(np.float32([-0.2, 0, -5]), np.float32([0.2, 3, 5])))
    position(e)[:] = [0.05, 0, 0]
    state.press("d")
    state.press("w")
    run(1.0, 1 / 60)
    assert position(e)[0] == pytest.approx(0.05)  # no side step at all
    assert position(e)[2] == pytest.approx(-3 / np.sqrt(2), abs=1e-3)  # still walks on


def test_a_colliders_offset_moves_the_box_that_blocks(player):
    e, state = player
    # the box's centre is 1 m to the side of its entity: right ahead of the player
    esper.create_entity(
        Transform(np.float32([-1, 0.5, -2])),
        Collider(np.float32([0.5, 0.5, 0.5]), offset=np.float32([1, 0, 0])),
    )
    state.press("w")
    run(2.0, 1 / 60)
    assert position(e)[2] == pytest.approx(-2 + 0.5 + 0.3, abs=0.02)


@pytest.mark.parametrize(
    "centre, half, blocks",
    [
        ((0.4, 2.0, -2), (0.4, 0.5, 0.25), False),  # bottom at 1.5: the head (1.5) passes under
        ((0.4, 2.0, -2), (0.4, 0.6, 0.25), True),  # bottom at 1.4: hits the head
        ((0.4, -0.5, -2), (0.4, 0.5, 0.25), False),  # top at 0: under the feet
        ((0.4, -0.5, -2), (0.4, 0.6, 0.25), True),  # top at 0.1: in the way
        ((0.65, 0.5, -2), (0.4, 0.5, 0.25), True),  # its side 0.25 off the path: in reach (0.3)
        ((0.75, 0.5, -2), (0.4, 0.5, 0.25), False),  # 0.35 off: the player passes by
        ((-0.75, 0.5, -2), (0.4, 0.5, 0.25), False),  # the same on the other side
        ((-0.65, 0.5, -2), (0.4, 0.5, 0.25), True),
    ],
)  # fmt: skip
def test_a_box_blocks_only_what_it_overlaps_in_height_and_in_reach(player, centre, half, blocks):
    """The player stands 1.5 m tall (eye height) at x 0.2 and walks toward -Z
    past a box (``centre`` relative to them); it blocks when it overlaps their
    height and their circle (radius 0.3)."""
    e, state = player
    p = esper.component_for_entity(e, Player)
    p.eye_height = 1.5
    position(e)[:] = [0.2, 0, 0]
    c = np.float32(centre) + np.float32([0.2, 0, 0])
    esper.create_entity(Transform(c), Collider(np.float32(half)))
    state.press("w")
    run(2.0, 1 / 60)
    stopped = position(e)[2] > c[2]
    assert stopped == blocks
    if blocks:  # where the circle meets the box's edge (a step, 0.05 m, short at most)
        side = max(abs(centre[0]) - half[0], 0.0)
        reach = np.sqrt(0.3**2 - side**2)
        assert position(e)[2] == pytest.approx(c[2] + half[2] + reach + 0.025, abs=0.026)


def test_a_box_out_of_reach_listed_first_does_not_hide_one_in_the_way(player):
    e, state = player
    shelf = (np.float32([0, 2.5, -1]), np.float32([1, 0.2, 1]))  # above the head
    wall = (np.float32([0, 0.5, -2]), np.float32([1, 0.5, 0.1]))
    for centre, half in (shelf, wall):
        esper.create_entity(Transform(centre), Collider(half))
    state.press("w")
    run(2.0, 1 / 60)
    assert position(e)[2] == pytest.approx(-2 + 0.1 + 0.3, abs=0.02)


def test_the_scene_clock_runs_in_seconds(world):
    from engine.components import Environment

    esper.add_processor(AnimationSystem())
    esper.create_entity(Environment(time=2.0))
    run(1.5, 1 / 60)
    env = next(e for _, e in esper.get_component(Environment))
    assert env.time == pytest.approx(3.5, abs=1e-6)


@pytest.mark.parametrize("speed, dt, frames", [(1.0, 1 / 60, 60), (90.0, 1.0, 1), (45.0, 0.5, 2)])
def test_a_spin_turns_speed_times_time_whatever_the_frame_length(world, speed, dt, frames):
    esper.add_processor(AnimationSystem())
    e = esper.create_entity(Transform(), Spin(np.float32([0, 1, 0]), speed))
    for _ in range(frames):
        esper.process(dt)
    rot = esper.component_for_entity(e, Transform).rotation
    want = speed * dt * frames  # degrees about +Y (counter-clockwise from above)
    np.testing.assert_allclose(rot, rotation_ypr([want, 0, 0]), atol=1e-5)


def test_two_spinning_entities_each_keep_their_own_turn(world):
    esper.add_processor(AnimationSystem())
    turned = Transform(rotation=rotation_ypr([0, 90, 0]))  # already pitched up
    a = esper.create_entity(turned, Spin(np.float32([0, 1, 0]), 90.0))
    b = esper.create_entity(Transform(), Spin(np.float32([1, 0, 0]), 30.0))
    run(1.0, 1 / 60)
    got_a = esper.component_for_entity(a, Transform).rotation
    got_b = esper.component_for_entity(b, Transform).rotation
    np.testing.assert_allclose(
        got_a, rotation_ypr([90, 0, 0]) @ rotation_ypr([0, 90, 0]), atol=1e-4
    )
    np.testing.assert_allclose(got_b, rotation_ypr([0, 30, 0]), atol=1e-4)
