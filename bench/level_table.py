"""The shipped levels against the bench room, from one ``funhouse bench`` run.

    funhouse bench --mirrors 8 --method default --quality medium,high \\
        --level levels/showcase.json --level levels/examples/courtyard.json ... \\
        > docs/bench/levels.jsonl
    python bench/level_table.py docs/bench/levels.jsonl

Prints a markdown table: each level's median frame time at each quality, and
its ratio to the bench room's default time at M = 8 measured in the same
frames (the target of docs/performance.md: at most 1). Every number comes
from the file.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def load(path: str) -> list[dict]:
    lines = Path(path).read_text().splitlines()
    return [json.loads(line) for line in lines if line.startswith("{")]


def table(rows: list[dict]) -> str:
    room = {r["quality"]: r["ms_median"] for r in rows
            if "level" not in r and r["mirrors"] == 8 and r["method"] == "default"}  # fmt: skip
    out = [
        "| level | mirrors | quality | ms median | p10 | p90 | / bench room M=8 | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for q, ms in room.items():
        out.append(f"| bench room (reference) | 8 | {q} | {ms:.1f} | | | 1.00 | |")
    for r in (r for r in rows if "level" in r):
        ref = room.get(r["quality"])
        ratio = f"{r['ms_median'] / ref:.2f}" if ref else ""
        met = ("yes" if r["ms_median"] <= ref else "no") if ref else ""
        out.append(
            f"| {r['level']} | {r['mirrors']} | {r['quality']} | {r['ms_median']:.1f} | "
            f"{r['ms_p10']:.1f} | {r['ms_p90']:.1f} | {ratio} | {met} |"
        )
    return "\n".join(out)


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    print(table(load(argv[0])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
