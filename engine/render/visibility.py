"""Which mirrors must be captured, which cube faces, and which objects each view draws.

All of it is vectorised over mirrors, faces and objects: the Python work per
frame does not grow with entities x faces.
"""

from __future__ import annotations

import numpy as np

from engine.math3d import frustum_planes, spheres_visible
from engine.render.frame import KIND_CODES, DrawList, MirrorTable, ObjectTable, Views

CUBE_KINDS = (KIND_CODES["dynamic"], KIND_CODES["recursive"])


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
    """(M,6) bool: faces whose directions a flat mirror can ever sample.

    Reflected (and parallax-corrected) directions stay in the front hemisphere
    of a flat mirror; a bump tilts normals by up to ``a`` and so reflections by
    up to ``2a``; those faces lying wholly behind stay unrendered.
    """
    dots = np.einsum("fkj,mj->mfk", _FACE_DIRS, mirrors.normal)  # (M,6,K)
    tilt = bump_tilt(mirrors)
    reach = np.sin(np.minimum(2 * np.arcsin(tilt), np.pi / 2)) + margin
    return dots.max(axis=-1) > -reach[:, None]


def mirrors_in_view(mirrors: MirrorTable, view_proj: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(M,) bool: mirrors inside the camera's frustum with their front toward it."""
    if len(mirrors) == 0:
        return np.zeros(0, bool)
    spheres = np.hstack([mirrors.center, mirrors.sphere_radius[:, None]])
    inside = spheres_visible(frustum_planes(view_proj), spheres)[0]
    facing = np.einsum("mj,mj->m", eye[None, :] - mirrors.center, mirrors.normal) > 0
    return inside & facing


def mirror_sees(mirrors: MirrorTable) -> np.ndarray:
    """(M,M) bool: ``sees[i, j]`` when mirror j's front can appear in mirror i."""
    c, n, r = mirrors.center, mirrors.normal, mirrors.sphere_radius
    d = c[None, :, :] - c[:, None, :]  # d[i, j] = Cj - Ci
    in_front_of_i = np.einsum("ijk,ik->ij", d, n) > -r[None, :]
    j_faces_i = np.einsum("ijk,jk->ij", -d, n) > -r[:, None]
    sees = in_front_of_i & j_faces_i
    np.fill_diagonal(sees, False)
    return sees


def mirrors_needed(mirrors: MirrorTable, seen: np.ndarray) -> np.ndarray:
    """Mirrors seen directly, or through a chain of mirrors that reflect others."""
    needed = seen.copy()
    if not needed.any():
        return needed
    sees = mirror_sees(mirrors)
    reflects_others = np.isin(mirrors.kind, CUBE_KINDS + (KIND_CODES["planar"],))
    frontier = needed & reflects_others
    while frontier.any():
        new = sees[frontier].any(axis=0) & ~needed
        needed |= new
        frontier = new & reflects_others
    return needed


def draw_list(
    objects: ObjectTable,
    mirrors: MirrorTable,
    views: Views,
    sources: np.ndarray,
    behind_plane: np.ndarray | None = None,
) -> DrawList:
    """Frustum-culled (object, view) instances grouped by mesh, and mirror instances.

    ``sources`` (M,) says what each mirror samples in this pass. ``behind_plane``
    (V,4) optionally drops objects wholly behind a plane (a capture never
    samples behind its flat mirror).
    """
    planes = frustum_planes(views.view_proj)
    vis = (
        spheres_visible(planes, objects.sphere) if len(objects) else np.zeros((len(views), 0), bool)
    )
    hide = views.hide_for[:, None]
    vis &= ~((hide >= 0) & (objects.hidden_for[None, :] == hide))
    if behind_plane is not None and len(objects):
        dist = behind_plane[:, :3] @ objects.sphere[:, :3].T + behind_plane[:, 3:4]
        vis &= dist > -objects.sphere[None, :, 3]
    v_idx, n_idx = np.nonzero(vis)
    order = np.argsort(objects.mesh[n_idx], kind="stable")
    v_idx, n_idx = v_idx[order], n_idx[order]
    mesh_ids, counts = np.unique(objects.mesh[n_idx], return_counts=True)
    instances = np.stack([n_idx, v_idx], axis=1).astype(np.int32)
    commands = np.stack([mesh_ids, counts], axis=1).astype(np.int32)

    if len(mirrors):
        spheres = np.hstack([mirrors.center, mirrors.sphere_radius[:, None]])
        mvis = spheres_visible(planes, spheres)
        mvis &= np.arange(len(mirrors))[None, :] != views.exclude_mirror[:, None]
        mv, mm = np.nonzero(mvis)
        mirror_instances = np.stack([mm, mv, sources[mm]], axis=1).astype(np.int32)
    else:
        mirror_instances = np.zeros((0, 3), np.int32)
    return DrawList(
        instances.reshape(-1, 2), commands.reshape(-1, 2), mirror_instances.reshape(-1, 3)
    )
