"""``funhouse validate LEVEL...``: one line per problem, exit 1 if any."""

from __future__ import annotations

import argparse
import sys

from engine.errors import LevelError
from engine.level.loader import load_level


def register(subs) -> None:
    p = subs.add_parser("validate", help="check level files (exit 1 on any problem)")
    p.add_argument("levels", nargs="+", metavar="LEVEL")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.levels:
        if path.endswith(".schema.json"):
            continue  # the shipped JSON Schema sits beside the levels
        try:
            load_level(path)
        except LevelError as exc:
            bad += 1
            for problem in exc.problems:
                print(problem, file=sys.stdout)
    return 1 if bad else 0
