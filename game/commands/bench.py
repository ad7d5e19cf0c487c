"""``funhouse bench``: time the bench room (docs/bench-room.md) headless.

One JSON object per line per (method, mirrors); see :mod:`engine.bench.runner`.
"""

from __future__ import annotations

import argparse
import sys

from engine.bench.runner import UPDATES
from engine.level.schema import DEFAULT_CAPTURE_BUDGET_MS
from engine.render.quality import CHOICES as QUALITY_CHOICES
from game.commands.common import size, vec3


def _int_list(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N,N,..., got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def _name_list(text: str) -> tuple[str, ...]:
    return tuple(v.strip() for v in text.split(",") if v.strip())


def register(subs) -> None:
    p = subs.add_parser(
        "bench",
        help="time the bench room headless (one JSON line per method and mirror count)",
        description="Time the bench room of docs/bench-room.md: each timed frame is every "
        "pass plus a synchronous read-back of the frame; methods are interleaved frame by frame.",
    )
    p.add_argument("--mirrors", type=_int_list, default=None, help="mirror counts (0,1,2,4,8)")
    p.add_argument("--method", type=_name_list, default=None,
                   help="render methods, interleaved (naive,default; default alone with --level)")  # fmt: skip
    p.add_argument("--frames", type=int, default=200, help="timed frames (200)")
    p.add_argument("--warmup", type=int, default=30, help="untimed frames first (30)")
    p.add_argument("--size", type=size, default=(1280, 720), help="main view WxH (1280x720)")
    p.add_argument("--cube", type=int, default=256, help="cube face size (256)")
    p.add_argument("--update", choices=UPDATES, default="always",
                   help="the mirrors' update policy (always)")  # fmt: skip
    p.add_argument("--budget-ms", type=float, default=None,
                   help="with --update budget: the capture budget per frame, estimated ms "
                   f"(the level default, {DEFAULT_CAPTURE_BUDGET_MS:g})")  # fmt: skip
    p.add_argument("--moving", action="store_true", help="spin the 64 boxes about +Y")
    p.add_argument("--sway", action="store_true",
                   help="turn the camera a little every frame (nothing it sees can be reused)")  # fmt: skip
    p.add_argument("--plot", metavar="FILE.png", help="plot ms/frame against M (matplotlib)")
    p.add_argument("--passes", action="store_true",
                   help="also report per-pass times (GL timer queries, finish per pass)")  # fmt: skip
    p.add_argument("--finish", action="store_true",
                   help="end timed frames with ctx.finish() instead of the read-back")  # fmt: skip
    p.add_argument("--cpu", action="store_true",
                   help="Python-CPU target: null backend, 1000 objects, 8 mirrors")  # fmt: skip
    p.add_argument("--profile", action="store_true",
                   help="cProfile the timed frames; top functions to stderr")  # fmt: skip
    p.add_argument("--level", action="append", default=[], metavar="LEVEL",
                   help="time a level file (repeatable), interleaved with the others; "
                   "with --mirrors the bench room runs in the same frames")  # fmt: skip
    p.add_argument("--walk", action="store_true",
                   help="the levels' player walks a 1 m circle about their start, looking "
                   "about, seen from their eyes (what a player runs)")  # fmt: skip
    p.add_argument("--eye", type=vec3, help="the levels' camera X,Y,Z (default: the player's eyes)")
    p.add_argument("--target", type=vec3, help="the point the levels' camera looks at X,Y,Z")
    p.add_argument("--quality", type=_name_list, default=("auto",),
                   help=f"quality presets, each run interleaved ({','.join(QUALITY_CHOICES)}; auto)")  # fmt: skip
    p.add_argument("--parallax", type=_name_list, default=("none",),
                   help="the bench room mirrors' parallax modes, each run interleaved "
                   "(none,room,depth: against the room's box; none)")  # fmt: skip
    p.add_argument("--shape", type=_name_list, default=("flat",),
                   help="the bench room mirrors' shapes, each run interleaved "
                   "(flat,cylinder: convex cylinders of curvature 0.3; flat)")  # fmt: skip
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from engine.bench.plot import check_plotting, plot_results
    from engine.bench.runner import BenchOptions, run_bench
    from engine.errors import FunhouseError

    if args.plot is not None:
        if not args.plot.lower().endswith(".png"):
            raise FunhouseError(f"{args.plot}: the plot must be a .png file")
        check_plotting()
    if args.level:  # the bench room too only when --mirrors asks for it
        mirrors = args.mirrors or ()
        methods = args.method or ("default",)
    else:
        mirrors = args.mirrors or ((8,) if args.cpu else (0, 1, 2, 4, 8))
        methods = args.method or ("naive", "default")
    opts = BenchOptions(
        mirrors=mirrors,
        methods=methods,
        frames=args.frames,
        warmup=args.warmup,
        size=args.size,
        cube=args.cube,
        update=args.update,
        moving=args.moving,
        sway=args.sway,
        walk=args.walk,
        passes=args.passes,
        finish=args.finish,
        cpu=args.cpu,
        profile=args.profile,
        levels=tuple(args.level),
        eye=args.eye,
        target=args.target,
        quality=args.quality,
        budget_ms=args.budget_ms,
        parallax=args.parallax,
        shape=args.shape,
    )
    results = run_bench(opts)
    if args.plot is not None:
        plot_results(results, args.plot)
        print(f"plot: {args.plot}", file=sys.stderr)
    return 0
