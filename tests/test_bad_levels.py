"""Hand-written bad levels: each has one mistake and its expected error line.

``bad_levels/expected.json`` maps each file to a substring of the one problem
it must produce (json path included), so the messages users see are pinned.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from engine.errors import LevelError
from engine.level import load_level

HERE = Path(__file__).parent / "bad_levels"
EXPECTED: dict[str, str] = json.loads((HERE / "expected.json").read_text(encoding="utf-8"))
FILES = sorted(p.name for p in HERE.glob("*.json") if p.name != "expected.json")


def test_every_file_is_listed() -> None:
    assert sorted(EXPECTED) == FILES
    assert len(FILES) >= 30


@pytest.mark.parametrize("name", FILES)
def test_bad_level(name: str) -> None:
    path = HERE / name
    with pytest.raises(LevelError) as info:
        load_level(path)
    problems = info.value.problems
    lines = [str(p) for p in problems]
    assert len(problems) == 1, lines  # one mistake -> one problem
    assert lines[0].startswith(f"{path}: "), lines
    assert EXPECTED[name] in lines[0], lines
