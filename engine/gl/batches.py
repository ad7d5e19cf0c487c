"""A scene pass's draws packed for the GPU: the bytes each buffer takes and the
draws each program makes (numpy only; the backend binds and draws them).

A pass the planner kept (nothing moved) comes back as the same ScenePassData,
so its batches are kept too (:class:`BatchCache`), while what they are packed
from holds (:class:`PackInputs`): a still frame packs nothing again. On a CPU
rasteriser this Python is time the rasteriser threads wait for.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from engine.gl.packing import indirect_commands, instance_bytes
from engine.render.cones import cone_eligible
from engine.render.frame import MirrorTable, ScenePassData, Source
from engine.render.visibility import draws_of_views

CURVED = 60  # added to a mirror's program group (source * 12 + ...) when it is a mesh
SCENE, MATTE, LIT = 0, 1, 2  # the scene programs a run of records may use (see pack_pass)


def group_parts(group: int) -> tuple[int, int, int, int]:
    """A flat mirror group's program: (source, bumped, parallax, clipped to cones)."""
    return group // 12, (group // 3) % 2, group % 3, (group // 6) % 2


@dataclass(eq=False)
class PackInputs:
    """What every pass of a frame is packed from besides itself; ``key`` is
    equal from frame to frame while all of it is but the object rows, which
    moving objects change every frame (their instance rows alone are packed
    again: ``rows_version``)."""

    object_rows: np.ndarray  # (N,W) float32: each object's part of an instance row
    rows_version: int  # which object rows those are (objects move without a new key)
    shiny: np.ndarray  # (N,) bool: the object shines (at this quality)
    mesh_ranges: np.ndarray  # (K,3): first index, index count, base vertex
    mesh_flat: np.ndarray  # (K,) bool: flat-shaded (may be lit per vertex)
    lit: bool  # the scene has a lit-per-vertex program
    mirror_code: np.ndarray  # (M,) 6 * clipped to cones + 3 * bumped + box parallax
    mirror_depth: np.ndarray  # (M,) bool: depth parallax (where it samples a live cube)
    curved_ids: np.ndarray  # (M,) each mirror's mesh (CurvedMeshes), -1 the flat quad
    curved_records: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    capture_march: bool  # depth mirrors march their capture inside captures too
    key: tuple


