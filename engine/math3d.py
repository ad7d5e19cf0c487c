"""Vector and matrix helpers in numpy, column-vector convention (``M @ v``).

Batched where the frame path needs it: one call builds every entity's model
matrix, so Python work does not grow with entities. Projection and look-at come
from pyrr (which stores row-vector matrices; we transpose once here).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pyrr
from numpy.typing import ArrayLike

F32 = np.float32

# GL cube-face order +X, -X, +Y, -Y, +Z, -Z: view direction and up vector of the
# camera rendering each face, as the GL spec's face-selection table implies.
CUBE_DIRS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=F32
)
CUBE_UPS = np.array(
    [[0, -1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0, -1, 0], [0, -1, 0]], dtype=F32
)


def normalize(v: ArrayLike, axis: int = -1) -> np.ndarray:
    """Unit vectors along ``axis``; zero vectors stay zero instead of NaN."""
    v = np.asarray(v, dtype=F32)
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    return np.where(n > 1e-20, v / np.maximum(n, 1e-20), 0.0).astype(F32)


def rotation_ypr(angles_deg: ArrayLike) -> np.ndarray:
    """Rotation matrices from ``[yaw, pitch, roll]`` degrees, shape (..., 3) -> (..., 3, 3).

    Yaw about +Y (counter-clockwise seen from above), then pitch about the
    rotated +X, then roll about the rotated +Z: ``R = Ry @ Rx @ Rz``. So yaw 0
    looks toward -Z and yaw 90 toward -X, as the contract says.
    """
    a = np.radians(np.asarray(angles_deg, dtype=np.float64))
    cy, sy = np.cos(a[..., 0]), np.sin(a[..., 0])
    cp, sp = np.cos(a[..., 1]), np.sin(a[..., 1])
    cr, sr = np.cos(a[..., 2]), np.sin(a[..., 2])
    shape = a.shape[:-1] + (3, 3)
    ry = np.zeros(shape)
    ry[..., 0, 0], ry[..., 0, 2], ry[..., 1, 1], ry[..., 2, 0], ry[..., 2, 2] = cy, sy, 1, -sy, cy
    rx = np.zeros(shape)
    rx[..., 0, 0], rx[..., 1, 1], rx[..., 1, 2], rx[..., 2, 1], rx[..., 2, 2] = 1, cp, -sp, sp, cp
    rz = np.zeros(shape)
    rz[..., 0, 0], rz[..., 0, 1], rz[..., 1, 0], rz[..., 1, 1], rz[..., 2, 2] = cr, -sr, sr, cr, 1
    return (ry @ rx @ rz).astype(F32)


def ypr_from_rotation(r: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_ypr` for one matrix (pitch in [-90, 90])."""
    r = np.asarray(r, dtype=np.float64)
    pitch = np.arcsin(np.clip(-r[1, 2], -1.0, 1.0))
    if abs(r[1, 2]) < 0.999999:
        yaw = np.arctan2(r[0, 2], r[2, 2])
        roll = np.arctan2(r[1, 0], r[1, 1])
    else:  # gimbal lock: fold roll into yaw
        yaw = np.arctan2(-r[2, 0], r[0, 0])
        roll = 0.0
    return np.degrees([yaw, pitch, roll]).astype(F32)


def axis_angles(axes: np.ndarray, angles_deg: np.ndarray) -> np.ndarray:
    """(N,3,3) rotations about axes (N,3) (not necessarily unit) by angles (N,)."""
    x, y, z = normalize(np.asarray(axes, dtype=F32).reshape(-1, 3)).T
    a = np.radians(np.asarray(angles_deg, dtype=F32).reshape(-1))
    c, s = np.cos(a), np.sin(a)
    t = 1 - c
    return np.stack(
        [
            np.stack([t * x * x + c, t * x * y - s * z, t * x * z + s * y], axis=-1),
            np.stack([t * x * y + s * z, t * y * y + c, t * y * z - s * x], axis=-1),
            np.stack([t * x * z - s * y, t * y * z + s * x, t * z * z + c], axis=-1),
        ],
        axis=1,
    ).astype(F32)


