"""``funhouse play [LEVEL]``: open the window (the default command).

The level is validated before any window opens, so a bad level prints its
problems (one line each, as ``validate`` does) and exits 1 even with no display.
"""

from __future__ import annotations

import argparse
import sys

from engine.errors import LevelError
from engine.level.loader import load_level
from game.commands.common import default_level, size


def register(subs) -> None:
    p = subs.add_parser("play", help="open the window with a level (default: the showcase)")
    p.add_argument("level", nargs="?", metavar="LEVEL", help="level file (default: showcase)")
    p.add_argument("--size", type=size, default=(1280, 720), help="WIDTHxHEIGHT (1280x720)")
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

    run_window(loaded, args.size, hooks=GameKeys)
    return 0
