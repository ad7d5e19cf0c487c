"""No suitable OpenGL: one line saying what was found and what is needed.

The real cases run the CLI in a subprocess with Mesa told to offer an older
OpenGL (``MESA_GL_VERSION_OVERRIDE``) or with no EGL vendor library at all.
"""

from __future__ import annotations

import os
import subprocess
import sys
from types import SimpleNamespace

import pytest

from engine.errors import GLUnavailableError
from engine.gl.context import check
from engine.paths import levels_dir

SHOWCASE = levels_dir() / "showcase.json"


def test_a_context_too_old_names_what_was_found_and_what_is_needed():
    old = SimpleNamespace(
        version_code=330, info={"GL_VERSION": "3.3 (Core Profile) Mesa", "GL_RENDERER": "toy"}
    )
    with pytest.raises(GLUnavailableError) as err:
        check(old)
    assert str(err.value) == (
        "OpenGL 3.3 (Core Profile) Mesa (toy) found; Funhouse needs OpenGL 4.3 or newer"
    )
    new = SimpleNamespace(version_code=450, info={})
    assert check(new) is new


def _render(tmp_path, **env) -> subprocess.CompletedProcess:
    out = tmp_path / "shot.png"
    return subprocess.run(
        [sys.executable, "-m", "game.cli", "render", str(SHOWCASE), "-o", str(out),
         "--size", "64x36"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": os.getcwd(), **env},
    )  # fmt: skip


@pytest.mark.parametrize(
    "env",
    [
        {"MESA_GL_VERSION_OVERRIDE": "3.3", "MESA_GLSL_VERSION_OVERRIDE": "330"},
        {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"},
    ],
    ids=["old-opengl", "no-egl"],
)
def test_render_without_a_suitable_opengl_is_one_line(tmp_path, env):
    result = _render(tmp_path, **env)
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("funhouse: ") and "OpenGL 4.3 or newer" in lines[0]
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "shot.png").exists()
