"""The game window: a pyglet window running an :class:`Engine` in first person.

The only module importing pyglet's window, and only when a window is opened
(importing pyglet's window with no display raises, and ``funhouse render`` must
work on a server). Events become :class:`InputState` keys named as in
:data:`engine.input.BINDINGS`; the simulation advances in fixed 1/60 s steps
while every window frame is rendered on the window's own GL context and copied
to the screen. Game keys (mirror toggles, the level editor) come from *hooks*
made by the game, because the engine never imports the game.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import esper
import numpy as np
from PIL import Image

from engine.app import STEP, Engine
from engine.components import Mirror, Player
from engine.errors import DisplayUnavailableError, FunhouseError, GLUnavailableError
from engine.hotreload import POLL_S, HotReload
from engine.level.loader import LoadedLevel, load_level
from engine.math3d import rotation_ypr
from engine.platform.gamepad import Gamepads, controller_manager
from engine.platform.hud import Hud, PassTimes, pass_lines, project_outline, wrap
from engine.text import shown

NO_DISPLAY = (
    "no display: `funhouse play` needs a window; "
    "use `funhouse render LEVEL -o shot.png` to render headless"
)
PROFILE_EVERY = 4  # the HUD's pass times: GPU timer queries in one frame of this many
HUD_REFRESH_S = 0.25  # how often the HUD's numbers change (the image is rebuilt then)
MESSAGE_S = 4.0  # how long a status message stays on the HUD, in seconds (not frames)
MAX_ERROR_LINES = 12  # HUD lines the errors may take once wrapped
METER_S = 1.0  # the frame rate shown is over the frames of about this last second
MAX_FRAME_S = 0.5  # the most real time one frame may simulate (see FixedStep)
SCALES = (0.25, 1.0)  # the least and most --scale: the render size over the window's
# keys that do not count as "another key" after a refused quit (modifiers alone)
SILENT_KEYS = frozenset(
    ("lshift", "rshift", "lctrl", "rctrl", "lalt", "ralt", "lmeta", "rmeta", "lwindows",
     "rwindows", "lcommand", "rcommand", "capslock", "numlock")
)  # fmt: skip


class WindowHooks(Protocol):
    """What the game adds to the window: its keys, HUD lines and outlines."""

    def on_key(self, key: str, ctrl: bool, shift: bool) -> str | None:
        """A key the window does not use itself; a status message, or None if unused."""

    def hud_lines(self) -> list[str]: ...

    def outlines(self) -> list[np.ndarray]:
        """Closed polygons in world space (N, 3) to outline, e.g. the selected mirror."""

    # Optional (looked up with getattr): what the game holds that quitting or a
    # reload would lose.
    # quit_hold() -> str | None: why quitting now loses work (asked once; None: quit)
    # reload_hold() -> str | None: why an edited file must wait for F5 (None: reload)
    # tick(dt) -> None: once a frame (the editor's autosave)
    # on_quit() -> None: the window is about to close


HooksFactory = Callable[[Engine], WindowHooks]


@dataclass
class FixedStep:
    """Turns real frame times into whole simulation steps of ``step`` seconds.

    The remainder carries over to the next frame, so the simulation runs at the
    same speed at any frame rate down to ``1 / max_frame`` frames a second (a
    slow frame simulates several steps; they do not render, so they cost next
    to nothing). A longer frame or a stall (a dragged window, a debugger)
    counts as ``max_frame`` seconds instead of fast-forwarding: at most
    ``max_frame / step`` steps a frame, so slow steps cannot spiral.
    """

    step: float = STEP
    max_frame: float = MAX_FRAME_S
    acc: float = 0.0

    def advance(self, dt: float) -> int:
        self.acc += min(max(dt, 0.0), self.max_frame)
        n = int((self.acc + 1e-9) // self.step)
        self.acc = max(self.acc - n * self.step, 0.0)
        return n


@dataclass
class Meter:
    """Frame rate and frame time over the last ``window`` seconds of frames,
    shown at a readable pace.

    A mean over time, not over a count of frames: at 0.4 frames a second the
    first frames say so at once, and a fast start (the first frames of an
    empty level) leaves the figure within a second.
    """

    window: float = METER_S
    shown: tuple[float, float] = (0.0, 0.0)
    refreshed: bool = False  # whether the last add() refreshed ``shown``
    _frames: deque = field(default_factory=deque)  # (dt, work ms) of the last frames
    _span: float = 0.0  # the dts in _frames, summed
    _since: float = 0.0

    @property
    def fps(self) -> float:
        return len(self._frames) / self._span if self._span > 0 else 0.0

    @property
    def ms(self) -> float:
        return sum(ms for _, ms in self._frames) / len(self._frames) if self._frames else 0.0

    def add(self, dt: float, work_ms: float) -> None:
        dt = max(dt, 0.0)
        self._frames.append((dt, work_ms))
        self._span += dt
        while len(self._frames) > 1 and self._span - self._frames[0][0] >= self.window:
            self._span -= self._frames.popleft()[0]
        self._since += dt
        self.refreshed = self._since >= HUD_REFRESH_S or self.shown == (0.0, 0.0)
        if self.refreshed:
            self.shown, self._since = (self.fps, self.ms), 0.0


def _import_pyglet() -> Any:
    """pyglet with its window module, or DisplayUnavailableError (never a traceback)."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise DisplayUnavailableError(NO_DISPLAY)
    import pyglet

    if "pyglet.gl" not in sys.modules:
        pyglet.options["shadow_window"] = False  # one GL context: the window's own
    try:
        import pyglet.window
    except Exception:
        raise DisplayUnavailableError(NO_DISPLAY) from None
    return pyglet


