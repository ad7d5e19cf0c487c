"""A long run: mirrors added, removed and resized every 50 frames for 2,000 frames.

GL objects (counted with glIs* over every name given out) and process memory
must stay flat, and no GL error may appear.
"""

from __future__ import annotations

import esper
import numpy as np

from engine.components import Mirror, Name, Transform
from engine.gl import rawgl
from engine.math3d import rotation_ypr
from tests.helpers import engine_for

KINDS = ("dynamic", "recursive", "planar", "static")


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_two_thousand_frames_of_mirrors_coming_and_going(tmp_path, gl_backend):
    data = {"room": {"min": [-4, 0, -4], "max": [4, 3, 4]}, "player": {"position": [0, 0, 3]},
            "entities": [{"mesh": "builtin:sphere", "position": [0, 1, 0], "spin": {"axis": [0, 1, 0], "speed": 30}}]}  # fmt: skip
    e = engine_for(tmp_path, data, gl_backend, size=(48, 27))
    rng = np.random.default_rng(1)
    mirrors: list[int] = []
    samples = []
    for frame in range(2000):
        if frame % 50 == 0:
            e.world.activate()
            if mirrors and (len(mirrors) > 4 or rng.random() < 0.4):
                esper.delete_entity(mirrors.pop(int(rng.integers(len(mirrors)))), immediate=True)
            else:
                yaw = float(rng.uniform(-60, 60))
                pos = np.float32([rng.uniform(-3, 3), 1.5, -3.9])
                kind = KINDS[frame // 50 % len(KINDS)]
                mirrors.append(esper.create_entity(
                    Name(f"m{frame}"), Transform(pos, rotation_ypr([yaw, 0, 0])),
                    Mirror(size=(1.0, 1.0), reflection=kind, resolution=int(rng.choice([16, 32]))),
                ))  # fmt: skip
            for m in mirrors:  # resize them all
                old = esper.component_for_entity(m, Mirror)
                esper.add_component(m, Mirror(size=(float(rng.uniform(0.5, 2)), 1.0), reflection=old.reflection,
                                              resolution=old.resolution))  # fmt: skip
        e.step()
        if frame % 50 == 49:
            assert gl_backend.ctx.error == "GL_NO_ERROR", f"GL error at frame {frame}"
            samples.append((rawgl.live_objects(), rss_bytes()))
    e.close()
    names = [s[0] for s in samples]
    memory = np.array([s[1] for s in samples], float)
    half = len(samples) // 2
    for kind in names[0]:
        counts = [n[kind] for n in names]
        assert max(counts[half:]) <= max(counts[:half]), f"{kind} keep growing: {counts}"
    growth = memory[half:].max() - memory[:half].max()
    assert growth < 40e6, f"process memory grew by {growth / 1e6:.1f} MB in the second half"
