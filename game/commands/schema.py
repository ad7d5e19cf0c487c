"""``funhouse schema``: print the level format's JSON Schema."""

from __future__ import annotations

import argparse
import sys

from engine.level.jsonschema import schema_text


def register(subs) -> None:
    p = subs.add_parser("schema", help="print the level JSON Schema")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    sys.stdout.write(schema_text())
    return 0
