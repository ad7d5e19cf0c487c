"""The ``funhouse`` command.

Each sub-command lives in its own module under :mod:`game.commands` with a
``register(subparsers)`` function. Every user-caused failure is a
FunhouseError, printed as one line (no traceback) with exit code 1.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from engine.errors import FunhouseError
from engine.text import shown
from game import commands


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="funhouse", description="A first-person walk through a room of cubemap mirrors."
    )
    subs = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(subs)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    if not argv or argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv = ["play", *argv]
    args = parser.parse_args(_join_negative_values(argv))
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    try:
        return int(args.run(args) or 0)
    except FunhouseError as exc:
        for line in str(exc).splitlines() or [type(exc).__name__]:
            line = shown(line, None)  # a path may hold escape codes or not be UTF-8
            print(f"funhouse: {line}" if not _has_file_prefix(line) else line, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into head and closed early
        return 1


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--target -2,1,0`` would read as an option to argparse: make it ``--target=-2,1,0``."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if (
            arg.startswith("--")
            and "=" not in arg
            and len(nxt) > 1
            and nxt[0] == "-"
            and (nxt[1].isdigit() or nxt[1] == ".")
        ):
            out.append(f"{arg}={nxt}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


def _has_file_prefix(line: str) -> bool:
    """Level problems already start with ``FILE:``; do not prefix them twice."""
    head = line.split(":", 1)[0]
    return head.endswith(".json") or "/" in head


if __name__ == "__main__":
    raise SystemExit(main())
