"""The storage buffers' layouts are written once (engine/gl/packing.py LAYOUTS): the
GLSL structs the shaders compile are generated from it, and the packed bytes land at
its offsets, where the GPU reads them."""

from __future__ import annotations

import re

import moderngl
import numpy as np

from engine.gl.packing import (
    INSTANCE_ATTRIBUTES,
    LAYOUTS,
    WORDS,
    glsl_structs,
    instance_bytes,
    instance_format,
    instance_glsl,
    mirrors_bytes,
    object_rows,
    offsets,
    view_rows,
    views_bytes,
    window_ndc,
)
from engine.gl.shaders import load_source
from engine.paths import shaders_dir
from engine.render.frame import MirrorKind, MirrorTable, ObjectTable, Views


def a_mirror_table(n: int = 3) -> MirrorTable:
    """Every packed field a different number, so a field at the wrong offset shows."""
    seq = iter(np.arange(1, 10_000, dtype=np.float32))

    def f(*shape: int) -> np.ndarray:
        return np.array([next(seq) for _ in range(int(np.prod(shape)))], np.float32).reshape(shape)

    return MirrorTable(
        entity=np.arange(n), names=[f"m{i}" for i in range(n)], center=f(n, 3), normal=f(n, 3),
        right=f(n, 3), up=f(n, 3), half_size=f(n, 2),
        kind=np.int32([MirrorKind.RECURSIVE] * n), slot=np.arange(n, dtype=np.int32) + 7,
        resolution=np.int32([64] * n), box_center=f(n, 3), box_rotation=f(n, 3, 3),
        box_half=f(n, 3), box_enabled=np.array([True] * n), bump=f(n, 4), tint=f(n, 4),
        update=["always"] * n,
    )  # fmt: skip


def a_views(n: int = 2) -> Views:
    rng = np.random.default_rng(1)
    return Views(
        view=rng.normal(size=(n, 4, 4)).astype(np.float32),
        proj=(np.eye(4, dtype=np.float32)[None] * 2).repeat(n, 0),
        eye=rng.normal(size=(n, 3)).astype(np.float32), layer=np.int32([3, 11][:n]),
        exclude_mirror=np.int32([-1, 5][:n]), hide_for=np.int64([-1] * n),
        clip=rng.normal(size=(n, 4)).astype(np.float32),
        cone=rng.normal(size=(n, 4, 4)).astype(np.float32),
    )  # fmt: skip


def test_the_shaders_compile_the_generated_structs():
    generated = glsl_structs()
    for name in ("scene.vert", "scene.frag", "mirror.vert", "sky.vert", "clear.vert"):
        assert generated in load_source(name).text, name
    for path in shaders_dir().iterdir():  # and no hand-written copy of them anywhere
        for struct in LAYOUTS:
            assert not re.search(rf"struct\s+{struct}\b", path.read_text()), (path.name, struct)


def test_packed_bytes_land_at_the_table_offsets():
    m = a_mirror_table()
    o = offsets("MirrorData")
    rows = np.frombuffer(mirrors_bytes(m), np.float32).reshape(len(m), -1)
    assert rows.shape[1] == o["size"] == sum(WORDS[t] for t, _, _ in LAYOUTS["MirrorData"])
    np.testing.assert_array_equal(rows[:, o["center"] : o["center"] + 3], m.center)
    np.testing.assert_array_equal(rows[:, o["center"] + 3], m.kind)
    np.testing.assert_array_equal(rows[:, o["normal"] + 3], m.slot)
    np.testing.assert_array_equal(rows[:, o["up"] + 3], m.half_size[:, 1])
    np.testing.assert_array_equal(rows[:, o["box_y"] : o["box_y"] + 3], m.box_rotation[:, :, 1])
    np.testing.assert_array_equal(rows[:, o["tint"] : o["tint"] + 4], m.tint)
    v = a_views()
    ov = offsets("ViewData")
    vrows = np.frombuffer(views_bytes(v), np.float32).reshape(len(v), -1)
    assert vrows.shape[1] == ov["size"]
    np.testing.assert_array_equal(vrows[:, ov["eye"] : ov["eye"] + 3], v.eye)
    info = vrows[:, ov["info"] : ov["info"] + 4].view(np.int32)
    np.testing.assert_array_equal(info[:, :2], np.stack([v.layer, v.exclude_mirror], 1))


def test_the_gpu_reads_each_field_where_the_table_put_it(gl_context):
    """A compute shader with the generated structs copies fields back out."""
    m, v = a_mirror_table(), a_views()
    inc = load_source("common.glsl").text
    prog = gl_context.compute_shader(
        "#version 450\nlayout(local_size_x = 1) in;\n"
        + inc
        + """
layout(std430, binding = 3) writeonly buffer Out { vec4 got[]; };
void main() {
    uint i = gl_GlobalInvocationID.x;
    MirrorData m = mirrors[i];
    got[4 * i] = m.center;
    got[4 * i + 1] = m.box_y;
    got[4 * i + 2] = m.tint;
    got[4 * i + 3] = i < 2u ? vec4(views[i].info) : vec4(0.0);
}"""
    )
    bufs = [gl_context.buffer(mirrors_bytes(m)), gl_context.buffer(views_bytes(v)),
            gl_context.buffer(reserve=len(m) * 4 * 16)]  # fmt: skip
    bufs[0].bind_to_storage_buffer(2)
    bufs[1].bind_to_storage_buffer(1)
    bufs[2].bind_to_storage_buffer(3)
    prog.run(len(m))
    got = np.frombuffer(bufs[2].read(), np.float32).reshape(len(m), 4, 4)
    np.testing.assert_array_equal(got[:, 0, :3], m.center)
    np.testing.assert_array_equal(got[:, 0, 3], m.kind)
    np.testing.assert_array_equal(got[:, 1, :3], m.box_rotation[:, :, 1])
    np.testing.assert_array_equal(got[:, 2], m.tint)
    np.testing.assert_array_equal(got[:2, 3, :2], np.stack([v.layer, v.exclude_mirror], 1))
    for b in bufs:
        b.release()
    prog.release()


