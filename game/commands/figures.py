"""``funhouse figures -o DIR``: render the report's figures (levels/figures/) headless."""

from __future__ import annotations

import argparse

from engine.errors import FunhouseError
from game.commands.common import size


def register(subs) -> None:
    p = subs.add_parser("figures", help="render the report's figures to PNGs")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for the PNGs")
    p.add_argument("--size", type=size, default=(960, 540), help="WIDTHxHEIGHT (960x540)")
    p.add_argument(
        "--frames", type=int, default=10, help="frames simulated per figure (10; recursive "
        "mirrors gain one bounce per frame)",
    )  # fmt: skip
    p.add_argument("--only", metavar="NAME", action="append", help="render only this figure")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from game.figures import FIGURES, render_all

    if args.frames < 1:
        raise FunhouseError(f"--frames must be at least 1, got {args.frames}")
    known = {f.name for f in FIGURES}
    for name in args.only or []:
        if name not in known:
            raise FunhouseError(f"unknown figure {name!r} (known: {', '.join(sorted(known))})")
    try:
        render_all(args.output, args.size, args.frames, args.only, log=print)
    except OSError as exc:
        raise FunhouseError(f"{args.output}: cannot write: {exc.strerror or exc}") from None
    return 0
