"""The command line as a user meets it: exit codes, one-line errors, real PNGs."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from engine.paths import levels_dir
from game.cli import main
from tests.helpers import write_level

SHOWCASE = str(levels_dir() / "showcase.json")


def test_render_writes_a_png_of_the_players_view(tmp_path, capsys):
    out = tmp_path / "shot.png"
    assert main(["render", SHOWCASE, "-o", str(out), "--size", "160x90", "--frames", "2"]) == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (90, 160, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50  # a lit room, not a flat colour


def test_render_from_an_eye_with_negative_coordinates(tmp_path):
    out = tmp_path / "eye.png"
    args = [
        "render",
        SHOWCASE,
        "-o",
        str(out),
        "--size",
        "64x36",
        "--eye",
        "-2,1.7,3",
        "--target",
        "-5,1,-2",
    ]
    assert main(args) == 0 and out.exists()


def test_bad_level_gives_one_line_per_problem_and_exit_1(tmp_path, capsys):
    path = write_level(
        tmp_path, {"mirrors": [{"position": [0, 1, 0], "size": "big"}], "ambiant": 1}
    )
    code = main(["render", str(path), "-o", str(tmp_path / "x.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert f"{path}: ambiant: unknown key (did you mean 'ambient'?)" in err
    assert any(line.startswith(f"{path}: mirrors[0].size: ") for line in err)
    assert not (tmp_path / "x.png").exists()


def test_validate_exit_codes(tmp_path, capsys):
    good = [
        str(p) for p in sorted(levels_dir().rglob("*.json")) if not p.name.endswith(".schema.json")
    ]
    assert main(["validate", *good]) == 0
    assert capsys.readouterr().out.splitlines() == [f"{path}: ok" for path in good]
    bad = write_level(tmp_path, {"mirrors": [{"position": [0, 1, 0], "size": [0, 2]}]})
    assert main(["validate", good[0], str(bad)]) == 1
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines == [f"{good[0]}: ok", f"{bad}: mirrors[0].size[0]: must be >= 0.0001, got 0"]


def test_validate_an_empty_path_says_so(capsys):
    assert main(["validate", ""]) == 1
    assert capsys.readouterr().out == "'': empty path (expected a level file name)\n"


def test_render_refuses_a_camera_with_no_direction(tmp_path, capsys):
    level = str(levels_dir() / "showcase.json")
    out = tmp_path / "a.png"
    args = ["render", level, "-o", str(out), "--eye", "0,1,0", "--target", "0,1,0"]
    assert main(args) == 1
    err = capsys.readouterr().err.splitlines()
    assert err == ["funhouse: --eye and --target are the same point: the camera would look nowhere"]
    assert not out.exists()


def test_render_refuses_a_missing_output_folder(tmp_path, capsys):
    out = tmp_path / "x" / "y" / "a.png"
    assert main(["render", str(levels_dir() / "showcase.json"), "-o", str(out)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "no folder" in err[0] and str(tmp_path / "x" / "y") in err[0]
    assert not (tmp_path / "x").exists()


def test_vec3_refuses_non_finite_numbers():
    import argparse

    from game.commands.common import vec3

    assert vec3("1,-2,3.5") == (1.0, -2.0, 3.5)
    for text in ("nan,0,0", "0,inf,0", "0,0,1e39"):
        with pytest.raises(argparse.ArgumentTypeError, match="finite"):
            vec3(text)


def test_missing_file_is_one_line(tmp_path, capsys):
    assert main(["render", str(tmp_path / "nope.json"), "-o", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope.json" in err[0] and "cannot read" in err[0]


def test_schema_is_json_schema_for_the_level(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"].startswith("Funhouse level")
    assert {"format", "room", "mirrors", "entities"} <= set(schema["properties"])


def test_no_opengl_is_one_line(tmp_path, capsys, monkeypatch):
    import moderngl

    def refuse(*a, **k):
        raise Exception("eglInitialize failed (0x3001)")

    monkeypatch.setattr(moderngl, "create_standalone_context", refuse)
    assert main(["render", SHOWCASE, "-o", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "OpenGL 4.3" in err[0] and "eglInitialize failed" in err[0]


def test_too_old_opengl_says_what_was_found():
    from engine.errors import GLUnavailableError
    from engine.gl.context import check

    class Old:
        version_code = 330
        info = {"GL_VERSION": "3.3 (Core Profile) Mesa 20.0", "GL_RENDERER": "softpipe"}

    with pytest.raises(GLUnavailableError, match=r"OpenGL 3.3 .*softpipe.* needs OpenGL 4.3"):
        check(Old())


def test_installed_command_runs_without_traceback(tmp_path):
    bad = write_level(tmp_path, {"room": {"min": [0, 0, 0], "max": [-1, 2, 2]}})
    proc = subprocess.run(
        [sys.executable, "-m", "game.cli", "validate", str(bad)], capture_output=True, text=True
    )
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr + proc.stdout
    assert (
        proc.stdout.strip()
        == f"{bad}: room.max: must be greater than min on every axis (by >= 0.0001)"
    )


def test_render_from_the_players_own_eyes_does_not_show_the_inside_of_their_head(tmp_path):
    level = str(levels_dir() / "examples" / "one_mirror.json")  # the player at (0, 0, 3), yaw 0
    shots = {}
    for name, extra in (
        ("own", []),
        ("free", ["--eye", "0,1.7,3", "--target", "0,1.7,2"]),  # the same eyes, looking the same way
        ("facing", ["--eye", "0,1.6,1.8", "--target", "0,1.2,3"]),  # in front, looking at them
    ):
        out = tmp_path / f"{name}.png"
        assert main(["render", level, "-o", str(out), "--size", "160x90", *extra]) == 0
        shots[name] = np.asarray(Image.open(out).convert("RGB")).astype(int)
    # the visor and the inside of the head covered a third of the frame: now it is the
    # player's own view
    diff = np.abs(shots["free"] - shots["own"]).max(axis=2)
    assert (diff > 24).mean() < 0.01
    assert len(np.unique(shots["free"][:45].reshape(-1, 3), axis=0)) > 20  # the room, not black
    # from outside the body it is drawn: a camera in front sees the blue shirt in the middle
    r, g, b = np.moveaxis(shots["facing"][30:60, 60:100], 2, 0)
    assert ((b > 140) & (b > r + 60) & (b > g + 30)).mean() > 0.3
