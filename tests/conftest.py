"""Shared fixtures: a private esper world per test, a GL context per session.

GL tests render for real on the headless EGL context (Mesa llvmpipe here) and
fail if they leave a GL error behind.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.ecs.world import World

FAILURES = Path(__file__).parent / "_failures"


@pytest.fixture
def world():
    with World() as w:
        yield w


@pytest.fixture(scope="session")
def gl_context():
    from engine.errors import GLUnavailableError
    from engine.gl.context import headless_context

    try:
        ctx = headless_context()
    except GLUnavailableError as exc:  # pragma: no cover - CI has llvmpipe
        pytest.skip(str(exc))
    yield ctx
    ctx.release()


@pytest.fixture
def gl_backend(gl_context):
    from engine.gl.backend import GLBackend

    gl_context.error  # noqa: B018 - reading it clears anything a previous test left
    backend = GLBackend(gl_context)
    yield backend
    backend.release()
    assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def gl_backends(gl_context):
    """A factory of fresh GL backends on the shared context (runs that must not
    share cube pools or caches), all released after the test."""
    from engine.gl.backend import GLBackend

    made = []

    def make():
        made.append(GLBackend(gl_context))
        return made[-1]

    yield make
    for b in made:
        b.release()


def save_failure(name: str, **images: np.ndarray) -> Path:
    """Write images (and their difference) for a failed pixel comparison."""
    FAILURES.mkdir(exist_ok=True)
    for label, img in images.items():
        Image.fromarray(np.asarray(img, np.uint8)[..., :3]).save(FAILURES / f"{name}-{label}.png")
    return FAILURES


# Markers by the fixtures a test uses (registered in pyproject.toml), so that
# `pytest -m "not window"` or `-m "not gl"` picks tests by what they need.
MARK_BY_FIXTURE = {"gl_context": "gl", "gl_backend": "gl", "display": "window", "showcase": "window"}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        for fixture in getattr(item, "fixturenames", ()):
            mark = MARK_BY_FIXTURE.get(fixture)
            if mark is not None and mark not in item.keywords:
                item.add_marker(mark)
