"""ECS -> numpy tables, once a frame, with Python work proportional to what moved.

The full object table is rebuilt only when the world's structure changes
(esper hands out a new query list after any component is added, replaced or
removed). Each frame only the rows of moving entities (those with Spin, a
player body, or a Moving marker) are recomputed. Mirrors are few and are read
every frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

import esper
import numpy as np

from engine.components import (
    Material,
    Mesh,
    Mirror,
    Moving,
    Name,
    PlayerModel,
    Spin,
    Transform,
)
from engine.math3d import normal_matrices, trs
from engine.render.frame import KIND_CODES, MirrorTable, ObjectTable
from engine.resources import Resources
from engine.shapes import SHAPE_CODES, effective, geometry_key, sagitta
from engine.shapes import spread as shape_spread

_T = TypeVar("_T")


@dataclass
class _Cache:
    rows: list | None = None
    table: ObjectTable | None = None
    moving_rows: np.ndarray | None = None
    moving: list | None = None  # (row, Transform) pairs
    local_spheres: np.ndarray | None = None  # (N,4) mesh-space centre + radius
    meshes: list[str] | None = None
    textures: list[str] | None = None


class ObjectTables:
    """Keeps the object table in step with the world."""

    def __init__(self, resources: Resources) -> None:
        self.resources = resources
        self._c = _Cache()
        self.previous_model: np.ndarray | None = None

    def objects(self) -> tuple[ObjectTable, list[str], list[str], np.ndarray]:
        """The table, mesh refs, texture refs and the rows that changed since last call."""
        rows = esper.get_components(Transform, Mesh, Material)
        c = self._c
        if rows is not c.rows:
            self._rebuild(rows)
        table, meshes, textures = c.table, c.meshes, c.textures
        assert table is not None and meshes is not None and textures is not None  # built above
        if c.moving:
            idx, local_spheres = c.moving_rows, c.local_spheres
            assert idx is not None and local_spheres is not None  # built with c.moving
            tf = [t for _, t in c.moving]
            model = trs(
                np.array([t.position for t in tf]),
                np.array([t.rotation for t in tf]),
                np.array([t.scale for t in tf]),
            )
            table.model[idx] = model
            table.normal[idx] = normal_matrices(model)
            table.sphere[idx] = _world_spheres(model, local_spheres[idx])
        if self.previous_model is None or len(self.previous_model) != len(table):
            changed = np.ones(len(table), np.bool_)
        else:
            changed = np.any(table.model != self.previous_model, axis=(1, 2))
        self.previous_model = table.model.copy() if c.moving or changed.any() else table.model
        return table, meshes, textures, changed

    def _rebuild(self, rows: list) -> None:
        c = self._c
        c.rows = rows
        meshes: dict[str, int] = {}
        textures: dict[str, int] = {}
        ent, mesh_ids, tex, colors, mats, hidden = [], [], [], [], [], []
        pos, rot, scl, local = [], [], [], []
        moving = []
        for row, (e, (t, m, mat)) in enumerate(rows):
            ent.append(e)
            mesh_ids.append(meshes.setdefault(m.ref, len(meshes)))
            layer = -1 if mat.texture is None else textures.setdefault(mat.texture, len(textures))
            tex.append(layer)
            colors.append([*mat.color, 1.0])
            mats.append([mat.specular, mat.shininess, layer, mat.uv_scale])
            body = esper.try_component(e, PlayerModel)
            hidden.append(body.player if body else -1)
            pos.append(t.position)
            rot.append(t.rotation)
            scl.append(t.scale)
            centre, radius = self.resources.mesh(m.ref).bounding_sphere()
            local.append([*centre, radius])
            if body or esper.has_component(e, Spin) or esper.has_component(e, Moving):
                moving.append((row, t))
        n = len(ent)
        # Rows sorted by mesh: draw lists then come out grouped by mesh for free.
        order = np.argsort(np.array(mesh_ids, np.int64), kind="stable")
        inv = np.empty(n, np.int64)
        inv[order] = np.arange(n)
        ent, mesh_ids, colors = _take(ent, order), _take(mesh_ids, order), _take(colors, order)
        mats, hidden, pos = _take(mats, order), _take(hidden, order), _take(pos, order)
        rot, scl, local = _take(rot, order), _take(scl, order), _take(local, order)
        moving = [(int(inv[r]), t) for r, t in moving]
        model = trs(
            np.array(pos).reshape(n, 3), np.array(rot).reshape(n, 3, 3), np.array(scl).reshape(n, 3)
        )
        c.local_spheres = np.array(local, np.float32).reshape(n, 4)
        c.table = ObjectTable(
            entity=np.array(ent, np.int64),
            mesh=np.array(mesh_ids, np.int32),
            model=model,
            normal=normal_matrices(model) if n else np.zeros((0, 3, 3), np.float32),
            color=np.array(colors, np.float32).reshape(n, 4),
            material=np.array(mats, np.float32).reshape(n, 4),
            sphere=_world_spheres(model, c.local_spheres),
            hidden_for=np.array(hidden, np.int64),
        )
        c.moving = moving
        c.moving_rows = np.array([r for r, _ in moving], np.int64)
        c.meshes = list(meshes)
        c.textures = list(textures)
        self.previous_model = None


def _take(seq: list[_T], order: np.ndarray) -> list[_T]:
    return [seq[i] for i in order]


# A bounding sphere's stretch (its largest axis scale) is rounded up to a multiple of this,
# past a margin: a spinning object keeps its radius bit for bit, where the rounding of its
# rotation matrix moved it in the last bits from frame to frame, and every plan that culls
# by spheres (visibility.culling_key) was made again for it. Up: the sphere still holds it.
STRETCH_STEP = 2.0**-16


def _world_spheres(model: np.ndarray, local: np.ndarray) -> np.ndarray:
    centre = np.einsum("nij,nj->ni", model[:, :3, :3], local[:, :3]) + model[:, :3, 3]
    stretch = np.linalg.norm(model[:, :3, :3], axis=1).max(axis=1)  # largest axis scale
    stretch = np.ceil(stretch / STRETCH_STEP + 1 / 16) * STRETCH_STEP
    return np.hstack([centre, (local[:, 3] * stretch)[:, None]]).astype(np.float32)


def mirror_table(time: float, room_box: tuple | None) -> MirrorTable:
    """Read every mirror (few) into a table; its pool layers (``slot``, -1 here) are
    the render system's to assign (engine/render/pools.py)."""
    rows = esper.get_components(Transform, Mirror)
    m = len(rows)
    ent = np.array([e for e, _ in rows], np.int64)
    tf = [t for _, (t, _) in rows]
    mi = [mir for _, (_, mir) in rows]
    rot = np.array([t.rotation for t in tf], np.float32).reshape(m, 3, 3)
    names = []
    for e, _ in rows:
        n = esper.try_component(e, Name)
        names.append(n.value if n else f"mirror{e}")
    box_c, box_r, box_h, box_on = [], [], [], []
    for x in mi:
        box = x.parallax
        if x.parallax_mode in ("room", "depth") and room_box is not None:
            lo, hi = (np.asarray(v, np.float32) for v in room_box)
            box_c.append((lo + hi) / 2)
            box_r.append(np.eye(3))
            box_h.append((hi - lo) / 2)
            box_on.append(True)
        elif box is not None and x.parallax_mode != "none":
            box_c.append(box.center)
            box_r.append(box.rotation)
            box_h.append(box.half_size)
            box_on.append(True)
        else:
            box_c.append(np.zeros(3))
            box_r.append(np.eye(3))
            box_h.append(np.ones(3))
            box_on.append(False)
    bump = np.array(
        [
            [b.amplitude, b.frequency[0], b.frequency[1], b.speed * time]
            if (b and x.bump_enabled)
            else [0, 0, 0, 0]
            for x in mi
            for b in [x.bump]
        ],
        np.float32,
    ).reshape(m, 4)
    half = np.array(
        [[x.size[0] * t.scale[0] / 2, x.size[1] * t.scale[1] / 2] for t, x in zip(tf, mi)],
        np.float32,
    ).reshape(m, 2)
    drawn = [effective(x.shape, x.curvature) for x in mi]
    spread, bound, geometry = np.zeros(m, np.float32), np.zeros(m, np.float32), []
    for i, (x, shape) in enumerate(zip(mi, drawn)):  # (few mirrors)
        hs = (float(half[i, 0]), float(half[i, 1]))
        if shape == "ball":
            half[i] = hs[0]  # diameter size[0]
            bound[i] = hs[0]
        elif shape == "mesh":
            half[i] = x.mesh_extent[:2]
            bound[i] = x.mesh_extent[2]
        else:
            bound[i] = np.hypot(np.hypot(*hs), sagitta(shape, x.curvature, x.axis, hs))
        spread[i] = shape_spread(shape, x.curvature, x.axis, hs)
        geometry.append(
            geometry_key(shape, x.curvature, x.axis, tuple(half[i]), x.mesh, tuple(x.mesh_scale))
        )
    return MirrorTable(
        entity=ent,
        names=names,
        center=np.array([t.position for t in tf], np.float32).reshape(m, 3),
        normal=rot[:, :, 2].copy(),
        right=rot[:, :, 0].copy(),
        up=rot[:, :, 1].copy(),
        half_size=half,
        kind=np.array([KIND_CODES[x.reflection] for x in mi], np.int32),
        slot=np.full(len(ent), -1, np.int32),
        resolution=np.array([x.resolution for x in mi], np.int32),
        box_center=np.array(box_c, np.float32).reshape(m, 3),
        box_rotation=np.array(box_r, np.float32).reshape(m, 3, 3),
        box_half=np.array(box_h, np.float32).reshape(m, 3),
        box_enabled=np.array(box_on, bool),
        bump=bump,
        tint=np.array([[*x.tint, x.reflectance] for x in mi], np.float32).reshape(m, 4),
        update=[x.update for x in mi],
        depth=np.array(
            [x.parallax_mode == "depth" and x.reflection in ("dynamic", "recursive") for x in mi],
            bool,
        ).reshape(m)
        & np.array(box_on, bool).reshape(m),
        shape=np.array([SHAPE_CODES[s] for s in drawn], np.int32).reshape(m),
        spread=spread,
        bound=bound,
        geometry=geometry,
    )
