"""bench/perf_table.py: the tables of docs/performance.md come from the JSON lines."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("perf_table", ROOT / "bench" / "perf_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _line(method, mirrors, ms, **extra):
    return {"method": method, "mirrors": mirrors, "ms_median": ms, "ms_p10": ms - 1,
            "ms_p90": ms + 1, "scene_passes": 1, "draw_calls": 1, "faces": 0,
            "cpu_ms_median": 0.5, "renderer": "llvmpipe", **extra}  # fmt: skip


def _write(path, rows):
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return str(path)


def test_targets_are_computed_from_the_lines(tmp_path, capsys):
    always = [_line("naive", 0, 20), _line("default", 0, 20), _line("naive", 2, 40),
              _line("default", 2, 25), _line("naive", 8, 100), _line("default", 8, 44,
              gpu_memory_per_mirror=6 * 2**20, cube=256)]  # fmt: skip
    auto = [_line("naive", 0, 20), _line("default", 0, 20), _line("default", 8, 25)]
    cpu = [
        {"method": "default", "renderer": "null", "cpu_ms_median": 0.8, "sway": False},
        {"method": "default", "renderer": "null", "cpu_ms_median": 7.5, "sway": True},
    ]
    files = [_write(tmp_path / n, r) for n, r in (("a", always), ("b", auto), ("c", cpu))]
    assert _tool().main(files) == 0
    out = capsys.readouterr().out
    assert "| always: default / naive at M=8 <= 0.5 | 0.44 | yes |" in out
    assert "| always: default / naive at M=2 <= 0.6 | 0.62 | no |" in out
    assert "| always: (t(8) - t(0)) / 8 <= 1.5 ms | 3.00 ms | no |" in out
    assert "| auto, nothing moving: t(8) / t(0) <= 1.2 | 1.25 | no |" in out
    assert "8 mirrors) <= 1 ms | 0.80 ms | yes |" in out
    assert "(`--sway`) | 7.50 ms | reported |" in out
    assert "| 6.0 MiB | reported |" in out
    assert "| default | 2 | 25.0 |" in out and "| 0.62 |" in out
