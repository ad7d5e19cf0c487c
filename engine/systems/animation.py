"""Animation system: spins entities and advances the scene clock."""

from __future__ import annotations

import esper
import numpy as np

from engine.components import Environment, Spin, Transform
from engine.math3d import axis_angles


class AnimationSystem(esper.Processor):
    def process(self, dt: float = 0.0) -> None:
        for _, env in esper.get_component(Environment):
            env.time += dt
        # All spinning entities' rotations in one batch (a thousand spinning boxes
        # cost 19 ms of Python a frame one matrix at a time); resting ones are left.
        rows = [(spin, tf) for _, (spin, tf) in esper.get_components(Spin, Transform)
                if spin.speed != 0.0]  # fmt: skip
        if not rows or dt == 0.0:
            return
        axes = np.array([spin.axis for spin, _ in rows], np.float32).reshape(-1, 3)
        angles = np.array([spin.speed * dt for spin, _ in rows], np.float32)
        turned = axis_angles(axes, angles) @ np.array([tf.rotation for _, tf in rows], np.float32)
        for (_, tf), rotation in zip(rows, turned):
            tf.rotation[:] = rotation
