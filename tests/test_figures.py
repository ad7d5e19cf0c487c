"""The report's figures (``game/figures.py``, ``levels/figures/``) as a user sees them.

Each figure is rendered small (240x135, 64 px cube faces) from its own camera and
compared with its partner: the mirror's pixels (``mirror_mask``) must change the
way the report says, and nothing outside the mirror may change. Then the
``funhouse figures`` command, and ``bench/accuracy.py``'s empty box at low
resolution.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from PIL import Image, ImageFilter

from engine.level.loader import LoadedLevel, load_level
from game.cli import main
from game.figures import FIGURES, PAIRS, figure, figures_dir, mirror_mask, render_frames, view_proj
from tests.conftest import save_failure

SIZE = (240, 135)
CUBE = 64


def edit_mirrors(**update):
    """An ``edit`` hook: every mirror changed by ``update`` (and small cubes)."""
    update = {"resolution": CUBE, **update}

    def edit(loaded: LoadedLevel) -> LoadedLevel:
        mirrors = [m.model_copy(update=update) for m in loaded.level.mirrors]
        return replace(loaded, level=loaded.level.model_copy(update={"mirrors": mirrors}))

    return edit


def without_entity(name: str):
    def edit(loaded: LoadedLevel) -> LoadedLevel:
        kept = [e for e in loaded.level.entities if e.name != name]
        assert len(kept) == len(loaded.level.entities) - 1, f"no entity {name!r}"
        level = loaded.level.model_copy(update={"entities": kept})
        return edit_mirrors()(replace(loaded, level=level))

    return edit


def render(backend, name: str, frames: int = 1, edit=None, every: bool = False):
    """Figure ``name`` at SIZE: the last frame as (H,W,3) uint8, or all frames if ``every``."""
    fig = figure(name)
    extra = edit or edit_mirrors()
    hook = extra if fig.edit is None else (lambda loaded: extra(fig.edit(loaded)))
    out = render_frames(
        backend, fig.level, fig.eye, fig.target, fig.fov, SIZE, frames, every=every, edit=hook
    )
    return out if every else out[-1]


def masks(name: str, mirror: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(inside, outside) of the figure's mirror(s): inside eroded, outside grown by 2 px."""
    fig = figure(name)
    vp = view_proj(fig.eye, fig.target, fig.fov, SIZE)
    mirrors = [m for m in load_level(fig.level).level.mirrors if mirror in (None, m.name)]
    assert mirrors, mirror
    inside = np.zeros(SIZE[::-1], bool)
    quad = np.zeros(SIZE[::-1], bool)
    for m in mirrors:
        inside |= mirror_mask(m, vp, SIZE)
        quad |= mirror_mask(m, vp, SIZE, erode=0)
    grown = Image.fromarray(quad.astype(np.uint8) * 255).filter(ImageFilter.MaxFilter(5))
    assert inside.sum() > 1000, "the mirror must fill a good part of the frame"
    return inside, ~(np.asarray(grown) > 127)


def differ(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H,W) bool: pixels whose colours differ by more than 16 of 255."""
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 16


def bright_red(img: np.ndarray) -> np.ndarray:
    i = img.astype(int)
    return (i[..., 0] > 150) & (i[..., 1] < 70) & (i[..., 2] < 70)


def assert_same_outside(name, a, b, outside):
    if not np.array_equal(a[outside], b[outside]):
        path = save_failure(name, a=a, b=b, diff=np.abs(a.astype(int) - b.astype(int)) * 8)
        pytest.fail(f"pixels outside the mirror changed (images in {path})")


# -- the figure levels -----------------------------------------------------------
def test_every_figure_level_validates_and_every_level_is_a_figure(capsys):
    levels = sorted(figures_dir().glob("*.json"))
    assert main(["validate", *map(str, levels)]) == 0, capsys.readouterr().out
    assert {p.name for p in levels} == {f.level.name for f in FIGURES}
    names = {f.name for f in FIGURES}
    assert all(a in names and b in names for _, a, b in PAIRS)


# -- what each figure shows ------------------------------------------------------
def test_static_mirror_shows_the_sky_the_dynamic_one_the_room(gl_backend):
    """Figures 2 and 3: the same room; only the dynamic mirror reflects the red ball."""
    static = render(gl_backend, "fig2_prerendered")
    dynamic = render(gl_backend, "fig3_dynamic")
    no_ball = render(gl_backend, "fig3_dynamic", edit=without_entity("red ball"))
    inside, outside = masks("fig3_dynamic")
    try:
        assert differ(static, dynamic)[inside].mean() > 0.5
        red = {k: int(bright_red(v)[inside].sum()) for k, v in
               (("static", static), ("dynamic", dynamic), ("no ball", no_ball))}  # fmt: skip
        assert red["dynamic"] > 40 and red["static"] == 0 and red["no ball"] == 0, red
    except AssertionError:
        save_failure("fig2_fig3", static=static, dynamic=dynamic, no_ball=no_ball)
        raise
    assert_same_outside("fig2_fig3", static, dynamic, outside)


def test_bump_warps_the_reflection_and_nothing_else(gl_backend):
    """Figure 4: the bumped mirror against the same mirror flat."""
    flat = render(gl_backend, "fig4_flat")
    bump = render(gl_backend, "fig4_bump")
    inside, outside = masks("fig4_bump")
    if not differ(flat, bump)[inside].mean() > 0.2:
        save_failure("fig4", flat=flat, bump=bump)
        pytest.fail("the bump must change a good part of the mirror's image")
    assert_same_outside("fig4", flat, bump, outside)


def test_parallax_correction_changes_only_the_mirror_toward_the_exact_reflection(gl_backend):
    """Figure 7: corrected against the room box, the reflection is nearer the planar truth."""
    off = render(gl_backend, "fig7_parallax_off")
    on = render(gl_backend, "fig7_parallax_on")
    exact = render(gl_backend, "fig7_parallax_on", edit=edit_mirrors(reflection="planar"))
    inside, outside = masks("fig7_parallax_on")

    def error(img):
        return float(np.abs(img.astype(float) - exact.astype(float))[inside].mean())

    try:
        assert differ(off, on)[inside].mean() > 0.2
        assert error(on) < 0.6 * error(off), (error(on), error(off))
    except AssertionError:
        save_failure("fig7", off=off, on=on, planar=exact)
        raise
    assert_same_outside("fig7", off, on, outside)


def test_depth_figure_puts_the_player_and_ball_nearer_planar_than_room(gl_backend):
    """Figure 10: the same mirror planar / room / depth; depth's error against planar is
    well below room's, and nothing outside the mirror changes."""
    img = {n: render(gl_backend, f"fig10_{n}", edit=edit_mirrors(resolution=128))
           for n in ("planar", "room", "depth")}  # fmt: skip
    inside, outside = masks("fig10_depth")

    def error(name):
        return float(np.abs(img[name].astype(float) - img["planar"].astype(float))[inside].mean())

    try:
        assert error("depth") < 0.6 * error("room"), (error("depth"), error("room"))
    except AssertionError:
        save_failure("fig10", **img)
        raise
    assert_same_outside("fig10", img["room"], img["depth"], outside)


