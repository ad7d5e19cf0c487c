"""numpy tables -> the std430 byte layouts of shaders/common.glsl (vectorised).

The layouts are written once, in :data:`LAYOUTS`: the packing below places each
field at the table's offset, and the GLSL structs are generated from the same
table (:func:`glsl_structs`, ``#include <std430>`` in common.glsl), so the two
cannot drift apart.
"""

from __future__ import annotations

import numpy as np

from engine.render.frame import MirrorTable, ObjectTable, Views

# GLSL type -> its size in 4-byte words (every field is 16-byte aligned in std430)
WORDS = {"vec4": 4, "ivec4": 4, "mat4": 16, "vec4[4]": 16}

# struct -> (GLSL type, name, what it holds), in buffer order
LAYOUTS: dict[str, tuple[tuple[str, str, str], ...]] = {
    "ObjectData": (
        ("mat4", "model", ""),
        ("mat4", "normal", "inverse-transpose of the model's 3x3, in a mat4 for alignment"),
        ("vec4", "color", "rgb, 1"),
        ("vec4", "material", "specular, shininess, texture layer (-1: none), uv scale"),
    ),
    "ViewData": (
        ("mat4", "view_proj", ""),
        ("mat4", "inv_view_proj", ""),
        ("mat4", "view", ""),
        ("vec4", "eye", "xyz"),
        ("vec4", "clip", "plane; dot(p, xyz) + w < 0 is clipped (planar reflections)"),
        ("vec4[4]", "cone", "planes: the window of a cube face a layered capture renders"),
        ("ivec4", "info", "layer, excluded mirror, -, -"),
    ),
    "MirrorData": (
        ("vec4", "center", "xyz, kind (frame.MirrorKind: KIND_*)"),
        ("vec4", "normal", "xyz, slot (cube / planar layer)"),
        ("vec4", "right", "unit xyz, half width"),
        ("vec4", "up", "unit xyz, half height"),
        ("vec4", "box_center", "xyz, parallax enabled"),
        ("vec4", "box_half", "xyz"),
        ("vec4", "box_x", "box axes in world space"),
        ("vec4", "box_y", ""),
        ("vec4", "box_z", ""),
        ("vec4", "bump", "amplitude, frequency u, frequency v, phase"),
        ("vec4", "tint", "rgb, reflectance"),
    ),
}


def offsets(struct: str) -> dict[str, int]:
    """Each field's offset in 4-byte words, and ``"size"``: the struct's stride."""
    out, at = {}, 0
    for typ, name, _ in LAYOUTS[struct]:
        out[name] = at
        at += WORDS[typ]
    out["size"] = at
    return out


def glsl_structs() -> str:
    """The GLSL declarations of :data:`LAYOUTS` (what ``#include <std430>`` expands to)."""
    blocks = []
    for struct, fields in LAYOUTS.items():
        lines = [f"struct {struct} {{"]
        for typ, name, note in fields:
            decl = f"    {typ.split('[')[0]} {name}{typ[len(typ.split('[')[0]):]};"
            lines.append(f"{decl:<21}// {note}" if note else decl)
        blocks.append("\n".join([*lines, "};"]))
    return "\n\n".join(blocks) + "\n"


OBJ, VIEW, MIR = offsets("ObjectData"), offsets("ViewData"), offsets("MirrorData")


def _columns(m: np.ndarray) -> np.ndarray:
    """(N,4,4) row-major matrices -> (N,16) column-major floats (GLSL's order)."""
    return m.transpose(0, 2, 1).reshape(len(m), 16)


def objects_bytes(t: ObjectTable) -> bytes:
    n, o = len(t), OBJ
    out = np.zeros((max(n, 1), o["size"]), np.float32)
    if n:
        out[:n, o["model"] : o["model"] + 16] = _columns(t.model)
        normal4 = np.zeros((n, 4, 4), np.float32)
        normal4[:, :3, :3] = t.normal
        out[:n, o["normal"] : o["normal"] + 16] = _columns(normal4)
        out[:n, o["color"] : o["color"] + 4] = t.color
        out[:n, o["material"] : o["material"] + 4] = t.material
    return out.tobytes()


def views_bytes(v: Views) -> bytes:
    n, o = len(v), VIEW
    vp = v.view_proj.astype(np.float64)
    out = np.zeros((n, o["size"]), np.float32)
    out[:, o["view_proj"] : o["view_proj"] + 16] = _columns(vp.astype(np.float32))
    out[:, o["inv_view_proj"] : o["inv_view_proj"] + 16] = _columns(
        np.linalg.inv(vp).astype(np.float32)
    )
    out[:, o["view"] : o["view"] + 16] = _columns(v.view)
    out[:, o["eye"] : o["eye"] + 3] = v.eye
    out[:, o["clip"] : o["clip"] + 4] = v.clip
    out[:, o["cone"] : o["cone"] + 16] = v.cone.reshape(n, 16)
    info = out[:, o["info"] : o["info"] + 4].view(np.int32)
    info[:, 0] = v.layer
    info[:, 1] = v.exclude_mirror
    return out.tobytes()


def mirrors_bytes(m: MirrorTable) -> bytes:
    n, o = len(m), MIR
    out = np.zeros((max(n, 1), o["size"]), np.float32)
    if n:

        def put(name: str, xyz: np.ndarray, w: np.ndarray | None = None) -> None:
            at = o[name]
            out[:n, at : at + xyz.shape[1]] = xyz
            if w is not None:
                out[:n, at + 3] = w

        put("center", m.center, m.kind)
        put("normal", m.normal, m.slot)
        put("right", m.right, m.half_size[:, 0])
        put("up", m.up, m.half_size[:, 1])
        put("box_center", m.box_center, m.box_enabled)
        put("box_half", m.box_half)
        put("box_x", m.box_rotation[:, :, 0])
        put("box_y", m.box_rotation[:, :, 1])
        put("box_z", m.box_rotation[:, :, 2])
        put("bump", m.bump)
        put("tint", m.tint)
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
