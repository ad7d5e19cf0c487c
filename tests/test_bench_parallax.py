"""``funhouse bench --parallax``: the bench room's mirrors in each parallax mode."""

from __future__ import annotations

import json

import esper
import numpy as np
import pytest

from engine.app import Engine
from engine.bench.room import build_bench_room
from engine.components import Mirror
from game.cli import main

TINY = ["--frames", "2", "--warmup", "1", "--size", "64x36", "--cube", "16"]


def test_each_parallax_mode_is_a_configuration_with_its_own_line(gl_context, capsys):
    args = ["bench", "--mirrors", "0,3", "--method", "default", "--parallax", "room,depth"]
    assert main([*args, *TINY]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    got = sorted((x["mirrors"], x["parallax"]) for x in lines)
    assert got == [(0, "depth"), (0, "room"), (3, "depth"), (3, "room")]


@pytest.mark.parametrize("value", ["box", "room,room", ""])
def test_a_bad_parallax_is_one_line(value, capsys):
    assert main(["bench", "--mirrors", "1", "--parallax", value, *TINY]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--parallax" in err[0]


def _frame(backend, parallax: str) -> np.ndarray:
    size = (320, 180)
    engine = Engine(backend, size=size)
    try:
        room = build_bench_room(3, resources=engine.resources, cube=64, parallax=parallax)
        assert {esper.component_for_entity(e, Mirror).parallax_mode for e in room.mirrors} == {
            parallax
        }
        for _ in range(2):
            engine.step()
        return backend.read_frame()[..., :3].astype(float)
    finally:
        engine.close()


def test_the_modes_change_only_the_mirrors_pixels(world, gl_backend):
    # Mirror 2 (on the back wall) is in the bench camera's view.
    img = {p: _frame(gl_backend, p) for p in ("none", "room", "depth")}
    for a, b in (("none", "room"), ("room", "depth")):
        changed = np.abs(img[a] - img[b]).max(axis=-1) > 24
        assert changed.sum() > 100, (a, b)  # the reflection moved
        assert changed.mean() < 0.2, (a, b)  # and nothing else: the mirror is a part of the view
