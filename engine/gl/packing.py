"""numpy tables -> the std430 byte layouts of shaders/common.glsl (vectorised).

The layouts are written once, in :data:`LAYOUTS`: the packing below places each
field at the table's offset, and the GLSL structs are generated from the same
table (:func:`glsl_structs`, ``#include <std430>`` in common.glsl), so the two
cannot drift apart. The same holds for the scene program's per-instance vertex
attributes (:data:`INSTANCE_ATTRIBUTES`, ``#include <instance>``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from engine.render.frame import MirrorTable, ObjectTable, Views

# GLSL type -> its size in 4-byte words (every field is 16-byte aligned in std430)
WORDS = {"vec4": 4, "ivec4": 4, "mat4": 16, "vec4[4]": 16}

# struct -> (GLSL type, name, what it holds), in buffer order
LAYOUTS: dict[str, tuple[tuple[str, str, str], ...]] = {
    "ViewData": (
        ("mat4", "view_proj", ""),
        ("mat4", "inv_view_proj", ""),
        ("mat4", "view", ""),
        ("vec4", "eye", "xyz"),
        ("vec4", "clip", "plane; dot(p, xyz) + w < 0 is clipped (planar reflections)"),
        ("vec4", "window", "x0, y0, x1, y1 in NDC: the part of the target drawn (window_ndc)"),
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


VIEW, MIR = offsets("ViewData"), offsets("MirrorData")

# The scene program's per-instance vertex attributes, one row per drawn (object,
# view) pair (divisor 1), in buffer order: (GLSL type, name, what it holds); the
# object's part, then its view's. They were storage buffers the vertex shader
# read per vertex, indexed by the instance: llvmpipe gathers such a read lane by
# lane (as slowly with an index the compiler can prove uniform), but fetches an
# instanced attribute once per instance (docs/performance.md). Together with the
# mesh's four they fill the 16 attributes GL guarantees (and llvmpipe has), so
# the model matrix comes as three rows and its normal matrix is derived in the
# shader (scene.vert).
OBJECT_ATTRIBUTES: tuple[tuple[str, str, str], ...] = (
    ("vec4", "in_model0", "the model matrix's rows (its last row is 0 0 0 1)"),
    ("vec4", "in_model1", ""),
    ("vec4", "in_model2", ""),
    ("vec4", "in_obj_color", "rgb, 1"),
    ("vec4", "in_obj_material", "specular, shininess, texture layer (-1: none), uv scale"),
)
VIEW_ATTRIBUTES: tuple[tuple[str, str, str], ...] = (
    ("vec4", "in_view_proj0", "the view's view_proj, by column"),
    ("vec4", "in_view_proj1", ""),
    ("vec4", "in_view_proj2", ""),
    ("vec4", "in_view_proj3", ""),
    ("vec4", "in_window", "ViewData.window"),
    ("vec4", "in_clip", "ViewData.clip"),
    ("vec4", "in_eye", "xyz, the target's layer (a float: exact to 2^24)"),
)
INSTANCE_ATTRIBUTES = OBJECT_ATTRIBUTES + VIEW_ATTRIBUTES
_ATTR_WORDS = {"vec3": 3, "vec4": 4, "ivec2": 2}  # (moderngl's format: so many f, or i for ivecN)
OBJECT_WORDS = sum(_ATTR_WORDS[t] for t, _, _ in OBJECT_ATTRIBUTES)
INSTANCE_WORDS = sum(_ATTR_WORDS[t] for t, _, _ in INSTANCE_ATTRIBUTES)
INSTANCE_AT = dict(  # each attribute's offset in 4-byte words
    zip([n for _, n, _ in INSTANCE_ATTRIBUTES],
        np.cumsum([0] + [_ATTR_WORDS[t] for t, _, _ in INSTANCE_ATTRIBUTES])[:-1].tolist())
)  # fmt: skip


def instance_glsl() -> str:
    """The ``in`` declarations of :data:`INSTANCE_ATTRIBUTES` (``#include <instance>``)."""
    lines = []
    for typ, name, note in INSTANCE_ATTRIBUTES:
        decl = f"in {typ} {name};"
        lines.append(f"{decl:<26}// {note}" if note else decl)
    return "\n".join(lines) + "\n"


def instance_format(present: Callable[[str], bool]) -> tuple[str, list[str]]:
    """The vertex array's format of the instance buffer and the names bound:
    attributes a program compiled away (``present`` false) become padding."""
    parts, names = [], []
    for typ, name, _ in INSTANCE_ATTRIBUTES:
        if present(name):
            parts.append(f"{_ATTR_WORDS[typ]}{'i' if typ.startswith('i') else 'f'}")
            names.append(name)
        else:
            parts.append(f"{4 * _ATTR_WORDS[typ]}x")
    return " ".join(parts) + "/i", names


def object_rows(t: ObjectTable) -> np.ndarray:
    """(N, OBJECT_WORDS) float32: each object's part of an instance row."""
    n = len(t)
    out = np.zeros((n, OBJECT_WORDS), np.float32)
    if n:
        at = INSTANCE_AT
        model = at["in_model0"]
        out[:, model : model + 12] = t.model[:, :3, :4].reshape(n, 12)
        out[:, at["in_obj_color"] : at["in_obj_color"] + 4] = t.color
        out[:, at["in_obj_material"] : at["in_obj_material"] + 4] = t.material
    return out


def window_ndc(rect: np.ndarray) -> np.ndarray:
    """(V,4) ``Views.rect`` (x0, y0, x1, y1 in 0..1) in NDC, for clip distances
    ``x - x0 w``, ``x1 w - x``, ... (``window_distances`` in common.glsl): the
    same half-spaces as ``Views.cone``'s planes, four numbers instead of
    sixteen. A side at the target's edge moves out to 2, where the frustum
    already clips, so nothing is clipped twice there."""
    r = np.asarray(rect, np.float32)
    ndc = 2.0 * r - 1.0
    ndc[r <= 0.0] = -2.0
    ndc[r >= 1.0] = 2.0
    return ndc


def view_rows(v: Views) -> np.ndarray:
    """(V, INSTANCE_WORDS - OBJECT_WORDS) float32: each view's part of an instance row."""
    n, at = len(v), {k: w - OBJECT_WORDS for k, w in INSTANCE_AT.items()}
    out = np.zeros((n, INSTANCE_WORDS - OBJECT_WORDS), np.float32)
    vp = at["in_view_proj0"]
    out[:, vp : vp + 16] = _columns(v.view_proj.astype(np.float32))
    out[:, at["in_window"] : at["in_window"] + 4] = window_ndc(v.rect)
    out[:, at["in_clip"] : at["in_clip"] + 4] = v.clip
    out[:, at["in_eye"] : at["in_eye"] + 3] = v.eye
    out[:, at["in_eye"] + 3] = v.layer
    return out


def instance_bytes(objects: np.ndarray, views: np.ndarray, inst: np.ndarray) -> bytes:
    """The instance buffer of draw instances ``inst`` (K,2: object row, view):
    each object's part (:func:`object_rows`) and its view's (:func:`view_rows`)."""
    out = np.empty((len(inst), INSTANCE_WORDS), np.float32)
    out[:, :OBJECT_WORDS] = objects[inst[:, 0]]
    out[:, OBJECT_WORDS:] = views[inst[:, 1]]
    return out.tobytes()


def _columns(m: np.ndarray) -> np.ndarray:
    """(N,4,4) row-major matrices -> (N,16) column-major floats (GLSL's order)."""
    return m.transpose(0, 2, 1).reshape(len(m), 16)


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
    out[:, o["window"] : o["window"] + 4] = window_ndc(v.rect)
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