def trs(position: np.ndarray, rotation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Model matrices from positions (N,3), rotations (N,3,3), scales (N,3): (N,4,4)."""
    position = np.asarray(position, dtype=F32).reshape(-1, 3)
    n = len(position)
    m = np.zeros((n, 4, 4), dtype=F32)
    m[:, :3, :3] = np.asarray(rotation, dtype=F32).reshape(n, 3, 3) * np.asarray(
        scale, dtype=F32
    ).reshape(n, 1, 3)
    m[:, :3, 3] = position
    m[:, 3, 3] = 1.0
    return m


def normal_matrices(model: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the upper 3x3 of each model matrix (N,4,4) -> (N,3,3)."""
    return np.linalg.inv(model[:, :3, :3].astype(np.float64)).transpose(0, 2, 1).astype(F32)


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """GL projection matrix (clip z in [-1, 1])."""
    return pyrr.matrix44.create_perspective_projection(fovy_deg, aspect, near, far, dtype=F32).T


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0, 1, 0)) -> np.ndarray:
    """View matrix of a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, dtype=F32) for v in (eye, target, up))
    forward = target - eye
    fu, ff, uu = float(forward @ up), float(forward @ forward), float(up @ up)
    if ff * uu - fu * fu < 1e-12:  # |forward x up|^2: looking straight up/down
        up = np.array([0, 0, -1], dtype=F32) if forward[1] > 0 else np.array([0, 0, 1], F32)
    return pyrr.matrix44.create_look_at(eye, target, up, dtype=F32).T


def view_from_rotation(eye: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """View matrix of a camera at ``eye`` whose orientation is ``rotation`` (3x3)."""
    v = np.eye(4, dtype=F32)
    v[:3, :3] = rotation.T
    v[:3, 3] = -rotation.T @ np.asarray(eye, dtype=F32)
    return v


def cube_face_views(eye: np.ndarray) -> np.ndarray:
    """The six (6,4,4) view matrices of a cube capture at ``eye`` in GL face order."""
    eye = np.asarray(eye, dtype=F32)
    return np.stack([look_at(eye, eye + d, u) for d, u in zip(CUBE_DIRS, CUBE_UPS)])


@cache
def _cube_base() -> np.ndarray:
    base = cube_face_views(np.zeros(3, dtype=F32))
    base.setflags(write=False)
    return base


def cube_face_views_batch(eyes: np.ndarray) -> np.ndarray:
    """Cube views for many capture points at once: (M,3) -> (M,6,4,4)."""
    eyes = np.asarray(eyes, dtype=F32).reshape(-1, 3)
    base = _cube_base()  # rotation part is shared
    out = np.repeat(base[None], len(eyes), axis=0)
    out[:, :, :3, 3] = -np.einsum("fij,mj->mfi", base[:, :3, :3], eyes)
    return out


def frustum_planes(view_proj: np.ndarray) -> np.ndarray:
    """Inward-facing, normalised planes (V,6,4) of view-projection matrices (V,4,4).

    A point p is inside when ``planes[..., :3] @ p + planes[..., 3] >= 0`` for all six.
    """
    m = np.asarray(view_proj, dtype=F32).reshape(-1, 4, 4)
    r0, r1, r2, r3 = m[:, 0], m[:, 1], m[:, 2], m[:, 3]
    planes = np.stack([r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2], axis=1)
    return planes / np.linalg.norm(planes[..., :3], axis=-1, keepdims=True)


def spheres_visible(planes: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """(V,N) mask: sphere n (centre xyz, radius w) touches frustum v.

    Three fused multiply-adds over (V,6,N) in float32 (faster here than einsum,
    and than a BLAS product on a busy 2-core machine).
    """
    p = planes.astype(np.float32, copy=False)[..., None]  # (V,6,4,1)
    s = spheres.astype(np.float32, copy=False)
    d = p[:, :, 0] * s[:, 0] + p[:, :, 1] * s[:, 1] + p[:, :, 2] * s[:, 2] + p[:, :, 3]
    return (d >= -s[:, 3]).all(axis=1)


def reflect_matrix(point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """4x4 reflection through the plane with ``normal`` passing through ``point``."""
    n = normalize(np.asarray(normal, dtype=F32))
    d = -float(n @ np.asarray(point, dtype=F32))
    m = np.eye(4, dtype=F32)
    m[:3, :3] -= 2.0 * np.outer(n, n)
    m[:3, 3] = -2.0 * d * n
    return m
