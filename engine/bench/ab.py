"""Two engines on one scene, their frames alternated: the bench's A/B in one process.

Processes minutes apart differ by 10-20 % on a shared 2-core machine, more than
most changes worth measuring, so ``bench/ab_shaders.py`` and
``bench/ab_planner.py`` run the two sides in one process instead: an engine each
(on its own GL backend, one context), frames in pairs, and each run's pair made
in turns first and running first in turns. The engine made first ran 2-3 %
slower, and the one whose frame comes first in a pair up to 5-9 % faster, with
the same code on both sides: the two orders of a pair of runs cancel both.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.bench.progress import Progress
from engine.bench.runner import (
    UPDATES,
    BenchOptions,
    _new_level_run,
    _new_run,
    _Run,
    move_scripted,
)
from engine.gl.backend import GLBackend


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """The scene options both tools take: a level or the bench room, how it moves."""
    parser.add_argument("--level", action="append", default=[], help="a level file (repeatable)")
    parser.add_argument("--mirrors", default="", help="bench room mirror counts (e.g. 0,8)")
    parser.add_argument("--walk", action="store_true", help="the levels' player walks (bench --walk)")
    parser.add_argument("--moving", action="store_true", help="the bench room's boxes spin")
    parser.add_argument("--sway", action="store_true", help="the bench camera turns every frame")
    parser.add_argument("--update", default="always", choices=UPDATES)
    parser.add_argument("--budget-ms", type=float, default=None)
    parser.add_argument("--frames", type=int, default=150, help="timed frames of each (150)")
    parser.add_argument("--warmup", type=int, default=20)
    parser.add_argument("--runs", type=int, default=2, help="runs, each with new backends (2)")
    parser.add_argument("--size", default="1280x720")


def run_pairs(
    parser: argparse.ArgumentParser,
    args: argparse.Namespace,
    tool: str,
    sides: tuple[str, str],
    make_backends: Callable[[bool], tuple[GLBackend, GLBackend]],
    setup: Callable[[_Run, int], None] | None = None,
    every_frame: bool = False,
) -> None:
    """Each scene of ``args`` for ``args.runs`` runs of a new pair of sides
    (``make_backends(b_made_first)``: side a's backend, then b's), printing a
    line per run and the mean of their ratios b / a. ``tool``: the progress
    bar's name; ``sides``: what a and b are called in the lines."""
    mirrors = [int(m) for m in args.mirrors.split(",") if m]
    if not mirrors and not args.level:
        parser.error("give a --level or --mirrors")
    w, h = (int(v) for v in args.size.split("x"))
    opts = BenchOptions(size=(w, h), moving=args.moving, sway=args.sway, walk=args.walk,
                        update=args.update, budget_ms=args.budget_ms)  # fmt: skip
    a, b = sides
    configs: list[str | int] = [*mirrors, *args.level]
    total = len(configs) * args.runs * 2 * (args.warmup + args.frames)
    with Progress(total, tool) as bar:
        for config in configs:
            name = config if isinstance(config, str) else f"bench room M = {config}"
            ratios = []
            for run in range(args.runs):
                # new sides each run, made in turns first and running first in turns
                backends = make_backends(run % 2 == 1)
                pair = alternate(config, opts, backends, args.warmup, args.frames, bar,
                                 b_first=run % 2 == 1, setup=setup, every_frame=every_frame)  # fmt: skip
                ratios.append(pair.ratio)
                print(f"{name}: {a} {pair.a_ms:.2f} ms, {b} {pair.b_ms:.2f} ms, {b} / {a} "
                      f"{pair.ratio:.3f}, max diff {pair.max_diff} ({pair.pixels_off} pixels > 8)"
                      f"{' over every frame' if every_frame else ''}", flush=True)  # fmt: skip
                for backend in backends:
                    backend.release()
            if len(ratios) > 1:
                print(f"{name}: {b} / {a} over {len(ratios)} runs: mean "
                      f"{statistics.fmean(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f})")  # fmt: skip


@dataclass
class Pair:
    """What one run of the two sides measured: the median ms of each, and how far
    their pictures were apart (the last frame's, or every frame's worst)."""

    a_ms: float
    b_ms: float
    max_diff: int
    pixels_off: int  # the most pixels more than 8 levels apart in a frame compared

    @property
    def ratio(self) -> float:
        return self.b_ms / self.a_ms


def alternate(
    config: str | int,
    opts: BenchOptions,
    backends: tuple[GLBackend, GLBackend],
    warmup: int,
    frames: int,
    bar: Progress,
    b_first: bool = False,
    setup: Callable[[_Run, int], None] | None = None,
    every_frame: bool = False,
) -> Pair:
    """Side a on ``backends[0]``, b on ``backends[1]``, both on ``config`` (a level
    file or the bench room's mirror count), ``warmup + frames`` frames each in
    pairs; ``b_first``: b's frame comes first in even pairs. ``setup(run, side)``
    changes a side's engine once made (side 0 or 1). ``every_frame``: compare
    the pictures of every pair, not only the last."""

    def new(backend: GLBackend) -> _Run:
        if isinstance(config, str):
            return _new_level_run(config, "default", opts, backend)
        return _new_run("default", config, opts, backend)

    runs = [new(b) for b in backends]
    if setup is not None:
        for side, run in enumerate(runs):
            setup(run, side)
    times: tuple[list[float], list[float]] = ([], [])
    worst, off = 0, 0
    for i in range(warmup + frames):
        shots: list[np.ndarray] = [np.zeros(0), np.zeros(0)]
        for side in (0, 1) if (i % 2 == 0) != b_first else (1, 0):
            run = runs[side]
            move_scripted(run)
            run.engine.world.activate()
            t0 = time.perf_counter()
            run.engine.step()
            shots[side] = backends[side].read_frame()
            if i >= warmup:
                times[side].append((time.perf_counter() - t0) * 1e3)
            bar.step()
        if every_frame or i == warmup + frames - 1:
            diff = np.abs(shots[0].astype(np.int16) - shots[1].astype(np.int16)).max(axis=-1)
            worst, off = max(worst, int(diff.max())), max(off, int((diff > 8).sum()))
    for run in runs:
        run.engine.close()
    return Pair(statistics.median(times[0]), statistics.median(times[1]), worst, off)
