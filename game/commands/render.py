"""``funhouse render LEVEL -o OUT.png``: simulate N frames headless, write the last."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from engine.errors import FunhouseError
from engine.render.quality import CHOICES as QUALITY_CHOICES
from engine.text import shown
from game.commands.common import size, vec3


def register(subs) -> None:
    p = subs.add_parser("render", help="render a level headless to a PNG")
    p.add_argument("level")
    p.add_argument("-o", "--output", required=True, help="PNG file to write")
    p.add_argument("--size", type=size, default=(1280, 720), help="WIDTHxHEIGHT (1280x720)")
    p.add_argument("--frames", type=int, default=None,
                   help="frames simulated at 1/60 s (default 1; 10 when the level has "
                   "recursive mirrors: each frame adds one bounce, so nested mirrors fill in; "
                   "60 when mirrors are on the capture budget, which renders a few cube faces "
                   "a frame)")  # fmt: skip
    p.add_argument("--eye", type=vec3, help="camera position X,Y,Z (default: the player's eyes)")
    p.add_argument("--target", type=vec3, help="point the camera looks at X,Y,Z")
    p.add_argument("--fov", type=float, default=None, help="vertical field of view, degrees")
    p.add_argument("--method", choices=("default", "naive"), default="default")
    p.add_argument("--quality", choices=QUALITY_CHOICES, default="auto",
                   help="texture filtering and cube sizes (auto: high on a GPU, medium on a "
                   "software renderer)")  # fmt: skip
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.frames is not None and args.frames < 1:
        raise FunhouseError(f"--frames must be at least 1, got {args.frames}")
    if (args.eye is None) != (args.target is None):
        raise FunhouseError("--eye and --target go together")
    if args.fov is not None and not 1.0 <= args.fov <= 179.0:
        raise FunhouseError(f"--fov must be between 1 and 179 degrees, got {args.fov}")
    if args.eye is not None and not _distinct(args.eye, args.target):
        raise FunhouseError("--eye and --target are the same point: the camera would look nowhere")
    out = Path(args.output)
    name = shown(str(out))
    if out.suffix.lower() != ".png":
        raise FunhouseError(f"{name}: the output must be a .png file")
    if not out.parent.is_dir():  # a typo in a folder name must not create folders
        raise FunhouseError(f"{name}: no folder {shown(str(out.parent))} to write into")
    from game.headless import render_level

    image = render_level(
        args.level, args.size, args.frames, args.eye, args.target, args.fov, args.method,
        args.quality,
    )
    try:
        image.save(out)
    except OSError as exc:
        raise FunhouseError(f"{name}: cannot write: {exc.strerror or exc}") from None
    print(shown(str(out), None))
    return 0


def _distinct(eye: tuple[float, float, float], target: tuple[float, float, float]) -> bool:
    """Whether the camera has a direction (float32 must tell the points apart)."""
    a, b = np.array(eye, np.float32), np.array(target, np.float32)
    return bool(np.linalg.norm(b - a) > 1e-6 * max(1.0, float(np.abs(a).max())))
