"""The docs stand alone: every file a doc, docstring or comment names is in the repository.

A reader of a clone has nothing else: a reference to a design folder, a shared drive
or a file of another checkout is a dead end for them.
"""

from __future__ import annotations

import ast
import io
import re
import subprocess
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# a relative path with at least one folder, ending in a file type the project has
PATH = re.compile(
    r"(?<![\w./~-])((?:\.\.?/)?(?:[\w.-]+/)+[\w.-]+\.(?:md|py|jsonl|json|glsl|frag|vert|png|toml))"
    r"(?![\w.])"
)
LINK = re.compile(r"\]\(([^)\s]+)\)")
# what a command shown in the text writes: it need not exist before the command runs
WRITTEN = re.compile(r"(?:>|-o|--output|--plot)\s+(\S+)")
# folders a module's text names paths from (``ecs/world.py`` in engine/)
PACKAGES = (ROOT / "engine", ROOT / "game")
ILLUSTRATIVE = {"levels/bad.json": "docs/levels.md: an example of validate's output"}
OUTSIDE = re.compile(r"design/|contract\.md|shared/|/work/|/home/|~/")


def repo_files() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    return [ROOT / p for p in out if (ROOT / p).is_file() and Path(p).suffix in (".md", ".py")]


def prose(path: Path) -> list[str]:
    """A doc's text, or a module's docstrings and comments."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".md":
        return [text]
    out = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node)
            if doc:
                out.append(doc)
    tokens = tokenize.generate_tokens(io.StringIO(text).readline)
    out += [tok.string for tok in tokens if tok.type == tokenize.COMMENT]
    return out


def exists(name: str, where: Path) -> bool:
    return any((base / name).exists() for base in (ROOT, where, *PACKAGES))


def dangling(path: Path) -> list[str]:
    bad = []
    for text in prose(path):
        bad += [f"names {m.group(0)!r}" for m in OUTSIDE.finditer(text)]
        written = {m.group(1) for m in WRITTEN.finditer(text)}
        for m in PATH.finditer(text):
            name = m.group(1)
            if name not in ILLUSTRATIVE and name not in written and not exists(name, path.parent):
                bad.append(f"names {name}, which is not in the repository")
        if path.suffix == ".md":
            for m in LINK.finditer(text):
                target = m.group(1).split("#")[0]
                if target and "://" not in target and not (path.parent / target).exists():
                    bad.append(f"links to {target}, which is not in the repository")
    return [f"{path.relative_to(ROOT)}: {line}" for line in bad]


def test_no_doc_or_docstring_points_outside_the_repository():
    files = repo_files()
    assert ROOT / "README.md" in files and ROOT / "engine" / "app.py" in files
    problems = [line for path in files if path != Path(__file__) for line in dangling(path)]
    assert problems == []


@pytest.mark.parametrize(
    "text",
    [
        "The contract is `design/contract.md`.",
        "See [the room](../design/bench-room.md).",
        "Measured on `docs/nowhere.md`.",
    ],
)
def test_the_check_catches_a_reference_outside(tmp_path, text):
    doc = ROOT / "docs" / f".probe-{tmp_path.name}.md"
    doc.write_text(text)
    try:
        assert dangling(doc)
    finally:
        doc.unlink()


def test_the_conventions_and_the_bench_room_are_written_down():
    conventions = (ROOT / "docs" / "conventions.md").read_text()
    for needed in ("+Y up", "Yaw 0 looks toward **-Z**", "Unknown keys are errors", "exit 1"):
        assert needed in conventions
    room = (ROOT / "docs" / "bench-room.md").read_text()
    assert "8746 triangles in 73 objects" in room and "(0, 1.7, 5)" in room
    from engine.bench import room as built

    for i in range(len(built.MIRRORS)):
        centre, _, size = built.mirror_placement(i)
        x, y, z = (f"{float(v):.3g}" for v in centre)
        assert f"| {i} | ({x}, {y}, {z}) |" in room
    assert size == (2.0, 3.0) and "each 2 x 3 m" in room