def _open_window(pyglet: Any, size: tuple[int, int], caption: str, visible: bool) -> Any:
    """A resizable window with an OpenGL 4.3 core context (or the best the display has)."""
    gl = pyglet.gl
    wanted = gl.Config(
        major_version=4, minor_version=3, forward_compatible=True, double_buffer=True, depth_size=24
    )
    for config in (wanted, gl.Config(double_buffer=True, depth_size=24)):
        try:
            return pyglet.window.Window(
                *size, caption=caption, resizable=True, vsync=False, config=config,
                visible=visible,
            )  # fmt: skip
        except pyglet.window.NoSuchConfigException:
            continue
        except Exception as exc:
            if type(exc).__name__ == "NoSuchDisplayException":
                raise DisplayUnavailableError(NO_DISPLAY) from None
            raise
    raise GLUnavailableError("the display offers no OpenGL context Funhouse can use (needs 4.3)")


def screenshot_path(folder: Path, now: time.struct_time | None = None) -> Path:
    """``funhouse-YYYYmmdd-HHMMSS.png`` in ``folder``, never overwriting a file."""
    stem = time.strftime("funhouse-%Y%m%d-%H%M%S", now or time.localtime())
    path, n = folder / f"{stem}.png", 2
    while path.exists():
        path, n = folder / f"{stem}-{n}.png", n + 1
    return path


