"""Builds the frame's render graph from the scene tables: the mirrors' capture
passes, planar reflections, the main pass and the recursive cubemap swap.

Two methods, same images:

* ``default``: every capture of a pool in one layered pass (all needed faces of
  all its mirrors; the vertex shader routes each instance to its layer), faces
  a flat mirror can never sample skipped, objects culled per face and behind
  the mirror, one instanced draw per mesh.
* ``naive``: the report's method, one pass per face, one draw per object.

Pools: ``dynamic`` holds one cube per dynamic mirror; recursive mirrors own a
cube in each of ``rec0`` and ``rec1``. Each frame they capture into the back
buffer while every mirror samples last frame's front, then the two swap. No
pass ever samples the texture it renders into.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from engine.math3d import cube_face_views_batch, frustum_planes, perspective, reflect_matrix
from engine.render.cluster_culling import ClusterCache
from engine.render.cones import (
    WINDOW_HOLD,
    MirrorViewers,
    hold_radius,
    mirror_viewer_rects,
    sampled_windows,
)
from engine.render.face_windows import (
    WINDOW_COST,
    hemisphere_windows,
    spheres_in_cones,
    window_planes,
    window_rects,
)
from engine.render.frame import (
    CAPTURE_FAR,
    CAPTURE_NEAR,
    NO_PLANE,
    POOL_SOURCE,
    CommitData,
    FrameScene,
    MirrorKind,
    MirrorTable,
    ScenePassData,
    Source,
    SwapData,
    Target,
    Views,
    on_budget,
)
from engine.render.graph import RenderGraph, RenderPass
from engine.render.memo import Memo
from engine.render.planar_windows import planar_windows
from engine.render.sky import draws_sky, sky_hidden, sky_key
from engine.render.visibility import MirrorFacts, culling_key, draw_list, draws_of_views

DYN, REC, PLANAR = MirrorKind.DYNAMIC, MirrorKind.RECURSIVE, MirrorKind.PLANAR
FACE_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")
# The capture budget's cuts of a kept capture pass, kept per pass (the last used
# first out): the budget takes its faces in rounds, so the same cuts come back
# (the still showcase: 48 different ones among 200 over 100 frames, most again
# within 16 frames; the bench room's 8 budget mirrors at one face a frame: 40,
# again after 20-60 frames), and a cut kept is a cut neither made nor packed
# again (the backend keeps its batches as long as the cut is kept).
KEEP_PARTS = 64


@dataclass
class ViewCamera:
    """The main view of a frame (what the player sees through; not the ECS's
    ``components.Camera``, which says where a level's camera is)."""

    view: np.ndarray
    proj: np.ndarray
    eye: np.ndarray
    hide_for: int = -1  # the player looking through it (their body is not drawn)


def cube_resources(name: str, kind: int, which: str, naive: bool) -> list[str]:
    """Graph resource names of a mirror's cubemap (one per face in the naive method)."""
    base = f"cube:{name}" if kind == DYN else f"cube:{name}:{which}"
    return [f"{base}#{f}" for f in FACE_NAMES] if naive else [base]


def make_views(view, proj, eye, layer, exclude, hide=-1, clip=None, cone=None, rect=None) -> Views:
    v = len(eye)
    return Views(
        view=np.asarray(view, np.float32).reshape(v, 4, 4),
        proj=np.broadcast_to(np.asarray(proj, np.float32), (v, 4, 4)).copy(),
        eye=np.asarray(eye, np.float32).reshape(v, 3),
        layer=np.asarray(layer, np.int32).reshape(v),
        exclude_mirror=np.broadcast_to(np.asarray(exclude, np.int32), (v,)).copy(),
        hide_for=np.full(v, hide, np.int64),
        clip=np.tile(NO_PLANE, (v, 1)) if clip is None else np.float32(clip),
        cone=np.zeros((0, 4, 4), np.float32) if cone is None else np.float32(cone),  # see Views
        rect=np.zeros((0, 4), np.float32) if rect is None else np.float32(rect),
    )


def subset(views: Views, idx) -> Views:
    idx = np.asarray(idx)
    return Views(
        views.view[idx], views.proj[idx], views.eye[idx], views.layer[idx],
        views.exclude_mirror[idx], views.hide_for[idx], views.clip[idx], views.cone[idx],
        views.rect[idx], picked_from=(views, idx),
    )  # fmt: skip


class Planner:
    def __init__(self, method: str = "default") -> None:
        if method not in ("default", "naive"):
            raise ValueError(f"unknown render method {method!r}")
        self.method = method
        self.clip_cones = True  # see cones.py; off only to measure what it saves
        self.window_cost = WINDOW_COST  # see merge_windows; inf: one window per face
        self.cluster_once = False  # True: cull clusters in plans used once too (to compare)
        self.keep_parts = KEEP_PARTS  # the budget's cuts kept per pass; 0: cut afresh (to compare)
        # Last frames' answers, kept while their inputs are the same (memo.py):
        # the cones' windows (until the camera or the mirrors change, see _cones),
        # each pool's capture passes and, per front buffer, the main pass's data.
        self.window_hold = WINDOW_HOLD  # metres a moving camera keeps its windows; 0: exact
        self._windows: Memo[tuple] = Memo()
        self._held_windows: Memo[tuple] = Memo()  # a moving camera's (see _cones)
        self._anchor: tuple[bytes, np.ndarray, float] | None = None  # where they were made
        self._last_camera = b""
        self._windows_key: object = b""  # the key of the windows this frame uses
        self._mirror_viewers: Memo[MirrorViewers] = Memo()  # their part of the windows
        self._capture_passes_of: dict[str, Memo[list[RenderPass]]] = {}
        self._planned_key: dict[str, tuple] = {}  # per pool: last frame's capture plan key
        self._capture_views_of: dict[int, Memo[Views]] = {}  # per cube kind: see _add_captures
        self._sky_hidden_of: dict[int, Memo[np.ndarray]] = {}  # per cube kind: sky.sky_hidden
        # per cube kind and pool written: the kept capture pass the budget's parts
        # are cut from, and its parts by the views and mirrors they keep (_of_faces)
        self._parts_of: dict[tuple[int, str], tuple[RenderPass, dict[bytes, RenderPass]]] = {}
        self._objects_epoch = 0  # bumps whenever what culling reads of the objects changes
        self._main_pass_of: dict[str, Memo[ScenePassData]] = {}
        # The whole plan, per front buffer, while every input above is the same
        # (a still scene: the same graph, its passes and their data, again).
        self._plan_of: dict[str, Memo[RenderGraph]] = {}
        self._seen: tuple[object, object] = (None, None)  # the object table and clusters
        self._objects_culled = b""
        # The views' culled clusters, kept while they hold; None: culled afresh (to compare)
        self.cluster_cache: ClusterCache | None = ClusterCache()

    def plan(
        self,
        scene: FrameScene,
        camera: ViewCamera,
        capture: np.ndarray,
        facts: MirrorFacts,
        front: str = "rec0",
        face_mask: np.ndarray | None = None,
    ) -> RenderGraph:
        """``capture``: mirrors re-rendered this frame; ``facts``: this frame's
        mirror facts (visibility.py; ``facts.needed``: the mirrors the main view
        shows, directly or through other mirrors); ``front``: the
        recursive buffer holding last frame's images; ``face_mask`` (M,6): the
        only faces of the captured mirrors to render (the capture budget's
        choice; the others keep their last image). ``scene.every_frame``: the
        mirrors whose captures may be cut to what is sampled now. What every
        pass shares is decided here; the builders below add the captures, the planar pass,
        the main pass, then the commit and the swap, in that order. With every
        input as on the last frame with this front buffer, that frame's graph."""
        # The draw lists depend on what culling reads of the objects, not on
        # every move: a box spinning in place keeps last frame's lists, and plan.
        culled = culling_key(scene.objects, scene.clusters)
        seen = (scene.objects, scene.clusters)
        if culled != self._objects_culled or any(a is not b for a, b in zip(seen, self._seen)):
            self._objects_epoch += 1
            self._seen, self._objects_culled = seen, culled
        key = (
            self._objects_epoch, scene.mirrors_key,
            *(np.ascontiguousarray(a).tobytes() for a in (camera.view, camera.proj, camera.eye)),
            camera.hide_for, capture.tobytes(), None if face_mask is None else face_mask.tobytes(),
            None if scene.every_frame is None else scene.every_frame.tobytes(),
            *(a.tobytes() for a in (facts.in_view, facts.needed, facts.sees, facts.faces,
                                    facts.reach)),
            sky_key(scene), scene.size, tuple(sorted(scene.pool_resolution.items())),
            self.method, self.clip_cones, self.window_cost, self.window_hold,
            self.cluster_cache is None,
        )  # fmt: skip
        memo = self._plan_of.setdefault(front, Memo())
        return memo.get(key, self._plan, scene, camera, capture, facts, front, face_mask)

    def _plan(
        self,
        scene: FrameScene,
        camera: ViewCamera,
        capture: np.ndarray,
        facts: MirrorFacts,
        front: str,
        face_mask: np.ndarray | None,
    ) -> RenderGraph:
        naive = self.method == "naive"
        if self.cluster_cache is not None:
            self.cluster_cache.next_frame()
        m = scene.mirrors
        back = "rec1" if front == "rec0" else "rec0"
        kind = m.kind
        capture = capture & (m.slot >= 0) & ((kind == DYN) | (kind == REC))
        graph = RenderGraph()
        graph.add_history(
            r for i in np.flatnonzero(kind == REC) for r in self._res(m, i, "front", naive)
        )
        visible = facts.needed
        faces = facts.faces if len(m) and not naive else np.ones((len(m), 6), bool)
        # The budget's choice changes every frame: the capture passes are planned
        # for every face the mirrors may need (kept while nothing they depend on
        # changes) and this frame's faces taken from them (_add_captures).
        all_capture, all_faces = capture, faces
        if face_mask is not None:
            faces = faces & face_mask
            capture = capture & faces.any(axis=1)
        # A recursive mirror on the capture budget renders a few faces a frame:
        # they are committed (copied) from back to front after the capture, and
        # its buffers are not flipped, so front always holds all its faces.
        budgeted = on_budget(m) & (kind == REC)
        committed, flipped = capture & budgeted, capture & (kind == REC) & ~budgeted
        commits = tuple(f"commit:{m.names[i]}" for i in np.flatnonzero(committed))

        # What each mirror samples, and the resource that stands for it.
        rec_now = np.where(flipped, POOL_SOURCE[back], POOL_SOURCE[front])
        final = np.select(
            [kind == DYN, kind == REC, kind == PLANAR], [Source.DYNAMIC, rec_now, Source.PLANAR],
            Source.SKY,
        )  # fmt: skip

        # A planar mirror's image is drawn for the main view only, in its screen
        # rect (mirrors inside captures show planar ones as the sky): rendered
        # while it is in view, not while it is seen only through another mirror.
        planar_rows = np.flatnonzero(facts.in_view & (kind == PLANAR) & (m.slot >= 0))
        visible = visible & ((kind != PLANAR) | facts.in_view)
        mirror_key = scene.mirrors_key
        cones = None
        if self.clip_cones and not naive and all_capture.any():  # (budget mirrors: never clipped)
            cones = self._cones(scene, camera, all_capture, planar_rows, mirror_key, facts)
        if naive:  # (a pass per face anyway: just the chosen ones)
            self._add_captures(graph, scene, capture, faces, front, mirror_key, None, facts.reach)
        else:
            chosen = faces & capture[:, None] if face_mask is not None else None
            self._add_captures(
                graph, scene, all_capture, all_faces, front, mirror_key, cones, facts.reach, chosen
            )
        if len(planar_rows):
            self._add_planar(graph, scene, camera, planar_rows, final, front, commits)
        self._add_main(graph, scene, camera, visible, final, front, commits, mirror_key)
        self._add_commit_and_swap(graph, m, faces, committed, flipped, front, naive)
        return graph

    def _add_captures(
        self, graph: RenderGraph, scene: FrameScene, capture: np.ndarray, faces: np.ndarray,
        front: str, mirror_key: bytes, cones: tuple | None, reach: np.ndarray,
        chosen: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        """The capture passes: the dynamic pool's, then the recursive back buffer's.
        ``chosen`` (M,6): of those passes, only these faces (the capture budget's)."""
        naive = self.method == "naive"
        kind = scene.mirrors.kind
        back = "rec1" if front == "rec0" else "rec0"
        for pool, k in (("dynamic", DYN), (back, REC)):
            rows = np.flatnonzero(capture & (kind == k))
            if not len(rows):
                continue
            src = np.select(
                [kind == DYN, kind == REC],
                [Source.SKY if k == DYN else Source.DYNAMIC, POOL_SOURCE[front]],
                Source.SKY,
            )
            # The capture passes depend on the mirrors, their windows and the
            # objects, not on the camera otherwise: while none of those changed,
            # last frame's passes are drawn again (not planned again). Their views
            # (the cube-face cameras and windows) do not depend on the objects:
            # kept while only objects move (spinning boxes), the same in either
            # recursive buffer. The windows count only where one of the pool's
            # mirrors is clipped to them: a pool of budget mirrors (never
            # clipped) keeps its passes while the camera turns.
            pool_cones = cones if cones is not None and cones[0][rows].any() else None
            windows_key = self._windows_key if pool_cones is not None else b""
            views_key = (naive, rows.tobytes(), faces[rows].tobytes(), mirror_key, windows_key)
            key = (
                *views_key, pool, front, src.tobytes(), self._objects_epoch,
                sky_key(scene), scene.pool_resolution.get(pool),
            )  # fmt: skip
            memo = self._capture_passes_of.setdefault(pool, Memo())
            # The budget's faces come from a plan of every face once its inputs
            # have held for a frame (then kept for as long as they hold); while
            # they change every frame (a player walking in front of the
            # mirrors), only this frame's faces are planned, as planning all
            # of them again every frame would cost more than it saves. Such a
            # plan draws whole meshes: used for one frame, culling its clusters
            # cost more Python than the vertex work it saved (docs/performance.md).
            steady = memo.key == key or self._planned_key.get(pool) == key
            self._planned_key[pool] = key
            if chosen is not None and not steady:
                for planned in self._capture_passes(
                    scene, pool, k, rows, faces, src, pool_cones, front, reach, views_key, chosen
                ):  # fmt: skip
                    graph.add(planned)
                continue
            passes = memo.get(
                key, self._capture_passes, scene, pool, k, rows, faces, src, pool_cones, front,
                reach, views_key,
            )  # fmt: skip
            for planned in passes:
                part = planned if chosen is None else self._of_faces(
                    planned, scene, chosen, k, src, front
                )
                if part is not None:
                    graph.add(part)

    def _add_planar(
        self, graph: RenderGraph, scene: FrameScene, camera: ViewCamera, planar_rows: np.ndarray,
        final: np.ndarray, front: str, commits: tuple[str, ...],
    ) -> None:  # fmt: skip
        """All planar mirrors' reflected cameras: one layered pass into the 2-D array."""
        naive = self.method == "naive"
        m = scene.mirrors
        clusters = None if naive else scene.clusters  # the report's method draws whole meshes
        src = np.where(m.kind == PLANAR, Source.SKY, final)
        pv = self._planar_views(scene, camera, planar_rows)
        keep = None if naive else spheres_in_cones(pv.cone, scene.objects.sphere)
        data = ScenePassData(
            target=Target("planar", "planar", scene.size),
            views=pv,
            draws=draw_list(scene.objects, m, pv, src, keep=keep, clusters=clusters,
                            cluster_cache=self.cluster_cache),  # fmt: skip
            draw_sky=draws_sky(scene, pv),
            per_object_draws=naive,
            mirrored=True,
        )
        writes = tuple(f"planar:{m.names[i]}" for i in planar_rows)
        reads = self._reads(scene, range(len(m)), src, front, naive) + list(commits)
        graph.add(RenderPass("planar", "scene", tuple(reads), writes, data))

    def _add_main(
        self, graph: RenderGraph, scene: FrameScene, camera: ViewCamera, visible: np.ndarray,
        final: np.ndarray, front: str, commits: tuple[str, ...], mirror_key: bytes,
    ) -> None:  # fmt: skip
        """The player's view."""
        naive = self.method == "naive"
        m = scene.mirrors
        # The main pass's views and draws, like the captures, are reused while
        # the camera, the mirrors, what they sample and the objects stay put.
        key = (
            *(np.ascontiguousarray(a).tobytes() for a in (camera.view, camera.proj, camera.eye)),
            camera.hide_for, final.tobytes(), mirror_key, self._objects_epoch,
            sky_key(scene), scene.size, naive,
        )  # fmt: skip
        def main_pass() -> ScenePassData:
            main = make_views(
                camera.view[None], camera.proj, camera.eye[None], [0], -1, camera.hide_for
            )
            return ScenePassData(
                target=Target("frame", size=scene.size),
                views=main,
                draws=draw_list(scene.objects, m, main, final),
                draw_sky=draws_sky(scene, main),
                per_object_draws=naive,
            )

        # one per buffer the mirrors sample
        data = self._main_pass_of.setdefault(front, Memo()).get(key, main_pass)
        reads = self._reads(scene, np.flatnonzero(visible), final, front, naive) + list(commits)
        graph.add(RenderPass("main", "scene", tuple(reads), ("frame",), data))

    def _add_commit_and_swap(self, graph, m, faces, committed, flipped, front, naive) -> None:
        """After the recursive capture: the budget mirrors' faces copied from
        back to front (``commit:recursive``), then, if any other recursive
        mirror was captured, the flip of front and back (``swap:recursive``),
        carrying every layer of the mirrors not flipped into the new front."""
        back = "rec1" if front == "rec0" else "rec0"
        res = self._res
        rows = np.flatnonzero(committed)
        commits = tuple(f"commit:{m.names[i]}" for i in rows)
        if len(rows):
            layers = [6 * int(m.slot[i]) + f for i in rows for f in np.flatnonzero(faces[i])]
            graph.add(
                RenderPass(
                    "commit:recursive", "commit",
                    tuple(r for i in rows for r in res(m, i, "back", naive)), commits,
                    CommitData(src=back, dst=front, layers=layers),
                )  # fmt: skip
            )
        flip = np.flatnonzero(flipped)
        if len(flip):
            carry = [6 * int(m.slot[i]) + f for i in np.flatnonzero(m.kind == REC)
                     if m.slot[i] >= 0 and not flipped[i] for f in range(6)]  # fmt: skip
            graph.add(
                RenderPass(
                    "swap:recursive",
                    "swap",
                    tuple(r for i in flip for r in res(m, i, "back", naive)) + commits,
                    tuple(r for i in flip for r in res(m, i, "front", naive)),
                    SwapData(new_front=back, carry=carry),
                )
            )

    def _capture_passes(
        self, scene, pool, k, rows, faces, src, cones, front, reach, views_key, only=None
    ) -> list[RenderPass]:
        """The capture pass of one cube pool (or, naive, one pass per face);
        ``only`` (M,6): of the views of ``faces``, just these faces'."""
        m = scene.mirrors
        naive = self.method == "naive"
        views = self._capture_views_of.setdefault(int(k), Memo()).get(
            views_key, self._capture_views, m, rows, faces, not naive, reach, cones
        )
        # which views may see the sky: kept with the views, as they are
        hidden = self._sky_hidden_of.setdefault(int(k), Memo()).get(
            (views, sky_key(scene)), sky_hidden, scene.room, views
        )
        if only is not None:  # (the views do not depend on the objects: kept, then cut)
            chosen = np.flatnonzero(_of_chosen(views, only))
            views, hidden = subset(views, chosen), hidden[chosen]
            rows = rows[only[rows].any(axis=1)]
            if not len(views):
                return []
        # which objects each view may draw: those in its window (None: no limit)
        keep = None if naive else spheres_in_cones(views.cone, scene.objects.sphere)
        res = int(scene.pool_resolution.get(pool, 256))
        chunks = [[v] for v in range(len(views))] if naive else [np.arange(len(views))]
        passes = []
        for chunk in chunks:
            sub = subset(views, chunk)
            writes, reads = self._capture_io(scene, [] if naive else rows, sub, src, front, naive)
            if naive:
                owner = int(sub.exclude_mirror[0])
                face = int(sub.layer[0]) % 6
                name = f"capture:{m.names[owner]}:{FACE_NAMES[face]}"
                writes = [self._res(m, owner, "back", True)[face]]
                behind = None
            else:
                name = f"capture:{'dynamic' if k == DYN else 'recursive'}"
                behind = self._behind_planes(m, sub.exclude_mirror)
            sub_keep = None if keep is None else keep[chunk]
            data = ScenePassData(
                target=Target("cubes", pool, (res, res), face=int(sub.layer[0]) if naive else -1),
                views=sub,
                draws=draw_list(
                    scene.objects,
                    m,
                    sub,
                    src,
                    behind,
                    sub.layer % 6,
                    sub_keep,
                    None if naive or (only is not None and not self.cluster_once) else scene.clusters,
                    self.cluster_cache,
                ),  # fmt: skip
                draw_sky=draws_sky(scene, sub, hidden[chunk]),
                per_object_draws=naive,
            )
            passes.append(RenderPass(name, "scene", tuple(reads), tuple(writes), data))
        return passes

    def _capture_io(self, scene, rows, views: Views, src, front: str, naive: bool = False):
        """A capture pass's writes (the back buffers of mirrors ``rows``) and reads
        (what the mirrors its views see sample)."""
        m = scene.mirrors
        writes = [w for i in rows for w in self._res(m, i, "back", naive)]
        owners = set(views.exclude_mirror.tolist())
        seen = [i for i in range(len(m)) if owners - {i}]  # a mirror never sees itself
        return writes, self._reads(scene, seen, src, front, naive)

    def _of_faces(
        self, render_pass: RenderPass, scene: FrameScene, chosen: np.ndarray, k, src, front: str
    ) -> RenderPass | None:
        """The part of a capture pass planned for every face that draws the faces
        ``chosen`` (M,6); None when it draws none of them."""
        data = render_pass.data
        assert isinstance(data, ScenePassData)
        views = data.views
        keep = _of_chosen(views, chosen)
        if keep.all():
            return render_pass
        if not keep.any():
            return None
        rows = np.flatnonzero(chosen.any(axis=1) & (scene.mirrors.kind == k))
        # The same cut of the same kept pass is the same part (what else it
        # depends on, the pass's key holds): kept, it keeps its packed batches too.
        at = (int(k), data.target.pool)  # (a flipping recursive pool: a kept pass each)
        held = self._parts_of.get(at)
        if held is None or held[0] is not render_pass:
            held = self._parts_of[at] = (render_pass, {})
        parts, key = held[1], keep.tobytes() + rows.tobytes()
        cut = parts.pop(key, None)
        if cut is None:
            sub = subset(views, np.flatnonzero(keep))
            writes, reads = self._capture_io(scene, rows, sub, src, front)
            part = replace(data, views=sub, draws=draws_of_views(data.draws, keep), kept_part=True)
            cut = RenderPass(render_pass.name, render_pass.kind, tuple(reads), tuple(writes), part)
        parts[key] = cut  # (the last used last: dicts keep their order)
        while len(parts) > self.keep_parts:
            del parts[next(iter(parts))]
        return cut

    def _reads(self, scene: FrameScene, rows, source, front: str, naive: bool) -> list[str]:
        """Graph resources a pass reads: the sky, and what mirrors ``rows`` sample."""
        m = scene.mirrors
        back = "rec1" if front == "rec0" else "rec0"
        out = ["sky"] if scene.sky else []
        for i in rows:
            s = int(source[i])
            if s == Source.DYNAMIC:
                out += self._res(m, i, "", naive)
            elif s == POOL_SOURCE[front]:
                out += self._res(m, i, "front", naive)
            elif s == POOL_SOURCE[back]:
                out += self._res(m, i, "back", naive)
            elif s == Source.PLANAR:
                out.append(f"planar:{m.names[i]}")
        return out

    @staticmethod
    def _res(m, i: int | np.integer, which: str, naive: bool) -> list[str]:
        return cube_resources(m.names[i], int(m.kind[i]), which, naive)

    @staticmethod
    def _behind_planes(m, owners: np.ndarray) -> np.ndarray:
        """Planes of each view's own mirror: a flat mirror never samples behind it."""
        n = m.normal[owners]
        planes = np.hstack([n, -np.einsum("vj,vj->v", n, m.center[owners])[:, None]])
        # no plane: a bump or a curved surface may look behind it
        planes[(m.bump[owners, 0] > 0) | (m.spread[owners] > 0)] = 0
        return planes

    def _cones(
        self, scene: FrameScene, camera: ViewCamera, capture: np.ndarray, planar_rows,
        mirror_key: bytes, facts: MirrorFacts,
    ) -> tuple:  # fmt: skip
        """(clipped (M,), windows (M,6,4)): which captures are limited to what this
        frame's viewers sample, and the window of each face they need (cones.py).

        They depend only on the camera and the mirrors, not on what else moves.
        A camera standing still gets the windows of exactly what it sees, kept
        while it stands. A moving one (a walking player) gets windows that hold
        what it samples from anywhere near where they were made, looking
        anywhere (cones.WINDOW_HOLD, a little larger), kept until it has moved
        away from there: the captures are still rendered every frame; only this
        arithmetic, and the capture passes' plans that follow from the windows,
        are not made again (4-5 ms of a walking frame with two parallax
        mirrors in view).
        """
        m = scene.mirrors
        view_proj = camera.proj @ camera.view
        eye = np.asarray(camera.eye, np.float32)
        rows = np.flatnonzero(capture)
        camera_key = np.ascontiguousarray(view_proj).tobytes() + eye.tobytes()
        # (moved since the frame before; a first frame has none: it stands)
        moved = self._last_camera not in (b"", camera_key)
        self._last_camera = camera_key
        cost = np.float64(self.window_cost).tobytes()
        every_frame = scene.every_frame
        again = b"" if every_frame is None else every_frame.tobytes()
        base = b"".join([rows.tobytes(), planar_rows.tobytes(), mirror_key, cost, again])

        def windows(eye: np.ndarray, hold: float) -> tuple:
            planar_eyes = {}
            for p in planar_rows.tolist():
                refl = reflect_matrix(m.center[p], m.normal[p])
                planar_eyes[p] = refl[:3, :3] @ eye + refl[:3, 3]
            return sampled_windows(
                m, rows, facts.in_view, eye, facts.sees, planar_eyes,
                frustum_planes(view_proj)[0], facts.reach, self.window_cost, mirror_viewers, hold,
                every_frame,
            )  # fmt: skip

        def mirror_viewers(ok: np.ndarray) -> MirrorViewers:
            # What the mirrors sample of one another does not move with the camera.
            reach = facts.reach
            key = (mirror_key, ok.tobytes(), facts.sees.tobytes(), np.asarray(reach).tobytes())
            return self._mirror_viewers.get(key, mirror_viewer_rects, m, ok, facts.sees, reach)

        if moved and self.window_hold > 0:
            held_base = base + facts.in_view.tobytes()  # (a mirror coming into view: anew)
            a = self._anchor
            if a is None or a[0] != held_base or float(np.linalg.norm(eye - a[1])) > a[2]:
                seen = rows[facts.in_view[rows]]
                r = hold_radius(m, seen, eye, self.window_hold)
                a = self._anchor = (held_base, eye.copy(), r)  # (a copy: eyes move in place)
            if a[2] > 0:
                self._windows_key = (held_base, a[1].tobytes(), a[2])
                return self._held_windows.get(self._windows_key, windows, a[1], a[2])
        self._windows_key = (base, camera_key)
        return self._windows.get(self._windows_key, windows, eye, 0.0)

    @staticmethod
    def _capture_views(
        m: MirrorTable, rows: np.ndarray, faces: np.ndarray, limit: bool, reach: np.ndarray,
        cones=None,
    ) -> Views:  # fmt: skip
        """Cube-face cameras of the mirrors ``rows``, for their needed faces.
        ``reach``: the frame's ``MirrorFacts.reach``.

        With ``limit``, each view renders only the window of its face that its
        mirror can sample: the front hemisphere of a flat mirror (within the
        tilt of a bump), or, with ``cones``, for a mirror sampled only by this
        frame's viewers, the windows they reach (a view per window, so a face
        may have several); faces nobody reaches are not rendered at all. The
        window is given twice: as four planes through the
        capture point (``Views.cone``: clip distances in a layered pass, and
        culling here) and as a rectangle of the face (``Views.rect``: the
        scissor when faces are drawn one at a time).
        """
        cube = cube_face_views_batch(m.center[rows])  # (R,6,4,4)
        need = faces[rows]
        r_idx, f_idx = np.nonzero(need)
        given = np.zeros(len(r_idx), bool)  # views whose window the cones give
        given_rect = np.zeros((len(r_idx), 4), np.float32)
        if cones is not None:  # clipped mirrors: a view per window of a needed face
            clipped, windows = cones
            whole = ~clipped[rows[r_idx]]
            pos = np.full(len(m), -1)
            pos[rows] = np.arange(len(rows))
            w_row = pos[windows.mirror]
            sel = np.flatnonzero((w_row >= 0) & clipped[windows.mirror])
            sel = sel[need[w_row[sel], windows.face[sel]]]
            r_idx = np.concatenate([r_idx[whole], w_row[sel]])
            f_idx = np.concatenate([f_idx[whole], windows.face[sel]])
            given = np.concatenate([given[whole], np.ones(len(sel), bool)])
            given_rect = np.concatenate([given_rect[whole], windows.bounds[sel]])
            order = np.lexsort((f_idx, r_idx))
            r_idx, f_idx = r_idx[order], f_idx[order]
            given, given_rect = given[order], given_rect[order]
        owners = rows[r_idx]
        proj = perspective(90.0, 1.0, CAPTURE_NEAR, CAPTURE_FAR)
        view = cube[r_idx, f_idx]
        cone, rect = None, None
        if limit:
            wins = hemisphere_windows(m.normal[owners], f_idx, reach[owners])
            # A viewer's window, within the hemisphere's: each holds all its mirror
            # samples on the face, so both do (a cone's whole face stays a part).
            lo = np.maximum(given_rect[given][:, 0::2], wins[given][:, 0::2])
            hi = np.minimum(given_rect[given][:, 1::2], wins[given][:, 1::2])
            wins[given] = np.stack([lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1]], axis=1)
            cone = window_planes(m.center[owners], f_idx, wins)
            rect = window_rects(proj @ view, m.center[owners], f_idx, wins)
        return make_views(
            view, proj, m.center[owners], 6 * m.slot[owners] + f_idx, owners, cone=cone, rect=rect
        )

    @staticmethod
    def _planar_views(scene: FrameScene, camera: ViewCamera, rows: np.ndarray) -> Views:
        m = scene.mirrors
        refl = np.stack([reflect_matrix(m.center[i], m.normal[i]) for i in rows])
        eye = np.einsum("vij,j->vi", refl[:, :3, :3], camera.eye) + refl[:, :3, 3]
        n = m.normal[rows]
        clip = np.hstack([n, -np.einsum("vj,vj->v", n, m.center[rows])[:, None]])
        view = camera.view[None] @ refl
        hw, hh = m.half_size[rows, 0, None], m.half_size[rows, 1, None]
        right, up = m.right[rows] * hw, m.up[rows] * hh
        corners = m.center[rows][:, None] + np.stack(
            [-right - up, right - up, right + up, -right + up], axis=1
        )
        cone, rect = planar_windows(
            corners, camera.proj @ camera.view, camera.proj[None] @ view, scene.size,
            m.bump[rows, 0] > 0,
        )  # fmt: skip
        return make_views(view, camera.proj, eye, m.slot[rows], rows, -1, clip, cone, rect)


def _of_chosen(views: Views, chosen: np.ndarray) -> np.ndarray:
    """(V,) which cube-face views draw a face of ``chosen`` (M,6)."""
    return chosen[views.exclude_mirror, views.layer % 6]
