"""The game's mirror keys (P, B, R, M), checked by what the next frame renders."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.app import Engine
from engine.components import Mirror, Player
from engine.level.loader import load_level
from engine.paths import levels_dir
from engine.render.null_backend import NullBackend
from game import controls
from tests.helpers import engine_for

SHOWCASE = levels_dir() / "showcase.json"
ROOM = {"min": [-4, 0, -4], "max": [4, 3, 4]}


@pytest.fixture
def showcase():
    engine = Engine(NullBackend(), size=(160, 90))
    engine.load(load_level(SHOWCASE))
    yield engine
    engine.close()


def passes(engine: Engine) -> list[str]:
    """The pass list of the next frame."""
    engine.step()
    return engine.render.report.pass_names


def scene(engine: Engine):
    """The mirror table of the next frame (what the shaders get)."""
    engine.step()
    engine.world.activate()
    return engine.render.build_scene().mirrors


def row(table, name: str) -> int:
    return table.names.index(name)


def kinds(engine: Engine) -> dict[str, str]:
    return {controls.mirror_name(e): m.reflection for e, _, m in controls.mirrors(engine)}


def test_r_turns_recursion_off_and_back(showcase):
    first = passes(showcase)
    # the showcase's recursive pair is on the capture budget: its faces are
    # committed back to front (no flip)
    assert "capture:recursive" in first and "commit:recursive" in first

    assert controls.toggle_recursion(showcase).startswith("recursion off")
    after = passes(showcase)
    assert not {"capture:recursive", "commit:recursive", "swap:recursive"} & set(after)
    assert "capture:dynamic" in after
    assert kinds(showcase)["west"] == "dynamic" and kinds(showcase)["east"] == "dynamic"
    assert "recursion off" in controls.toggles_line(showcase)

    assert controls.toggle_recursion(showcase) == "recursion on"
    again = passes(showcase)
    assert "capture:recursive" in again and "capture:dynamic" in again
    k = kinds(showcase)
    assert (k["west"], k["east"], k["funhouse"]) == ("recursive", "recursive", "dynamic")


def test_r_in_a_level_without_recursive_mirrors_makes_dynamic_ones_recursive(tmp_path):
    level = {
        "room": ROOM,
        "player": {"position": [0, 0, 2]},
        "mirrors": [{"name": "m", "position": [0, 1.5, -3.9], "size": [2, 2]}],
    }
    engine = engine_for(tmp_path, level, NullBackend())
    try:
        assert "capture:dynamic" in passes(engine)
        assert controls.toggle_recursion(engine) == "recursion on"
        assert "capture:recursive" in passes(engine)
        controls.toggle_recursion(engine)
        assert kinds(engine) == {"m": "dynamic"}
        assert "capture:dynamic" in passes(engine)
    finally:
        engine.close()


def test_r_without_cube_mirrors_says_so(tmp_path):
    level = {"mirrors": [{"position": [0, 1, -3], "size": [1, 1], "reflection": "planar"}]}
    engine = engine_for(tmp_path, level, NullBackend())
    try:
        assert "no dynamic or recursive" in controls.toggle_recursion(engine)
        assert kinds(engine) == {"mirror0": "planar"}
    finally:
        engine.close()


def test_p_turns_parallax_off_and_back_to_the_level_setting(showcase):
    m = scene(showcase)
    on = {n: bool(m.box_enabled[row(m, n)]) for n in m.names}
    assert on["west"] and on["east"] and on["funhouse"]
    # as authored: the recursive pair marches depths, the bumped funhouse uses the room
    assert m.depth[row(m, "west")] and m.depth[row(m, "east")] and not m.depth[row(m, "funhouse")]
    assert "parallax on (depth)" in controls.toggles_line(showcase)

    assert controls.toggle_parallax(showcase) == "parallax off"
    m = scene(showcase)
    assert not m.box_enabled.any()
    assert "parallax off" in controls.toggles_line(showcase)

    assert controls.toggle_parallax(showcase) == "parallax on (room)"
    m = scene(showcase)
    assert not m.depth.any()
    assert m.box_enabled.all()  # mirrors without a setting use the room
    lo, hi = np.float32([-6, 0, -6]), np.float32([6, 4, 6])
    np.testing.assert_allclose(m.box_center[row(m, "west")], (lo + hi) / 2)
    np.testing.assert_allclose(m.box_half[row(m, "west")], (hi - lo) / 2)

    assert controls.toggle_parallax(showcase) == "parallax on (depth)"  # room -> depth
    m = scene(showcase)
    assert m.depth[[row(m, n) for n in ("west", "east", "funhouse")]].all()


def test_p_keeps_a_mirrors_own_box(tmp_path):
    box = {"min": [-1, 0, -4], "max": [1, 2, 0]}
    level = {
        "room": ROOM,
        "mirrors": [{"name": "b", "position": [0, 1, -3.9], "size": [1, 1], "parallax": box}],
    }
    engine = engine_for(tmp_path, level, NullBackend())
    try:
        assert controls.toggle_parallax(engine) == "parallax on (depth)"
        assert scene(engine).depth.all()
        assert controls.toggle_parallax(engine) == "parallax off"
        assert not scene(engine).box_enabled.any()
        controls.toggle_parallax(engine)
        m = scene(engine)
        assert not m.depth.any()
        np.testing.assert_allclose(m.box_center[0], [0, 1, -2])  # its own box, not the room
    finally:
        engine.close()


def test_p_without_a_room_or_box_cannot_turn_parallax_on(tmp_path):
    level = {"mirrors": [{"position": [0, 1, -3], "size": [1, 1]}]}
    engine = engine_for(tmp_path, level, NullBackend())
    try:
        assert "no box" in controls.toggle_parallax(engine)
        assert not scene(engine).box_enabled.any()
    finally:
        engine.close()


def test_b_toggles_the_bump(showcase):
    m = scene(showcase)
    assert m.bump[row(m, "funhouse"), 0] > 0
    assert controls.toggle_bump(showcase) == "bump off"
    m = scene(showcase)
    assert (m.bump[:, 0] == 0).all()
    assert controls.toggle_bump(showcase) == "bump on"
    m = scene(showcase)
    assert m.bump[row(m, "funhouse"), 0] == pytest.approx(0.05)


def test_b_without_bumpy_mirrors_says_so(tmp_path):
    engine = engine_for(
        tmp_path, {"mirrors": [{"position": [0, 1, -3], "size": [1, 1]}]}, NullBackend()
    )
    try:
        assert controls.toggle_bump(engine) == "bump: no mirror has one"
    finally:
        engine.close()


def test_m_cycles_the_nearest_mirror_through_every_kind(tmp_path):
    level = {
        "room": ROOM,
        "player": {"position": [0, 0, 2]},
        "mirrors": [
            {"name": "near", "position": [0, 1.5, -1], "size": [2, 2], "reflection": "static"},
            {"name": "far", "position": [3, 1.5, -3.9], "size": [1, 1], "reflection": "static"},
        ],
    }
    engine = engine_for(tmp_path, level, NullBackend())
    try:
        assert controls.mirror_name(controls.nearest_mirror(engine)) == "near"
        assert passes(engine) == ["main"]  # static mirrors only sample the sky
        assert controls.cycle_kind(engine) == "near: dynamic"
        assert passes(engine)[0] == "capture:dynamic"
        assert engine.render.report.captured == ["near"]
        assert controls.cycle_kind(engine) == "near: recursive"
        assert "capture:recursive" in passes(engine)
        assert controls.cycle_kind(engine) == "near: planar"
        assert passes(engine) == ["planar", "main"]
        assert controls.cycle_kind(engine) == "near: static"
        assert passes(engine) == ["main"]
        assert kinds(engine) == {"near": "static", "far": "static"}
    finally:
        engine.close()


def test_m_follows_the_player(tmp_path):
    level = {
        "room": ROOM,
        "mirrors": [
            {"name": "a", "position": [-3, 1.5, 0], "size": [1, 1]},
            {"name": "b", "position": [3, 1.5, 0], "size": [1, 1]},
        ],
    }
    engine = engine_for(tmp_path, level, NullBackend())
    try:
        engine.player_transform().position[:] = [2.5, 0, 0]
        assert controls.cycle_kind(engine) == "b: recursive"
        engine.player_transform().position[:] = [-2.5, 0, 0]
        assert controls.cycle_kind(engine) == "a: recursive"
    finally:
        engine.close()


def test_m_is_an_edit_while_r_is_a_view_toggle(showcase):
    controls.toggle_recursion(showcase)  # west: recursive -> dynamic (view)
    showcase.world.activate()
    west = next(e for e, _, _ in controls.mirrors(showcase) if controls.mirror_name(e) == "west")
    assert esper.component_for_entity(west, controls.Authored).reflection == "recursive"
    controls.cycle_kind(showcase, west)  # dynamic -> recursive, and that is now the level's
    assert esper.component_for_entity(west, Mirror).reflection == "recursive"
    assert esper.component_for_entity(west, controls.Authored).reflection == "recursive"


def test_toggle_line_shows_each_state(showcase):
    line = controls.toggles_line(showcase)
    assert "parallax on" in line and "bump on" in line and "recursion on" in line
    controls.toggle_bump(showcase)
    assert "bump off" in controls.toggles_line(showcase)


def test_toggles_with_no_mirrors(tmp_path):
    engine = engine_for(tmp_path, {"room": ROOM}, NullBackend())
    try:
        assert controls.toggle_parallax(engine) == "parallax: no mirrors"
        assert controls.cycle_kind(engine) == "no mirror to change"
        assert "parallax -" in controls.toggles_line(engine)
        engine.world.activate()
        assert len(esper.get_component(Player)) == 1
    finally:
        engine.close()
