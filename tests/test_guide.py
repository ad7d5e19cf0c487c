"""docs/guide.md works as written: its Python blocks run, in order, in one namespace.

Headless: the window block only defines its hooks (``__name__`` is not ``__main__``),
and the next block drives those hooks without a window.
"""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import numpy as np
from PIL import Image

GUIDE = Path(__file__).resolve().parent.parent / "docs" / "guide.md"


def python_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", GUIDE.read_text(encoding="utf-8"), re.S | re.M)


def test_every_block_of_the_guide_runs(gl_context, tmp_path, monkeypatch):
    blocks = python_blocks()
    assert len(blocks) >= 8
    monkeypatch.chdir(tmp_path)  # what the blocks write lands here
    module = types.ModuleType("guide")  # as a reader's own script (dataclasses look it up)
    monkeypatch.setitem(sys.modules, "guide", module)
    for i, block in enumerate(blocks):
        code = compile(block, f"{GUIDE.name} block {i + 1}", "exec", dont_inherit=True)
        exec(code, module.__dict__)  # noqa: S102 - the guide's own code, shown to readers
    image = np.asarray(Image.open(tmp_path / "orbit.png").convert("RGB")).astype(int)
    assert image.shape == (180, 320, 3)
    # the ball is red-orange: some pixels of it are in the picture (seen or mirrored)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    assert ((r > 150) & (r > g + 60) & (r > b + 60)).sum() > 50
