"""The game window for real: pyglet under Xvfb, GL through GLX on Mesa.

The X server is started here on a free display number (``-displayfd``); the
tests skip only when the Xvfb binary is missing. Rendering is slow on a
software rasteriser, so windows are tiny and frames few.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import esper
import numpy as np
import pytest
from PIL import Image

from engine.app import STEP, Engine
from engine.errors import DisplayUnavailableError
from engine.level.loader import load_level
from engine.paths import levels_dir
from engine.platform.hud import PassTimes, pass_lines
from engine.platform.window import (
    HUD_REFRESH_S,
    MAX_FRAME_S,
    NO_DISPLAY,
    PROFILE_EVERY,
    FixedStep,
    Meter,
    run_window,
    screenshot_path,
)
from engine.platform.xvfb import start_xvfb
from engine.render.null_backend import NullBackend
from game.cli import main

SHOWCASE = levels_dir() / "showcase.json"
ONE_MIRROR = levels_dir() / "examples" / "one_mirror.json"
SIZE = (192, 108)


# -- without a display ---------------------------------------------------------------
def test_fixed_step_carries_the_remainder():
    clock = FixedStep()
    assert [clock.advance(STEP / 2) for _ in range(4)] == [0, 1, 0, 1]
    assert clock.advance(STEP * 3) == 3
    assert clock.advance(10.0) == round(MAX_FRAME_S / STEP)  # a stall: at most MAX_FRAME_S
    assert clock.advance(-1.0) == 0


def test_fixed_step_keeps_the_worlds_speed_down_to_five_frames_a_second():
    for fps in (60.0, 24.0, 5.0, 1.0 / MAX_FRAME_S):
        clock = FixedStep()
        steps = sum(clock.advance(1.0 / fps) for _ in range(int(fps * 4)))  # 4 s of frames
        assert steps * STEP == pytest.approx(4.0, abs=STEP), fps


def test_meter_shows_the_frame_rate_of_the_last_second_from_the_start():
    meter = Meter()
    for _ in range(20):
        meter.add(1 / 1774, 0.5)  # a fast start (nothing drawn yet) ...
    assert meter.shown[0] == pytest.approx(1774, rel=0.01)
    meter.add(2.5, 2400.0)  # ... then the showcase at 0.4 frames a second
    assert meter.shown == (pytest.approx(0.4), pytest.approx(2400.0))
    for _ in range(30):
        meter.add(0.1, 90.0)
    assert meter.shown[0] == pytest.approx(10.0, rel=0.05)
    assert meter.shown[1] == pytest.approx(90.0)


def test_play_refuses_a_scale_out_of_range_in_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["play", str(SHOWCASE), "--scale", "3"]) == 1
    assert capsys.readouterr().err == "funhouse: --scale must be between 0.25 and 1, got 3\n"


def test_screenshot_names_never_overwrite(tmp_path):
    now = time.strptime("2024-05-06 07:08:09", "%Y-%m-%d %H:%M:%S")
    first = screenshot_path(tmp_path, now)
    assert first.name == "funhouse-20240506-070809.png"
    first.touch()
    assert screenshot_path(tmp_path, now).name == "funhouse-20240506-070809-2.png"


def test_pass_lines_list_the_frames_passes_in_order_and_fit():
    engine = Engine(NullBackend(), size=SIZE)  # no GL: the pass list the planner makes
    engine.load(load_level(SHOWCASE))
    engine.step()
    names = engine.render.report.pass_names
    engine.close()
    # the showcase's cube mirrors are on the capture budget: recursive faces are committed;
    # its planar mirror is behind the player (seen only in cube mirrors): no planar pass
    assert names == ["capture:dynamic", "capture:recursive", "commit:recursive", "main"]
    names = [*names[:3], "planar", "main"]  # and a planar pass, as when facing it
    ms = dict(zip(names, [4.12, 2.0, 0.0, 0.5, 9.7]))
    assert pass_lines(names, ms) == [
        "passes 5 (GPU 16.3 ms): capture:dynamic 4.1 ms, capture:recursive 2.0 ms, "
        "commit:recursive 0.0 ms, planar 0.5 ms, main 9.7 ms"
    ]
    narrow = pass_lines(names, ms, fits=lambda t: len(t) <= 44)
    assert narrow == [
        "passes 5 (GPU 16.3 ms): capture:dynamic 4.1 ms",
        "  capture:recursive 2.0 ms",
        "  commit:recursive 0.0 ms, +2 more (10.2 ms)",
    ]
    assert pass_lines(names, ms, fits=lambda t: len(t) <= 46, max_lines=2) == [
        "passes 5 (GPU 16.3 ms): capture:dynamic 4.1 ms",
        "  capture:recursive 2.0 ms, +3 more (10.2 ms)",
    ]
    assert pass_lines(names, None) == ["passes 5: GPU times from the next frame"]
    assert pass_lines([], {}) == []
    assert pass_lines(["main", "main"], {"main": 3.0}) == ["passes 2 (GPU 3.0 ms): main 3.0 ms"]


def test_pass_times_show_the_first_frame_then_interval_means():
    times = PassTimes(refresh_s=0.25)
    times.add(["a", "main"], {"a": 1.0, "main": 5.0}, 0.1)
    assert times.shown == (["a", "main"], {"a": 1.0, "main": 5.0})  # at once: nothing shown yet
    times.add(["a", "main"], {"a": 3.0, "main": 7.0}, 0.1)
    assert times.shown == (["a", "main"], {"a": 1.0, "main": 5.0})  # held until 0.25 s
    times.add(["main"], {"main": 9.0}, 0.2)
    assert times.shown == (["main"], {"main": 8.0})  # the last frame's passes, averaged
    times.reset()
    assert times.shown is None


def test_no_display_is_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(DisplayUnavailableError) as err:
        run_window(SHOWCASE, SIZE)
    assert str(err.value) == NO_DISPLAY
    assert main([]) == 1
    assert capsys.readouterr().err == f"funhouse: {NO_DISPLAY}\n"


def test_play_checks_the_level_before_opening_a_window(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": 1, "mirrors": [{"position": [0, 1, 0], "size": [1, -1]}]}')
    assert main(["play", str(bad)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out and all(line.startswith(f"{bad}: mirrors[0].size") for line in out)


# -- a real window ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def display():
    """A private Xvfb server; DISPLAY points at it while this module runs."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb) - real-window tests need it")
    try:
        server, name = start_xvfb("800x600x24")
    except DisplayUnavailableError as exc:
        pytest.fail(str(exc))
    saved = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = name
    try:
        with _keep_egl_current():
            yield os.environ["DISPLAY"]
    finally:
        if saved is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = saved
        server.terminate()
        server.wait(10)


