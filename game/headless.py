"""Headless rendering of a level: the engine on an EGL context, no window."""

from __future__ import annotations

from pathlib import Path

from PIL import Image

from engine.app import Engine
from engine.level.loader import load_level


def render_level(
    level: str | Path,
    size: tuple[int, int] = (1280, 720),
    frames: int = 1,
    eye=None,
    target=None,
    fov: float | None = None,
    method: str = "default",
) -> Image.Image:
    """Simulate ``frames`` fixed 1/60 s steps and return the last frame."""
    loaded = load_level(level)  # validate before any GL work
    from engine.gl.backend import GLBackend

    backend = GLBackend()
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
