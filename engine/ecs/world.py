"""An owned esper world.

esper 3.x keeps its worlds in module globals; :class:`World` gives each game
(or each test) its own named context and deletes it on close, so no entity or
processor leaks from one to the next.
"""

from __future__ import annotations

import itertools
from types import TracebackType

import esper

_ids = itertools.count(1)


class World:
    """A private esper context; use as a context manager or call :meth:`close`."""

    def __init__(self, name: str | None = None) -> None:
        self.name = name or f"funhouse-{next(_ids)}"
        self._previous = esper.current_world
        esper.switch_world(self.name)
        self.closed = False

    def activate(self) -> None:
        """Make this world esper's current one (before running its systems)."""
        if esper.current_world != self.name:
            esper.switch_world(self.name)

    def close(self) -> None:
        if self.closed:
            return
        fallback = self._previous if self._previous != self.name else "default"
        if esper.current_world == self.name:
            esper.switch_world(fallback if fallback in esper.list_worlds() else "default")
        if self.name in esper.list_worlds():
            esper.delete_world(self.name)
        self.closed = True

    def __enter__(self) -> World:
        return self

    def __exit__(
        self, exc: type[BaseException] | None, val: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