def an_object_table(n: int = 3) -> ObjectTable:
    """Every packed field a different number (see a_mirror_table)."""
    seq = iter(np.arange(1, 10_000, dtype=np.float32))

    def f(*shape: int) -> np.ndarray:
        return np.array([next(seq) for _ in range(int(np.prod(shape)))], np.float32).reshape(shape)

    return ObjectTable(
        entity=np.arange(n), mesh=np.zeros(n, np.int32), model=f(n, 4, 4), normal=f(n, 3, 3),
        color=f(n, 4), material=f(n, 4), sphere=f(n, 4), hidden_for=np.full(n, -1),
    )  # fmt: skip


def test_the_vertex_shader_reads_each_instance_attribute_where_the_table_put_it(gl_context):
    """A vertex shader declaring the generated attributes, drawn instanced,
    writes what it read into a storage buffer: each instance gets its object's
    model rows, colour and material and its view's view-projection, window,
    clip plane, eye and layer; the attributes it does not read are padding in
    the format."""
    t, v = an_object_table(), a_views()
    v.rect = np.float32([[0.0, 0.25, 0.5, 1.0], [0.1, 0.0, 1.0, 0.9]])
    inst = np.int32([[2, 1], [0, 0], [2, 0]])
    vs = ("#version 450\n" + instance_glsl()
          + "layout(std430, binding = 0) writeonly buffer Out { float o[]; };\n"
          + "void main() { int b = gl_InstanceID * 32;\n"
          + "  for (int k = 0; k < 4; ++k) { o[b + k] = in_model0[k]; o[b + 4 + k] = in_model2[k];\n"
          + "    o[b + 8 + k] = in_obj_color[k]; o[b + 12 + k] = in_obj_material[k];\n"
          + "    o[b + 16 + k] = in_view_proj1[k]; o[b + 20 + k] = in_window[k];\n"
          + "    o[b + 24 + k] = in_clip[k]; o[b + 28 + k] = in_eye[k]; }\n"
          + "  gl_Position = vec4(2.0, 2.0, 2.0, 1.0); }\n")  # fmt: skip
    prog = gl_context.program(
        vertex_shader=vs, fragment_shader="#version 450\nout vec4 f;\nvoid main() { f = vec4(1.0); }"
    )
    fmt, names = instance_format(lambda name: name in prog)
    assert len(names) == 8 < len(INSTANCE_ATTRIBUTES)  # the rest: padding
    buf = gl_context.buffer(instance_bytes(object_rows(t), view_rows(v), inst))
    vao = gl_context.vertex_array(prog, [(buf, fmt, *names)])
    out = gl_context.buffer(reserve=len(inst) * 32 * 4)
    out.bind_to_storage_buffer(0)
    fbo = gl_context.simple_framebuffer((1, 1))  # (no draw happens without a complete one)
    fbo.use()
    vao.render(moderngl.POINTS, vertices=1, instances=len(inst))
    got = np.frombuffer(out.read(), np.float32).reshape(len(inst), 32)
    rows, views = inst[:, 0], inst[:, 1]
    np.testing.assert_array_equal(got[:, 0:4], t.model[rows, 0])
    np.testing.assert_array_equal(got[:, 4:8], t.model[rows, 2])
    np.testing.assert_array_equal(got[:, 8:12], t.color[rows])
    np.testing.assert_array_equal(got[:, 12:16], t.material[rows])
    np.testing.assert_array_equal(got[:, 16:20], v.view_proj[views][:, :, 1])  # a column
    np.testing.assert_array_equal(got[:, 20:24], window_ndc(v.rect)[views])
    np.testing.assert_array_equal(got[:, 24:28], v.clip[views])
    np.testing.assert_array_equal(got[:, 28:31], v.eye[views])
    np.testing.assert_array_equal(got[:, 31], v.layer[views])
    assert gl_context.error == "GL_NO_ERROR"
    gl_context.detect_framebuffer(0).use()  # never leave a released framebuffer bound
    for b in (vao, buf, out, prog, fbo):
        b.release()
    assert gl_context.error == "GL_NO_ERROR"


def test_a_window_in_ndc_is_its_rectangle_with_the_targets_edges_left_to_the_frustum():
    rect = np.float32([[0.25, 0.0, 0.75, 1.0], [0.0, 0.0, 1.0, 1.0]])
    np.testing.assert_array_equal(
        window_ndc(rect), np.float32([[-0.5, -2.0, 0.5, 2.0], [-2.0, -2.0, 2.0, 2.0]])
    )
