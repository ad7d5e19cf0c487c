"""Where a frame's time goes, function by function, in real time (not profiled).

    .venv/bin/python bench/frame_sections.py --level levels/showcase.json --walk

cProfile inflates the many small numpy calls of a frame several times over, so
its shares mislead; this times the frame's main steps instead (the render
system's tables, the capture policy and budget, the planner's parts, the
backend's frame set-up, pass execution and draws, the read-back that waits for
the GPU) by wrapping each in ``time.perf_counter`` for ``--frames`` frames of a
level (the player's eyes, or ``--walk``: walking as ``funhouse bench --walk``)
or of the bench room, and prints milliseconds a frame, largest first. Sections
nest (``Planner.plan`` holds the ``Planner._add_*``; ``GLBackend.execute`` holds
``_draw`` and the waits for captures): they do not add up to the frame.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from engine.bench.progress import Progress  # noqa: E402
from engine.bench.runner import (  # noqa: E402
    UPDATES,
    BenchOptions,
    _new_level_run,
    _new_run,
    move_scripted,
)
from engine.errors import FunhouseError  # noqa: E402
from engine.gl.backend import GLBackend  # noqa: E402
from engine.render import budget, planner  # noqa: E402
from engine.systems import render  # noqa: E402

SECTIONS = [  # (class, method): the frame's steps, outermost first
    (render.RenderSystem, "render_frame"),
    (render.RenderSystem, "build_scene"),
    (render.RenderSystem, "capture_mask"),
    (render.RenderSystem, "_budget_faces"),
    (budget.CameraShare, "get"),
    (budget.CaptureBudget, "choose"),
    (planner.Planner, "plan"),
    (planner.Planner, "_add_captures"),
    (planner.Planner, "_add_main"),
    (planner.Planner, "_add_planar"),
    (planner.Planner, "_cones"),
    (GLBackend, "begin_frame"),
    (GLBackend, "execute"),
    (GLBackend, "_draw"),
    (GLBackend, "read_frame"),
]


def _timed(totals: dict[str, float], label: str, fn):
    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            totals[label] += time.perf_counter() - t0

    return timed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", default=None, help="a level file (default: the bench room)")
    parser.add_argument("--mirrors", type=int, default=8, help="the bench room's mirrors (8)")
    parser.add_argument("--walk", action="store_true", help="the level's player walks")
    parser.add_argument("--sway", action="store_true", help="the bench camera turns every frame")
    parser.add_argument("--moving", action="store_true", help="the bench room's boxes spin")
    parser.add_argument("--update", default="always", choices=UPDATES,
                        help="the bench room's mirrors' update (always)")  # fmt: skip
    parser.add_argument("--budget-ms", type=float, default=None,
                        help="with --update budget: the room's capture_budget_ms")  # fmt: skip
    parser.add_argument("--frames", type=int, default=200, help="timed frames (200)")
    parser.add_argument("--warmup", type=int, default=30)
    parser.add_argument("--size", default="1280x720")
    args = parser.parse_args(argv)
    w, h = (int(v) for v in args.size.split("x"))
    totals: dict[str, float] = collections.defaultdict(float)
    for cls, name in SECTIONS:
        setattr(cls, name, _timed(totals, f"{cls.__name__}.{name}", getattr(cls, name)))
    backend = GLBackend()
    opts = BenchOptions(
        size=(w, h), walk=args.walk, sway=args.sway, moving=args.moving,
        update=args.update, budget_ms=args.budget_ms,
    )  # fmt: skip
    if args.level:
        run = _new_level_run(args.level, "default", opts, backend)
    else:
        run = _new_run("default", args.mirrors, opts, backend)
    wall = cpu = 0.0
    with Progress(args.warmup + args.frames, "sections") as bar:
        for i in range(args.warmup + args.frames):
            if i == args.warmup:
                totals.clear()
            move_scripted(run)
            t0, c0 = time.perf_counter(), time.thread_time()
            run.engine.step()
            backend.read_frame()
            if i >= args.warmup:
                wall += time.perf_counter() - t0
                cpu += time.thread_time() - c0
            bar.step()
    run.engine.close()
    n = max(args.frames, 1)
    what = args.level or f"bench room M = {args.mirrors}"
    print(f"{what}{' walking' if args.walk else ''}: frame {wall / n * 1e3:.2f} ms, "
          f"this thread's CPU {cpu / n * 1e3:.2f} ms")  # fmt: skip
    for label, total in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {label:32s} {total / n * 1e3:7.3f} ms")
    backend.release()
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except FunhouseError as exc:  # a broken shader, a level with a typo: one line
        sys.exit(f"frame_sections: {exc}")
