"""The report's figures, rendered headless from the levels in ``levels/figures/``.

Each figure is a level plus a fixed camera (the table :data:`FIGURES`); the
off/on pairs of the report (Figures 7 and 8, and 2 against 3) are also written
side by side (:data:`PAIRS`), and planar / room / depth in a row (:data:`ROWS`). ``funhouse figures -o DIR`` runs it all.

The helpers :func:`mirror_corners` and :func:`mirror_mask` (which pixels of an
image show a mirror) are shared with the tests and ``bench/accuracy.py``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFilter

from engine.app import Engine
from engine.components import VIEW_FAR, VIEW_NEAR
from engine.level.loader import LoadedLevel, load_level
from engine.math3d import look_at, perspective, rotation_ypr
from engine.paths import levels_dir

DEFAULT_SIZE = (960, 540)
DEFAULT_FRAMES = 10  # recursive mirrors gain one bounce per frame; 10 have converged


@dataclass(frozen=True)
class Figure:
    """One figure: a level in ``levels/figures/`` seen from a fixed camera."""

    name: str
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    fov: float
    caption: str
    source: str | None = None  # another figure's level, changed by ``edit``
    edit: Callable[[LoadedLevel], LoadedLevel] | None = None

    @property
    def level(self) -> Path:
        return figures_dir() / f"{self.source or self.name}.json"


def without_bump(loaded: LoadedLevel) -> LoadedLevel:
    """The same level with every mirror flat (for the bump comparison)."""
    mirrors = [m.model_copy(update={"bump": None}) for m in loaded.level.mirrors]
    return replace(loaded, level=loaded.level.model_copy(update={"mirrors": mirrors}))


def mirrors_as(reflection: str, parallax: str) -> Callable[[LoadedLevel], LoadedLevel]:
    """An ``edit``: every mirror of the level as ``reflection`` with ``parallax``
    (the depth figure's planar truth and its box-corrected cube)."""

    def edit(loaded: LoadedLevel) -> LoadedLevel:
        update = {"reflection": reflection, "parallax": parallax}
        mirrors = [m.model_copy(update=update) for m in loaded.level.mirrors]
        return replace(loaded, level=loaded.level.model_copy(update={"mirrors": mirrors}))

    return edit


# The camera of each figure (eye, target, vertical field of view in degrees).
# fmt: off
FIGURES: tuple[Figure, ...] = (
    Figure("fig2_prerendered",   (1.6, 1.6, 1.6),  (-0.2, 1.2, -5.0), 60,
           "Pre-rendered cubemap: the static mirror shows the sky only, none of the objects."),
    Figure("fig3_dynamic",       (1.6, 1.6, 1.6),  (-0.2, 1.2, -5.0), 60,
           "Dynamic cubemap: the same mirror captures its own cube, so objects appear."),
    Figure("fig4_bump",          (-0.6, 1.5, 0.4), (0.2, 1.2, -4.0), 60,
           "Funhouse bump: the normal bent by sines (amplitude 0.06, 6 rad/m) warps the image."),
    Figure("fig4_flat",          (-0.6, 1.5, 0.4), (0.2, 1.2, -4.0), 60,
           "The same mirror without the bump, for comparison.", "fig4_bump", without_bump),
    Figure("fig7_parallax_off",  (1.2, 1.5, 0.8),  (-0.2, 0.9, -2.5), 70,
           "Dynamic mirror near objects, no parallax correction: floor and walls do not line up."),
    Figure("fig7_parallax_on",   (1.2, 1.5, 0.8),  (-0.2, 0.9, -2.5), 70,
           "The same mirror corrected against the room box: the reflection continues the room."),
    Figure("fig8_recursive_off", (-1.2, 1.5, 1.0), (2.9, 1.3, -0.2), 60,
           "Two facing recursive mirrors, no parallax: the other mirror appears too large."),
    Figure("fig8_recursive_on",  (-1.2, 1.5, 1.0), (2.9, 1.3, -0.2), 60,
           "With parallax correction: the tunnel of reflections shrinks as it should."),
    Figure("fig10_planar",       (0.9, 1.75, 1.9), (-0.1, 1.2, -3.0), 60,
           "The player in front of the mirror: the exact planar reflection (the truth).",
           "fig10_depth", mirrors_as("planar", "none")),
    Figure("fig10_room",         (0.9, 1.75, 1.9), (-0.1, 1.2, -3.0), 60,
           "The same mirror as a cube corrected against the room box: player and ball bent.",
           "fig10_depth", mirrors_as("dynamic", "room")),
    Figure("fig10_depth",        (0.9, 1.75, 1.9), (-0.1, 1.2, -3.0), 60,
           "Depth parallax: the march through the capture's depths puts them where planar does."),
)
# fmt: on

# Side-by-side comparisons: output name, then the figures from left to right.
ROWS: tuple[tuple[str, str, str, str], ...] = (
    ("fig10_depth_compare", "fig10_planar", "fig10_room", "fig10_depth"),
)
PAIRS: tuple[tuple[str, str, str], ...] = (
    ("fig2_fig3_static_vs_dynamic", "fig2_prerendered", "fig3_dynamic"),
    ("fig4_bump_compare", "fig4_flat", "fig4_bump"),
    ("fig7_parallax_compare", "fig7_parallax_off", "fig7_parallax_on"),
    ("fig8_recursive_compare", "fig8_recursive_off", "fig8_recursive_on"),
)


def figures_dir() -> Path:
    return levels_dir() / "figures"


def figure(name: str) -> Figure:
    for f in FIGURES:
        if f.name == name:
            return f
    raise KeyError(name)


# -- cameras and mirror masks -------------------------------------------------
def view_proj(eye, target, fov: float, size: tuple[int, int]) -> np.ndarray:
    """The same view-projection :meth:`Engine.set_view` uses."""
    w, h = size
    return perspective(fov, w / h, VIEW_NEAR, VIEW_FAR) @ look_at(np.float32(eye), np.float32(target))


def mirror_corners(mirror) -> np.ndarray:
    """(4,3) world corners of a level's mirror spec, counter-clockwise from its front."""
    r = rotation_ypr(np.float32(mirror.rotation))
    hw, hh = mirror.size[0] / 2, mirror.size[1] / 2
    local = np.array([[-hw, -hh, 0], [hw, -hh, 0], [hw, hh, 0], [-hw, hh, 0]], np.float32)
    return local @ r.T + np.float32(mirror.position)


def project(points: np.ndarray, vp: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(N,2) pixel coordinates (x right, y down) of world points."""
    w, h = size
    p = np.hstack([points, np.ones((len(points), 1), np.float32)]) @ vp.T
    ndc = p[:, :2] / p[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) * 0.5 * w, (1 - ndc[:, 1]) * 0.5 * h], axis=1)


def mirror_mask(mirror, vp: np.ndarray, size: tuple[int, int], erode: int = 2) -> np.ndarray:
    """(H,W) bool: pixels inside the mirror's projected quad, shrunk by ``erode`` pixels.

    The mirror must lie wholly in front of the camera (true for every figure).
    """
    poly = [tuple(map(float, p)) for p in project(mirror_corners(mirror), vp, size)]
    img = Image.new("L", size, 0)
    ImageDraw.Draw(img).polygon(poly, fill=255)
    if erode > 0:
        img = img.filter(ImageFilter.MinFilter(2 * erode + 1))
    return np.asarray(img) > 127


# -- rendering ---------------------------------------------------------------
@contextmanager
def gl_backend(quality: str = "auto"):
    """One OpenGL backend for many renders (at ``quality``); released at the end."""
    from engine.gl.backend import GLBackend

    backend = GLBackend(quality=quality)
    try:
        yield backend
    finally:
        backend.release()
        backend.ctx.release()


def _forget_cubes(backend) -> None:
    """Drop a reused backend's cube pools so a level never sees the previous one's images."""
    pools = getattr(backend, "pools", None)
    if isinstance(pools, dict):
        for pool in pools.values():
            pool.release()
        pools.clear()


def render_frames(
    backend,
    level: str | Path | LoadedLevel,
    eye,
    target,
    fov: float,
    size: tuple[int, int],
    frames: int,
    every: bool = False,
    edit: Callable[[LoadedLevel], LoadedLevel] | None = None,
) -> list[np.ndarray]:
    """Render ``frames`` fixed steps from one camera; the last frame, or all if ``every``.

    ``eye`` None: from the player's own eyes (their body hidden there, as in play;
    a fixed camera is nobody's view, so it sees the body). ``edit`` may change the
    loaded level (e.g. lower cube resolutions in tests).
    """
    loaded = level if isinstance(level, LoadedLevel) else load_level(level)
    if edit is not None:
        loaded = edit(loaded)
    _forget_cubes(backend)
    engine = Engine(backend, size=size)
    out: list[np.ndarray] = []
    try:
        engine.load(loaded)
        engine.set_fov(fov)
        if eye is not None:
            engine.set_view(eye, target, fov)
        for i in range(frames):
            engine.step()
            if every or i == frames - 1:
                out.append(backend.read_frame()[..., :3].copy())
    finally:
        engine.close()
    return out


def render_figure(backend, fig: Figure, size=DEFAULT_SIZE, frames=DEFAULT_FRAMES) -> Image.Image:
    pixels = render_frames(
        backend, fig.level, fig.eye, fig.target, fig.fov, size, frames, edit=fig.edit
    )[-1]
    return Image.fromarray(pixels, "RGB")


def side_by_side(left: Image.Image, right: Image.Image, labels: Sequence[str] = ()) -> Image.Image:
    """Two images next to each other with a small gap and optional labels on top."""
    return in_a_row([left, right], labels)


def in_a_row(images: Sequence[Image.Image], labels: Sequence[str] = ()) -> Image.Image:
    """Images next to each other with a small gap and optional labels on top."""
    gap = max(4, images[0].width // 120)
    xs = [sum(im.width + gap for im in images[:i]) for i in range(len(images))]
    out = Image.new("RGB", (xs[-1] + images[-1].width, max(im.height for im in images)), "white")
    for im, x in zip(images, xs):
        out.paste(im, (x, 0))
    draw = ImageDraw.Draw(out)
    for text, x in zip(labels, xs):
        box = draw.textbbox((x + 8, 6), text)
        draw.rectangle((box[0] - 4, box[1] - 3, box[2] + 4, box[3] + 3), fill=(0, 0, 0))
        draw.text((x + 8, 6), text, fill=(255, 255, 255))
    return out


def render_all(
    out_dir: str | Path,
    size: tuple[int, int] = DEFAULT_SIZE,
    frames: int = DEFAULT_FRAMES,
    names: Iterable[str] | None = None,
    log: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write one PNG per figure and one per comparison pair; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    wanted = set(names) if names is not None else None
    figs = [f for f in FIGURES if wanted is None or f.name in wanted]
    images: dict[str, Image.Image] = {}
    written: list[Path] = []
    with gl_backend() as backend:
        for fig in figs:
            images[fig.name] = render_figure(backend, fig, size, frames)
            path = out / f"{fig.name}.png"
            images[fig.name].save(path, optimize=True)
            written.append(path)
            if log:
                log(str(path))
    for name, a, b in PAIRS:
        if a in images and b in images:
            labels = (_label(a), _label(b))
            path = out / f"{name}.png"
            side_by_side(images[a], images[b], labels).save(path, optimize=True)
            written.append(path)
            if log:
                log(str(path))
    for name, *parts in ROWS:
        if all(p in images for p in parts):
            path = out / f"{name}.png"
            row = in_a_row([images[p] for p in parts], [_label(p) for p in parts])
            row.save(path, optimize=True)
            written.append(path)
            if log:
                log(str(path))
    return written


def _label(name: str) -> str:
    return {
        "fig2_prerendered": "static (pre-rendered sky)",
        "fig3_dynamic": "dynamic cubemap",
        "fig4_flat": "flat",
        "fig4_bump": "bump: amplitude 0.06, frequency [6, 6]",
        "fig7_parallax_off": "parallax: none",
        "fig7_parallax_on": "parallax: room",
        "fig8_recursive_off": "recursive, parallax: none",
        "fig8_recursive_on": "recursive, parallax: room",
        "fig10_planar": "planar (exact)",
        "fig10_room": "dynamic, parallax: room",
        "fig10_depth": "dynamic, parallax: depth",
    }.get(name, name)
