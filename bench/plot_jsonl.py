"""Plot ``funhouse bench`` JSON lines from several runs in one figure.

    python bench/plot_jsonl.py -o docs/img/bench_scale.png docs/bench/scale_always.jsonl \\
        docs/bench/scale_budget.jsonl

Lines are told apart by whatever differs between the rows (method, update,
parallax, quality), as ``funhouse bench --plot`` does for one run.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from engine.bench.plot import plot_results


def main(argv: list[str]) -> int:
    if len(argv) < 3 or argv[0] not in ("-o", "--output"):
        print(__doc__, file=sys.stderr)
        return 2
    out, files = argv[1], argv[2:]
    rows = [json.loads(line) for f in files for line in Path(f).read_text().splitlines()
            if line.startswith("{")]  # fmt: skip
    plot_results(rows, out)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