def mirror_codes(
    m: MirrorTable, every_frame: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(M,) each mirror's program group before its source, (M,) depth parallax.
    ``every_frame``: FrameScene.every_frame (whose clipped captures read level 0)."""
    code = 6 * cone_eligible(m, every_frame) + 3 * (m.bump[:, 0] > 0) + m.box_enabled
    return code.astype(np.int64), m.box_enabled & m.depth


@dataclass(eq=False)
class PassBatches:
    """One scene pass (or the views ``span`` of it), ready to submit."""

    instances: bytes  # instance rows (object part + view part) in draw order
    instance_count: int
    drawn: np.ndarray  # (K,2) the (object row, view) instances, to pack their rows again
    view_rows: np.ndarray  # the views' part of the instance rows
    rows_version: int  # the object rows ``instances`` were packed from
    mirror_instances: bytes  # (mirror row, view, source) int32 rows, in program order
    mirror_records: bytes  # glDrawArraysIndirect records, one per flat group
    mirror_groups: list[int]  # each flat record's group (group_parts)
    curved_records: bytes  # glDrawElementsIndirect records, a run of one mesh each
    curved_groups: list[tuple[int, int, int]]  # (group, first record, records)
    commands: bytes  # the meshes' glDrawElementsIndirect records
    runs: list[tuple[int, int, int]]  # (SCENE / MATTE / LIT, first record, records)
    clips: list[int]  # clip distances to enable


def pack_pass(
    data: ScenePassData,
    inputs: PackInputs,
    view_rows: np.ndarray,
    span: tuple[int, int] | None,
    windows: bool,
) -> PassBatches:
    """The batches of ``data``'s draws (of views ``span`` only, when given)."""
    draws = data.draws
    inst, cmds, mirrors = draws.instances, draws.commands, draws.mirrors
    if span is not None and span != (0, len(data.views)):
        mask = np.zeros(len(data.views), bool)
        mask[span[0] : span[1]] = True
        part = draws_of_views(draws, mask, renumber=False)
        inst, cmds, mirrors = part.instances, part.commands, part.mirrors
    inst = np.asarray(inst)

    # Mirrors grouped by program: what they sample, whether bumped, and parallax
    # (0 none, 1 box, 2 depth: only where they sample a live cube, which has
    # depths), and whether clipped to cones. Curved mirrors (a mesh each, CURVED
    # + the group) after the flat quads, each group's instances in runs of one mesh.
    source = mirrors[:, 2].astype(np.int64)
    group = source * 12
    geo = np.full(len(mirrors), -1, np.int64)
    if len(mirrors):
        rows = mirrors[:, 0]
        live = (source == Source.DYNAMIC) | (source == Source.REC0) | (source == Source.REC1)
        if data.target.kind == "cubes" and not inputs.capture_march:
            live[:] = False  # depth mirrors inside a capture: the box only
        group = group + inputs.mirror_code[rows] + (inputs.mirror_depth[rows] & live)
        geo = inputs.curved_ids[rows]
        group = group + CURVED * (geo >= 0)
    order = np.lexsort((geo, group))
    mirrors, group, geo = mirrors[order], group[order], geo[order]
    n_flat = int((group < CURVED).sum())
    groups, starts, counts = np.unique(group[:n_flat], return_index=True, return_counts=True)
    # glDrawArraysIndirect records (6 corners, instances, first vertex, base
    # instance), padded to the 20-byte stride moderngl's render_indirect uses
    # for every vertex array, indexed or not.
    records = np.zeros((len(groups), 5), np.uint32)
    records[:, 0], records[:, 1], records[:, 3] = 6, counts, starts
    curved_records, curved_groups = b"", []
    if n_flat < len(group):
        g, mesh = group[n_flat:], geo[n_flat:]
        first = np.flatnonzero(np.concatenate(([True], (g[1:] != g[:-1]) | (mesh[1:] != mesh[:-1]))))
        lengths = np.diff(np.concatenate((first, [len(g)])))
        curved_records = inputs.curved_records(mesh[first], lengths, first + n_flat).tobytes()
        codes, at, n = np.unique(g[first], return_index=True, return_counts=True)
        curved_groups = list(zip(codes.tolist(), at.tolist(), n.tolist()))

    commands = indirect_commands(inputs.mesh_ranges, cmds, data.per_object_draws)
    scene_runs: list[tuple[int, int, int]] = []
    if len(cmds):
        per_object = data.per_object_draws
        mesh_of = cmds[:, 0] if not per_object else np.repeat(cmds[:, 0], cmds[:, 1])
        # Each record's program: lit per vertex (a flat mesh, nothing in it
        # shines, directional lights only), matte (nothing in it shines) or
        # the scene's. In the records' order (runs of one program), so the
        # picture is the same as one multi-draw's; per record for the naive method.
        shiny = inputs.shiny[inst[:, 0]]
        if not per_object:  # any of a record's instances
            first_i, n_inst = commands[:, 4].astype(np.int64), commands[:, 1].astype(np.int64)
            seen = np.concatenate(([0], np.cumsum(shiny)))
            shiny = seen[first_i + n_inst] > seen[first_i]
        kind = np.where(shiny, SCENE, MATTE)
        if inputs.lit:
            kind = np.where(inputs.mesh_flat[mesh_of] & ~shiny, LIT, kind)
        run_starts = (np.arange(len(commands)) if per_object
                      else np.flatnonzero(np.concatenate(([True], kind[1:] != kind[:-1]))))  # fmt: skip
        run_counts = np.diff(np.concatenate((run_starts, [len(commands)])))
        runs = zip(run_starts.tolist(), run_counts.tolist())
        scene_runs = [(int(kind[k]), k, n) for k, n in runs]
    # Clip distances only where they cut something. 0: a planar mirror's
    # camera (behind its plane); 1-4: the windows of a layered capture.
    views = data.views
    clips = [0] if (views.clip[:, :3] != 0).any() else []
    if windows and (views.cone[:, :, :3] != 0).any():
        clips += [1, 2, 3, 4]
    return PassBatches(
        instances=instance_bytes(inputs.object_rows, view_rows, inst),
        instance_count=len(inst),
        drawn=inst,
        view_rows=view_rows,
        rows_version=inputs.rows_version,
        mirror_instances=np.ascontiguousarray(mirrors, np.int32).tobytes(),
        mirror_records=records.tobytes(),
        mirror_groups=groups.tolist(),
        curved_records=curved_records,
        curved_groups=curved_groups,
        commands=commands.tobytes(),
        runs=scene_runs,
        clips=clips,
    )


class BatchCache:
    """The batches of the passes of the last frames, kept per (pass data, span,
    windows) while the frame's PackInputs key holds (with the instance rows
    packed again where objects moved); aged out when unused for ``keep_frames``.
    The capture budget's cuts of a kept pass (``ScenePassData.kept_part``) come
    back some frames later, as the budget takes its faces in rounds: theirs are
    kept for as long as the planner keeps the cut (engine/render/planner.py)."""

    def __init__(self, keep_frames: int = 2) -> None:
        self.keep_frames = keep_frames
        self._kept: dict[tuple, tuple[tuple, PassBatches, int]] = {}
        # the cuts' batches, gone with the cut (its pass data) when the planner drops it
        self._of_parts: weakref.WeakKeyDictionary[ScenePassData, dict] = weakref.WeakKeyDictionary()

    def get(
        self, key: tuple, inputs: PackInputs, frame: int, pack: Callable[[], PassBatches]
    ) -> PassBatches:
        data = key[0]
        if data.kept_part:  # (the inner key leaves the data out: it would keep it alive)
            store, key = self._of_parts.setdefault(data, {}), key[1:]
        else:
            store = self._kept
        hit = store.get(key)
        if hit is None or hit[0] != inputs.key:
            batches = pack()
        elif hit[1].rows_version != inputs.rows_version:
            b = hit[1]
            batches = replace(b, instances=instance_bytes(inputs.object_rows, b.view_rows, b.drawn),
                              rows_version=inputs.rows_version)  # fmt: skip
        else:
            batches = hit[1]
        store[key] = inputs.key, batches, frame
        return batches

    def age(self, frame: int) -> None:
        for k in [k for k, (_, _, used) in self._kept.items() if used < frame - self.keep_frames]:
            del self._kept[k]
