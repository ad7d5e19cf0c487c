"""The render system: reads the ECS, decides which mirrors to capture, builds
the frame's render graph and runs it on a backend."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import esper
import numpy as np

from engine.components import (
    VIEW_FAR,
    VIEW_NEAR,
    Camera,
    Environment,
    Light,
    Mesh,
    Player,
    PlayerModel,
    RoomBounds,
    Transform,
)
from engine.gpu_memory import pool_resolution
from engine.math3d import look_at, perspective, rotation_ypr, view_from_rotation
from engine.render.backend import Backend
from engine.render.budget import (
    MS_PER_MPIXEL,
    CameraShare,
    CaptureBudget,
    bounces_to_settle,
    screen_coverage,
)
from engine.render.cones import cone_eligible, cone_inputs
from engine.render.frame import (
    CUBE_KINDS,
    KIND_CODES,
    FrameScene,
    LightTable,
    ObjectTable,
    RoomShade,
    Update,
    captures_every_frame,
    on_budget,
    update_is,
)
from engine.render.graph import RenderPass
from engine.render.memo import Memo
from engine.render.planner import Planner, ViewCamera
from engine.render.pools import SlotPools
from engine.render.quality import is_software
from engine.render.tables import ObjectTables, mirror_table
from engine.render.visibility import MirrorFacts, MirrorLayout
from engine.resources import Resources


@dataclass
class BudgetReport:
    """What the capture budget did in the last frame (HUD and bench)."""

    spent_ms: float  # the estimated cost of the faces chosen
    faces: int  # faces chosen
    ages: np.ndarray  # frames since each face of a seen budget mirror was rendered

    @property
    def staleness(self) -> tuple[float, int]:
        """(median, worst) frames since the seen faces were rendered."""
        if not len(self.ages):
            return 0.0, 0
        return float(np.median(self.ages)), int(self.ages.max())


@dataclass
class FrameReport:
    """What the last frame did (for the HUD, the bench and tests)."""

    passes: list[RenderPass] = field(default_factory=list)
    captured: list[str] = field(default_factory=list)
    visible: list[str] = field(default_factory=list)

    @property
    def pass_names(self) -> list[str]:
        return [p.name for p in self.passes]


class RenderSystem(esper.Processor):
    def __init__(
        self,
        backend: Backend,
        resources: Resources,
        size: tuple[int, int] = (1280, 720),
        method: str = "default",
        settle_frames: int = 12,
    ) -> None:
        self.backend = backend
        self.resources = resources
        self.size = size
        self.planner = Planner(method)
        self._facts: Memo[MirrorFacts] = Memo()  # kept while the mirrors and the camera hold
        self._layout: Memo[MirrorLayout] = Memo()  # kept while the mirrors hold
        self.objects = ObjectTables(resources)
        self.pools = SlotPools()
        self.front = "rec0"
        self.frame = 0
        self.settle_frames = settle_frames  # frames an "auto" mirror keeps capturing after a change
        self._dirty_until: dict[int, int] = {}
        self._captured_once: set[int] = set()
        self._owed: set[int] = set()  # auto mirrors last captured in windows (see capture_mask)
        self.every_frame = np.zeros(0, bool)  # (M,) captured again next frame (capture_mask)
        self._pool_shape: dict[str, tuple[int, int]] = {}
        self._last_mirror_state: dict[int, bytes] = {}
        self._last_phase: dict[int, float] = {}  # each bumped mirror's ripple phase
        self.report = FrameReport()
        self.camera_override: ViewCamera | None = None
        self._look_at: tuple[bytes, np.ndarray | None] = (b"", None)  # see main_camera
        self._bounds: dict[str, tuple[object, np.ndarray, np.ndarray]] = {}  # see _mesh_bounds
        self._clusters: tuple[list | None, list] = (None, [])  # (mesh list, their clusters)
        self.enabled = True
        kind = "software" if is_software(backend.quality.renderer) else "gpu"
        self.budget = CaptureBudget(MS_PER_MPIXEL[kind])
        self.budget_report: BudgetReport | None = None  # the last frame's, with budget mirrors
        self._share = CameraShare()  # the camera's share of each face (_budget_faces)

    # -- camera -----------------------------------------------------------
    def main_camera(self) -> ViewCamera:
        if self.camera_override is not None:
            return self._hide_body_around(self.camera_override)
        w, h = self.size
        aspect = w / max(h, 1)
        for _, cam in esper.get_component(Camera):
            proj = perspective(cam.fov_y, aspect, cam.near, cam.far)
            if cam.follow is not None and esper.entity_exists(cam.follow):
                p = esper.component_for_entity(cam.follow, Player)
                t = esper.component_for_entity(cam.follow, Transform)
                eye = t.position + np.array([0, p.eye_height, 0], np.float32)
                view = view_from_rotation(eye, rotation_ypr([p.yaw, p.pitch, 0]))
                return ViewCamera(view, proj, eye.astype(np.float32), cam.follow)
            target = cam.target if cam.target is not None else cam.position + [0, 0, -1]
            key = np.array([*cam.position, *target], np.float32).tobytes()
            if self._look_at[0] != key:  # a fixed camera: the same matrix every frame
                self._look_at = key, look_at(cam.position, target)
            fixed_view = self._look_at[1]
            assert fixed_view is not None  # set above, the first frame
            fixed = ViewCamera(fixed_view, proj, cam.position.astype(np.float32))
            return self._hide_body_around(fixed)
        eye = np.array([0, 1.7, 5], np.float32)
        return ViewCamera(look_at(eye, eye - [0, 0, 1]), perspective(60, aspect, VIEW_NEAR, VIEW_FAR), eye)

    def _hide_body_around(self, camera: ViewCamera) -> ViewCamera:
        """A free camera inside a player's body does not draw that body, as the
        player's own view does not: from in there one sees only its inside."""
        if camera.hide_for >= 0:
            return camera
        for _, (body, mesh, t) in esper.get_components(PlayerModel, Mesh, Transform):
            lo, hi = self._mesh_bounds(mesh.ref)
            local = (t.rotation.T @ (camera.eye - t.position)) / np.maximum(t.scale, 1e-12)
            if np.all(local >= lo) and np.all(local <= hi):
                return replace(camera, hide_for=body.player)
        return camera

    def _mesh_bounds(self, ref: str) -> tuple[np.ndarray, np.ndarray]:
        """A mesh's box in its own space (cached while the mesh loaded is the same
        one: a body is tested every frame, and a reload may bring a new model)."""
        data = self.resources.mesh(ref)
        cached = self._bounds.get(ref)
        if cached is None or cached[0] is not data:
            cached = self._bounds[ref] = data, data.positions.min(axis=0), data.positions.max(axis=0)
        return cached[1], cached[2]

    # -- scene tables --------------------------------------------------------
    def build_scene(self) -> FrameScene:
        env = next((e for _, e in esper.get_component(Environment)), Environment())
        room_entity, room = next(iter(esper.get_component(RoomBounds)), (-1, None))
        objects, meshes, textures, changed = self.objects.objects()
        self._changed_objects = changed
        if self._clusters[0] is not meshes:  # the same list until the tables rebuild
            self._clusters = meshes, [self.resources.mesh(r).clusters() for r in meshes]
        mt = mirror_table(env.time, (room.min, room.max) if room else None)
        mt.resolution = self.backend.quality.cube_sizes(mt.resolution)
        slots = self.pools.assign(mt.entity, mt.kind)
        mt.slot = np.array([slots.get(int(e), -1) for e in mt.entity], np.int32)
        lights = esper.get_component(Light)
        lt = LightTable(
            ambient=env.ambient,
            vectors=np.array(
                [[*li.vector, 0.0 if li.kind == "directional" else 1.0] for _, li in lights],
                np.float32,
            ).reshape(-1, 4),
            colors=np.array(
                [[*(li.color * li.intensity), li.range] for _, li in lights], np.float32
            ).reshape(-1, 4),
        )
        res = {}
        for pool, kind in (("dynamic", "dynamic"), ("recursive", "recursive")):
            sel = mt.kind == KIND_CODES[kind]
            res[pool] = pool_resolution(mt.resolution[sel])  # the rule the level check counts
        cap = self.pools.capacity
        self._reallocated_pools(mt, res, cap)
        return FrameScene(
            objects=objects,
            mirrors=mt,
            lights=lt,
            meshes=meshes,
            textures=textures,
            sky=env.sky,
            base_dir=env.base_dir,
            clear_color=env.clear_color,
            time=env.time,
            size=self.size,
            objects_changed=bool(changed.any()),
            clusters=self._clusters[1],
            room=_room_shade(room_entity, room, objects),
            pool_resolution={
                "dynamic": res["dynamic"],
                "rec0": res["recursive"],
                "rec1": res["recursive"],
                "planar": 0,
            },
            pool_capacity={
                "dynamic": cap["dynamic"],
                "rec0": cap["recursive"],
                "rec1": cap["recursive"],
                "planar": cap["planar"],
            },
        )

    def _reallocated_pools(self, mt, res: dict[str, int], cap: dict[str, int]) -> None:
        """A pool whose size changes is reallocated (its images are lost): its
        mirrors must be captured again, whatever their update policy."""
        shape = {p: (res[p], cap[p]) for p in ("dynamic", "recursive")}
        for pool, kind in (("dynamic", "dynamic"), ("recursive", "recursive")):
            if self._pool_shape.get(pool) != shape[pool]:
                members = {int(e) for e in mt.entity[mt.kind == KIND_CODES[kind]]}
                self.pools.fresh |= members
                self._captured_once -= members
        self._pool_shape = shape

    # -- which mirrors to capture -------------------------------------------
    def capture_mask(self, scene: FrameScene, facts: MirrorFacts) -> np.ndarray:
        """Apply each mirror's ``update`` policy to the mirrors someone sees
        (``facts.needed``)."""
        m = scene.mirrors
        is_cube = (m.kind == CUBE_KINDS[0]) | (m.kind == CUBE_KINDS[1])  # (np.isin is slow)
        cap = np.zeros(len(m), bool)
        if not len(m):
            self.every_frame = cap
            return cap
        changed_spheres = scene.objects.sphere[self._changed_objects]
        state = np.hstack(  # not the bump's phase: it changes no capture of its own
            [m.center, m.normal, m.half_size, m.bump[:, :3], m.tint, m.box_center, m.box_half,
             m.spread[:, None], m.bound[:, None]]  # fmt: skip
        )
        sees, needed = facts.sees, facts.needed
        f = self.frame
        ents = m.entity.tolist()
        moved = np.zeros(len(m), bool)
        rippled = np.zeros(len(m), bool)
        for i, e in enumerate(ents):  # (few mirrors: one bytes compare each)
            key = state[i].tobytes() + m.kind[i].tobytes() + m.geometry[i].encode()
            moved[i] = self._last_mirror_state.get(e) != key or e in self.pools.fresh
            self._last_mirror_state[e] = key
            phase = float(m.bump[i, 3]) if m.bump[i, 0] > 0 else 0.0
            rippled[i] = self._last_phase.get(e, phase) != phase
            self._last_phase[e] = phase
        until = np.array([self._dirty_until.get(e, -1) for e in ents], np.int64)
        # A moved mirror, and the mirrors showing it, must settle again; so must
        # the mirrors showing a bumped one whose ripples move (its own cube holds).
        shown = moved | rippled
        touched = moved | (sees[:, shown].any(axis=1) if shown.any() else False)
        if len(changed_spheres):  # something moved in front of a mirror
            off = changed_spheres[None, :, :3] - m.center[:, None, :]
            d = (off @ m.normal[:, :, None])[..., 0]
            slack = m.facing_slack[:, None] * np.linalg.norm(off, axis=-1)  # a curved front
            touched |= (d > -changed_spheres[None, :, 3] - slack).any(axis=1)
        until[touched] = f + self.settle_frames
        for _ in range(len(m)):  # a mirror showing an unsettled one is unsettled too
            grown = np.maximum(until, np.where(sees, until[None, :], -1).max(axis=1))
            if np.array_equal(grown, until):
                break
            until = grown
        self._dirty_until.update(zip(ents, until.tolist()))
        # once: until first captured; auto: while unsettled; always and budget
        # (a candidate, its faces chosen in _budget_faces): whenever needed.
        not_yet = np.array([e not in self._captured_once for e in ents], bool)
        once, auto = update_is(m, Update.ONCE), update_is(m, Update.AUTO)
        # An auto mirror whose last capture was cut to what was sampled then owes
        # a whole one: outside those windows its cube holds an older image.
        owed = np.array([e in self._owed for e in ents], bool)
        cap = is_cube & np.where(once, not_yet, needed & (~auto | (until >= f) | owed))
        # Captured again next frame (still settling, and seen whole once before):
        # an auto mirror's capture is then cut to what is sampled now, as an
        # "always" one's; its last frame of settling captures it whole. Not where
        # cubes have mip chains (quality "high"): cut, a cube reads level 0 only,
        # and a settling mirror seen small would alias until it settles.
        settling = auto & (until > f) & ~not_yet & (not self.backend.quality.cube_mips)
        self.every_frame = scene.every_frame = captures_every_frame(m) | settling
        windowed = cap & auto & cone_eligible(m, self.every_frame)
        self._owed |= {ents[i] for i in np.flatnonzero(windowed)}
        self._owed -= {ents[i] for i in np.flatnonzero(cap & auto & ~windowed)}
        self._forget_dead(set(m.entity.tolist()))
        return cap

    def _budget_faces(
        self, scene: FrameScene, camera: ViewCamera, capture: np.ndarray, facts: MirrorFacts
    ) -> np.ndarray | None:
        """(M,6) the faces to render of the mirrors captured this frame: all of
        them but for ``update: "budget"`` mirrors, whose faces the capture
        budget chooses (engine/render/budget.py). None without budget mirrors."""
        m = scene.mirrors
        budgeted = on_budget(m) & capture
        if not budgeted.any():
            self.budget_report = None
            return None
        env = next((e for _, e in esper.get_component(Environment)), Environment())
        sees, direct = facts.sees, facts.in_view
        coverage = screen_coverage(m, camera.proj, camera.eye, direct, sees)
        # The camera's windows change only when it or the mirrors move: reused
        # while the mirrors stay and the camera stays near (budget.CameraShare).
        rows = np.flatnonzero(direct & budgeted)
        share = self._share.get(m, rows, camera.eye, camera.view, camera.proj, cone_inputs(m))
        until = np.array([self._dirty_until.get(int(e), -1) for e in m.entity], np.int64)
        faces = facts.faces
        is_cube = (m.kind == CUBE_KINDS[0]) | (m.kind == CUBE_KINDS[1])
        # A mirror showing a live cube settles one bounce per render of its face.
        bounces = np.where((sees & is_cube[None, :]).any(axis=1), bounces_to_settle(m.tint[:, 3]), 1)
        chosen = self.budget.choose(
            m, self.frame, budgeted, faces, until >= self.frame, coverage, share,
            env.capture_budget_ms, bounces,
        )  # fmt: skip
        shown = budgeted & (coverage > 0)
        ages = np.minimum(self.budget.ages(m.entity, self.frame), self.frame + 1)
        seen = ages[shown][faces[shown]]
        self.budget_report = BudgetReport(self.budget.spent_ms, int(chosen.sum()), seen)
        mask = np.ones((len(m), 6), bool)
        mask[budgeted] = chosen[budgeted]
        return mask

    def _forget_dead(self, alive: set[int]) -> None:
        for d in (self._dirty_until, self._last_mirror_state, self._last_phase):
            for e in [e for e in d if e not in alive]:
                del d[e]
        self._captured_once &= alive
        self._owed &= alive

    # -- the frame ------------------------------------------------------------
    def process(self, dt: float = 0.0) -> None:
        if not self.enabled:
            return
        self.render_frame()

    def render_frame(self) -> FrameScene:
        scene = self.build_scene()
        camera = self.main_camera()
        m = scene.mirrors
        # The facts once a frame, kept while the mirrors and the camera hold (and
        # what the mirrors decide alone, while they do: for a walking camera).
        view_proj, mirrors = camera.proj @ camera.view, scene.mirrors_key
        layout = self._layout.get(mirrors, MirrorLayout.of, m)
        key = (mirrors, view_proj.tobytes(), np.asarray(camera.eye).tobytes())
        facts = self._facts.get(key, MirrorFacts.of, m, view_proj, camera.eye, layout)
        capture = self.capture_mask(scene, facts)
        face_mask = self._budget_faces(scene, camera, capture, facts)
        graph = self.planner.plan(scene, camera, capture, facts, self.front, face_mask)
        passes = graph.compile()
        self.backend.begin_frame(scene, self.resources)
        for p in passes:
            self.backend.execute(p, scene)
            if p.kind == "swap":
                self.front = p.data.new_front
        self.backend.end_frame()
        captured = [m.names[i] for i in np.flatnonzero(capture)]
        self._captured_once.update(int(m.entity[i]) for i in np.flatnonzero(capture))
        self.report = FrameReport(passes, captured, [m.names[i] for i in np.flatnonzero(facts.needed)])
        self.frame += 1
        return scene


def _room_shade(entity: int, room: RoomBounds | None, objects: ObjectTable) -> RoomShade | None:
    """The room as its object row draws it, if its walls' colours are known (the
    level's room box); the fill of depth mirrors shades it (engine/render/frame.py)."""
    if room is None or room.colors is None:
        return None
    row = np.flatnonzero(objects.entity == entity)
    if not len(row):  # not drawn (no mesh): nothing of it to shade
        return None
    if not np.array_equal(objects.model[row[0]], np.eye(4, dtype=objects.model.dtype)):
        return None  # moved off its box (a game's doing): its walls are not where the box says
    color = objects.color[row[0], :3]
    return RoomShade(room.min, room.max, room.colors * color, objects.material[row[0]], room.ceiling)
