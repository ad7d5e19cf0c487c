"""Stable layers for mirrors in the cube pools and the planar array.

A mirror keeps its slot while it lives, so its cubemap (and a recursive
mirror's history) survives other mirrors coming and going. Freed slots are
reused first; a pool holds exactly as many mirrors as its highest slot needs,
so GPU memory is what the level's budget check computed.
"""

from __future__ import annotations

import numpy as np

from engine.render.frame import MirrorKind

# keyed by int: the tables hold kinds as plain int32 codes
POOL_OF_KIND: dict[int, str] = {MirrorKind.DYNAMIC: "dynamic", MirrorKind.RECURSIVE: "recursive",
                MirrorKind.PLANAR: "planar"}  # fmt: skip


class SlotPools:
    def __init__(self) -> None:
        self.slots: dict[str, dict[int, int]] = {p: {} for p in POOL_OF_KIND.values()}
        self.capacity: dict[str, int] = {p: 0 for p in POOL_OF_KIND.values()}
        self.fresh: set[int] = set()  # entities given a slot this frame (never captured yet)

    def assign(self, entities: np.ndarray, kinds: np.ndarray) -> dict[int, int]:
        """Update slots for this frame's mirrors; returns entity -> slot."""
        self.fresh = set()
        out: dict[int, int] = {}
        for pool in self.slots:
            members = {int(e) for e, k in zip(entities, kinds) if POOL_OF_KIND.get(int(k)) == pool}
            table = self.slots[pool]
            for e in list(table):
                if e not in members:
                    del table[e]
            used = set(table.values())
            free = (s for s in range(len(members) + len(used) + 1) if s not in used)
            for e in sorted(members - table.keys()):
                table[e] = next(free)
                self.fresh.add(e)
            self.capacity[pool] = max(table.values(), default=-1) + 1
            out.update(table)
        return out
