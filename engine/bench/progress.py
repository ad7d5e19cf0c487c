"""A progress bar on stderr for long runs, silent when stderr is not a terminal
(so piped JSON lines and CI logs stay clean)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

WIDTH = 30
EVERY_S = 0.2  # redraw at most this often


class Progress:
    """``with Progress(total, "bench") as bar: ... bar.step()``."""

    def __init__(self, total: int, label: str, stream: TextIO | None = None) -> None:
        self.total, self.label, self.done = max(total, 1), label, 0
        self.stream = stream if stream is not None else sys.stderr
        self.shown = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0

    def step(self, n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        now = time.monotonic()
        if self.shown and (now - self._last >= EVERY_S or self.done == self.total):
            self._last = now
            fill = WIDTH * self.done // self.total
            self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (WIDTH - fill)}] "
                              f"{100 * self.done // self.total:3d}%")  # fmt: skip
            self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.shown:
            self.stream.write("\r" + " " * (len(self.label) + WIDTH + 8) + "\r")
            self.stream.flush()
