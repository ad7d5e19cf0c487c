"""Turn ``funhouse bench`` JSON lines into the tables of docs/performance.md.

    funhouse bench --plot docs/img/bench_always.png > always.jsonl
    funhouse bench --update auto --plot docs/img/bench_auto.png > auto.jsonl
    funhouse bench --cpu > cpu.jsonl; funhouse bench --cpu --sway >> cpu.jsonl
    funhouse bench --sway --mirrors 0,2,8 > sway.jsonl         (optional)
    python bench/perf_table.py always.jsonl auto.jsonl cpu.jsonl [sway.jsonl]

Prints markdown: one table per file, then each target of issue 4 with the
measured figure and whether it is met. Every number comes from the files.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def load(path: str) -> list[dict]:
    return [
        json.loads(line) for line in Path(path).read_text().splitlines() if line.startswith("{")
    ]


def table(rows: list[dict]) -> str:
    gl = [r for r in rows if r.get("renderer") != "null"]
    if not gl:
        return ""
    naive = {r["mirrors"]: r["ms_median"] for r in gl if r["method"] == "naive"}
    out = [
        "| method | M | ms median | p10 | p90 | scene passes | draw calls | faces | "
        "Python ms | default / naive |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in gl:
        ratio = ""
        if r["method"] == "default" and r["mirrors"] in naive:
            ratio = f"{r['ms_median'] / naive[r['mirrors']]:.2f}"
        out.append(
            f"| {r['method']} | {r['mirrors']} | {r['ms_median']:.1f} | {r['ms_p10']:.1f} | "
            f"{r['ms_p90']:.1f} | {r['scene_passes']} | {r['draw_calls']} | {r['faces']} | "
            f"{r['cpu_ms_median']:.2f} | {ratio} |"
        )
    return "\n".join(out)


def ms(rows: list[dict], method: str, mirrors: int) -> float | None:
    for r in rows:
        if (
            r.get("method") == method
            and r.get("mirrors") == mirrors
            and r.get("renderer") != "null"
        ):
            return r["ms_median"]
    return None


def targets(always: list[dict], auto: list[dict], cpu: list[dict]) -> str:
    lines = ["| target | measured | met |", "|---|---|---|"]

    def add(name: str, value: float | None, limit: float, fmt: str = "{:.2f}") -> None:
        if value is None:
            lines.append(f"| {name} | not measured | - |")
        else:
            lines.append(f"| {name} | {fmt.format(value)} | {'yes' if value <= limit else 'no'} |")

    for m, limit in ((8, 0.5), (2, 0.6)):
        d, n = ms(always, "default", m), ms(always, "naive", m)
        add(f"always: default / naive at M={m} <= {limit}", d / n if d and n else None, limit)
    t0, t8 = ms(always, "default", 0), ms(always, "default", 8)
    add(
        "always: (t(8) - t(0)) / 8 <= 1.5 ms",
        (t8 - t0) / 8 if t0 is not None and t8 is not None else None,
        1.5,
        "{:.2f} ms",
    )
    a0, a8 = ms(auto, "default", 0), ms(auto, "default", 8)
    add("auto, nothing moving: t(8) / t(0) <= 1.2", a8 / a0 if a0 and a8 else None, 1.2)

    def cpu_ms(sway: bool) -> float | None:
        c = [
            r for r in cpu
            if r.get("renderer") == "null" and r.get("method") == "default"
            and bool(r.get("sway")) == sway
        ]  # fmt: skip
        return c[0]["cpu_ms_median"] if c else None

    add("Python CPU a frame (null backend, 1000 objects, 8 mirrors) <= 1 ms", cpu_ms(False), 1.0,
        "{:.2f} ms")  # fmt: skip
    swayed = cpu_ms(True)
    if swayed is not None:
        lines.append(
            f"| the same with the camera turning every frame (`--sway`) | {swayed:.2f} ms | "
            "reported |"
        )
    mem = [r for r in always if r.get("method") == "default" and r.get("gpu_memory_per_mirror")]
    if mem:
        r = mem[-1]
        lines.append(
            f"| GPU memory per mirror (M={r['mirrors']}, {r['cube']} px faces) | "
            f"{r['gpu_memory_per_mirror'] / 2**20:.1f} MiB | reported |"
        )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    always, auto, cpu = (load(p) for p in argv[:3])
    print("### --update always\n")
    print(table(always))
    print("\n### --update auto\n")
    print(table(auto))
    if len(argv) == 4:
        print("\n### --update always --sway (the camera turns every frame)\n")
        print(table(load(argv[3])))
    print("\n### Targets\n")
    print(targets(always, auto, cpu))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
