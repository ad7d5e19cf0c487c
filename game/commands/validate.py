"""``funhouse validate LEVEL...``: ``FILE: ok`` or one line per problem; exit 1 if any.

Saying ``ok`` for each good file (as other validators do) tells a user the command ran
and which files it read.
"""

from __future__ import annotations

import argparse
import sys

from engine.errors import LevelError
from engine.level.loader import load_level
from engine.text import shown


def register(subs) -> None:
    p = subs.add_parser("validate", help="check level files (exit 1 on any problem)")
    p.add_argument("levels", nargs="+", metavar="LEVEL")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.levels:
        if path.endswith(".schema.json"):
            print(f"{shown(path, None)}: skipped (the JSON Schema, not a level)")
            continue  # the shipped JSON Schema sits beside the levels
        try:
            load_level(path)
        except LevelError as exc:
            bad += 1
            for problem in exc.problems:
                print(problem, file=sys.stdout)
        else:
            print(f"{shown(path, None)}: ok")
    return 1 if bad else 0
