"""Which mirrors must be captured, which cube faces, and which objects each view draws.

All of it is vectorised over mirrors, faces and objects: the Python work per
frame does not grow with entities x faces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.math3d import frustum_planes, spheres_visible
from engine.render.cluster_culling import WHOLE, ClusterCache, cluster_commands, view_planes
from engine.render.face_windows import FACE_AXES, FACE_SIGN, spheres_in_cones
from engine.render.frame import DrawList, MirrorKind, MirrorTable, ObjectTable, Views


def _face_directions(n: int = 9) -> np.ndarray:
    """(6, n*n, 3) unit directions spread over each cube face (GL order)."""
    s = np.linspace(-1.0, 1.0, n)
    a, b = (g.ravel() for g in np.meshgrid(s, s))
    one = np.ones_like(a)
    faces = [
        (one, a, b), (-one, a, b), (a, one, b), (a, -one, b), (a, b, one), (a, b, -one),
    ]  # fmt: skip
    d = np.stack([np.stack(f, axis=-1) for f in faces])
    return (d / np.linalg.norm(d, axis=-1, keepdims=True)).astype(np.float32)


_FACE_DIRS = _face_directions()


def bump_tilt(mirrors: MirrorTable) -> np.ndarray:
    """(M,) sine of the largest angle the bump can tilt a normal by (0 when flat)."""
    amp = mirrors.bump[:, 0] * np.sqrt(2.0)
    return np.clip(np.sin(np.arctan(amp)), 0.0, 1.0)


def needed_faces(mirrors: MirrorTable, margin: float = 0.05) -> np.ndarray:
    """(M,6) bool: faces whose directions a mirror can ever sample.

    Reflected (and parallax-corrected) directions stay in the front hemisphere
    of a flat mirror; a bump tilts normals by up to ``a`` and so reflections by
    up to ``2a``; a curved surface's normals by its spread; those faces lying
    wholly behind stay unrendered (a ball needs all six).
    """
    dots = np.einsum("fkj,mj->mfk", _FACE_DIRS, mirrors.normal)  # (M,6,K)
    return dots.max(axis=-1) > -sample_reach(mirrors, margin)[:, None]


def sample_reach(mirrors: MirrorTable, margin: float = 0.05) -> np.ndarray:
    """(M,) how far behind its plane a mirror may sample: ``d . n > -reach``
    for every direction ``d`` it reads (a margin for filtering, plus twice the
    tilt of a bump, plus the spread of a curved surface's normals: a ray
    reflected where the normal tilts by ``s`` stays within ``90° + s`` of the
    front normal). A curved mirror corrected against a box samples toward box
    points from a capture point its surface may lie behind: every direction."""
    tilt = bump_tilt(mirrors)
    angle = 2 * np.arcsin(tilt) + mirrors.spread
    reach = np.sin(np.minimum(angle, np.pi / 2)) + margin
    return np.where((mirrors.spread > 0) & mirrors.box_enabled, 1.0 + margin, reach)


def mirrors_in_view(mirrors: MirrorTable, view_proj: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(M,) bool: mirrors inside the camera's frustum with their front toward it."""
    if len(mirrors) == 0:
        return np.zeros(0, bool)
    spheres = np.hstack([mirrors.center, mirrors.sphere_radius[:, None]])
    inside = spheres_visible(frustum_planes(view_proj), spheres)[0]
    to_eye = eye[None, :] - mirrors.center
    slack = mirrors.facing_slack * np.linalg.norm(to_eye, axis=1)  # a curved front
    facing = np.einsum("mj,mj->m", to_eye, mirrors.normal) > -slack
    return inside & facing


def mirror_sees(mirrors: MirrorTable) -> np.ndarray:
    """(M,M) bool: ``sees[i, j]`` when mirror j's front can appear in mirror i
    (bounding spheres; a curved surface's front and what it reflects reach
    behind its plane by its normals' spread)."""
    c, n, r = mirrors.center, mirrors.normal, mirrors.sphere_radius
    d = c[None, :, :] - c[:, None, :]  # d[i, j] = Cj - Ci
    slack = mirrors.facing_slack
    dist = np.linalg.norm(d, axis=-1)
    in_front_of_i = np.einsum("ijk,ik->ij", d, n) > -r[None, :] - slack[:, None] * dist
    j_faces_i = np.einsum("ijk,jk->ij", -d, n) > -r[:, None] - slack[None, :] * dist
    sees = in_front_of_i & j_faces_i
    np.fill_diagonal(sees, False)
    return sees