@contextlib.contextmanager
def _keep_egl_current():
    """Park the session's headless EGL context while windows run, then give it back.

    libglvnd lets a thread have one current context across EGL and GLX, so the
    other GL tests' EGL context must be released for a window's GLX context to
    become current, and made current again afterwards.
    """
    try:
        egl, glx = ctypes.CDLL("libEGL.so.1"), ctypes.CDLL("libGL.so.1")
    except OSError:
        yield
        return
    vp = ctypes.c_void_p
    for lib, name in ((egl, "eglGetCurrentDisplay"), (egl, "eglGetCurrentContext"),
                      (glx, "glXGetCurrentContext"), (glx, "glXGetCurrentDisplay")):  # fmt: skip
        getattr(lib, name).restype = vp
    egl.eglGetCurrentSurface.restype, egl.eglGetCurrentSurface.argtypes = vp, [ctypes.c_int]
    egl.eglMakeCurrent.argtypes = [vp] * 4
    glx.glXMakeCurrent.argtypes = [vp, ctypes.c_ulong, vp]
    state = (
        egl.eglGetCurrentDisplay(),
        egl.eglGetCurrentSurface(0x3059),  # EGL_DRAW
        egl.eglGetCurrentSurface(0x305A),  # EGL_READ
        egl.eglGetCurrentContext(),
    )
    if state[3]:
        egl.eglMakeCurrent(state[0], None, None, None)
    try:
        yield
    finally:
        if glx.glXGetCurrentContext():
            glx.glXMakeCurrent(glx.glXGetCurrentDisplay(), 0, None)
        if state[3]:
            egl.eglMakeCurrent(*state)


def open_window(level, hooks=None, size=SIZE):
    from engine.platform.window import GameWindow

    gw = GameWindow(load_level(level), size, hooks, capture_mouse=False)
    gw.hud_visible = False
    return gw


def press(gw, symbol: int, modifiers: int = 0) -> None:
    gw.window.dispatch_event("on_key_press", symbol, modifiers)
    gw.window.dispatch_events()  # pyglet queues events sent while it is not dispatching


def release(gw, symbol: int) -> None:
    gw.window.dispatch_event("on_key_release", symbol, 0)
    gw.window.dispatch_events()


def joined(lines: list[str]) -> str:
    """Wrapped HUD lines as one text again (continuation indents dropped)."""
    return "".join(line.strip() for line in lines)


def show(gw, dt: float = STEP) -> np.ndarray:
    """One window frame; what the window shows (read before the flip)."""
    assert gw.frame(dt)
    image = gw.read_screen()
    gw.window.flip()
    return image


@pytest.fixture(scope="module")
def showcase(display):
    gw = open_window(SHOWCASE)
    yield gw
    gw.close()


def headless(level: Path, frames: int, tmp: Path) -> np.ndarray:
    out = tmp / "headless.png"
    cmd = [sys.executable, "-m", "game.cli", "render", str(level), "-o", str(out)]
    cmd += ["--size", f"{SIZE[0]}x{SIZE[1]}", "--frames", str(frames)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=60)
    return np.asarray(Image.open(out).convert("RGB"))


