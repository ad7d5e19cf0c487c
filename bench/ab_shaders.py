"""A folder of edited shaders against the shipped ones, frame by frame in one process.

    cp -r shaders /tmp/variant   # then edit /tmp/variant/*.glsl, *.frag, *.vert
    .venv/bin/python bench/ab_shaders.py /tmp/variant --level levels/showcase.json --walk
    .venv/bin/python bench/ab_shaders.py /tmp/variant --mirrors 8 --moving --sway \\
        --update budget --budget-ms 2.2

What a piece of a shader costs on this renderer is easiest to learn by taking it
out: this builds two GL backends on one context, one from ``shaders/`` and one
from the folder given, runs the same scene in each (a level, or the bench room
at each ``--mirrors`` count) and alternates their frames (ABBA), so both see the
same machine load: the ratio of their medians is good to 2-4 % where separate
processes, minutes apart, differ by 10-20 % on this machine. Each ``--runs`` is a
new pair of backends and engines, made in turns first (the one made first ran
2-3 % slower) and running first in turns in each pair of frames (the first ran
up to 5-9 % faster), and the summary is the mean over the runs: keep ``--runs`` even.
It also prints how far the variant's last frame is from the shipped one's (max
difference and pixels more than 8 levels off): a change that promises the same
picture must show 0. The shipped folder against itself gives the noise floor:

    .venv/bin/python bench/ab_shaders.py shaders --level levels/showcase.json
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from engine.bench.progress import Progress  # noqa: E402
from engine.bench.runner import (  # noqa: E402
    UPDATES,
    BenchOptions,
    _new_level_run,
    _new_run,
    _Run,
    move_scripted,
)
from engine.errors import FunhouseError  # noqa: E402
from engine.gl.backend import GLBackend  # noqa: E402
from engine.gl.context import headless_context  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variant", type=Path, help="a folder of shader files (a copy of shaders/)")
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
    args = parser.parse_args(argv)
    if not (args.variant / "scene.frag").is_file():
        parser.error(f"{args.variant} holds no shaders (no scene.frag): copy shaders/ first")
    mirrors = [int(m) for m in args.mirrors.split(",") if m]
    if not mirrors and not args.level:
        parser.error("give a --level or --mirrors")
    w, h = (int(v) for v in args.size.split("x"))
    opts = BenchOptions(size=(w, h), moving=args.moving, sway=args.sway, walk=args.walk,
                        update=args.update, budget_ms=args.budget_ms)  # fmt: skip
    ctx = headless_context()
    configs: list[str | int] = [*mirrors, *args.level]
    total = len(configs) * args.runs * 2 * (args.warmup + args.frames)
    with Progress(total, "ab_shaders") as bar:
        for config in configs:
            name = config if isinstance(config, str) else f"bench room M = {config}"
            ratios = []
            for run in range(args.runs):
                # new backends each run, made in turns first and running first in
                # turns: the one made first ran 2-3 % slower, and the one whose frame
                # comes first in each pair 5-9 % faster (the same code on both
                # sides), so runs go in pairs
                if run % 2 == 0:
                    shipped, variant = GLBackend(ctx), GLBackend(ctx, shaders=args.variant)
                else:
                    variant, shipped = GLBackend(ctx, shaders=args.variant), GLBackend(ctx)
                ratio, line = _compare(config, opts, shipped, variant, args.warmup, args.frames,
                                       bar, variant_first=run % 2 == 1)  # fmt: skip
                ratios.append(ratio)
                print(f"{name}: {line}", flush=True)
                for b in (shipped, variant):
                    b.release()
            if len(ratios) > 1:
                print(f"{name}: variant / shipped over {len(ratios)} runs: mean "
                      f"{statistics.fmean(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f})")  # fmt: skip
    return 0


def _compare(
    config: str | int, opts: BenchOptions, shipped: GLBackend, variant: GLBackend,
    warmup: int, frames: int, bar: Progress, variant_first: bool = False,
) -> tuple[float, str]:  # fmt: skip
    """One pair of engines on ``config``, their frames alternated: the ratio of
    their medians, and a line saying it."""

    def new(backend: GLBackend) -> _Run:
        if isinstance(config, str):
            return _new_level_run(config, "default", opts, backend)
        return _new_run("default", config, opts, backend)

    runs = {"shipped": (new(shipped), shipped), "variant": (new(variant), variant)}
    times: dict[str, list[float]] = {"shipped": [], "variant": []}
    shots: dict[str, np.ndarray] = {}
    for i in range(warmup + frames):
        for key in ("shipped", "variant") if (i % 2 == 0) != variant_first else ("variant", "shipped"):
            run, backend = runs[key]
            move_scripted(run)
            run.engine.world.activate()
            t0 = time.perf_counter()
            run.engine.step()
            shots[key] = backend.read_frame()
            if i >= warmup:
                times[key].append((time.perf_counter() - t0) * 1e3)
            bar.step()
    for run, _ in runs.values():
        run.engine.close()
    a, b = (statistics.median(times[k]) for k in ("shipped", "variant"))
    diff = np.abs(shots["shipped"].astype(int) - shots["variant"].astype(int)).max(axis=-1)
    return b / a, (f"shipped {a:.2f} ms, variant {b:.2f} ms, variant / shipped {b / a:.3f}, "
                   f"max diff {diff.max()} ({int((diff > 8).sum())} pixels > 8)")  # fmt: skip


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except FunhouseError as exc:  # a broken shader, a level with a typo: one line
        sys.exit(f"ab_shaders: {exc}")