def mirrors_needed(
    mirrors: MirrorTable, seen: np.ndarray, sees: np.ndarray | None = None
) -> np.ndarray:
    """Mirrors seen directly, or through a chain of mirrors that reflect others
    (``sees``: :func:`mirror_sees`, computed here when not given)."""
    needed = seen.copy()
    if not needed.any():
        return needed
    if sees is None:
        sees = mirror_sees(mirrors)
    reflects_others = mirrors.kind != MirrorKind.STATIC
    frontier = needed & reflects_others
    while frontier.any():
        new = sees[frontier].any(axis=0) & ~needed
        needed |= new
        frontier = new & reflects_others
    return needed


@dataclass(frozen=True, eq=False)
class MirrorFacts:
    """What one frame knows about its mirrors, computed once (in
    ``RenderSystem.render_frame``) and handed to the capture policy, the
    capture budget and the planner.

    ``in_view`` (M,): in the camera's frustum, front toward it
    (:func:`mirrors_in_view`); ``needed`` (M,): seen directly or through other
    mirrors (:func:`mirrors_needed`); ``sees`` (M,M): ``sees[i, j]`` when j can
    appear in i (:func:`mirror_sees`); ``faces`` (M,6): the cube faces each can
    ever sample (:func:`needed_faces`); ``reach`` (M,): how far behind its
    plane each samples (:func:`sample_reach`).
    """

    in_view: np.ndarray
    needed: np.ndarray
    sees: np.ndarray
    faces: np.ndarray
    reach: np.ndarray

    @staticmethod
    def of(
        mirrors: MirrorTable,
        view_proj: np.ndarray,
        eye: np.ndarray,
        layout: MirrorLayout | None = None,
    ) -> MirrorFacts:
        """The facts of ``mirrors`` seen by a camera (``view_proj``, ``eye``);
        ``layout``: the mirrors' own part, when kept (else computed here)."""
        layout = layout or MirrorLayout.of(mirrors)
        in_view = mirrors_in_view(mirrors, view_proj, eye)
        needed = mirrors_needed(mirrors, in_view, layout.sees)
        return MirrorFacts(in_view, needed, layout.sees, layout.faces, layout.reach)


@dataclass(frozen=True)
class MirrorLayout:
    """The part of :class:`MirrorFacts` the mirrors decide alone, whatever the
    camera (kept while they hold still: ``RenderSystem`` keeps it for a walking
    camera)."""

    sees: np.ndarray
    faces: np.ndarray
    reach: np.ndarray

    @staticmethod
    def of(mirrors: MirrorTable) -> MirrorLayout:
        if len(mirrors) == 0:
            none = np.zeros((0, 0), bool)
            return MirrorLayout(none, np.ones((0, 6), bool), np.zeros(0, np.float32))
        return MirrorLayout(mirror_sees(mirrors), needed_faces(mirrors), sample_reach(mirrors))


