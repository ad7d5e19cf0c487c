"""Level -> entities: turns a validated level into components in the current world.

Every mirror entry becomes an entity with Transform + Mirror (+ Name); every
entity entry one with Transform + Mesh + Material (+ Collider, Spin); the
player gets Player + Intent + its body (Mesh + PlayerModel) and a following
Camera. The room becomes a generated mesh, bounds for collision, and the
default parallax box.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import esper
import numpy as np

from engine import components as c
from engine.assets import room_box, room_faces
from engine.level.loader import LoadedLevel
from engine.level.schema import AxisBox, MirrorSpec, OrientedBox
from engine.math3d import normalize, rotation_ypr
from engine.resources import Resources
from engine.shapes import mesh_extent

F32 = np.float32


@dataclass
class Spawned:
    """Entity ids a level created, by role."""

    player: int | None = None
    camera: int | None = None
    room: int | None = None
    entities: list[int] = field(default_factory=list)
    mirrors: list[int] = field(default_factory=list)


def mirror_component(
    spec: MirrorSpec, loaded: LoadedLevel | None = None, resources: Resources | None = None
) -> c.Mirror:
    """The Mirror component of a level's mirror entry (``loaded`` and ``resources``
    resolve and measure a mesh mirror's mesh)."""
    p = spec.parallax
    box, mode = None, "none"
    if isinstance(p, AxisBox):
        lo, hi = np.array(p.min, F32), np.array(p.max, F32)
        box, mode = c.ParallaxBox((lo + hi) / 2, (hi - lo) / 2), "box"
    elif isinstance(p, OrientedBox):
        box = c.ParallaxBox(
            np.array(p.center, F32), np.array(p.size, F32) / 2, rotation_ypr(p.rotation)
        )
        mode = "box"
    elif p in ("room", "depth"):
        mode = p
    bump = None
    if spec.bump is not None:
        b = spec.bump
        bump = c.Bump(b.amplitude, (b.frequency[0], b.frequency[1]), b.speed)
    return c.Mirror(
        size=(spec.size[0], spec.size[1]),
        reflection=spec.reflection,
        resolution=spec.resolution,
        parallax=box,
        parallax_mode=mode,
        bump=bump,
        update=spec.update,
        tint=np.array(spec.tint, F32),
        reflectance=spec.reflectance,
        shape=spec.shape,
        curvature=spec.curvature,
        axis=spec.axis,
        **_mirror_mesh(spec, loaded, resources),
    )


def _mirror_mesh(spec: MirrorSpec, loaded: LoadedLevel | None, resources: Resources | None):
    """A mesh mirror's resolved mesh, scale and extent (the tables' bounds)."""
    if spec.shape != "mesh" or spec.mesh is None:
        return {}
    ref = spec.mesh if loaded is None else _mesh(spec.mesh, loaded)
    half: tuple[float, float] | np.ndarray = (0.0, 0.0)
    radius = 0.0
    if resources is not None:
        half, radius = mesh_extent(resources.mesh(ref).positions, spec.scale)
    extent = (float(half[0]), float(half[1]), float(radius))
    return {"mesh": ref, "mesh_scale": np.array(spec.scale, F32), "mesh_extent": extent}


def spawn_mirror(
    spec: MirrorSpec,
    index: int,
    loaded: LoadedLevel | None = None,
    resources: Resources | None = None,
) -> int:
    return esper.create_entity(
        c.Name(spec.name or f"mirror{index}"),
        c.Transform(
            np.array(spec.position, F32), rotation_ypr(spec.rotation), np.array([1, 1, 1], F32)
        ),
        mirror_component(spec, loaded, resources),
    )


def build_level(loaded: LoadedLevel, resources: Resources) -> Spawned:
    """Create the level's entities in esper's current world."""
    lv = loaded.level
    out = Spawned()
    sky = lv.sky.cubemap if lv.sky else None
    if sky is not None and not sky.startswith("builtin:"):
        sky = str((loaded.base_dir / sky).resolve())
    env = c.Environment(lv.ambient, sky, base_dir=str(loaded.base_dir))
    env.capture_budget_ms = lv.capture_budget_ms
    esper.create_entity(env)
    for light in lv.lights:
        vec = (
            normalize(np.array(light.direction, F32))
            if light.kind == "directional"
            else np.array(light.position, F32)
        )
        esper.create_entity(
            c.Light(light.kind, vec, np.array(light.color, F32), light.intensity, light.range)
        )

    if lv.room is not None:
        r = lv.room
        col = r.colors
        colors = {"floor": col.floor, "ceiling": col.ceiling, "-x": col.minus_x, "+x": col.plus_x,
                  "-z": col.minus_z, "+z": col.plus_z}  # fmt: skip
        mesh = room_box(r.min, r.max, colors, ceiling_on=r.ceiling)
        ref = resources.register_mesh(f"room:{loaded.path.name}", mesh)
        out.room = esper.create_entity(
            c.Name("room"),
            c.Transform(),
            c.Mesh(ref),
            c.Material(
                np.array([1, 1, 1], F32), texture=_texture(r.texture, loaded), specular=0.05
            ),
            c.RoomBounds(
                np.array(r.min, F32),
                np.array(r.max, F32),
                np.array([colors[k] for k in room_faces()[0]], F32),
                r.ceiling,
            ),
        )

    for i, e in enumerate(lv.entities):
        comps: list = [
            c.Name(e.name or f"entity{i}"),
            c.Transform(
                np.array(e.position, F32), rotation_ypr(e.rotation), np.array(e.scale, F32)
            ),
            c.Mesh(_mesh(e.mesh, loaded)),
            c.Material(
                np.array(e.color, F32),
                _texture(e.texture, loaded),
                e.specular,
                e.shininess,
                uv_scale=e.texture_repeat,
            ),
        ]
        if e.collide:
            mesh = resources.mesh(comps[2].ref)
            lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
            rot = np.abs(rotation_ypr(e.rotation)) * np.array(e.scale, F32)[None, :]
            half = rot @ ((hi - lo) / 2)
            offset = rotation_ypr(e.rotation) @ (((hi + lo) / 2) * np.array(e.scale, F32))
            comps.append(c.Collider(half.astype(F32), offset.astype(F32)))
        if e.spin is not None:
            comps.append(c.Spin(np.array(e.spin.axis, F32), e.spin.speed))
        out.entities.append(esper.create_entity(*comps))

    p = lv.player
    player = c.Player(
        yaw=p.yaw, pitch=p.pitch, eye_height=p.eye_height, speed=p.speed, radius=p.radius
    )
    out.player = esper.create_entity(
        c.Name("player"),
        player,
        c.Intent(),
        c.Transform(np.array(p.position, F32), rotation_ypr([p.yaw, 0, 0])),
    )
    if p.model is not None:
        esper.add_component(out.player, c.Mesh(_mesh(p.model, loaded)))
        esper.add_component(out.player, c.Material(np.array([1, 1, 1], F32), specular=0.1))
        esper.add_component(out.player, c.PlayerModel(out.player))
    out.camera = esper.create_entity(c.Camera(follow=out.player))

    for i, m in enumerate(lv.mirrors):
        out.mirrors.append(spawn_mirror(m, i, loaded, resources))
    return out


def _mesh(ref: str, loaded: LoadedLevel) -> str:
    return ref if ref.startswith("builtin:") else str((loaded.base_dir / ref).resolve())


def _texture(ref: str | None, loaded: LoadedLevel) -> str | None:
    return None if ref is None else _mesh(ref, loaded)
