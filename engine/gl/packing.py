"""numpy tables -> the std430 byte layouts of shaders/common.glsl (vectorised)."""

from __future__ import annotations

import numpy as np

from engine.render.frame import MirrorTable, ObjectTable, Views


def _columns(m: np.ndarray) -> np.ndarray:
    """(N,4,4) row-major matrices -> (N,16) column-major floats (GLSL's order)."""
    return m.transpose(0, 2, 1).reshape(len(m), 16)


def objects_bytes(t: ObjectTable) -> bytes:
    n = len(t)
    out = np.zeros((max(n, 1), 40), np.float32)
    if n:
        out[:n, 0:16] = _columns(t.model)
        normal4 = np.zeros((n, 4, 4), np.float32)
        normal4[:, :3, :3] = t.normal
        out[:n, 16:32] = _columns(normal4)
        out[:n, 32:36] = t.color
        out[:n, 36:40] = t.material
    return out.tobytes()


def views_bytes(v: Views) -> bytes:
    n = len(v)
    vp = v.view_proj.astype(np.float64)
    out = np.zeros((n, 76), np.float32)
    out[:, 0:16] = _columns(vp.astype(np.float32))
    out[:, 16:32] = _columns(np.linalg.inv(vp).astype(np.float32))
    out[:, 32:48] = _columns(v.view)
    out[:, 48:51] = v.eye
    out[:, 52:56] = v.clip
    out[:, 56:72] = v.cone.reshape(n, 16)
    info = out[:, 72:76].view(np.int32)
    info[:, 0] = v.layer
    info[:, 1] = v.exclude_mirror
    return out.tobytes()


def mirrors_bytes(m: MirrorTable) -> bytes:
    n = len(m)
    out = np.zeros((max(n, 1), 44), np.float32)
    if n:
        out[:n, 0:3], out[:n, 3] = m.center, m.kind
        out[:n, 4:7], out[:n, 7] = m.normal, m.slot
        out[:n, 8:11], out[:n, 11] = m.right, m.half_size[:, 0]
        out[:n, 12:15], out[:n, 15] = m.up, m.half_size[:, 1]
        out[:n, 16:19], out[:n, 19] = m.box_center, m.box_enabled
        out[:n, 20:23] = m.box_half
        out[:n, 24:27] = m.box_rotation[:, :, 0]
        out[:n, 28:31] = m.box_rotation[:, :, 1]
        out[:n, 32:35] = m.box_rotation[:, :, 2]
        out[:n, 36:40] = m.bump
        out[:n, 40:44] = m.tint
    return out.tobytes()


def indirect_commands(ranges: np.ndarray, commands: np.ndarray, per_instance: bool) -> np.ndarray:
    """glDrawElementsIndirect records (count, instances, first, base vertex, base instance).

    ``per_instance`` gives one record per instance (one draw per object: the
    naive method); otherwise one per command (a mesh, or a run of its clusters)
    with all its instances.
    """
    if len(commands) == 0:
        return np.zeros((0, 5), np.uint32)
    mesh, count, offset, length = commands.T
    base_inst = np.concatenate([[0], np.cumsum(count)[:-1]])
    if per_instance:
        mesh, offset, length = (np.repeat(a, count) for a in (mesh, offset, length))
        base_inst = np.arange(int(count.sum()))
        count = np.ones_like(mesh)
    r = ranges[mesh]
    indices = np.where(length >= 0, length, r[:, 1])  # -1: the whole mesh
    return np.stack([indices, count, r[:, 0] + offset, r[:, 2], base_inst], 1).astype(np.uint32)
