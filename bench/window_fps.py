"""A level in the real window: frames a second with the HUD shown and hidden.

    .venv/bin/python bench/window_fps.py --frames 120

What the player meets first is the window, not the bench's read-back: this runs
the game's own frame (``GameWindow.frame``: simulation steps, the render, the
frame and the HUD drawn onto the window) and the buffer flip, ``--frames`` of
each after a warm-up, with the HUD on, then off, and prints the median
milliseconds of the frame, of the flip and of both, and frames a second. It
needs a display: without ``DISPLAY`` it starts a private Xvfb (as the window
tests do), so it runs on a machine without a screen too.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import time
from collections.abc import Iterator
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from engine.bench.progress import Progress  # noqa: E402
from engine.errors import DisplayUnavailableError, FunhouseError  # noqa: E402
from engine.level.loader import load_level  # noqa: E402
from engine.paths import levels_dir  # noqa: E402
from engine.platform.xvfb import start_xvfb  # noqa: E402

WARMUP = 20


@contextlib.contextmanager
def display() -> Iterator[None]:
    """The current display, or a private Xvfb for as long as the run lasts."""
    if os.environ.get("DISPLAY"):
        yield
        return
    try:
        server, name = start_xvfb("1400x900x24")
    except DisplayUnavailableError as exc:
        sys.exit(f"window_fps: no DISPLAY, and {exc}")
    os.environ["DISPLAY"] = name
    try:
        yield
    finally:
        server.terminate()
        server.wait(10)


def timed(window, frames: int, bar: Progress) -> dict[str, float]:
    """Median ms of the frame, the flip and both, over ``frames`` after the warm-up."""
    frame_ms, flip_ms, total_ms = [], [], []
    last = time.perf_counter()
    for i in range(WARMUP + frames):
        t0 = time.perf_counter()
        window.window.dispatch_events()
        dt, last = t0 - last, t0
        shown = window.frame(dt)
        t1 = time.perf_counter()
        if shown:
            window.window.flip()
        t2 = time.perf_counter()
        bar.step()
        if i >= WARMUP:
            frame_ms.append((t1 - t0) * 1e3)
            flip_ms.append((t2 - t1) * 1e3)
            total_ms.append((t2 - t0) * 1e3)
    med = statistics.median
    return {"frame_ms": med(frame_ms), "flip_ms": med(flip_ms), "ms": med(total_ms),
            "fps": 1e3 / med(total_ms)}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", default=str(levels_dir() / "showcase.json"))
    parser.add_argument("--frames", type=int, default=120, help="timed frames of each (120)")
    parser.add_argument("--size", default="1280x720")
    args = parser.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    try:
        loaded = load_level(args.level)
    except FunhouseError as exc:  # a level with a typo, a missing file: one line
        sys.exit(f"window_fps: {exc}")
    with display():
        from engine.platform.window import GameWindow
        from game.editor import GameKeys

        window = GameWindow(loaded, size, GameKeys, capture_mouse=False)  # type: ignore[arg-type]
        try:
            with Progress(2 * (WARMUP + args.frames), "window") as bar:
                rows = []
                for hud in (True, False):
                    window.hud_visible = hud
                    rows.append((hud, timed(window, args.frames, bar)))
        finally:
            window.close()
    print(f"{args.level} at {args.size}, {window.backend.quality.label}:")
    for hud, r in rows:
        print(f"  HUD {'on ' if hud else 'off'}: frame {r['frame_ms']:.1f} ms + flip "
              f"{r['flip_ms']:.1f} ms = {r['ms']:.1f} ms, {r['fps']:.1f} frames a second")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
