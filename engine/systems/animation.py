"""Animation system: spins entities and advances the scene clock."""

from __future__ import annotations

import esper

from engine.components import Environment, Spin, Transform
from engine.math3d import axis_angle


class AnimationSystem(esper.Processor):
    def process(self, dt: float = 0.0) -> None:
        for _, env in esper.get_component(Environment):
            env.time += dt
        for _, (spin, tf) in esper.get_components(Spin, Transform):
            tf.rotation[:] = axis_angle(spin.axis, spin.speed * dt) @ tf.rotation