class GameWindow:
    """A level in a window: first-person controls, HUD, screenshots, live reload."""

    def __init__(
        self,
        level: LoadedLevel,
        size: tuple[int, int] = (1280, 720),
        hooks: HooksFactory | None = None,
        *,
        capture_mouse: bool = True,
        visible: bool = True,
        scale: float = 1.0,
        quality: str = "auto",
        controllers: Any = None,
    ) -> None:
        """``controllers``: where game controllers come from (a pyglet
        ControllerManager or a test's fake); by default the platform's."""
        if not SCALES[0] <= scale <= SCALES[1]:
            raise FunhouseError(
                f"--scale must be between {SCALES[0]:g} and {SCALES[1]:g}, got {scale:g}"
            )
        self.scale = scale
        pyglet = _import_pyglet()
        self.pyglet = pyglet
        self.keys = pyglet.window.key
        title = f"Funhouse - {level.level.name}"
        self.window = _open_window(pyglet, size, title, visible)
        try:
            self.window.switch_to()
            from engine.gl.backend import GLBackend
            from engine.gl.context import window_context

            self.ctx = window_context()
            self.backend = GLBackend(self.ctx, quality=quality)
        except BaseException:
            self.window.close()
            raise
        self.hooks_factory = hooks
        self.hooks: WindowHooks | None = None
        self.engine: Engine = self._start(level)
        self.clock = FixedStep()
        self.meter = Meter()
        self.hud = Hud(self.framebuffer_size())
        self.hud_visible = True
        self._drawn_once = False  # a frame shown: the meter times the ones after it
        # The HUD's lines as last shown: made again at the meter's pace, or at once
        # after input (a key can change what they say). Made every frame, the
        # counts changed the text every frame, and drawing it (Pillow) and the
        # lines themselves (the toggles' and the editor's state, the pass times'
        # wrapping) cost the showcase's window ~12 ms a frame at 1280x720.
        self._lines: list[str] | None = None
        self._lines_passes: object = None  # the pass times they show (None: none yet)
        self.pass_times = PassTimes(HUD_REFRESH_S)
        self._timed_passes: list[str] | None = None  # the passes of the frame being timed
        self._profiling, self._profile_frame = False, 0  # pass times wanted; frames since
        self._untimed_s = 0.0  # seconds of frames since the pass times last took one
        self.running = True
        self.minimized = False
        self.captured = False
        self.closed = False
        self.message, self._message_until = "", 0.0
        self._quit_armed = False  # a quit was asked for and refused once (unsaved work)
        self._shader_error_said: str | None = None  # the last shader error printed
        self._render_error: str | None = None  # why the last frame could not be drawn
        self.screenshot_dir = Path.cwd()
        self.last_screenshot: Path | None = None
        self._want_screenshot = False
        self.hot = HotReload(self.engine, POLL_S, apply=self.reload, hold=self._reload_hold)
        manager = controllers if controllers is not None else controller_manager()
        self.gamepad = Gamepads(manager, lambda: self.engine.input, self.window)
        self.window.push_handlers(self)
        if capture_mouse:
            self.capture(True)

    # -- engine ------------------------------------------------------------------
    def _start(self, level: LoadedLevel) -> Engine:
        engine = Engine(self.backend, size=self.render_size())
        try:
            engine.load(level)
            self.hooks = self.hooks_factory(engine) if self.hooks_factory else None
        except BaseException:
            engine.close()
            raise
        return engine

    @property
    def level_error(self) -> list[str]:
        """The problems of the last broken level edit (the running level is the last good one)."""
        return self.hot.level_problems

    def framebuffer_size(self) -> tuple[int, int]:
        w, h = self.window.get_framebuffer_size()
        return max(int(w), 1), max(int(h), 1)

    def render_size(self) -> tuple[int, int]:
        """The size the scene is rendered at: the window's, times ``scale``
        (the frame is then drawn filtered onto the whole window)."""
        w, h = self.framebuffer_size()
        return max(int(round(w * self.scale)), 1), max(int(round(h * self.scale)), 1)

    def reload(self, loaded: LoadedLevel) -> None:
        """Swap in a new version of the level; the player keeps where they stand.

        The new engine is built before the old one goes: one that fails to build
        leaves the last good level (and the game's hooks on it) running.
        """
        old, old_hooks = self.engine, self.hooks
        pose = _player_pose(old)
        try:
            engine = self._start(loaded)
        except BaseException:
            self.hooks = old_hooks
            old.world.activate()
            raise
        old.close()
        self.engine = engine
        engine.world.activate()
        if pose is not None:
            _set_player_pose(self.engine, *pose)
        if hasattr(self, "hot"):
            self.hot.engine = engine

    # -- the frame ---------------------------------------------------------------
    def frame(self, dt: float) -> bool:
        """Advance ``dt`` seconds of real time and draw; False when nothing was shown."""
        start = time.perf_counter()
        self.window.switch_to()
        self._poll(dt)
        engine = self.engine
        self.gamepad.update()
        steps = self.clock.advance(dt)
        engine.render.enabled = False  # simulate without drawing; draw once below
        try:
            for _ in range(steps):
                engine.step(STEP)
        finally:
            engine.render.enabled = True
        if self.minimized:
            return False
        engine.world.activate()
        self._profile(self.hud_visible)
        try:
            engine.render.render_frame()
        except Exception as exc:  # e.g. a GPU allocation (moderngl.Error): never a crash
            return self._render_failed(exc)
        self._render_error = None
        self._collect_pass_times(dt)
        self._say_shader_error()
        if self._want_screenshot:
            self._write_screenshot()
        if engine.size != self.render_size():  # rendered for the size before a resize
            return False
        overlay = self._overlay()
        shown = self.backend.present(self.framebuffer_size(), overlay, self.hud.rect)
        # The first frame's dt is no frame's length (the time since the loop began:
        # next to nothing, a frame rate of thousands on the HUD): the meter starts after it.
        if self._drawn_once:
            self.meter.add(dt, (time.perf_counter() - start) * 1000.0)
        self._drawn_once = True
        return shown

    def read_screen(self) -> np.ndarray:
        """What the window shows (its back buffer) as (H, W, 3) uint8, top row first."""
        self.window.switch_to()
        self.ctx.screen.use()  # pyglet reads GL_BACK, which only the default framebuffer has
        buf = self.pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
        data = np.frombuffer(buf.get_data("RGB", buf.width * 3), np.uint8)
        return data.reshape(buf.height, buf.width, 3)[::-1].copy()

    def run(self) -> None:
        """The event loop: events, one frame, flip; until Esc twice, Q or the close button."""
        last = time.perf_counter()
        while self.running:
            self.window.dispatch_events()
            if not self.running:
                break
            now = time.perf_counter()
            dt, last = now - last, now
            if self.frame(dt):
                self.window.flip()
            else:
                time.sleep(0.02)  # minimised: do not spin

    def close(self) -> None:
        """Release GL objects and the window; a pending GL error is read, not raised."""
        if self.closed:
            return
        self.closed = True
        self.window.switch_to()
        self.gl_error = self.ctx.error  # reading clears it (window.close() could raise on it)
        self.gamepad.close()
        self.engine.close()
        self.backend.release()
        self.gl_error_at_close = self.ctx.error
        with contextlib.suppress(Exception):
            self.window.set_exclusive_mouse(False)
        self.window.close()
        self.ctx.release()

    # -- HUD ---------------------------------------------------------------------
    def say(self, text: str) -> None:
        """A status message: on the console and, for a few seconds, on the HUD."""
        self.message, self._message_until = text, time.monotonic() + MESSAGE_S
        self._lines = None
        print(text, flush=True)

    def _profile(self, on: bool) -> None:
        """GPU timer queries around every pass while the HUD shows their times: in
        one frame of PROFILE_EVERY (the first at once), as they cost llvmpipe
        ~1.2 ms a frame in the showcase's window."""
        if on != self._profiling:
            self._profiling, self._profile_frame, self._untimed_s = on, 0, 0.0
            self.pass_times.reset()  # times from an earlier showing are stale
        self.backend.profile = on and self._profile_frame % PROFILE_EVERY == 0
        self._profile_frame += 1

    def _collect_pass_times(self, dt: float) -> None:
        """After a frame: the GPU times of the frame before it.

        The backend reads a frame's queries back when the next frame begins, not
        right after each pass: the CPU waits at most for the previous frame to finish.
        """
        self._untimed_s += dt
        if self._timed_passes is not None:  # (the time since the last add: PassTimes' clock)
            self.pass_times.add(self._timed_passes, self.backend.last_pass_ms, self._untimed_s)
            self._untimed_s = 0.0
        self._timed_passes = self.engine.render.report.pass_names if self.backend.profile else None

    def pass_lines(self) -> list[str]:
        """The HUD's pass times, or the passes of the last frame before any is timed."""
        shown = self.pass_times.shown
        if shown is None:
            return pass_lines(self.engine.render.report.pass_names, None, self.hud.fits)
        return pass_lines(*shown, fits=self.hud.fits)

    def hud_lines(self) -> list[str]:
        engine, stats = self.engine, self.backend.stats
        engine.world.activate()
        fps, ms = self.meter.shown
        mirrors = len(esper.get_component(Mirror))
        entities = sum(1 for _ in esper.get_entities())
        w, h = engine.size
        scaled = f" (x{self.scale:g} of {self.hud.size[0]}x{self.hud.size[1]})"
        scaled = scaled if self.scale != 1 else ""
        lines = [
            f"{fps:5.1f} fps  {ms:5.1f} ms   {w}x{h}{scaled}  quality {self.backend.quality.label}",
            f"entities {entities}  mirrors {mirrors}  scene passes {stats.scene_passes}"
            f"  draws {stats.draw_calls}",
            *self.pass_lines(),
        ]
        budget = engine.render.budget_report
        if budget is not None:
            median, worst = budget.staleness
            lines.append(  # the age: frames since each face of a seen budget mirror was drawn
                f"budget {budget.faces} faces ~{budget.spent_ms:.1f} ms, age {median:.0f} (worst {worst})"
            )
        if self.hooks is not None:
            lines += self.hooks.hud_lines()
        if not self.captured:
            lines.append("click to look around (Esc or Q quits)")
        if self.message and time.monotonic() < self._message_until:
            lines.append(self.message)
        lines.append("F1 hides this  |  docs/controls.md lists every key")
        return lines

    def hud_errors(self) -> list[str]:
        """Shader and level errors, wrapped to the HUD's width (a path is long)."""
        errors = []
        if self.backend.programs.error:
            errors.append(f"shader: {self.backend.programs.error}")
        errors += [f"level: {line}" for line in self.level_error]
        lines = [row for text in errors for part in text.splitlines() for row in wrap(
            part[:2000], self.hud.fits)]  # fmt: skip
        if len(lines) > MAX_ERROR_LINES:
            lines = lines[: MAX_ERROR_LINES - 1] + [f"(+{len(lines) - MAX_ERROR_LINES + 1} lines)"]
        return lines

    def _overlay(self) -> np.ndarray | None:
        """The HUD at the window's own resolution (sharp whatever ``scale`` is)."""
        self.hud.size = self.framebuffer_size()
        outlines = []
        camera = self.engine.render.main_camera()
        view_proj = camera.proj @ camera.view
        for poly in self.hooks.outlines() if self.hooks else []:
            px = project_outline(poly, view_proj, self.hud.size)
            if px is not None:
                outlines.append(px)
        if not self.hud_visible:  # errors stay visible: they say why an edit did nothing
            return self.hud.image([], self.hud_errors(), outlines)
        # The pass times keep their own clock: taken up with the meter's, except the
        # first ones after the HUD appears (shown at once).
        first = self._lines_passes is None and self.pass_times.shown is not None
        if self._lines is None or self.meter.refreshed or first:
            self._lines, self._lines_passes = self.hud_lines(), self.pass_times.shown
        return self.hud.image(self._lines, self.hud_errors(), outlines)

    # -- screenshots and live reload ---------------------------------------------
    def _write_screenshot(self) -> None:
        self._want_screenshot = False
        path = screenshot_path(self.screenshot_dir)
        try:
            Image.fromarray(self.backend.read_frame()[..., :3], "RGB").save(path)
        except OSError as exc:
            self.say(f"screenshot failed: {path}: {exc.strerror or exc}")
            return
        self.last_screenshot = path
        self.say(f"screenshot: {path}")

    def _poll(self, dt: float) -> None:
        """Pick up edited shader files and level files (engine/hotreload.py: a
        broken edit keeps the old one) and controllers plugged in or out; shader
        errors go to the console too."""
        message = self.hot.poll(dt)
        if message:
            self.say(message)
            self._shader_error_said = self.backend.programs.error
        for said in self.gamepad.poll(dt):  # a controller plugged in or pulled out
            self.say(said)
        tick = getattr(self.hooks, "tick", None)
        if tick is not None:
            self.engine.world.activate()
            said = self._hook_call(tick, dt)
            if said:
                self.say(said)

    def _render_failed(self, exc: BaseException) -> bool:
        """A frame the GPU could not draw (out of memory, an incomplete
        framebuffer): said once, in one line; nothing is lost and the next
        frame tries again (an undo can take back what asked too much)."""
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        text = f"{type(exc).__name__}: {shown(text, 200)}" if text else type(exc).__name__
        line = f"cannot draw the frame: {text} (Ctrl+Z undoes the last edit)"
        if line != self._render_error:
            self._render_error = line
            self.say(line)
        return False

    def _say_shader_error(self) -> None:
        """A shader error that came up while drawing (a variant built for a new
        scene setup) is printed once, as a reload's is."""
        error = self.backend.programs.error
        if error and error != self._shader_error_said:
            print(f"shader: {error}", flush=True)
        self._shader_error_said = error

    def _reload_hold(self) -> str | None:
        hold = getattr(self.hooks, "reload_hold", None)
        return hold() if hold is not None else None

    def _hook_call(self, fn: Callable[..., Any], *args: Any) -> Any:
        """A hook's answer; its FunhouseError becomes a status message (the rest of
        its lines go to the console), never a crash of the window."""
        try:
            return fn(*args)
        except FunhouseError as exc:
            text, *rest = str(exc).splitlines() or [type(exc).__name__]
            for line in rest:
                print(line, flush=True)
            self.say(text)
            return None

    # -- input -------------------------------------------------------------------
    def key_name(self, symbol: int) -> str:
        """The key's name as engine.input names keys. A keysym pyglet has no
        name for arrives as a user key (the keycode): X11 sends Shift+Tab as
        ISO_Left_Tab, so such a key is named by the keycode's unshifted keysym."""
        if symbol >> 32:
            symbol = self._base_keysym(symbol >> 32) or symbol
        return self.keys.symbol_string(symbol).lower()

    def _base_keysym(self, keycode: int) -> int | None:
        display = getattr(self.window, "_x_display", None)
        if display is None:
            return None
        try:
            from pyglet.libs.x11 import xlib

            base = int(xlib.XKeycodeToKeysym(display, keycode, 0))
        except Exception:  # not X11, or no such keycode
            return None
        return base if self.keys.symbol_string(base) != str(base) and base else None

    def capture(self, on: bool) -> None:
        """Capture the pointer for mouse look (or give it back)."""
        self.captured = on
        self._lines = None  # the HUD says whether it is
        self.window.set_exclusive_mouse(on)

    def quit(self) -> None:
        """Q, Esc Esc or the close button: once more when the game holds unsaved
        work (the game says what and where its autosave is)."""
        hold = getattr(self.hooks, "quit_hold", None)
        if not self._quit_armed and hold is not None:
            self.engine.world.activate()
            reason = self._hook_call(hold)
            if reason:
                self._quit_armed = True
                self.say(reason)
                return
        on_quit = getattr(self.hooks, "on_quit", None)
        if on_quit is not None:
            self.engine.world.activate()
            self._hook_call(on_quit)
        self.running = False

    def on_key_press(self, symbol: int, modifiers: int) -> bool:
        k = self.keys
        name = self.key_name(symbol)
        ctrl = bool(modifiers & (k.MOD_CTRL | k.MOD_COMMAND))
        shift = bool(modifiers & k.MOD_SHIFT)
        quitting = (name == "escape" and not self.captured) or (name == "q" and not ctrl)
        self._lines = None  # what the HUD says may change with any key
        if not quitting and name not in SILENT_KEYS:
            self._quit_armed = False  # "press again to quit" means again, not later
        if name == "escape":
            if self.captured:
                self.capture(False)
                self.say("pointer released: Esc again or Q quits, click to look again")
            else:
                self.quit()
        elif name == "q" and not ctrl:
            self.quit()
        elif name == "f5":
            self.say(self.hot.accept() or "nothing to reload (the level file has not changed)")
        elif name == "f1":
            self.hud_visible = not self.hud_visible
        elif name == "f12":
            self._want_screenshot = True
        else:
            if not ctrl:  # Ctrl+S saves; it must not also walk backwards
                self.engine.input.press(name)
            if self.hooks is not None:
                self.engine.world.activate()
                text = self._hook_call(self.hooks.on_key, name, ctrl, shift)  # e.g. a failed save
                if text:
                    self.say(text)
        return True  # handled: pyglet's default closes the window on Esc

    def on_key_release(self, symbol: int, modifiers: int) -> bool:
        self.engine.input.release(self.key_name(symbol))
        return True

    def on_mouse_motion(self, x: int, y: int, dx: float, dy: float) -> None:
        if self.captured:
            self.engine.input.mouse_dx += dx
            self.engine.input.mouse_dy += dy

    def on_mouse_drag(self, x: int, y: int, dx: float, dy: float, buttons: int, mods: int) -> None:
        self.on_mouse_motion(x, y, dx, dy)

    def on_mouse_press(self, x: int, y: int, button: int, modifiers: int) -> None:
        if not self.captured:
            self.capture(True)

    def on_deactivate(self) -> None:
        """Focus lost: keys released elsewhere never reach us, so let go of them all."""
        self.engine.input.held.clear()
        self.engine.input.mouse_dx = self.engine.input.mouse_dy = 0.0
        if self.captured:
            self.capture(False)

    def on_resize(self, width: int, height: int) -> bool:
        if width <= 0 or height <= 0:
            self.minimized = True  # nothing to draw into; keep simulating
        else:
            self.minimized = False
            self.engine.resize(self.render_size())
        return True  # handled: pyglet's default would set its own viewport/projection

    def on_hide(self) -> None:
        self.minimized = True

    def on_show(self) -> None:
        self.minimized = False

    def on_close(self) -> bool:
        self.quit()
        return True


