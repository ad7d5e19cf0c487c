"""Hot reload while playing: shader files and the level file (the window's one watcher).

Saving a shader or the level reloads it on the next poll. A broken edit never
stops the game: the last good version keeps running and the error (file and
place) is returned for the HUD and the console. A level edit that arrives
while someone holds unsaved edits of that level waits for a yes
(:meth:`HotReload.accept`) instead of reloading over them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from engine.errors import FunhouseError, LevelError
from engine.level.loader import LoadedLevel, load_level
from engine.text import shown

POLL_S = 0.5  # seconds between looks at the files
MAX_PROBLEM_LINES = 3  # level problems kept for the HUD; the rest are counted


def file_stamp(path: Any) -> tuple[int, int] | None:
    """(mtime in ns, size) of a file, or None: an edit changes one or the other."""
    try:
        st = path.stat()
    except (OSError, ValueError):
        return None
    return st.st_mtime_ns, st.st_size


@dataclass
class HotReload:
    """Watches the engine's level and shaders; ``poll`` once a frame."""

    engine: Any  # engine.app.Engine, or anything with .level, .backend and .reload
    interval: float = POLL_S
    apply: Callable[[LoadedLevel], None] | None = None  # puts a new version in (engine.reload)
    hold: Callable[[], str | None] | None = None  # why a new version must wait, if it must
    error: str | None = None  # the current problem, shown until fixed
    level_problems: list[str] = field(default_factory=list)  # the last broken edit's, for the HUD
    pending: LoadedLevel | None = None  # a new version waiting for accept()
    _stamp: tuple[int, int] | None = None
    _due: float = 0.0

    def __post_init__(self) -> None:
        self.rebase()

    def rebase(self) -> None:
        """The level file as it is now is the running one (after a load or our own save)."""
        level = self.engine.level
        self._stamp = file_stamp(level.path) if level else None

    def poll(self, dt: float = 0.0, force: bool = False) -> str | None:
        """Advance ``dt`` seconds; every ``interval`` (or with ``force``) check the
        files. Returns a one-line message when something happened."""
        self._due -= dt
        if not force and self._due > 0:
            return None
        self._due = self.interval
        messages = [m for m in (self._shaders(), self._level()) if m]
        return " | ".join(messages) if messages else None

    def accept(self) -> str | None:
        """Reload the waiting version (the user said yes); None when none waits."""
        loaded, self.pending = self.pending, None
        return self._apply(loaded) if loaded is not None else None

    def _shaders(self) -> str | None:
        poll = getattr(self.engine.backend, "reload_shaders", None)
        if poll is None:
            return None
        try:
            changed, error = poll()
        except Exception as exc:  # a driver surprise must not end the game
            changed, error = False, f"{type(exc).__name__}: {shown(str(exc), 200)}"
        if error:
            return self._fail(f"shader error (the last good shaders keep running): {error}")
        if changed:
            self.error = None
            return "shaders reloaded"
        return None

    def _level(self) -> str | None:
        level = self.engine.level
        if level is None:
            return None
        stamp = file_stamp(level.path)
        if stamp is None or stamp == self._stamp:
            return None
        self._stamp = stamp
        try:
            loaded = load_level(level.path)
        except LevelError as exc:
            lines = [str(p) for p in exc.problems] or [str(exc)]
            more = len(lines) - MAX_PROBLEM_LINES
            self.level_problems = lines[:MAX_PROBLEM_LINES] + (
                [f"(+{more} more)"] if more > 0 else []
            )
            extra = f" (+{len(lines) - 1} more)" if len(lines) > 1 else ""
            return self._fail(
                f"level not reloaded, the last good one keeps running: {lines[0]}{extra}"
            )
        self.level_problems = []
        if level.text is not None and loaded.text == level.text:
            return None  # our own save, or touched without a change
        reason = self.hold() if self.hold else None
        if reason:
            self.pending = loaded
            return reason
        return self._apply(loaded)

    def _apply(self, loaded: LoadedLevel) -> str:
        try:
            (self.apply or self.engine.reload)(loaded)
        except FunhouseError as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            return self._fail(f"level not reloaded, the last good one keeps running: {first}")
        except Exception as exc:  # never a traceback for a user's edit
            return self._fail(
                f"level not reloaded, the last good one keeps running: {loaded.path.name}: "
                f"{type(exc).__name__}: {shown(str(exc), 200)}"
            )
        self.error = None
        self.rebase()
        return f"level reloaded: {shown(loaded.path.name, 200)}"

    def _fail(self, message: str) -> str:
        self.error = message
        return message
