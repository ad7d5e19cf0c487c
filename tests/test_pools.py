"""Cube pool and planar layers (engine/render/pools.py): a mirror keeps its slot while
it lives, freed slots are reused first, and a pool holds as many layers as its highest
slot needs."""

from __future__ import annotations

import numpy as np

from engine.render.frame import MirrorKind
from engine.render.pools import SlotPools

DYN, REC, PLANAR, STATIC = (
    MirrorKind.DYNAMIC,
    MirrorKind.RECURSIVE,
    MirrorKind.PLANAR,
    MirrorKind.STATIC,
)


def _assign(pools: SlotPools, mirrors: dict[int, int]) -> dict[int, int]:
    return pools.assign(np.array(list(mirrors)), np.array(list(mirrors.values())))


def test_slots_are_kept_reused_and_counted_per_pool():
    pools = SlotPools()
    assert _assign(pools, {5: DYN, 6: DYN, 7: REC, 8: STATIC}) == {5: 0, 6: 1, 7: 0}
    assert pools.capacity == {"dynamic": 2, "recursive": 1, "planar": 0}  # nothing planar: 0
    assert pools.fresh == {5, 6, 7}
    # two kept at slots 0 and 1, a third comes: slot 2; nothing new is fresh next frame
    assert _assign(pools, {5: DYN, 6: DYN, 9: DYN, 7: REC}) == {5: 0, 6: 1, 9: 2, 7: 0}
    assert pools.fresh == {9} and pools.capacity["dynamic"] == 3
    # 5 goes: its slot is the next one given, the others keep theirs
    assert _assign(pools, {6: DYN, 9: DYN, 7: REC}) == {6: 1, 9: 2, 7: 0}
    assert pools.capacity["dynamic"] == 3  # up to the highest slot held
    assert _assign(pools, {6: DYN, 9: DYN, 7: REC, 10: DYN, 11: PLANAR}) == {
        6: 1, 9: 2, 10: 0, 7: 0, 11: 0
    }  # fmt: skip
    assert pools.fresh == {10, 11}
    assert _assign(pools, {}) == {} and set(pools.capacity.values()) == {0}
