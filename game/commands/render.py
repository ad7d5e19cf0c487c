"""``funhouse render LEVEL -o OUT.png``: simulate N frames headless, write the last."""

from __future__ import annotations

import argparse
from pathlib import Path

from engine.errors import FunhouseError
from game.commands.common import size, vec3


def register(subs) -> None:
    p = subs.add_parser("render", help="render a level headless to a PNG")
    p.add_argument("level")
    p.add_argument("-o", "--output", required=True, help="PNG file to write")
    p.add_argument("--size", type=size, default=(1280, 720), help="WIDTHxHEIGHT (1280x720)")
    p.add_argument("--frames", type=int, default=1, help="frames simulated at 1/60 s (1)")
    p.add_argument("--eye", type=vec3, help="camera position X,Y,Z (default: the player's eyes)")
    p.add_argument("--target", type=vec3, help="point the camera looks at X,Y,Z")
    p.add_argument("--fov", type=float, default=None, help="vertical field of view, degrees")
    p.add_argument("--method", choices=("default", "naive"), default="default")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.frames < 1:
        raise FunhouseError(f"--frames must be at least 1, got {args.frames}")
    if (args.eye is None) != (args.target is None):
        raise FunhouseError("--eye and --target go together")
    if args.fov is not None and not 1.0 <= args.fov <= 179.0:
        raise FunhouseError(f"--fov must be between 1 and 179 degrees, got {args.fov}")
    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise FunhouseError(f"{out}: the output must be a .png file")
    from game.headless import render_level

    image = render_level(
        args.level, args.size, args.frames, args.eye, args.target, args.fov, args.method
    )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        image.save(out)
    except OSError as exc:
        raise FunhouseError(f"{out}: cannot write: {exc.strerror or exc}") from None
    print(out)
    return 0
