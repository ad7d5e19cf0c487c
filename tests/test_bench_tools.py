"""The bench's one-process comparison tools (bench/ab_shaders.py, bench/ab_planner.py,
bench/frame_sections.py)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

from engine.paths import levels_dir, shaders_dir

ROOT = Path(__file__).resolve().parent.parent
LEVEL = str(levels_dir() / "examples" / "one_mirror.json")
TINY = ["--frames", "2", "--warmup", "1", "--size", "64x36", "--runs", "2"]


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "bench" / script), *args],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )  # fmt: skip


def _variant(tmp_path: Path, old: str, new: str) -> Path:
    folder = tmp_path / "variant"
    shutil.copytree(shaders_dir(), folder)
    frag = folder / "scene.frag"
    text = frag.read_text()
    assert old in text
    frag.write_text(text.replace(old, new, 1))
    return folder


def test_a_variant_that_draws_otherwise_shows_in_the_picture_difference(tmp_path, gl_context):
    green = _variant(tmp_path, "void main() {", "void main() {\n    f_color = vec4(0, 1, 0, 1);\n    return;")
    out = _run("ab_shaders.py", str(green), "--level", LEVEL, *TINY)
    assert out.returncode == 0, out.stderr
    runs = re.findall(r"max diff (\d+) \((\d+) pixels > 8\)", out.stdout)
    assert len(runs) == 2 and all(int(d) > 8 and int(n) > 0 for d, n in runs)
    assert re.search(r"over 2 runs: mean \d\.\d{3} \(", out.stdout)
    same = _run("ab_shaders.py", str(shaders_dir()), "--level", LEVEL, *TINY)
    assert same.returncode == 0 and same.stdout.count("max diff 0 (0 pixels > 8)") == 2


def test_a_broken_variant_is_one_line_naming_its_file_and_line(tmp_path, gl_context):
    broken = _variant(tmp_path, "void main() {", "void main() {\n    oops;")
    out = _run("ab_shaders.py", str(broken), "--level", LEVEL, *TINY)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert re.fullmatch(rf"ab_shaders: {re.escape(str(broken))}/scene\.frag:\d+: error: .*oops.*\n",
                        out.stderr), out.stderr  # fmt: skip


def test_frame_sections_times_the_frames_steps_and_names_a_missing_level(tmp_path, gl_context):
    out = _run("frame_sections.py", "--level", LEVEL, "--frames", "3", "--warmup", "1",
               "--size", "64x36")  # fmt: skip
    assert out.returncode == 0, out.stderr
    rows = dict(re.findall(r"^  (\S+)\s+(\d+\.\d+) ms$", out.stdout, re.M))
    assert {"RenderSystem.render_frame", "Planner.plan", "GLBackend.read_frame"} <= set(rows)
    frame = float(re.search(r"frame (\d+\.\d+) ms", out.stdout).group(1))
    assert 0 < float(rows["RenderSystem.render_frame"]) <= frame
    missing = _run("frame_sections.py", "--level", str(tmp_path / "nope.json"), "--frames", "1")
    assert missing.returncode == 1 and missing.stderr.startswith("frame_sections: ")
    assert "nope.json" in missing.stderr and "Traceback" not in missing.stderr


def test_ab_planner_compares_every_frame_and_names_a_bad_switch(tmp_path, gl_context):
    # The moving camera's held windows against exact ones: the same pictures on
    # every frame of a walk (the tool's promise to whoever measures a saving).
    out = _run("ab_planner.py", "window_hold=0", "--level", LEVEL, "--walk", *TINY)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("max diff 0 (0 pixels > 8) over every frame") == 2, out.stdout
    assert re.search(r"window_hold=0\.0 / shipped over 2 runs: mean \d\.\d{3} \(", out.stdout)
    bad = _run("ab_planner.py", "window_hold=far", "--level", LEVEL, *TINY)
    assert bad.returncode == 2 and "window_hold is a number, not 'far'" in bad.stderr
    unknown = _run("ab_planner.py", "speed=2", "--level", LEVEL, *TINY)
    assert unknown.returncode == 2 and "'speed=2': give NAME=VALUE" in unknown.stderr
    missing = _run("ab_planner.py", "keep_parts=0", "--level", str(tmp_path / "nope.json"), *TINY)
    assert missing.returncode == 1 and missing.stderr.startswith("ab_planner: ")
    assert "nope.json" in missing.stderr and "Traceback" not in missing.stderr


def test_ab_planner_switches_a_level_wide_setting_on_one_side_only(gl_context):
    # capture_budget_ms: an Environment number, set in the switched side's world.
    # The same budget on both sides gives the same pictures; room for every face
    # on one side renders faces the other still lacks (the boxes move).
    room = ["--mirrors", "2", "--moving", "--update", "budget", "--budget-ms", "0.5", *TINY[:-2]]
    same = _run("ab_planner.py", "capture_budget_ms=0.5", *room, "--runs", "1")
    assert same.returncode == 0, same.stderr
    assert "max diff 0 (0 pixels > 8) over every frame" in same.stdout, same.stdout
    more = _run("ab_planner.py", "capture_budget_ms=100", *room, "--runs", "1")
    assert more.returncode == 0, more.stderr
    diff = re.search(r"capture_budget_ms=100\.0 / shipped \d\.\d{3}, max diff (\d+)", more.stdout)
    assert diff and int(diff.group(1)) > 8, more.stdout
    bad = _run("ab_planner.py", "capture_budget_ms=lots", *room)
    assert bad.returncode == 2 and "capture_budget_ms is a number, not 'lots'" in bad.stderr
