"""A GL backend switch on and off, frame by frame in one process (docs/performance.md).

    .venv/bin/python bench/ab_backend.py vertex_lit --mirrors 0,1,2,8
    .venv/bin/python bench/ab_backend.py one_view --level levels/showcase.json
    .venv/bin/python bench/ab_backend.py point_textures --level levels/showcase.json

Some of the GL backend's savings are attributes that can be turned off to compare
(``GLBackend.room_fill``; its ``scene_programs``' ``vertex_lit``, ``one_view`` and
``matte``). This runs the bench room (or a level) with one on and off in alternate frames of one backend, so both see the same
machine load, and prints the median frame time of each, their ratio and how far the
last two pictures differ (an optimisation that promises the same image must show
``max diff 0``). ``point_textures`` is not a backend attribute: on, the level's
textures are sampled at the nearest texel of the nearest mip level, the cheapest
there is, so "off / on" is what the quality preset's filtering costs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import moderngl
import numpy as np

from engine.bench.runner import BenchOptions, _new_level_run, _new_run
from engine.gl.backend import GLBackend


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("switch", help="a boolean GLBackend attribute, e.g. vertex_lit")
    parser.add_argument("--mirrors", default="0,2,8", help="bench room mirror counts (0,2,8)")
    parser.add_argument("--level", action="append", default=[], help="a level file (repeatable)")
    parser.add_argument("--frames", type=int, default=60, help="timed frames of each (60)")
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--size", default="1280x720")
    args = parser.parse_args(argv)
    w, h = (int(v) for v in args.size.split("x"))
    backend = GLBackend()
    point = args.switch == "point_textures"
    # a switch of the backend's or of its scene programs' (engine/gl/scene_programs.py)
    owner = next((o for o in (backend, backend.scene_programs)
                  if isinstance(getattr(o, args.switch, None), bool)), None)  # fmt: skip
    if not point and owner is None:
        parser.error(f"GLBackend has no boolean switch {args.switch!r}")
    opts = BenchOptions(size=(w, h))
    configs = [m for m in args.mirrors.split(",") if m] if not args.level else []
    for config in configs + args.level:
        if config in args.level:
            run = _new_level_run(config, "default", opts, backend)
        else:
            run = _new_run("default", int(config), opts, backend)
        times: dict[bool, list[float]] = {True: [], False: []}
        shots: dict[bool, np.ndarray] = {}
        for i in range(args.warmup + args.frames):
            for on in (True, False) if i % 2 == 0 else (False, True):
                textures = backend.images.textures
                if point and textures is not None:
                    textures.filter = (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
                    if not on:
                        backend.images.filter(backend.quality)
                elif not point:
                    setattr(owner, args.switch, on)
                run.engine.world.activate()
                t0 = time.perf_counter()
                run.engine.step()
                shots[on] = np.array(backend.read_frame())
                if i >= args.warmup:
                    times[on].append((time.perf_counter() - t0) * 1e3)
        on_ms, off_ms = (statistics.median(times[v]) for v in (True, False))
        diff = np.abs(shots[True].astype(int) - shots[False].astype(int)).max(axis=-1)
        name = config if config in args.level else f"bench room M = {config}"
        print(f"{name}: on {on_ms:.2f} ms, off {off_ms:.2f} ms, on / off {on_ms / off_ms:.3f}, "
              f"max diff {diff.max()} ({int((diff > 0).sum())} pixels)", flush=True)  # fmt: skip
        run.engine.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
