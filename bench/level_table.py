"""The shipped levels against the bench room, from one ``funhouse bench`` run.

    funhouse bench --mirrors 8 --method default --quality medium,high \\
        --level levels/showcase.json --level levels/examples/courtyard.json ... \\
        > docs/bench/levels.jsonl
    python bench/level_table.py docs/bench/levels.jsonl
    python bench/level_table.py docs/bench/levels.jsonl docs/bench/levels_walk.jsonl \
        --plot docs/img/levels.png

Prints a markdown table per file: each level's median frame time at each
quality, and its ratio to the bench room's default time at M = 8 measured in
the same frames (the target of docs/performance.md: at most 1). ``--plot``
draws those ratios as bars, a colour per file (a run standing, one with
``--walk``...), beside the line at 1. Every number comes from the files.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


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


def ratios(rows: list[dict]) -> dict[str, float]:
    """{level (quality): its median over the bench room's at M = 8, same quality}."""
    room = {r["quality"]: r["ms_median"] for r in rows
            if "level" not in r and r["mirrors"] == 8 and r["method"] == "default"}  # fmt: skip
    return {f"{Path(r['level']).stem} ({r['quality'].split(' (')[0]})": r["ms_median"] / room[r["quality"]]
            for r in rows if "level" in r and r["quality"] in room}  # fmt: skip


def plot(runs: dict[str, list[dict]], path: str) -> None:
    """Bars of each level's ratio to the bench room, a colour per run."""
    from engine.bench.plot import check_plotting

    check_plotting()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per_run = {name: ratios(rows) for name, rows in runs.items()}
    levels = sorted({k for r in per_run.values() for k in r})
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(levels) * len(runs) + 1.5), dpi=120)
    height = 0.8 / max(len(runs), 1)
    for i, (name, got) in enumerate(per_run.items()):
        y = np.arange(len(levels)) + i * height
        ax.barh(y, [got.get(k, 0.0) for k in levels], height, label=name)
    ax.axvline(1.0, color="k", lw=1, ls="--", label="the bench room at M = 8")
    ax.set_yticks(np.arange(len(levels)) + height * (len(runs) - 1) / 2, levels)
    ax.invert_yaxis()
    ax.set_xlabel("frame time / the bench room's at M = 8, same run")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str]) -> int:
    files = [a for a in argv if a != "--plot"]
    out = None
    if "--plot" in argv:
        i = argv.index("--plot")
        out = argv[i + 1] if i + 1 < len(argv) else None
        files = argv[:i] + argv[i + 2 :]
    if not files or ("--plot" in argv and not (out and out.endswith(".png"))):
        print(__doc__, file=sys.stderr)
        return 2
    runs = {}
    for f in files:
        rows = load(f)
        walk = any(r.get("walk") for r in rows)
        runs[f"{Path(f).stem} ({'walking' if walk else 'standing'})"] = rows
        print(f"{f}:\n{table(rows)}\n")
    if out is not None:
        plot(runs, out)
        print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