def cube_faces_visible(
    owners: np.ndarray,
    eyes: np.ndarray,
    faces: np.ndarray,
    spheres: np.ndarray,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """(V,N) mask for 90-degree cube-face views: the sphere overlaps the face's
    pyramid, i.e. ``major - |other| >= -r*sqrt(2)`` for both other axes.

    Equivalent to the four side planes of a cube face (near and far are left
    out: conservative, so the image is the same), computed once per capture
    point for all six faces, then picked per view. With ``normals`` (V,3; zero
    for none) objects wholly behind the capturing mirror's plane are dropped.
    """
    uniq, first, inv = np.unique(owners, return_index=True, return_inverse=True)
    d = spheres[None, :, :3] - eyes[first][:, None, :].astype(np.float32)  # (U,N,3)
    absd = np.abs(d)
    reach = -np.float32(np.sqrt(2.0)) * spheres[:, 3]
    per_face = np.empty((len(uniq), 6, len(spheres)), bool)
    for f, ((a, b, c), sign) in enumerate(
        zip(FACE_AXES, FACE_SIGN)
    ):  # 6 fixed faces, not per object
        major = d[..., a] * sign
        per_face[:, f] = (major - absd[..., b] >= reach) & (major - absd[..., c] >= reach)
    if normals is not None:
        n = normals[first].astype(np.float32)[:, None, :]
        ahead = (d * n).sum(axis=-1) > -spheres[:, 3]
        ahead |= ~n.any(axis=-1)  # no plane for this owner (a bumped mirror)
        per_face &= ahead[:, None, :]
    return per_face[inv, faces]


def draw_list(
    objects: ObjectTable,
    mirrors: MirrorTable,
    views: Views,
    sources: np.ndarray,
    behind_plane: np.ndarray | None = None,
    cube_faces: np.ndarray | None = None,
    keep: np.ndarray | None = None,
    clusters: list | None = None,
    cluster_cache: ClusterCache | None = None,
) -> DrawList:
    """Culled (object, view) instances grouped by mesh, and mirror instances.

    ``sources`` (M,) says what each mirror samples in this pass. ``behind_plane``
    (V,4) optionally drops objects wholly behind a plane (a capture never
    samples behind its flat mirror). ``cube_faces`` (V,) marks cube-face views
    (faster culling). ``keep`` (V,N) further limits the objects of each view
    (its sampled cone, see cones.py). Object rows are sorted by mesh (see
    tables.py), so object-major order groups instances by mesh with no sort here.
    ``clusters`` (per mesh, or None): draw only the clusters of each instance
    that its view can show (cluster_culling.py), reusing ``cluster_cache``'s answers.
    """
    n = len(objects)
    behind = behind_plane  # (the cube-face path folds it into its culling)
    if n == 0:
        vis = np.zeros((len(views), 0), bool)
    elif cube_faces is not None:
        normals = None if behind_plane is None else behind_plane[:, :3]
        vis = cube_faces_visible(
            views.exclude_mirror, views.eye, cube_faces, objects.sphere, normals
        )
        behind_plane = None  # done per capture point above
    else:
        vis = spheres_visible(frustum_planes(views.view_proj), objects.sphere)
    if keep is not None and n:
        vis &= keep
    hide = views.hide_for[:, None]
    if (hide >= 0).any():
        vis &= ~((hide >= 0) & (objects.hidden_for[None, :] == hide))
    if behind_plane is not None and n:
        s = objects.sphere
        bp = behind_plane[:, :, None]
        dist = bp[:, 0] * s[:, 0] + bp[:, 1] * s[:, 1] + bp[:, 2] * s[:, 2] + bp[:, 3]
        vis &= dist > -s[:, 3]
    n_idx, v_idx = np.nonzero(vis.T)
    n_idx, v_idx, mesh, mesh_ids, counts = _front_to_back(objects, views, n_idx, v_idx)
    if clusters:
        planes = view_planes(views, behind)
        instances, commands = cluster_commands(
            objects, views, planes, n_idx, v_idx, mesh_ids, counts, clusters, cluster_cache
        )
    else:
        instances = np.stack([n_idx, v_idx], axis=1).astype(np.int32)
        whole = np.zeros_like(mesh_ids), np.full_like(mesh_ids, WHOLE)
        commands = np.stack([mesh_ids, counts, *whole], axis=1).astype(np.int32)

    if len(mirrors):
        spheres = np.hstack([mirrors.center, mirrors.sphere_radius[:, None]]).astype(np.float32)
        mvis = spheres_visible(frustum_planes(views.view_proj), spheres)
        mvis &= np.arange(len(mirrors))[None, :] != views.exclude_mirror[:, None]
        coned = np.flatnonzero((views.cone[:, :, :3] != 0).any(axis=(1, 2)))
        if len(coned):
            mvis[coned] &= spheres_in_cones(views.cone[coned], spheres)
        mv, mm = np.nonzero(mvis)
        mirror_instances = np.stack([mm, mv, sources[mm]], axis=1).astype(np.int32)
    else:
        mirror_instances = np.zeros((0, 3), np.int32)
    return DrawList(
        instances.reshape(-1, 2), commands.reshape(-1, 4), mirror_instances.reshape(-1, 3)
    )


def _front_to_back(objects: ObjectTable, views: Views, n_idx: np.ndarray, v_idx: np.ndarray):
    """Instances in a near-first order, still grouped by mesh (one command each).

    The depth test then rejects hidden fragments before they are shaded (early
    z), which on a CPU rasteriser saves most of the overdraw. The key is the
    distance to the far side of the bounding sphere, so enclosing geometry (a
    room around the eye) goes last; meshes are ordered by their nearest instance.
    """
    mesh = objects.mesh[n_idx]
    if len(n_idx) == 0:
        return n_idx, v_idx, mesh, np.zeros(0, np.int64), np.zeros(0, np.int64)
    s = objects.sphere[n_idx]
    key = np.linalg.norm(s[:, :3] - views.eye[v_idx], axis=1) + s[:, 3]
    nearest = np.full(int(mesh.max()) + 1, np.inf, np.float32)
    np.minimum.at(nearest, mesh, key)
    order = np.lexsort((key, mesh, nearest[mesh]))
    n_idx, v_idx, mesh = n_idx[order], v_idx[order], mesh[order]
    starts = np.flatnonzero(np.concatenate(([True], mesh[1:] != mesh[:-1])))
    counts = np.diff(np.concatenate((starts, [len(mesh)])))
    return n_idx, v_idx, mesh, mesh[starts], counts


def draws_of_views(draws: DrawList, keep: np.ndarray, renumber: bool = True) -> DrawList:
    """The part of ``draws`` that the views ``keep`` (V,) bool draw, in the same
    order (so the same picture, view by view, as ``draws`` gave them).

    Culling is per (object, view), so this is what :func:`draw_list` gives for
    those views alone, with the commands' runs as they were (a run may end up
    shorter, never wrong). ``renumber``: the views numbered again 0.. as
    ``np.flatnonzero(keep)`` lists them (a pass of those views alone); without,
    they keep their numbers (a part of a pass whose views are all bound)."""
    keep = np.asarray(keep, bool)
    inst, cmds, mirrors = draws.instances, draws.commands, draws.mirrors
    take = keep[inst[:, 1]]
    sub_cmds = np.zeros((0, 4), np.int32)
    if len(cmds):  # (every command has instances, so its first one is a start)
        starts = np.concatenate(([0], np.cumsum(cmds[:-1, 1])))
        counts = np.add.reduceat(take.astype(np.int32), starts)
        sub_cmds = np.column_stack([cmds[:, 0], counts, cmds[:, 2:]]).astype(np.int32)
        sub_cmds = sub_cmds[counts > 0]
    sub_inst, sub_mirrors = inst[take], mirrors[keep[mirrors[:, 1]]]
    if renumber:
        number = (np.cumsum(keep) - 1).astype(np.int32)
        sub_inst = np.column_stack([sub_inst[:, 0], number[sub_inst[:, 1]]]).astype(np.int32)
        sub_mirrors = sub_mirrors.copy()
        sub_mirrors[:, 1] = number[sub_mirrors[:, 1]]
    return DrawList(sub_inst.reshape(-1, 2), sub_cmds, sub_mirrors.reshape(-1, 3))


def culling_key(objects: ObjectTable, clusters: list | None) -> bytes:
    """What :func:`draw_list` reads of the objects, as bytes: their bounding
    spheres, meshes and who they are hidden for, and the transforms of those
    whose mesh is culled by clusters. A draw list made with the same key holds
    (an object spinning in place about its centre changes none of it)."""
    clustered = np.array([c is not None and len(c) >= 2 for c in clusters or []], bool)
    rows = np.zeros(len(objects), bool)
    if len(clustered) and len(objects):
        mesh = objects.mesh
        rows = clustered[np.minimum(mesh, len(clustered) - 1)] & (mesh < len(clustered))
    parts = (objects.sphere, objects.mesh, objects.hidden_for, objects.model[rows])
    return b"".join(np.ascontiguousarray(a).tobytes() for a in parts)
