"""Headless rendering of a level: the engine on an EGL context, no window."""

from __future__ import annotations

from pathlib import Path

from PIL import Image

from engine.app import Engine
from engine.level.loader import load_level
from engine.render.frame import Update

RECURSIVE_FRAMES = 10
BUDGET_FRAMES = 60  # a capture budget renders a few faces a frame: let them settle
"""Frames rendered by default when a level has recursive mirrors: each frame adds one
bounce (a recursive mirror reads the others' images of the frame before), so a
nested mirror is black until this many frames have filled it in."""


def default_frames(level) -> int:
    """1; RECURSIVE_FRAMES for a level with recursive mirrors; BUDGET_FRAMES
    for one with mirrors on the capture budget."""
    if any(m.update == Update.BUDGET and m.reflection in ("dynamic", "recursive") for m in level.mirrors):
        return BUDGET_FRAMES
    return RECURSIVE_FRAMES if any(m.reflection == "recursive" for m in level.mirrors) else 1


def render_level(
    level: str | Path,
    size: tuple[int, int] = (1280, 720),
    frames: int | None = None,
    eye=None,
    target=None,
    fov: float | None = None,
    method: str = "default",
    quality: str = "auto",
) -> Image.Image:
    """Simulate ``frames`` fixed 1/60 s steps (None: :func:`default_frames`) and
    return the last frame."""
    loaded = load_level(level)  # validate before any GL work
    if frames is None:
        frames = default_frames(loaded.level)
    from engine.gl.backend import GLBackend

    backend = GLBackend(quality=quality)
    engine = Engine(backend, size=size, method=method)
    try:
        engine.load(loaded)
        if fov is not None:
            engine.set_fov(fov)
        if eye is not None:
            engine.set_view(eye, target, fov or 60.0)
        for _ in range(frames):
            engine.step()
        return Image.fromarray(backend.read_frame()[..., :3], "RGB")
    finally:
        engine.close()
        backend.release()
