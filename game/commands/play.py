"""``funhouse play [LEVEL]``: open the window (the default command).

The level is validated before any window opens, so a bad level prints its
problems (one line each, as ``validate`` does) and exits 1 even with no display.
"""

from __future__ import annotations

import argparse
import sys

from engine.errors import LevelError
from engine.level.loader import load_level
from engine.platform.window import SCALES
from engine.render.quality import CHOICES as QUALITY_CHOICES
from game.commands.common import default_level, size


def register(subs) -> None:
    p = subs.add_parser("play", help="open the window with a level (default: the showcase)")
    p.add_argument("level", nargs="?", metavar="LEVEL", help="level file (default: showcase)")
    p.add_argument("--size", type=size, default=(1280, 720), help="WIDTHxHEIGHT (1280x720)")
    p.add_argument("--scale", type=float, default=1.0,
                   help=f"render at this fraction of the window and upscale "
                   f"({SCALES[0]:g}..{SCALES[1]:g}; 1)")  # fmt: skip
    p.add_argument("--quality", choices=QUALITY_CHOICES, default="auto",
                   help="texture filtering and cube sizes; auto: high on a GPU, medium on a "
                   "software renderer (shown in the HUD)")  # fmt: skip
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    try:
        loaded = load_level(args.level or default_level())
    except LevelError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stdout)
        return 1
    from engine.platform.window import run_window
    from game.editor import GameKeys

    run_window(loaded, args.size, hooks=GameKeys, scale=args.scale, quality=args.quality)
    return 0
