"""Movement system: Intent x dt -> the player's Transform and look angles.

Speed is in metres per second whatever the frame rate; pitch is clamped; the
player is a circle of ``radius`` that slides along the room's walls and the
boxes of entities with a Collider (axis-separated resolution).
"""

from __future__ import annotations

import esper
import numpy as np

from engine.components import Collider, Intent, Player, RoomBounds, Transform
from engine.math3d import rotation_ypr

PITCH_LIMIT = 89.0
MAX_STEP = 0.1  # metres per sub-step, so a long frame cannot tunnel through a wall
MAX_SUBSTEPS = 64
"""Most sub-steps a frame: a fast player or a long frame costs at most this many slides."""


class MovementSystem(esper.Processor):
    def process(self, dt: float = 0.0) -> None:
        boxes = [
            (t.position + c.offset, c.half_extents)
            for _, (t, c) in esper.get_components(Transform, Collider)
        ]
        room = next((r for _, r in esper.get_component(RoomBounds)), None)
        for _, (player, intent, tf) in esper.get_components(Player, Intent, Transform):
            player.yaw = (player.yaw + float(intent.look[0])) % 360.0
            player.pitch = float(
                np.clip(player.pitch + float(intent.look[1]), -PITCH_LIMIT, PITCH_LIMIT)
            )
            intent.look = np.zeros(2, np.float32)
            tf.rotation[:] = rotation_ypr([player.yaw, 0.0, 0.0])
            speed = player.speed * (player.run_multiplier if intent.run else 1.0)
            yaw = np.radians(player.yaw)
            forward = np.array([-np.sin(yaw), 0.0, -np.cos(yaw)], np.float32)
            right = np.array([np.cos(yaw), 0.0, -np.sin(yaw)], np.float32)
            delta = (right * intent.move[0] + forward * intent.move[1]) * speed * dt
            distance = float(np.linalg.norm(delta))
            if not np.isfinite(distance):
                continue  # nothing sane to move by (the schema bounds speed; dt may be odd)
            steps = min(MAX_SUBSTEPS, max(1, int(np.ceil(distance / MAX_STEP))))
            for _ in range(steps):
                tf.position[:] = _slide(tf.position, delta / steps, player, room, boxes)


def _slide(pos: np.ndarray, delta: np.ndarray, player: Player, room, boxes) -> np.ndarray:
    """Move axis by axis: walls clamp the move, a box blocks that axis's step."""
    p = pos.copy()
    for axis in (0, 2):
        trial = p.copy()
        trial[axis] += delta[axis]
        if room is not None:
            lo, hi = room.min[axis] + player.radius, room.max[axis] - player.radius
            trial[axis] = min(max(trial[axis], lo), hi) if lo <= hi else p[axis]
        if not _blocked(trial, player, boxes):
            p = trial
    return p


def _blocked(p: np.ndarray, player: Player, boxes) -> bool:
    r = player.radius
    feet, head = p[1], p[1] + player.eye_height
    for centre, half in boxes:
        if feet >= centre[1] + half[1] or head <= centre[1] - half[1]:
            continue  # above or below the box
        dx = max(abs(p[0] - centre[0]) - half[0], 0.0)
        dz = max(abs(p[2] - centre[2]) - half[2], 0.0)
        if dx * dx + dz * dz < r * r:
            return True
    return False