def test_recursive_pair_gains_bounces_then_settles(gl_backend):
    """Figure 8 (corrected): each frame adds a bounce, damped by 0.9, until nothing moves."""
    frames = [f.astype(float) for f in render(gl_backend, "fig8_recursive_on", 16, every=True)]
    changes = [float(np.abs(b - a).mean()) for a, b in zip(frames, frames[1:])]
    assert changes[0] > 0.2 and changes[1] > 0.05, changes
    assert all(b <= a for a, b in zip(changes[:5], changes[1:6])), changes
    assert max(changes[-4:]) == 0.0, changes


def test_uncorrected_recursive_pair_shows_a_black_well_the_corrected_one_a_tunnel(gl_backend):
    """Figure 8: without parallax the two mirrors map their interiors onto each other, so
    the nested image never shrinks and goes to black (0.9 per bounce); corrected, it does."""
    off = render(gl_backend, "fig8_recursive_off", 10)
    on = render(gl_backend, "fig8_recursive_on", 10)
    inside, _ = masks("fig8_recursive_on", mirror="east")  # the one in front of the camera
    black = {k: float((v.max(axis=2) < 8)[inside].mean()) for k, v in (("off", off), ("on", on))}
    if not (black["off"] > 0.1 and black["on"] < 0.005):
        save_failure("fig8", off=off, on=on)
        pytest.fail(f"black share of the east mirror: {black}")


# -- the command ---------------------------------------------------------------------
def test_figures_command_writes_the_figure_and_its_comparison(tmp_path, capsys):
    args = ["figures", "-o", str(tmp_path), "--size", "160x90", "--frames", "2"]
    assert main([*args, "--only", "fig7_parallax_off", "--only", "fig7_parallax_on"]) == 0
    written = capsys.readouterr().out.split()
    names = ["fig7_parallax_off.png", "fig7_parallax_on.png", "fig7_parallax_compare.png"]
    assert written == [str(tmp_path / n) for n in names]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)
    one = np.asarray(Image.open(tmp_path / "fig7_parallax_on.png"))
    assert one.shape == (90, 160, 3) and one.std() > 20  # a picture, not a blank
    pair = Image.open(tmp_path / "fig7_parallax_compare.png")
    assert pair.height == 90 and pair.width > 320


def test_figures_command_with_an_unknown_name_is_one_line_and_exit_1(tmp_path, capsys):
    code = main(["figures", "-o", str(tmp_path / "out"), "--only", "fig9_nope"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and "unknown figure 'fig9_nope'" in err[0] and "fig4_bump" in err[0]
    assert not (tmp_path / "out").exists()


# -- bench/accuracy.py ---------------------------------------------------------------
def test_accuracy_parallax_corrected_cube_is_near_exact_in_the_empty_box(gl_backend):
    """Empty box, ``front`` view, 320x180 frame, 256 px cube: room >= 30 dB against planar
    and at least 10 dB above the uncorrected cube."""
    from bench import accuracy

    (row,) = accuracy.measure(
        (320, 180), 256, accuracy.SCENES[:1], accuracy.VIEWS[:1], keep_images=True,
        backend=gl_backend,
    )  # fmt: skip
    assert row.pixels > 2000
    if not (row.psnr_room >= 30.0 and row.psnr_room - row.psnr_none >= 10.0):
        save_failure("accuracy", **row.images)
        pytest.fail(f"PSNR room {row.psnr_room:.1f} dB, none {row.psnr_none:.1f} dB")
