"""Every shell command the README and the docs show works when pasted after the set-up.

The two set-up commands of the README make ``.venv`` and install ``funhouse`` in it, and
never put it on ``PATH``: so a command in a doc must name ``.venv/bin/funhouse`` (or
``.venv/bin/python``). Each command safe to run headless is run here, with what it writes
sent to a temporary folder and its sizes and frame counts made tiny.

Which commands are skipped, by rule:
- the set-up lines (``python3 -m venv ...``) and the test command: this *is* that run;
- ``play`` (``.venv/bin/funhouse`` alone too) and an example without ``--headless``: a
  window, played by a person;
- scripts under ``LONG``: they measure for minutes and have no tiny mode.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
SHELL = ("sh", "bash", "shell", "console")
COMMAND_WORDS = ("funhouse", "python", "python3", "pip", ".venv/")
LONG = {"bench/accuracy.py": "the accuracy sweep: minutes of renders at up to 2048 px faces",
        "tools/mutate.py": "mutation testing: tens of minutes per package"}
OUTPUTS = ("-o", "--output", "--plot", "--docs", "--headless")
TINY = {"--size": "64x36", "--frames": "2", "--warmup": "1", "--cube": "16"}
SETUP = "python3 -m venv .venv"


def shell_commands() -> list[tuple[str, str]]:
    """(doc, command) for every line of every shell block (a block tagged sh, or an
    untagged one whose lines all start with a command)."""
    out = []
    for doc in DOCS:
        if not doc.exists():
            continue
        for tag, body in FENCE.findall(doc.read_text(encoding="utf-8")):
            lines = [ln.strip() for ln in body.replace("\\\n", " ").splitlines()]
            lines = [ln for ln in lines if ln and not ln.startswith("#")]
            if tag in SHELL or (not tag and lines and all(ln.startswith(COMMAND_WORDS) for ln in lines)):
                out += [(doc.name, ln) for ln in lines]
    return out


def inline_commands() -> list[tuple[str, str]]:
    """Inline ``funhouse ...`` spans with arguments and no placeholder (no CAPS word, no
    ``[``, no ``...``): a command to paste, not a synopsis or the command's name."""
    out = []
    for doc in DOCS:
        if not doc.exists():
            continue
        for span in re.findall(r"`([^`\n]+)`", doc.read_text(encoding="utf-8")):
            words = span.split()
            if not words or Path(words[0]).name != "funhouse" or len(words) < 3:
                continue
            if "[" in span or "..." in span or any(re.fullmatch(r"[A-Z][A-Z_.,]+", w) for w in words):
                continue
            out.append((doc.name, span))
    return out


COMMANDS = shell_commands()


def test_every_command_names_the_venv():
    commands = COMMANDS + inline_commands()
    assert len(COMMANDS) >= 5  # the README's and the docs' blocks were found
    bare = [f"{doc}: {cmd}" for doc, cmd in commands
            if not (cmd.startswith(".venv/bin/") or cmd.startswith(SETUP))]  # fmt: skip
    assert bare == []


def skip_reason(argv: list[str]) -> str | None:
    if argv[0] != ".venv/bin/funhouse" and argv[0] != ".venv/bin/python":
        return "set-up"
    if argv[0] == ".venv/bin/python":
        if argv[1:3] == ["-m", "pytest"]:
            return "the test command itself"
        if argv[1].startswith("examples/") and "--headless" not in argv:
            return "an example without --headless opens a window"
        return LONG.get(argv[1])
    if len(argv) == 1 or argv[1] == "play" or argv[1].startswith("-"):
        return "play opens a window"
    return None


def tiny(argv: list[str], tmp: Path) -> tuple[list[str], Path | None, str]:
    """The command with the interpreter running these tests, its outputs under ``tmp``,
    its sizes and frame counts tiny; and where its stdout goes (``>`` / ``>>``)."""
    out, redirect, mode, i = [], None, "w", 0
    while i < len(argv):
        arg = argv[i]
        if arg in (">", ">>"):
            redirect, mode = tmp / Path(argv[i + 1]).name, "a" if arg == ">>" else "w"
            i += 2
            continue
        if arg in OUTPUTS and i + 1 < len(argv):
            out += [arg, str(tmp / Path(argv[i + 1]).name)]
            i += 2
            continue
        if arg in TINY and i + 1 < len(argv):
            out += [arg, TINY[arg]]
            i += 2
            continue
        if arg.endswith(".jsonl") and (tmp / Path(arg).name).exists():
            arg = str(tmp / Path(arg).name)  # written by a command before it
        out.append(arg)
        i += 1
    if out[0] == ".venv/bin/funhouse":
        out = [sys.executable, "-m", "game.cli", *out[1:]]
        sub = out[3]
        wanted = {"render": ("--size",), "figures": ("--size", "--frames"),
                  "bench": ("--size", "--frames", "--warmup", "--cube")}.get(sub, ())  # fmt: skip
        out += [a for opt in wanted if opt not in out for a in (opt, TINY[opt])]
    else:
        out[0] = sys.executable
    return out, redirect, mode


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("doc-commands")


@pytest.mark.slow
@pytest.mark.parametrize(("doc", "command"), COMMANDS, ids=[c for _, c in COMMANDS])
def test_the_docs_command_runs(doc, command, scratch):
    argv = shlex.split(command)
    reason = skip_reason(argv)
    if reason:
        pytest.skip(reason)
    argv, redirect, mode = tiny(argv, scratch)
    if redirect is None:
        done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
    else:
        with redirect.open(mode) as sink:
            done = subprocess.run(argv, cwd=ROOT, stdout=sink, stderr=subprocess.PIPE,
                                  text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, f"{doc}: {command}\n{done.stderr[-2000:]}"
    assert "Traceback" not in (done.stderr or "")
    written = [Path(a) for a in argv if a.startswith(str(scratch))]
    for path in written + ([redirect] if redirect else []):
        assert path.exists(), f"{doc}: {command} did not write {path.name}"
        if path.is_dir():
            assert any(path.iterdir())
        else:
            assert path.stat().st_size > 0
