"""A small frame graph: passes declare what they read and write.

Resources are names. Within a frame each resource has at most one writer, and
a read binds to that writer (read-after-write), wherever the passes were added.
A *history* resource (a recursive mirror's front cubemap) is different: reading
it means reading last frame's contents, so its readers must run before its
writer this frame (write-after-read). Passes whose outputs nothing needs,
transitively from the graph outputs, are dropped.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from heapq import heappop, heappush
from typing import Any


class GraphError(Exception):
    """The passes cannot be ordered (a cycle) or a resource has two writers."""


@dataclass
class RenderPass:
    name: str
    kind: str
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    data: Any = None

    def __repr__(self) -> str:
        return f"RenderPass({self.name!r}, reads={list(self.reads)}, writes={list(self.writes)})"


@dataclass
class RenderGraph:
    outputs: set[str] = field(default_factory=lambda: {"frame"})
    history: set[str] = field(default_factory=set)
    passes: list[RenderPass] = field(default_factory=list)

    def add(self, render_pass: RenderPass) -> RenderPass:
        self.passes.append(render_pass)
        return render_pass

    def add_history(self, names: Iterable[str]) -> None:
        """Declare resources that persist across frames (read = last frame's)."""
        self.history.update(names)

    def compile(self) -> list[RenderPass]:
        """The passes to run, in dependency order (ties keep insertion order)."""
        writer: dict[str, int] = {}
        for i, p in enumerate(self.passes):
            for w in p.writes:
                if w in writer:
                    raise GraphError(
                        f"resource {w!r} is written by both {self.passes[writer[w]].name!r} "
                        f"and {p.name!r}"
                    )
                writer[w] = i
        live = self._live(writer)
        deps: dict[int, set[int]] = {i: set() for i in live}
        for i in live:
            for r in self.passes[i].reads:
                j = writer.get(r)
                if j is None or j == i or j not in live:
                    continue
                if r in self.history:
                    deps[j].add(i)  # last frame's value: read it before it is overwritten
                else:
                    deps[i].add(j)
        return [self.passes[i] for i in _toposort(deps, self.passes)]

    def _live(self, writer: dict[str, int]) -> set[int]:
        needed = [r for r in self.outputs | self.history if r in writer]
        live: set[int] = set()
        while needed:
            j = writer.get(needed.pop())
            if j is None or j in live:
                continue
            live.add(j)
            needed.extend(r for r in self.passes[j].reads if r not in self.history)
        return live


def _toposort(deps: dict[int, set[int]], passes: list[RenderPass]) -> list[int]:
    users: dict[int, list[int]] = {i: [] for i in deps}
    indegree = {i: len(d) for i, d in deps.items()}
    for i, d in deps.items():
        for j in d:
            users[j].append(i)
    ready = [i for i, n in indegree.items() if n == 0]
    order: list[int] = []
    while ready:
        i = heappop(ready)
        order.append(i)
        for u in users[i]:
            indegree[u] -= 1
            if indegree[u] == 0:
                heappush(ready, u)
    if len(order) != len(deps):
        stuck = sorted(passes[i].name for i, n in indegree.items() if n > 0)
        raise GraphError(f"render passes depend on each other in a cycle: {', '.join(stuck)}")
    return order
