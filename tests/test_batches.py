"""A still frame packs nothing again (engine/gl/batches.py), and a frame after a
change draws what a backend with nothing kept draws."""

from __future__ import annotations

import esper
import numpy as np

import engine.gl.backend as backend_module
from engine.components import Moving, Transform
from tests.conftest import save_failure
from tests.helpers import engine_for
from tests.test_render_system import EAST, PLAYER, ROOM, WEST

CRATE = {"name": "crate", "mesh": "builtin:box", "position": [0.5, 0.5, -1],
         "color": [0.9, 0.2, 0.1]}  # fmt: skip
LEVEL = {"room": ROOM, "player": PLAYER, "mirrors": [WEST, EAST], "entities": [CRATE]}


def test_still_frames_pack_nothing_and_a_moved_box_is_drawn_where_it_is(
    tmp_path, gl_backends, monkeypatch
):
    packed: list[str] = []
    pack = backend_module.pack_pass

    def counting(data, *args, **kw):
        packed.append(data.target.kind)
        return pack(data, *args, **kw)

    monkeypatch.setattr(backend_module, "pack_pass", counting)
    (tmp_path / "kept").mkdir()
    (tmp_path / "fresh").mkdir()
    kept = engine_for(tmp_path / "kept", LEVEL, gl_backends())
    kept.world.activate()
    crate = kept.spawned.entities[0]
    esper.add_component(crate, Moving())
    for _ in range(3):
        kept.step()
    packed.clear()
    for _ in range(4):  # two of each front buffer
        kept.step()
    assert packed == []
    still = np.array(kept.backend.read_frame())

    kept.world.activate()
    esper.component_for_entity(crate, Transform).position = np.float32([-1.0, 0.5, 0.5])
    kept.step()
    assert "frame" in packed and "cubes" in packed
    kept.step()
    moved = np.array(kept.backend.read_frame())

    moved_level = {**LEVEL, "entities": [{**CRATE, "position": [-1.0, 0.5, 0.5]}]}
    fresh = engine_for(tmp_path / "fresh", moved_level, gl_backends())
    for _ in range(5):
        fresh.step()
    want = np.array(fresh.backend.read_frame())
    diff = np.abs(moved.astype(int) - want.astype(int)).max(axis=-1)
    if diff.max() > 0:
        save_failure("batches-moved", moved=moved, want=want)
    assert (np.abs(still.astype(int) - moved.astype(int)).max(axis=-1) > 40).sum() > 20  # it moved
    assert diff.max() == 0
    kept.close()
    fresh.close()


def test_a_box_spinning_in_place_is_drawn_as_a_fresh_packing_draws_it(tmp_path, gl_backends):
    # The planner keeps the main pass (the box's sphere holds still); its
    # instance rows change every frame and must be packed again.
    spin = {"axis": [0, 1, 0], "speed": 120}
    spinning = {**CRATE, "position": [0.0, 1.2, 1.0], "spin": spin}
    level = {**LEVEL, "mirrors": [], "entities": [spinning]}
    shots = []
    for name, afresh in (("kept", False), ("fresh", True)):
        (tmp_path / name).mkdir()
        e = engine_for(tmp_path / name, level, gl_backends())
        if afresh:
            cache = e.backend._batches
            cache.get = lambda key, inputs, frame, pack: pack()  # nothing kept
        e.step()
        main = e.render.report.passes[-1].data
        for _ in range(3):  # 6 degrees
            e.step()
            assert e.render.report.passes[-1].data is main  # the pass kept, the box turned
        shots.append(np.array(e.backend.read_frame()))
        e.close()
    kept, fresh = shots
    if not np.array_equal(kept, fresh):
        save_failure("batches-spinning", kept=kept, fresh=fresh)
    assert np.array_equal(kept, fresh)


def test_the_budgets_cuts_that_come_back_are_not_packed_again_and_draw_the_same(
    gl_backends, monkeypatch
):
    """Standing in the showcase, the capture budget's faces come in rounds: a cut
    of a kept capture pass that comes back keeps its batches (packed once), and
    the frames are those of a run that cuts and packs every frame afresh."""
    from engine.app import Engine
    from engine.level.loader import load_level
    from engine.paths import levels_dir

    packed: dict[str, int] = {}
    pack = backend_module.pack_pass
    who = ""

    def counting(data, *args, **kw):
        if data.target.kind == "cubes":
            packed[who] = packed.get(who, 0) + 1
        return pack(data, *args, **kw)

    monkeypatch.setattr(backend_module, "pack_pass", counting)
    runs = {}
    for name, keep in (("kept", None), ("fresh", 0)):
        e = Engine(gl_backends(), size=(160, 90))
        e.load(load_level(levels_dir() / "showcase.json"))
        if keep is not None:
            e.render.planner.keep_parts = keep
        runs[name] = e
    frames = {}
    for f in range(60):
        for name, e in runs.items():
            who = name if f >= 20 else ""
            e.step()
            frames[name] = np.array(e.backend.read_frame())
    assert packed["kept"] < 0.7 * packed["fresh"]  # (the fresh run packs every capture)
    assert np.array_equal(frames["kept"], frames["fresh"])
    # a cut's batches go with the cut: with none kept, only this frame's are held
    assert len(runs["fresh"].backend._batches._of_parts) <= 2 < len(runs["kept"].backend._batches._of_parts)
    for e in runs.values():
        e.close()
