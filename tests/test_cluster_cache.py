"""The planner's cluster cache: reused culling answers never change a draw.

``ClusterCache`` keeps which clusters each instance's view can show while the
instances' transforms and the views stay byte for byte the same. On the
showcase (a spinning object, capture-budget mirrors rendering different faces
each frame) every pass must draw exactly what culling afresh draws, frame
after frame, while the ball turns and moves, the camera walks and then turns
where it stands, and the cache must really be used.
"""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.app import Engine
from engine.components import Mirror, Name, Transform
from engine.level.loader import load_level
from engine.math3d import rotation_ypr
from engine.paths import levels_dir
from engine.render.null_backend import NullBackend

SIZE = (320, 180)


def _frames(cached: bool, update: str, frames: int = 26) -> tuple[list, int]:
    engine = Engine(NullBackend(SIZE), size=SIZE)
    try:
        engine.load(load_level(levels_dir() / "showcase.json"))
        planner = engine.render.planner
        if not cached:
            planner.cluster_cache = None
        engine.world.activate()
        for _, mirror in esper.get_component(Mirror):
            mirror.update = update if mirror.update == "budget" else mirror.update
        # (the budget's faces planned alone, for one frame, draw whole meshes
        # unless told to cull them too: here they are, to check the cache there)
        planner.cluster_once = update == "budget"
        engine.world.activate()
        ball = next(e for e, n in esper.get_component(Name) if n.value == "ball")
        shots = []
        for f in range(frames):
            if 6 <= f < 12:  # a clustered mesh turns and moves: its culling must follow it
                engine.world.activate()
                t = esper.component_for_entity(ball, Transform)
                t.position[0] += np.float32(0.15)
                t.rotation = rotation_ypr([40.0 * (f - 5), 25.0, 0.0]).astype(np.float32)
            if 12 <= f < 18:  # then the camera walks: new main and planar views each frame
                eye = np.float32([0.3 * (f - 12), 1.6, 3.0 - 0.1 * (f - 12)])
                engine.set_view(eye, eye + np.float32([0.2, -0.05, -1.0]))
            if f >= 18:  # and turns where it stands: new planes, the same eye
                yaw = np.radians(12.0 * (f - 18))
                engine.set_view(eye, eye + np.float32([np.sin(yaw), -0.05, -np.cos(yaw)]))
            engine.step()
            shots.append([
                (p.name, [(d.mesh, d.entities.tolist(), d.views.tolist(), d.triangles) for d in p.draws])
                for p in engine.backend.last
            ])  # fmt: skip
        return shots, planner.cluster_cache.hits if planner.cluster_cache else 0
    finally:
        engine.close()


@pytest.mark.parametrize("update", ["budget", "always"])
def test_cached_cluster_culling_draws_what_culling_afresh_draws(update):
    fresh, _ = _frames(cached=False, update=update)
    cached, hits = _frames(cached=True, update=update)
    # static meshes and faces the budget draws again were reused (where the planner
    # planned at all: it keeps whole passes while nothing culling reads moves)
    assert hits >= 5
    for f, (a, b) in enumerate(zip(fresh, cached)):
        assert a == b, f"frame {f}: the draws differ"
    assert any(d[3] >= 0 for frame in fresh for _, draws in frame for d in draws)  # clusters drawn


def test_each_input_of_a_kept_answer_is_part_of_its_key():
    # A sphere's clusters seen from one view; then the same with one input
    # changed at a time (moved, turned, a plane moved, the eye moved): each must
    # be culled afresh (the answer differs), not taken from the cache.
    from types import SimpleNamespace

    from engine.render.cluster_culling import ClusterCache, cluster_visible
    from engine.resources import Resources

    clusters = Resources(".").mesh("builtin:sphere").clusters()
    model = np.eye(4, dtype=np.float32)[None].copy()
    model[0, :3, 3] = [0.0, 0.0, -3.0]
    base = {
        "model": model,
        "normal": np.eye(3, dtype=np.float32)[None].copy(),
        "planes": np.float32([[[1, 0, 0, 0.2]]]),  # keeps x >= -0.2: cuts the sphere
        "eye": np.float32([[0, 0, 0]]),
    }
    moved = model.copy()
    moved[0, 0, 3] = 0.5  # half a metre to the right: more of it inside the plane
    changes = {
        "model": moved,
        "normal": rotation_ypr([90.0, 0.0, 0.0]).astype(np.float32)[None],  # turned
        "planes": np.float32([[[1, 0, 0, -0.3]]]),
        "eye": np.float32([[0, 0, -6]]),  # behind the sphere: the other side faces it
    }
    n = v = np.zeros(1, np.int64)

    def answer(cache, d):
        objects = SimpleNamespace(model=d["model"], normal=d["normal"])
        views = SimpleNamespace(eye=d["eye"])
        fresh = cluster_visible(objects, views, d["planes"], n, v, clusters)
        kept = cache.visible(objects, views, d["planes"], n, v, clusters)
        return fresh, kept

    cache = ClusterCache()
    first, _ = answer(cache, base)
    for name, change in changes.items():
        d = {**base, name: change}
        fresh, kept = answer(cache, d)
        assert not np.array_equal(fresh, first), f"changing the {name} must change the answer"
        np.testing.assert_array_equal(kept, fresh, err_msg=f"the {name} is not in the key")
    hits = cache.hits
    np.testing.assert_array_equal(answer(cache, base)[1], first)
    assert cache.hits == hits + 1  # the unchanged inputs: kept
    other = Resources(".").mesh("builtin:capsule").clusters()  # another mesh, the same inputs
    objects = SimpleNamespace(model=base["model"], normal=base["normal"])
    views = SimpleNamespace(eye=base["eye"])
    np.testing.assert_array_equal(
        cache.visible(objects, views, base["planes"], n, v, other),
        cluster_visible(objects, views, base["planes"], n, v, other),
    )