def _player_pose(engine: Engine) -> tuple[np.ndarray, float, float] | None:
    engine.world.activate()
    for _, player in esper.get_component(Player):
        tf = engine.player_transform()
        return (tf.position.copy(), player.yaw, player.pitch) if tf is not None else None
    return None


def _set_player_pose(engine: Engine, position: np.ndarray, yaw: float, pitch: float) -> None:
    engine.world.activate()
    tf = engine.player_transform()
    for _, player in esper.get_component(Player):
        player.yaw, player.pitch = yaw, pitch
    if tf is not None:
        tf.position[:] = position
        tf.rotation[:] = rotation_ypr([yaw, 0.0, 0.0])


def run_window(
    level: str | Path | LoadedLevel,
    size: tuple[int, int] = (1280, 720),
    hooks: HooksFactory | None = None,
    scale: float = 1.0,
    quality: str = "auto",
) -> None:
    """Open the level in a window and run until the player quits."""
    loaded = level if isinstance(level, LoadedLevel) else load_level(level)
    window = GameWindow(loaded, size, hooks, scale=scale, quality=quality)
    print(
        "Funhouse: WASD/arrows move, mouse looks, Shift runs, Esc frees the pointer, "
        "F1 HUD, F12 screenshot, Q quits (docs/controls.md)",
        flush=True,
    )
    try:
        window.run()
    finally:
        window.close()
