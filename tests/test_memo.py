"""The planner's reuse cache (engine/render/memo.py)."""

from __future__ import annotations

from engine.render.memo import Memo


def test_memo_keeps_the_value_while_the_key_is_equal():
    calls = []
    memo: Memo[int] = Memo()

    def compute(x):
        calls.append(x)
        return x * 2

    assert memo.get((1, b"a"), compute, 1) == 2
    assert memo.get((1, b"a"), compute, 5) == 2  # same inputs: kept
    assert memo.get((2, b"a"), compute, 3) == 6  # new inputs: recomputed
    assert calls == [1, 3] and memo.key == (2, b"a")
    assert Memo().get(None, compute, 4) == 8  # nothing kept yet, even for a None key
