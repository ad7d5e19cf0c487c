"""A folder of edited shaders against the shipped ones, frame by frame in one process.

    cp -r shaders /tmp/variant   # then edit /tmp/variant/*.glsl, *.frag, *.vert
    .venv/bin/python bench/ab_shaders.py /tmp/variant --level levels/showcase.json --walk
    .venv/bin/python bench/ab_shaders.py /tmp/variant --mirrors 8 --moving --sway \\
        --update budget --budget-ms 2.2

What a piece of a shader costs on this renderer is easiest to learn by taking it
out: this builds two GL backends on one context, one from ``shaders/`` and one
from the folder given, runs the same scene in each (a level, or the bench room
at each ``--mirrors`` count) and alternates their frames (ABBA), so both see the
same machine load: the ratio of their medians is good to 2-4 % where separate
processes, minutes apart, differ by 10-20 % on this machine. Each ``--runs`` is a
new pair of backends and engines, made in turns first (the one made first ran
2-3 % slower) and running first in turns in each pair of frames (the first ran
up to 5-9 % faster), and the summary is the mean over the runs: keep ``--runs`` even.
It also prints how far the variant's last frame is from the shipped one's (max
difference and pixels more than 8 levels off): a change that promises the same
picture must show 0. The shipped folder against itself gives the noise floor:

    .venv/bin/python bench/ab_shaders.py shaders --level levels/showcase.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from engine.bench.ab import add_scene_arguments, run_pairs  # noqa: E402
from engine.errors import FunhouseError  # noqa: E402
from engine.gl.backend import GLBackend  # noqa: E402
from engine.gl.context import headless_context  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variant", type=Path, help="a folder of shader files (a copy of shaders/)")
    add_scene_arguments(parser)
    args = parser.parse_args(argv)
    if not (args.variant / "scene.frag").is_file():
        parser.error(f"{args.variant} holds no shaders (no scene.frag): copy shaders/ first")
    ctx = headless_context()

    def backends(variant_first: bool) -> tuple[GLBackend, GLBackend]:
        if variant_first:  # (made in this order)
            variant = GLBackend(ctx, shaders=args.variant)
            return GLBackend(ctx), variant
        shipped = GLBackend(ctx)
        return shipped, GLBackend(ctx, shaders=args.variant)

    run_pairs(parser, args, "ab_shaders", ("shipped", "variant"), backends)
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except FunhouseError as exc:  # a broken shader, a level with a typo: one line
        sys.exit(f"ab_shaders: {exc}")
