"""Mutation testing of one engine package at a time (mutmut; docs/testing.md).

    .venv/bin/python tools/mutate.py systems          # engine/systems, its tests
    .venv/bin/python tools/mutate.py render --jobs 2  # engine/render
    .venv/bin/python tools/mutate.py level --only 'engine.level.save*'
    .venv/bin/python tools/mutate.py level --only NAME NAME...  # re-run some mutants

Runs in a scratch copy of the clone (``/tmp/funhouse-mutate/PACKAGE`` unless
``--workdir``), so the tree is never touched and two packages never share
mutmut's state. The copy's ``[tool.mutmut]`` is pointed at the package and
at the tests that exercise it, without GL, window or slow tests: each mutant
runs only the tests that cover the mutated function, and those run in
seconds, so a package takes minutes on 2 cores, not hours. Prints mutmut's
survivors and one line ``PACKAGE: K killed, S survived, N no tests, T timeout
(X % survivors)``; ``mutmut show NAME`` in the work folder shows a mutant.
Not run in CI: too slow for every push.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

# Tests per package: those that exercise it on the null backend. GL and window
# tests are left out (a forked worker cannot share the EGL context; they are slow):
# a test that renders unmarked hangs its mutant in llvmpipe's threads, which the
# fork left behind, and the mutant is reported as a timeout.
TESTS: dict[str, list[str]] = {
    "systems": ["test_systems.py", "test_render_system.py", "test_controls.py", "test_budget.py",
                "test_main_camera.py", "test_frame_scene.py", "test_over_time.py", "test_room_fill.py"],
    "render": ["test_render_system.py", "test_planar_windows.py", "test_bench.py", "test_budget.py", "test_cones.py",
               "test_face_windows.py",
               "test_graph.py", "test_quality.py", "test_clusters.py", "test_parallax_windows.py",
               "test_depth_march.py", "test_gpu_memory.py", "test_systems.py", "test_null_backend.py",
               "test_curved_mirrors.py", "test_frame_scene.py", "test_main_camera.py", "test_controls.py",
               "test_memo.py", "test_over_time.py", "test_tables.py", "test_visibility.py",
               "test_pools.py", "test_cluster_cache.py", "test_cone_sizes.py", "test_planner_passes.py"],
    "level": ["test_level.py", "test_bad_levels.py", "test_editor.py", "test_shipped_levels.py",
              "test_hotreload.py", "test_budget.py", "test_room_fill.py"],
    "assets": ["test_assets.py", "test_clusters.py", "test_level.py"],
}  # fmt: skip
SKIP_MARKERS = "not gl and not window and not slow"
COPIED = ["engine", "game", "tests", "shaders", "assets", "levels", "examples", "bench",
          "tools", "pyproject.toml", "README.md", "CONTRIBUTING.md", "docs"]  # fmt: skip


def _toml_list(items: list[str]) -> str:
    return "[" + ", ".join(f'"{i}"' for i in items) + "]"


def configure(pyproject: str, package: str) -> str:
    """``pyproject`` with its ``[tool.mutmut]`` table aimed at one package."""
    section = "\n".join([
        "[tool.mutmut]",
        'source_paths = ["engine"]',
        f'only_mutate = ["engine/{package}/*"]',
        f"also_copy = {_toml_list(['game', 'tests', 'shaders', 'assets', 'levels', 'examples', 'bench', 'docs'])}",
        f"pytest_add_cli_args_test_selection = {_toml_list(['tests/' + t for t in TESTS[package]])}",
        f'pytest_add_cli_args = ["-m", "{SKIP_MARKERS}", "-p", "no:cacheprovider", "-x"]',
        # a mutant's wall limit is (its tests' durations + constant) x multiplier; the
        # durations leave out the forked worker's collection: 5 s of headroom, not 1
        "timeout_multiplier = 5.0",
        "timeout_constant = 5.0",
    ])  # fmt: skip
    body = re.sub(r"\n\[tool\.mutmut\]\n(?:(?!\n\[).)*", "", pyproject, flags=re.S)
    return body.rstrip() + "\n\n" + section + "\n"


def summary(results: str) -> dict[str, int]:
    """Counts of ``mutmut results --all true`` lines (``name: status``) by status."""
    counts: dict[str, int] = {}
    for line in results.splitlines():
        if ":" in line:
            status = line.rsplit(":", 1)[1].strip()
            counts[status] = counts.get(status, 0) + 1
    return counts


def _link_or_copy(src: str, dst: str) -> str:
    """``shutil.copy2``, except that a symbolic link is copied as the link."""
    if os.path.islink(src):
        if os.path.lexists(dst):
            os.unlink(dst)
        os.symlink(os.readlink(src), dst)
        return dst
    return str(shutil.copy2(src, dst))


def mutmut() -> None:
    """mutmut's command line, copying the tests into its ``mutants/`` folder with their
    symbolic links kept as links (the bad-level fixtures hold a sky face that leaves
    the level's folder; copied as a file, it is not refused)."""
    from mutmut.__main__ import cli

    tree = shutil.copytree

    def copytree(
        src: Any, dst: Any, symlinks: bool = False, ignore: Any = None, *args: Any, **kw: Any
    ) -> Any:
        kw.pop("copy_function", None)
        return tree(src, dst, symlinks, ignore, _link_or_copy, *args[1:], **kw)

    shutil.copytree = copytree
    sys.exit(cli())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("package", choices=sorted(TESTS))
    parser.add_argument("--jobs", type=int, default=2, help="parallel mutants (default 2)")
    parser.add_argument("--only", nargs="+", default=None,
                        help="mutant names or globs, e.g. 'engine.level.save*'")  # fmt: skip
    parser.add_argument("--workdir", type=Path, default=None)
    parser.add_argument("--keep", action="store_true", help="reuse the work folder's results")
    args = parser.parse_args(argv)
    work = args.workdir or Path("/tmp/funhouse-mutate") / args.package
    if work.exists() and not args.keep:
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, work / name, dirs_exist_ok=True, copy_function=_link_or_copy,
                            ignore=shutil.ignore_patterns("__pycache__", "_failures", "*.pyc"))  # fmt: skip
        elif src.exists():
            shutil.copy2(src, work / name)
    py = work / "pyproject.toml"
    py.write_text(configure(py.read_text(encoding="utf-8"), args.package), encoding="utf-8")
    mutmut = str(Path(sys.executable).with_name("mutmut"))
    keep_links = f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import mutate; mutate.mutmut()"
    run = [sys.executable, "-c", keep_links, "run", "--max-children", str(args.jobs)]
    if args.only:
        run.extend(args.only)
    code = subprocess.call(run, cwd=work)
    results = subprocess.run([mutmut, "results", "--all", "true"], cwd=work,
                             capture_output=True, text=True).stdout  # fmt: skip
    counts = summary(results)
    for line in results.splitlines():
        if line.rstrip().endswith(("survived", "no tests")):
            print(line.strip())
    killed, survived = counts.get("killed", 0), counts.get("survived", 0)
    untested, timeout = counts.get("no tests", 0), counts.get("timeout", 0)
    total = max(killed + survived + untested + timeout, 1)
    print(f"{args.package}: {killed} killed, {survived} survived, {untested} no tests, "
          f"{timeout} timeout ({100 * (survived + untested) / total:.1f} % survivors); "
          f"work folder {work}")  # fmt: skip
    return code


if __name__ == "__main__":
    sys.exit(main())
