"""A planner switch against the shipped planner, frame by frame in one process.

    .venv/bin/python bench/ab_planner.py window_hold=0 --level levels/examples/recursive_pair.json --walk
    .venv/bin/python bench/ab_planner.py window_hold=0 --mirrors 8 --sway
    .venv/bin/python bench/ab_planner.py keep_parts=0 --level levels/showcase.json
    .venv/bin/python bench/ab_planner.py capture_budget_ms=2.7 --mirrors 8 --moving --sway \
        --update budget --budget-ms 1.4

Some of the planner's savings keep answers from frame to frame (``Planner``'s
``window_hold``: the moving camera's held capture windows, 0 makes them exact
every frame; ``keep_parts``: the capture budget's cuts kept; ``window_cost``:
what merging windows weighs, ``inf`` one per face; ``clip_cones``: windows at
all). Switching one on and off in one engine would mix what each side kept, so
this runs two engines on one GL context, the shipped planner (``shipped``) and
one with ``NAME=VALUE`` (``switched``), their frames alternated as
``bench/ab_shaders.py`` does (engine/bench/ab.py: each pair of runs made, and
running first, in both orders; keep ``--runs`` even), and compares the pictures
of every frame: a saving that promises the same picture must show ``max diff 0``.

``NAME`` may also be a number of the level's ``Environment``
(``capture_budget_ms``): what one more face of the capture budget costs a frame
is then the difference of the two sides at budgets one face apart, against the
budget's estimate (``budget.MS_PER_MPIXEL``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import esper

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from engine.bench.ab import add_scene_arguments, run_pairs  # noqa: E402
from engine.bench.runner import _Run  # noqa: E402
from engine.components import Environment  # noqa: E402
from engine.errors import FunhouseError  # noqa: E402
from engine.gl.backend import GLBackend  # noqa: E402
from engine.gl.context import headless_context  # noqa: E402
from engine.render.planner import Planner  # noqa: E402

TRUE, FALSE = ("1", "true", "on", "yes"), ("0", "false", "off", "no")


def _current(name: str) -> object:
    """The shipped value of a planner attribute or an Environment field ``name``
    (None: neither)."""
    if name.startswith("_"):
        return None
    planner = Planner("default")
    if hasattr(planner, name):
        return getattr(planner, name)
    fields = {f.name for f in dataclasses.fields(Environment)}
    return getattr(Environment(), name) if name in fields else None


def switch(text: str) -> tuple[str, bool | int | float]:
    """``NAME=VALUE`` of a number or boolean attribute of the planner (or a
    number of the level's Environment), VALUE read as that attribute's type."""
    name, sep, value = text.partition("=")
    current = _current(name) if sep else None
    if isinstance(current, bool):
        if value.lower() not in TRUE + FALSE:
            raise argparse.ArgumentTypeError(f"{name} is on or off, not {value!r}")
        return name, value.lower() in TRUE
    if isinstance(current, int | float):
        try:
            return name, type(current)(float(value)) if isinstance(current, int) else float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} is a number, not {value!r}") from None
    raise argparse.ArgumentTypeError(
        f"{text!r}: give NAME=VALUE, NAME a number or on/off attribute of Planner "
        "(window_hold, keep_parts, window_cost, clip_cones, cluster_once) or a number "
        "of the level's Environment (capture_budget_ms)"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("switch", type=switch, help="NAME=VALUE, e.g. window_hold=0")
    add_scene_arguments(parser)
    args = parser.parse_args(argv)
    name, value = args.switch
    ctx = headless_context()

    def backends(switched_first: bool) -> tuple[GLBackend, GLBackend]:
        first, second = GLBackend(ctx), GLBackend(ctx)
        return (second, first) if switched_first else (first, second)

    def setup(run: _Run, side: int) -> None:
        if side != 1:
            return
        if hasattr(run.engine.render.planner, name):
            setattr(run.engine.render.planner, name, value)
            return
        run.engine.world.activate()  # a level-wide setting: the switched side's world
        for _, env in esper.get_component(Environment):
            setattr(env, name, value)

    run_pairs(parser, args, "ab_planner", ("shipped", f"{name}={value}"), backends, setup=setup,
              every_frame=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except FunhouseError as exc:  # a level with a typo: one line
        sys.exit(f"ab_planner: {exc}")
