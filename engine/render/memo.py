"""One reuse cache: a value kept with the inputs it was computed from.

The planner keeps last frame's answers (the cones' windows, the capture
passes, the main pass) while their inputs stay the same; each of those is a
:class:`Memo`, named where it is held for what it keeps.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any, Generic, TypeVar

V = TypeVar("V")


class Memo(Generic[V]):
    """The last value computed and its key (what it was computed from): valid
    while a new key compares equal to it, recomputed (and kept) otherwise."""

    __slots__ = ("key", "_value", "_filled")

    def __init__(self) -> None:
        self.key: Hashable = None  # the inputs of the value kept (None: nothing kept yet)
        self._value: V | None = None
        self._filled = False

    def get(self, key: Hashable, compute: Callable[..., V], *args: Any) -> V:
        """The value for ``key``: the one kept if its key equals ``key``, else
        ``compute(*args)``, kept with ``key`` for next time."""
        if not self._filled or self.key != key:
            self._value, self.key, self._filled = compute(*args), key, True
        return self._value  # type: ignore[return-value]  # (filled above)
