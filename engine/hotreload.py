"""Hot reload while playing: shader files and the level file.

Saving a shader or the level reloads it on the next poll. A broken edit never
stops the game: the last good version keeps running and the error (file and
place) is returned for the HUD and the console.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from engine.errors import FunhouseError, LevelError
from engine.level.loader import load_level


def _mtime(path: Path) -> float | None:
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return None


@dataclass
class HotReload:
    engine: object  # engine.app.Engine (kept loose: no import cycle)
    interval: float = 0.25  # seconds between polls of the files
    error: str | None = None  # the current problem, shown until fixed
    _level_mtime: float | None = None
    _last_poll: float = field(default=0.0)

    def __post_init__(self) -> None:
        level = self.engine.level
        self._level_mtime = _mtime(level.path) if level else None

    def poll(self, force: bool = False) -> str | None:
        """Check the files; returns a one-line message when something happened."""
        now = time.monotonic()
        if not force and now - self._last_poll < self.interval:
            return None
        self._last_poll = now
        messages = [m for m in (self._shaders(), self._level()) if m]
        return " | ".join(messages) if messages else None

    def _shaders(self) -> str | None:
        poll = getattr(self.engine.backend, "reload_shaders", None)
        if poll is None:
            return None
        changed, error = poll()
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
        mtime = _mtime(level.path)
        if mtime is None or mtime == self._level_mtime:
            return None
        self._level_mtime = mtime
        try:
            loaded = load_level(level.path)
        except LevelError as exc:
            first = exc.problems[0] if exc.problems else exc
            more = f" (+{len(exc.problems) - 1} more)" if len(exc.problems) > 1 else ""
            return self._fail(f"level not reloaded, the last good one keeps running: {first}{more}")
        try:
            self.engine.reload(loaded)
        except FunhouseError as exc:
            return self._fail(f"level not reloaded: {exc}")
        self.error = None
        return f"{level.path.name} reloaded"

    def _fail(self, message: str) -> str:
        self.error = message
        return message