def test_window_shows_the_level_as_render_does(showcase, tmp_path):
    for _ in range(2):
        show(showcase)
    image = show(showcase)  # three fixed steps, three frames: as `render --frames 3`
    assert image.shape == (SIZE[1], SIZE[0], 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200  # not blank
    reference = headless(SHOWCASE, 3, tmp_path)
    diff = np.abs(image.astype(int) - reference.astype(int))
    if diff.mean() >= 2 or (diff.max(axis=2) > 24).mean() >= 0.01:
        from tests.conftest import save_failure

        save_failure("window-vs-render", window=image, render=reference, diff=diff * 4)
    assert diff.mean() < 2
    assert (diff.max(axis=2) > 24).mean() < 0.01
    assert showcase.ctx.error == "GL_NO_ERROR"


def test_at_scale_one_the_window_shows_the_rendered_frame_pixel_for_pixel(showcase):
    # One texel a pixel: the frame is copied onto the window unfiltered (nearest),
    # which is the same picture, and cheaper on a CPU rasteriser.
    showcase.hud_visible = False
    screen = show(showcase)
    frame = showcase.backend.read_frame()[..., :3]
    import moderngl

    assert showcase.backend.frame.color.filter == (moderngl.NEAREST, moderngl.NEAREST)
    np.testing.assert_array_equal(screen, frame)


def test_hud_draws_over_the_frame_but_not_into_screenshots(showcase, tmp_path, capsys):
    showcase.hud_visible = True
    showcase.screenshot_dir = tmp_path
    press(showcase, showcase.keys.F12)
    with_hud = show(showcase)
    showcase.hud_visible = False
    shot = np.asarray(Image.open(showcase.last_screenshot).convert("RGB"))
    assert showcase.last_screenshot.parent == tmp_path
    assert showcase.last_screenshot.name.startswith("funhouse-")
    assert f"screenshot: {showcase.last_screenshot}" in capsys.readouterr().out
    assert shot.shape == with_hud.shape
    corner = (slice(2, 12), slice(2, 40))  # the HUD panel: darker, with text
    assert with_hud[corner].mean() < shot[corner].mean() - 10
    bottom = (slice(SIZE[1] - 8, SIZE[1]), slice(None))  # below the HUD: the same
    assert np.abs(with_hud[bottom].astype(int) - shot[bottom].astype(int)).mean() < 1


def test_the_hud_changes_the_window_only_inside_what_it_drew(showcase):
    # The backend blends the HUD's image inside Hud.rect only (a scissor): every
    # pixel the HUD changes lies in it, and the panel's own corner does change.
    showcase.hud_visible = True
    with_hud = show(showcase, dt=0.0).astype(int)
    x0, y0, x1, y1 = showcase.hud.rect
    drawn = showcase.hud.image(showcase.hud_lines())[..., 3] > 0  # (the rect: of this image)
    dx1, dy1 = showcase.hud.rect[2:]
    assert not drawn[dy1:].any() and not drawn[:, dx1:].any()  # the rect holds all it shows
    showcase.hud_visible = False
    without = show(showcase, dt=0.0).astype(int)
    assert (x0, y0) == (0, 0) and 0 < x1 <= SIZE[0] and 0 < y1 <= SIZE[1]
    changed = np.abs(with_hud - without).max(axis=2) > 0
    ys, xs = np.nonzero(changed)
    assert changed[:4, :4].all()  # the panel's corner
    assert xs.max() < x1 and ys.max() < y1
    if y1 < SIZE[1]:
        assert not changed[y1:].any()


def test_hud_text_changes_at_the_meters_pace_not_every_frame(showcase):
    # Draw counts and the budget's numbers change every frame; drawing the HUD's
    # text again each frame cost ~8 ms at 1280x720, so they follow the fps line
    # (the pass times keep their own clock of the same pace).
    showcase.hud_visible = True
    texts = []
    for _ in range(24):
        show(showcase, dt=0.02)  # 0.48 s: the meter refreshes every HUD_REFRESH_S
        texts.append(showcase.hud.text)
    showcase.hud_visible = False
    changes = sum(a != b for a, b in zip(texts, texts[1:]))
    assert 1 <= changes <= 2 * (24 * 0.02 / HUD_REFRESH_S + 1)  # was every frame: 23
    assert any("budget" in line for line in texts[-1])  # the showcase's budget line is there


def test_f1_toggles_the_hud(showcase):
    press(showcase, showcase.keys.F1)
    assert showcase.hud_visible
    lines = showcase.hud_lines()
    assert "fps" in lines[0] and "mirrors 5" in lines[1] and "scene passes" in lines[1]
    press(showcase, showcase.keys.F1)
    assert not showcase.hud_visible


def test_resize_follows_the_framebuffer_and_survives_zero(showcase):
    showcase.window.set_size(256, 144)
    showcase.window.dispatch_events()
    show(showcase)  # the drawable may lag the window by one swap
    image = show(showcase)
    assert showcase.engine.size == (256, 144) == showcase.backend.frame.size
    assert image.shape == (144, 256, 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200
    assert image[:, SIZE[0] :].std() > 5 and image[SIZE[1] :, :].std() > 5  # all of it drawn

    showcase.window.dispatch_event("on_resize", 0, 0)  # minimised
    showcase.window.dispatch_events()
    assert showcase.frame(STEP) is False
    assert showcase.ctx.error == "GL_NO_ERROR"

    showcase.window.set_size(*SIZE)
    showcase.window.dispatch_events()
    show(showcase)
    assert show(showcase).shape == (SIZE[1], SIZE[0], 3)
    assert showcase.engine.size == SIZE


def test_w_walks_toward_minus_z_and_shift_runs(showcase):
    key = showcase.keys
    start = showcase.engine.player_transform().position.copy()
    press(showcase, key.W)
    showcase.frame(0.25)  # 15 fixed steps of 1/60 s
    release(showcase, key.W)
    showcase.frame(0.25)
    walked = showcase.engine.player_transform().position - start
    assert walked[2] == pytest.approx(-0.75, abs=1e-3)  # 3 m/s for 0.25 s, at yaw 0
    assert abs(walked[0]) < 1e-4

    start = showcase.engine.player_transform().position.copy()
    press(showcase, key.LSHIFT)
    press(showcase, key.DOWN)
    showcase.frame(0.25)
    release(showcase, key.DOWN)
    release(showcase, key.LSHIFT)
    assert (showcase.engine.player_transform().position - start)[2] == pytest.approx(1.5, abs=1e-3)


def test_walking_speed_holds_at_five_frames_a_second(showcase):
    key = showcase.keys
    start = showcase.engine.player_transform().position.copy()
    press(showcase, key.W)
    for _ in range(5):
        showcase.frame(0.2)  # a slow frame: 12 steps each
    release(showcase, key.W)
    walked = showcase.engine.player_transform().position - start
    assert walked[2] == pytest.approx(-3.0, abs=1e-3)  # 3 m/s for 1 s
    showcase.engine.player_transform().position[:] = start


def test_hud_shows_the_quality_chosen_for_the_renderer(showcase):
    line = showcase.hud_lines()[0]
    assert f"quality {showcase.backend.quality.label}" in line
    assert showcase.backend.quality.label == "auto: medium (llvmpipe)"
    assert showcase.backend.quality.anisotropy == 1.0


def test_scale_renders_at_a_fraction_and_fills_the_window(display, tmp_path):
    from engine.platform.window import GameWindow

    full = open_window(SHOWCASE)
    try:
        full_image = [show(full) for _ in range(3)][-1]
    finally:
        full.close()
    gw = GameWindow(load_level(SHOWCASE), SIZE, capture_mouse=False, scale=0.5)
    try:
        gw.hud_visible = True
        image = [show(gw) for _ in range(3)][-1]
        assert gw.engine.size == (SIZE[0] // 2, SIZE[1] // 2)
        assert image.shape == (SIZE[1], SIZE[0], 3)  # the whole window is drawn
        assert gw.hud.size == SIZE  # the HUD at the window's own resolution
        assert "(x0.5 of 192x108)" in gw.hud_lines()[0]
        gw.hud_visible = False
        image = show(gw)
        diff = np.abs(image.astype(int) - full_image.astype(int)).mean()
        assert diff < 6, diff  # the same picture, upscaled (edges softer)
        assert gw.ctx.error == "GL_NO_ERROR"
    finally:
        gw.close()


def test_mouse_looks_only_while_the_pointer_is_captured(showcase):
    from engine.components import Player

    def yaw() -> float:
        showcase.engine.world.activate()
        return next(p.yaw for _, p in esper.get_component(Player))

    before = yaw()
    showcase.window.dispatch_event("on_mouse_motion", 10, 10, 100, 0)
    showcase.window.dispatch_events()
    showcase.frame(STEP)
    assert yaw() == before  # not captured: the pointer is the user's
    showcase.capture(True)
    try:
        showcase.window.dispatch_event("on_mouse_motion", 10, 10, 100, 0)
        showcase.window.dispatch_events()
        showcase.frame(STEP)
        assert yaw() == pytest.approx((before - 15.0) % 360.0)  # right turns right
    finally:
        showcase.capture(False)
        showcase.engine.input.mouse_dx = 0.0


def test_losing_focus_lets_go_of_the_keys(showcase):
    press(showcase, showcase.keys.A)
    showcase.window.dispatch_event("on_deactivate")
    showcase.window.dispatch_events()
    start = showcase.engine.player_transform().position.copy()
    showcase.frame(0.25)
    np.testing.assert_allclose(showcase.engine.player_transform().position, start)


def test_hud_gives_the_gpu_time_of_every_pass(showcase):
    """After the other tests of the showcase window that resize it or read its pixels."""
    # a frame read back leaves the default framebuffer bound: the backend's resize
    # (releasing the bound frame target) would otherwise leave a GL error for pyglet
    show(showcase)
    showcase.window.set_size(320, 180)  # wide enough for all five passes on three lines
    for _ in range(10):  # the X server may take a few round trips to resize
        showcase.window.dispatch_events()
        show(showcase)
        if showcase.engine.size == (320, 180):
            break
    assert showcase.engine.size == (320, 180)
    press(showcase, showcase.keys.F1)
    assert showcase.hud_visible
    timed = []
    for _ in range(2 * PROFILE_EVERY + 1):
        show(showcase)
        timed.append(showcase.backend.profile)
    # timer queries while the HUD is up, in the first frame and one of every PROFILE_EVERY
    assert timed == [i % PROFILE_EVERY == 0 for i in range(len(timed))]
    # The times shown are those of the last frame timed (queries are read a frame
    # late); the showcase's capture budget may choose other passes from frame to frame.
    names = showcase.pass_times.shown[0]
    assert "main" in names and set(names) <= {
        "capture:dynamic", "capture:recursive", "commit:recursive", "planar", "main",
        "swap:recursive",
    }  # fmt: skip
    text = showcase.hud.text
    first = next(i for i, line in enumerate(text) if line.startswith("passes "))
    rows = [text[first], *itertools.takewhile(lambda t: t.startswith("  "), text[first + 1 :])]
    joined = ", ".join(line.strip() for line in rows)
    head = re.match(rf"passes {len(names)} \(GPU (\d+\.\d) ms\): ", joined)
    assert head, text
    found = re.findall(r"([\w:]+) (\d+\.\d) ms", joined[head.end() :])
    assert [n for n, _ in found] == names, text  # every pass, as executed, each with its ms
    total = sum(float(v) for _, v in found)
    assert abs(total - float(head.group(1))) <= 0.05 * (len(names) + 1)  # each rounded
    assert showcase.backend.last_pass_ms["main"] > 0  # measured: the GPU drew the main view
    assert all(showcase.hud.fits(line) for line in rows)
    press(showcase, showcase.keys.F1)
    show(showcase)
    assert not showcase.backend.profile


def test_editor_in_the_window_saves_one_more_mirror(display, tmp_path):
    from game.editor import GameKeys

    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    gw = open_window(level, GameKeys)
    try:
        key = gw.keys
        show(gw)
        press(gw, key.N)
        gw.hud_visible = True
        image = show(gw)
        assert "placed mirror 1" in gw.message
        toggles = r"\[P\] parallax (on|off|-)  \[B\] bump (on|off|-)  \[R\] recursion (on|off|-)"
        assert any(re.match(toggles, line) for line in gw.hud.text), gw.hud.text
        Image.fromarray(image).save(tmp_path / "editor-hud.png")
        press(gw, key.S, key.MOD_CTRL)
        assert gw.message.startswith(f"saved {level}")
        assert not gw.engine.input.action("back")  # Ctrl+S does not walk back
        saved = json.loads(level.read_text())
        assert [m["name"] for m in saved["mirrors"]] == ["north", "mirror 1"]
        assert (tmp_path / "one_mirror.json.bak").is_file()
        gw.frame(1.0)  # the window's file watch sees our own save: no reload
        assert gw.level_error == [] and "reloaded" not in gw.message

        press(gw, key.ESCAPE)  # pointer not captured: Esc quits
        assert not gw.running
        gw.running = True
        gw.capture(True)
        press(gw, key.ESCAPE)
        assert gw.running and not gw.captured  # first Esc only releases the pointer
        gw.window.dispatch_event("on_key_press", key.Q, 0)
        gw.run()  # dispatches the queued Q and returns
        assert not gw.running
        assert gw.ctx.error == "GL_NO_ERROR"
    finally:
        gw.close()
    assert gw.gl_error == "GL_NO_ERROR" and gw.gl_error_at_close == "GL_NO_ERROR"


def test_an_edited_level_is_reloaded_and_a_broken_one_reported(display, tmp_path):
    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    gw = open_window(level)
    try:
        gw.frame(STEP)
        data = json.loads(level.read_text())
        data["mirrors"][0]["reflection"] = "planar"
        level.write_text(json.dumps(data))
        os.utime(level, (time.time() + 5, time.time() + 5))
        gw.frame(1.0)
        assert "level reloaded" in gw.message
        assert gw.engine.level.level.mirrors[0].reflection == "planar"
        level.write_text('{"format": 1, "ambient": 7}')
        os.utime(level, (time.time() + 10, time.time() + 10))
        gw.frame(1.0)
        assert gw.level_error and "ambient" in gw.level_error[0]
        assert gw.engine.level.level.mirrors[0].reflection == "planar"  # the old level runs on
        assert gw.hud_errors()[0].startswith("level:")  # wrapped to the window's width
    finally:
        gw.close()
    assert gw.gl_error_at_close == "GL_NO_ERROR"


def test_the_huds_level_error_clears_once_the_file_is_fixed(display, tmp_path):
    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    good = level.read_text()
    gw = open_window(level)
    try:
        gw.hud_visible = True
        show(gw)
        for n, fixed in enumerate((good, good.replace('"dynamic"', '"planar"')), 1):
            level.write_text('{"format": 1, "ambient": 7}')
            _touch_later(level, 10 * n)
            show(gw, 1.0)
            assert any(line.startswith("level:") for line in gw.hud_errors())
            # Fixed: put back as it was (the running level's text), then changed and valid.
            level.write_text(fixed)
            _touch_later(level, 10 * n + 5)
            show(gw, 1.0)
            assert gw.level_error == [] and gw.hud_errors() == [], n
        assert gw.engine.level.level.mirrors[0].reflection == "planar"
    finally:
        gw.close()


def test_a_broken_shader_edit_keeps_the_last_good_program(display, tmp_path):
    from engine.paths import shaders_dir

    folder = tmp_path / "shaders"
    shutil.copytree(shaders_dir(), folder)
    gw = open_window(ONE_MIRROR)
    try:
        programs = gw.backend.programs
        programs.folder = folder
        programs.load_all()  # now built from (and watching) the copies
        gw.frame(STEP)
        frag = folder / "overlay.frag"
        frag.write_text(frag.read_text().replace("f_color = texture", "f_color = nope"))
        os.utime(frag, (time.time() + 5, time.time() + 5))
        assert gw.frame(1.0)  # still draws, with the old programs
        errors = gw.hud_errors()
        assert errors[0].startswith("shader:") and "overlay.frag" in joined(errors)
        assert all(gw.hud.fits(line) for line in errors)  # wrapped, not cut at the edge
        assert gw.ctx.error == "GL_NO_ERROR"
    finally:
        gw.close()


def test_showcase_window_closes_cleanly(showcase):
    assert showcase.ctx.error == "GL_NO_ERROR"
    showcase.close()
    assert showcase.gl_error == "GL_NO_ERROR" and showcase.gl_error_at_close == "GL_NO_ERROR"
    showcase.close()  # twice is fine


# -- hot reload and the editor's safety (issue 14) ----------------------------------------
def _touch_later(path: Path, seconds: float) -> None:
    os.utime(path, (time.time() + seconds, time.time() + seconds))


def _mirror_names(gw) -> list[str]:
    from game import controls

    return [controls.mirror_name(e) for e, _, _ in controls.mirrors(gw.engine)]


def test_hostile_level_edits_while_playing_keep_the_level(display, tmp_path):
    from tests.test_hotreload import HOSTILE_EDITS

    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    gw = open_window(level)
    try:
        gw.hud_visible = True
        show(gw)
        for n, (what, text) in enumerate(HOSTILE_EDITS.items(), 1):
            level.write_text(text, encoding="utf-8", errors="surrogatepass")
            _touch_later(level, 5 * n)
            show(gw, 1.0)  # polls, then draws the HUD with the error
            assert gw.running and gw.level_error, what
            assert "not reloaded" in gw.message, what
            assert _mirror_names(gw) == ["north"], what  # the last good level runs on
            assert all(gw.hud.fits(line) for line in gw.hud_errors()), what
        assert gw.ctx.error == "GL_NO_ERROR"
    finally:
        gw.close()


def test_quitting_with_unsaved_edits_asks_and_the_autosave_is_offered_next_time(
    display, tmp_path, capsys
):
    from game.editor import GameKeys, autosave_path

    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    original = level.read_bytes()
    autosave = autosave_path(level)
    assert autosave.name == ".one_mirror.autosave.json"
    gw = open_window(level, GameKeys)
    try:
        key = gw.keys
        press(gw, key.N)
        press(gw, key.Q)
        assert gw.running and "unsaved edits" in gw.message and "quit again" in gw.message
        assert autosave.is_file() and level.read_bytes() == original
        press(gw, key.W)  # another key: the next Q asks again
        release(gw, key.W)
        press(gw, key.Q)
        assert gw.running
        gw.window.dispatch_event("on_close")  # the close button, a second time: quits
        gw.window.dispatch_events()
        assert not gw.running
    finally:
        gw.close()
    assert json.loads(autosave.read_text())["mirrors"][1]["name"] == "mirror 1"

    gw = open_window(level, GameKeys)
    try:
        gw.hud_visible = True
        show(gw)
        assert any("Ctrl+R restores" in line for line in gw.hud.text), gw.hud.text
        assert _mirror_names(gw) == ["north"]
        press(gw, gw.keys.R, gw.keys.MOD_CTRL)
        assert "restored" in gw.message and _mirror_names(gw) == ["north", "mirror 1"]
        assert gw.hooks.editor.unsaved
        press(gw, gw.keys.S, gw.keys.MOD_CTRL)
        assert gw.message.startswith("saved") and not autosave.exists()
        assert [m["name"] for m in json.loads(level.read_text())["mirrors"]] == [
            "north", "mirror 1"
        ]  # fmt: skip
        press(gw, gw.keys.Q)  # nothing unsaved: quits at once
        assert not gw.running
    finally:
        gw.close()


def test_an_outside_edit_waits_while_the_editor_holds_unsaved_edits(display, tmp_path):
    from game.editor import GameKeys

    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    gw = open_window(level, GameKeys)
    try:
        key = gw.keys
        press(gw, key.N)
        outside = json.loads(level.read_text())
        outside["mirrors"][0]["reflection"] = "planar"
        level.write_text(json.dumps(outside))
        _touch_later(level, 5)
        gw.frame(1.0)
        assert "changed on disk" in gw.message and "F5 reloads" in gw.message
        assert _mirror_names(gw) == ["north", "mirror 1"]  # not reloaded over the edits
        press(gw, key.S, key.MOD_CTRL)
        assert "changed on disk since it was loaded: not saved" in gw.message
        assert json.loads(level.read_text()) == outside  # the outside edit is kept
        press(gw, key.S, key.MOD_CTRL | key.MOD_SHIFT)
        copy = tmp_path / "one_mirror-2.json"
        assert gw.message.startswith(f"saved {copy}")
        assert [m["name"] for m in json.loads(copy.read_text())["mirrors"]] == ["north", "mirror 1"]
        press(gw, key.F5)
        assert "level reloaded" in gw.message
        assert gw.engine.level.level.mirrors[0].reflection == "planar"
        assert _mirror_names(gw) == ["north"]
    finally:
        gw.close()


def test_undo_and_redo_keys_in_the_window(display, tmp_path):
    from game.editor import GameKeys

    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    gw = open_window(level, GameKeys)
    try:
        key = gw.keys
        press(gw, key.N)
        press(gw, key.EQUAL)
        press(gw, key.Z, key.MOD_CTRL)
        press(gw, key.Z, key.MOD_CTRL)
        assert _mirror_names(gw) == ["north"] and not gw.hooks.editor.unsaved
        press(gw, key.Z, key.MOD_CTRL | key.MOD_SHIFT)
        assert _mirror_names(gw) == ["north", "mirror 1"]
        press(gw, key.Y, key.MOD_CTRL)
        assert "mirror 1: dynamic 1.32x2.20" in gw.hooks.editor.status()
        show(gw)
        assert gw.ctx.error == "GL_NO_ERROR"
    finally:
        gw.close()


def test_shift_tab_as_the_x_server_sends_it_selects_back(display, tmp_path):
    """Shift+Tab through the X server's own keymap (ISO_Left_Tab), not pyglet's constant."""
    from pyglet.libs.x11 import xlib

    from game.editor import GameKeys

    gw = open_window(SHOWCASE, GameKeys)
    try:
        win = gw.window
        tab = xlib.XKeysymToKeycode(win._x_display, 0xFF09)  # XK_Tab's keycode

        def x_key(kind: int, state: int) -> None:
            ev = xlib.XEvent()
            ev.type = kind
            ev.xkey.display, ev.xkey.window = win._x_display, win._window
            ev.xkey.keycode, ev.xkey.state = tab, state
            win.dispatch_platform_event(ev)
            win.dispatch_events()

        x_key(xlib.KeyPress, xlib.ShiftMask)
        x_key(xlib.KeyRelease, xlib.ShiftMask)
        assert gw.message.startswith("sky window"), gw.message  # back from none: the last
        x_key(xlib.KeyPress, 0)
        x_key(xlib.KeyRelease, 0)
        assert gw.message == "selection cleared"
    finally:
        gw.close()


def test_status_messages_last_seconds_not_frames(display, monkeypatch):
    from engine.platform import window as window_module

    gw = open_window(ONE_MIRROR)
    try:
        now = [1000.0]
        monkeypatch.setattr(window_module.time, "monotonic", lambda: now[0])
        gw.say("hello")
        for _ in range(50):
            gw.frame(STEP)
        assert "hello" in gw.hud_lines()  # 50 frames: still there
        now[0] += window_module.MESSAGE_S + 0.01
        assert "hello" not in gw.hud_lines()
    finally:
        gw.close()


def test_a_frame_the_gpu_cannot_draw_is_one_line_and_the_edits_stay(display, tmp_path, capsys):
    from game.editor import GameKeys

    level = tmp_path / "one_mirror.json"
    shutil.copy(ONE_MIRROR, level)
    gw = open_window(level, GameKeys)
    try:
        press(gw, gw.keys.N)

        def incomplete(*args, **kwargs):
            raise RuntimeError("layered framebuffer incomplete (status 0x8cd6)")

        real = gw.engine.render.render_frame
        gw.engine.render.render_frame = incomplete
        assert gw.frame(STEP) is False and gw.running
        assert gw.message.startswith("cannot draw the frame: RuntimeError: layered framebuffer")
        assert capsys.readouterr().out.count("cannot draw the frame") == 1
        gw.engine.render.render_frame = real
        assert gw.hooks.editor.unsaved and _mirror_names(gw) == ["north", "mirror 1"]
    finally:
        gw.close()


def _fake_controllers():
    """A ControllerManager and controllers as pyglet's: events and pollable sticks."""
    import pyglet.event
    from pyglet.math import Vec2

    class Manager(pyglet.event.EventDispatcher):
        def __init__(self) -> None:
            self.pads: list = []

        def get_controllers(self) -> list:
            return list(self.pads)

    Manager.register_event_type("on_connect")
    Manager.register_event_type("on_disconnect")

    class Pad(pyglet.event.EventDispatcher):
        def __init__(self, name: str) -> None:
            self.name, self.opened_on, self.closed = name, None, False
            self.leftanalog = self.rightanalog = Vec2()  # as pyglet 2.1 creates them
            self.lefttrigger, self.leftstick = 0.0, False

        def open(self, window=None, exclusive=False) -> None:
            self.opened_on, self.closed = window, False

        def close(self) -> None:
            self.closed = True

    for event in ("on_button_press", "on_button_release", "on_dpad_motion", "on_stick_motion"):
        Pad.register_event_type(event)
    return Manager(), Pad, Vec2


def test_a_gamepad_plugged_in_while_playing_walks_looks_and_presses_keys(display, capsys):
    from engine.components import Player
    from engine.platform.window import GameWindow

    manager, Pad, Vec2 = _fake_controllers()
    gw = GameWindow(load_level(ONE_MIRROR), SIZE, capture_mouse=False, controllers=manager)
    gw.hud_visible = False
    try:
        gw.frame(STEP)
        assert gw.gamepad.controller is None and "gamepad" not in capsys.readouterr().out
        pad, spare = Pad("Fake Pad"), Pad("Spare Pad")
        manager.pads.append(pad)
        manager.dispatch_event("on_connect", pad)  # as pyglet's manager says it
        gw.frame(STEP)
        said = "gamepad connected: Fake Pad (left stick walks, right stick looks)"
        assert said in gw.hud_lines() and said in capsys.readouterr().out
        assert pad.opened_on is gw.window

        start = gw.engine.player_transform().position.copy()
        pad.left_analog = Vec2(0.0, 1.0)  # pyglet updates left_analog: full forward
        gw.frame(0.25)
        walked = gw.engine.player_transform().position - start
        assert walked[2] == pytest.approx(-0.75, abs=1e-3)  # 3 m/s for 0.25 s, like W
        pad.left_analog = Vec2(0.0, 0.0)
        pad.right_analog = Vec2(1.0, 0.0)  # full right for a quarter second
        gw.engine.world.activate()
        yaw = next(p.yaw for _, p in esper.get_component(Player))
        gw.frame(0.25)
        gw.engine.world.activate()
        turned = (yaw - next(p.yaw for _, p in esper.get_component(Player))) % 360
        assert turned == pytest.approx(30.0, abs=0.5)  # 120 degrees a second, to the right
        pad.right_analog = Vec2(0.0, 0.0)

        pad.dispatch_event("on_button_press", pad, "a")  # a button is a key
        assert "gamepad_a" in gw.engine.input.pressed and "gamepad_a" in gw.engine.input.held
        pad.dispatch_event("on_button_release", pad, "a")
        assert "gamepad_a" not in gw.engine.input.held
        start = gw.engine.player_transform().position.copy()
        pad.dispatch_event("on_dpad_motion", pad, Vec2(0, -1))  # the d-pad walks like arrows
        gw.frame(0.25)
        pad.dispatch_event("on_dpad_motion", pad, Vec2(0, 0))
        back = gw.engine.player_transform().position - start  # turned 30 degrees right above
        np.testing.assert_allclose(back, [-0.75 * np.sin(np.radians(30)), 0, 0.75 * np.cos(
            np.radians(30))], atol=2e-3)  # fmt: skip

        manager.pads.append(spare)  # a second pad waits while the first is used
        pad.left_analog = Vec2(0.0, 1.0)
        manager.pads.remove(pad)  # pulled out: noticed on the next look, with no event
        gw.frame(0.5)
        out = capsys.readouterr().out
        assert "gamepad disconnected: Fake Pad" in out and pad.closed
        assert "gamepad connected: Spare Pad" in out and gw.gamepad.controller is spare
        start = gw.engine.player_transform().position.copy()
        gw.frame(0.25)  # the unplugged stick pushed forward no longer walks
        np.testing.assert_allclose(gw.engine.player_transform().position, start, atol=1e-5)
        manager.pads.remove(spare)
        manager.dispatch_event("on_disconnect", spare)
        assert gw.gamepad.controller is None and spare.closed
        gw.frame(STEP)
        assert "gamepad disconnected: Spare Pad" in gw.hud_lines()
    finally:
        gw.close()


def test_the_frame_rate_starts_with_the_second_frame(display):
    # The first frame's dt is the time since the loop began (next to nothing: the
    # HUD read 362844.7 fps for its first quarter second); the meter starts after it.
    gw = open_window(ONE_MIRROR)
    try:
        show(gw, dt=1e-6)
        assert gw.meter.shown == (0.0, 0.0)
        show(gw, dt=0.05)
        assert gw.meter.shown[0] == pytest.approx(20.0)
    finally:
        gw.close()
