"""The OpenGL backend (moderngl): executes a frame's passes for real."""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np

from engine.gl import rawgl as gl
from engine.gl.batches import CURVED, BatchCache, PackInputs, group_parts, mirror_codes, pack_pass
from engine.gl.bindings import UNITS, Storage
from engine.gl.context import has_layer_export, headless_context
from engine.gl.curved import CurvedMeshes
from engine.gl.geometry import GrowingBuffer, MeshBuffers
from engine.gl.images import LevelImages
from engine.gl.packing import (
    INSTANCE_AT,
    instance_format,
    mirrors_bytes,
    object_rows,
    view_rows,
    views_bytes,
)
from engine.gl.present import Presenter
from engine.gl.programs import ProgramSet, mirror_program, set_uniform, uniform
from engine.gl.scene_programs import LightRows, ScenePrograms
from engine.gl.targets import FrameTarget, LayeredPool
from engine.parallax import DEPTH_SHADER_DEFINES
from engine.render.backend import FrameStats
from engine.render.frame import (
    CommitData,
    FrameScene,
    RoomShade,
    ScenePassData,
    SwapData,
    Views,
)
from engine.render.graph import RenderPass
from engine.render.quality import choose as choose_quality
from engine.resources import Resources

BACK_COLOR = (0.25, 0.25, 0.25)


class GLBackend:
    name = "gl"

    def __init__(
        self,
        ctx: moderngl.Context | None = None,
        profile: bool = False,
        quality: str = "auto",
        shaders: Path | None = None,
    ) -> None:
        """``shaders``: a folder of shader files to build from instead of the
        shipped ``shaders/`` (an edited copy, timed against it: bench/ab_shaders.py)."""
        self.ctx = ctx or headless_context()
        self.quality = choose_quality(quality, self.ctx.info.get("GL_RENDERER", ""))
        self.layered = has_layer_export(self.ctx)
        self.programs = ProgramSet(self.ctx) if shaders is None else ProgramSet(self.ctx, Path(shaders))
        self.programs.load_all()
        self.scene_programs = ScenePrograms(self.programs)  # the scene program's variants
        self._shiny = np.zeros(0, bool)  # per object row: whether it shines
        self._rows_key: tuple = ()  # what the object rows were packed from
        self._mirror_uniforms: dict[str, object] = {}
        self._room_fill = 0  # 1: depth mirrors shade the level's room where unseen (room.glsl)
        self.room_fill = True  # False: they guess from the capture there, as without a room
        self.meshes = MeshBuffers(self.ctx)
        self.instances = GrowingBuffer(self.ctx)
        self.indirect = GrowingBuffer(self.ctx)
        self.mirror_instances = GrowingBuffer(self.ctx)
        self.mirror_indirect = GrowingBuffer(self.ctx)
        self.curved = CurvedMeshes(self.ctx)  # curved mirrors' meshes (engine/shapes.py)
        self.curved_indirect = GrowingBuffer(self.ctx)
        self._curved_ids = np.zeros(0, np.int64)  # per mirror row: its mesh, -1 the quad
        self.ssbo = {s: GrowingBuffer(self.ctx) for s in Storage}  # at their bindings
        self._object_rows = np.zeros((0, 1), np.float32)  # each object's instance row
        # Packed views of the passes of the last frames, keyed by the Views object
        # itself (eq=False: hashed by identity, and held here, so no other object
        # can take its place): a pass the planner reused (nothing moved; recursive
        # pools alternate) is not packed again. Several kept, aged out (not a Memo).
        self._packed: dict[Views, tuple[bytes, np.ndarray, int]] = {}
        self._frame_no = 0
        # Each pass's batches (engine/gl/batches.py), kept with the pass data
        # like the packed views; PackInputs: what they are packed from this frame.
        self._batches = BatchCache()
        self._pack_inputs: PackInputs | None = None
        self._rows_version = 0  # bumps whenever the object rows are packed again
        self._shiny_version = 0  # bumps when which objects shine may change (a new table)
        self._unfinished: set[str] = set()  # written by a layered capture not waited for
        self._stale_mips: set[str] = set()  # cube pools written face by face, mips not rebuilt
        corners = np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], np.float32)
        self.quad = self.ctx.buffer(corners.tobytes())
        self.pools: dict[str, LayeredPool] = {}
        self.frame: FrameTarget | None = None
        self._readback: bytearray | None = None  # read_frame's buffer
        self.pack_invert = "GL_MESA_pack_invert" in self.ctx.extensions
        self.images = LevelImages(self.ctx)  # the sky and the material textures
        self._vaos: dict[str, moderngl.VertexArray] = {}
        # (source, bumped, parallax) -> the mirrors' VAO, made on first use (_mirror_vao)
        self._mirror_vaos: dict[tuple[int, ...], moderngl.VertexArray] = {}
        self._vao_key: tuple = ()
        self.presenter = Presenter(self.ctx, self.programs)  # the frame onto the window
        self.stats = FrameStats()
        self.profile = profile
        self._queries: list[tuple[str, moderngl.Query]] = []
        self._spare_queries: list[moderngl.Query] = []  # moderngl 5 queries cannot be released
        self.last_pass_ms: dict[str, float] = {}  # GPU ms per pass of the previous frame
        gl.enable(gl.GL_TEXTURE_CUBE_MAP_SEAMLESS)

    # -- resources ------------------------------------------------------------
    def _ensure_vaos(self) -> None:
        sp = self.scene_programs
        key = (self.programs.generation, self.meshes.version, self.instances.version,
               self.mirror_instances.version, *map(id, sp.all()), self.curved.version)  # fmt: skip
        if key == self._vao_key:
            return
        for v in (*self._vaos.values(), *self._mirror_vaos.values()):
            v.release()
        self._mirror_vaos = {}
        p = self.programs
        self._vaos = {
            "scene": self._scene_vao(sp.program),
            "scene_one": self._scene_vao(sp.program_one),
            "scene_matte": self._scene_vao(sp.matte_program),
            "scene_matte_one": self._scene_vao(sp.matte_program_one),
            "sky": self.ctx.vertex_array(p["sky"], []),
            "clear": self.ctx.vertex_array(p["clear"], []),
        }
        if sp.lit_program is not None and sp.lit_program_one is not None:
            self._vaos["scene_lit"] = self._scene_vao(sp.lit_program)
            self._vaos["scene_lit_one"] = self._scene_vao(sp.lit_program_one)
        self._vao_key = key

    def _scene_vao(self, prog: moderngl.Program) -> moderngl.VertexArray:
        """The meshes and the instance rows for one scene program: what a
        variant compiled away is padding."""
        layout, names = _vertex_layout(prog)
        per_instance, inst_names = instance_format(lambda name: name in prog)
        return self.ctx.vertex_array(
            prog,
            [(self.meshes.vbo, layout, *names), (self.instances.buffer, per_instance, *inst_names)],
            index_buffer=self.meshes.ibo,
            index_element_size=4,
        )

    def _mirror_vao(
        self, source: int, bump: int, parallax: int, lod0: int = 0, curved: int = 0
    ) -> moderngl.VertexArray:
        """The mirrors of one source, bumped or not, parallax-corrected or not
        (0 none, 1 box, 2 depth): a program each (shaders/mirror.frag), so a
        flat mirror's pixels neither run the bump, box or march code nor read
        their inputs (llvmpipe pays for all of it). ``lod0``: a mirror captured in
        windows (engine/render/cones.py) reads only level 0 of its cube: its
        coarser levels average in texels outside the windows, which nobody drew;
        so does every mirror where the cubes have no mips (the quality), sparing
        the depth variant its footprint arithmetic. ``curved``: the curved
        mirrors' meshes (engine/gl/curved.py), reflecting about the interpolated
        normal per pixel; flat mirrors keep the quad and the interpolated ray."""
        lod0 = int(lod0 or not self.quality.cube_mips)
        fill = self._room_fill if parallax == 2 else 0
        key = (source, bump, parallax, lod0, curved, fill)
        vao = self._mirror_vaos.get(key)
        if vao is None:
            defines: dict[str, int | str] = {
                "MIRROR_BUMP": bump, "MIRROR_PARALLAX": parallax, "MIRROR_LOD0": lod0
            }
            if curved:
                defines["MIRROR_CURVED"] = 1
            if parallax == 2:
                defines.update(DEPTH_SHADER_DEFINES)
            if fill:
                defines["ROOM_FILL"] = 1
            prog = self.programs.variant(mirror_program(source), defines)
            for name, value in self._mirror_uniforms.items():
                set_uniform(prog, name, value)
            inst = (self.mirror_instances.buffer, "3i/i", "in_inst")
            if curved:
                vao = self.ctx.vertex_array(
                    prog,
                    [(self.curved.vbo, "3f 3f", "in_pos", "in_normal"), inst],
                    index_buffer=self.curved.ibo,
                    index_element_size=4,
                )
            else:
                vao = self.ctx.vertex_array(prog, [(self.quad, "2f", "in_corner"), inst])
            self._mirror_vaos[key] = vao
        return vao

    def _ensure_pool(
        self, name: str, cube: bool, size: tuple[int, int], count: int
    ) -> LayeredPool | None:
        pool = self.pools.get(name)
        if count <= 0 or size[0] <= 0:
            return pool
        if pool is None or pool.size != size or pool.count != count:
            if pool is not None:
                pool.release()
            pool = self.pools[name] = LayeredPool(cube, size, count, mips=self.quality.cube_mips)
            gl.bind_framebuffer(pool.fbo, *size)
            gl.clear(0, 0, 0, 1)
        return pool

    # -- frame ------------------------------------------------------------------
    def begin_frame(self, scene: FrameScene, resources: Resources) -> None:
        self._collect_queries()
        self.stats = FrameStats()
        self._frame_no += 1
        old = [k for k, (_, _, used) in self._packed.items() if used < self._frame_no - 2]
        for k in old:
            del self._packed[k]
        self._batches.age(self._frame_no)
        self.meshes.ensure(scene.meshes, resources)
        self.images.ensure(scene, resources, self.quality)
        if self.frame is None or self.frame.size != scene.size:
            if self.frame is not None:
                self.ctx.detect_framebuffer(0).use()  # never leave a deleted FBO bound
                self.frame.release()
            self.frame = FrameTarget(self.ctx, scene.size)
        res, cap = scene.pool_resolution, scene.pool_capacity
        for name in ("dynamic", "rec0", "rec1"):
            self._ensure_pool(name, True, (res[name], res[name]), cap[name])
        self._ensure_pool("planar", False, scene.size, cap["planar"])
        rows_key = (scene.objects, self.quality.min_specular)
        if scene.objects_changed or rows_key != self._rows_key:
            self._object_rows = object_rows(scene.objects)  # else: as they were
            if rows_key != self._rows_key:  # (moved rows keep their materials)
                self._shiny = self.quality.shines(scene.objects.material[:, 0])
                self._shiny_version += 1
            spec = INSTANCE_AT["in_obj_material"]  # a highlight too faint is none
            self._object_rows[~self._shiny, spec] = 0.0
            self._rows_key = rows_key
            self._rows_version += 1
        self.ssbo[Storage.MIRRORS].write(mirrors_bytes(scene.mirrors))
        self.curved.ensure(scene.mirrors.geometry, resources)
        self._curved_ids = self.curved.ids(scene.mirrors.geometry)
        lights = self.scene_programs.choose(scene, self._shiny)
        lit = self.scene_programs.lit_program
        mirrors = scene.mirrors_key  # (what mirror_codes reads, and more)
        again = None if scene.every_frame is None else scene.every_frame.tobytes()
        pack_key = (self._shiny_version, self.meshes.version, lit is not None, mirrors,
                    self._curved_ids.tobytes(), tuple(self.curved.keys),
                    self.quality.capture_march, again)  # fmt: skip
        inputs = self._pack_inputs
        if inputs is None or inputs.key != pack_key:
            code, depth = mirror_codes(scene.mirrors, scene.every_frame)
            self._pack_inputs = PackInputs(
                object_rows=self._object_rows, rows_version=self._rows_version,
                shiny=self._shiny, mesh_ranges=self.meshes.ranges, mesh_flat=self.meshes.flat,
                lit=lit is not None, mirror_code=code, mirror_depth=depth,
                curved_ids=self._curved_ids, curved_records=self.curved.records,
                capture_march=self.quality.capture_march, key=pack_key,
            )  # fmt: skip
        elif inputs.rows_version != self._rows_version:  # moved objects: their rows only
            inputs.object_rows, inputs.rows_version = self._object_rows, self._rows_version
        self._room_fill = int(scene.room is not None and self.room_fill)  # (the programs' key)
        uniforms = {
            "u_has_sky": scene.sky is not None,
            "u_back_color": BACK_COLOR,
            "u_clear_color": tuple(float(c) for c in scene.clear_color[:3]),
            "u_viewport": (float(scene.size[0]), float(scene.size[1])),
            **self._fill_uniforms(scene.room if self._room_fill else None, scene.lights.ambient, lights),
        }
        if uniforms != self._mirror_uniforms:  # to every mirror program built so far
            self._mirror_uniforms = uniforms
            for vao in self._mirror_vaos.values():
                for name, value in uniforms.items():
                    set_uniform(vao.program, name, value)
        r, g, b = (float(c) for c in scene.clear_color[:3])
        self._scene_clear: tuple[float, float, float, float] = (r, g, b, 1.0)

    def _fill_uniforms(
        self,
        room: RoomShade | None,
        ambient: float,
        lights: LightRows,
    ) -> dict[str, object]:
        """What the room fill of depth mirrors reads (shaders/room.glsl): the room
        and the lights, as the scene programs get them (``lights``: padded;
        the highlight as faint as the quality draws: none below it); none
        without a room to shade (no program then reads them)."""
        if room is None:
            return {}
        mat = [float(v) for v in room.material]
        if not self.quality.shines(np.array([mat[0]]))[0]:
            mat[0] = 0.0
        return {
            "u_room_min": tuple(float(v) for v in room.min),
            "u_room_max": tuple(float(v) for v in room.max),
            "u_room_color": tuple(map(tuple, room.colors.tolist())),
            "u_room_material": tuple(mat),
            "u_room_ceiling": bool(room.ceiling),
            "u_ambient": float(ambient),
            "u_light_count": lights.count,
            **{k: tuple(map(tuple, v.tolist())) for k, v in lights.rows.items()},
        }

    def _bind_samplers(self, writing: str = "") -> None:
        """Bind every pool for sampling, except the one this pass renders into
        (bound and attached at once would be a feedback loop, even unsampled)."""
        for name in ("dynamic", "rec0", "rec1", "planar"):
            pool = self.pools.get(name) if name != writing else None
            target = gl.GL_TEXTURE_2D_ARRAY if name == "planar" else gl.GL_TEXTURE_CUBE_MAP_ARRAY
            gl.bind_texture(UNITS[name], target, pool.color if pool else 0)
            if name != "planar":  # the capture's depths (depth parallax)
                gl.bind_texture(UNITS[f"{name}_depth"], target, pool.depth if pool else 0)
        self.images.bind()

    def execute(self, render_pass: RenderPass, scene: FrameScene) -> None:
        if self._unfinished & set(render_pass.reads):
            # This pass samples what a layered capture just rendered: let that
            # finish first. llvmpipe would bin this pass on this thread while its
            # two threads rasterise the capture; on two cores the three contend,
            # and the frame measured 1-1.5 ms slower at 1-4 mirrors for it. (Face
            # passes, one small scene each, overlap better: they are not waited.)
            self.ctx.finish()
            self._unfinished.clear()
        data = render_pass.data
        writing = data.target.pool if isinstance(data, ScenePassData) else ""
        for name in sorted(self._stale_mips - {writing}):  # a pool written face by face
            self._stale_mips.discard(name)  # is complete once another pass runs
            if name in self.pools:
                self.pools[name].build_mips()
        if self.profile:
            q = self._spare_queries.pop() if self._spare_queries else self.ctx.query(time=True)
            with q:
                self._execute(render_pass, scene)
            self._queries.append((render_pass.name, q))
        else:
            self._execute(render_pass, scene)

    def _execute(self, render_pass: RenderPass, scene: FrameScene) -> None:
        data = render_pass.data
        if isinstance(data, SwapData):
            self._swap(data)
            return
        if isinstance(data, CommitData):
            src, dst = self.pools.get(data.src), self.pools.get(data.dst)
            if src is not None and dst is not None:
                self._copy_layers(src, dst, data.layers)
            return
        assert isinstance(data, ScenePassData)
        self.stats.scene_passes += 1
        self.stats.views += len(data.views)
        if data.target.kind != "frame":
            self.stats.faces += len(np.unique(data.views.layer))
        t = data.target
        if t.kind == "frame":
            fbo = self._frame_target().fbo
            fbo.use()
            self.ctx.viewport = (0, 0, *t.size)
            fbo.clear(*self._scene_clear, depth=1.0)
            self._draw(data)
            return
        pool = self.pools[t.pool]
        if t.face >= 0:  # one face (naive method)
            gl.bind_framebuffer(pool.layer_fbo(t.face), *pool.size)
            gl.clear(*self._scene_clear)
            self._draw(data)
            self._stale_mips.add(t.pool)  # its mips: once all its faces are drawn
        elif self.layered:  # every face of every mirror in one layered framebuffer
            gl.bind_framebuffer(pool.fbo, *pool.size)
            # (Submitting it in flushed parts, so llvmpipe rasterises one while
            # this thread bins the next, measured no faster on two cores.)
            self._draw(data, windows=True)
            self._unfinished.update(render_pass.writes)
        else:  # no gl_Layer in vertex shaders: one face at a time, same draw lists
            layers = data.views.layer
            for v in range(len(data.views)):
                gl.bind_framebuffer(pool.layer_fbo(int(layers[v])), *pool.size)
                if v == 0 or layers[v] != layers[v - 1]:  # a face's windows may overlap:
                    for u in np.flatnonzero(layers == layers[v]):  # all cleared first
                        self._scissor(data.views.rect[u], pool.size, clear=True)
                self._draw(data, (v, v + 1), scissor=pool.size)
        if t.face < 0:
            pool.build_mips()  # on the GPU: glGenerateMipmap after the capture
        self._frame_target().fbo.use()  # hand the binding back to moderngl (we bound ours raw)

    def _views_packed(self, views: Views) -> tuple[bytes, np.ndarray]:
        """The views' storage buffer and their parts of the instance rows, packed
        once per Views (a plan kept across frames keeps its Views); views picked
        from others are picked from what those packed (each view's rows are its own)."""
        hit = self._packed.get(views)
        if hit is not None:
            packed, rows = hit[0], hit[1]
        elif views.picked_from is not None:  # (the capture budget's faces of a kept pass)
            parent, idx = views.picked_from
            whole, parent_rows = self._views_packed(parent)
            packed = np.frombuffer(whole, np.float32).reshape(len(parent), -1)[idx].tobytes()
            rows = parent_rows[idx]
        else:
            packed, rows = views_bytes(views), view_rows(views)
        self._packed[views] = packed, rows, self._frame_no
        return packed, rows

    def _clear_windows(self, lo: int, hi: int) -> None:
        """Clear just the window of each face of views ``lo..hi``: the rest of
        the layers keeps what it holds (nobody samples it this frame)."""
        ctx = self.ctx
        ctx.disable(moderngl.CULL_FACE)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "1"  # always: write the far depth, as a clear does
        for k in range(1, 5):
            gl.enable(gl.GL_CLIP_DISTANCE0 + k)
        clear = self.programs["clear"]
        uniform(clear, "u_view_offset").value = lo
        uniform(clear, "u_color").value = self._scene_clear
        self._vaos["clear"].render(moderngl.TRIANGLES, vertices=3, instances=hi - lo)
        for k in range(1, 5):
            gl.disable(gl.GL_CLIP_DISTANCE0 + k)
        self.stats.draw_calls += 1

    def _draw(
        self,
        data: ScenePassData,
        span: tuple[int, int] | None = None,
        windows: bool = False,
        scissor: tuple[int, int] | None = None,
    ) -> None:
        """Draw the pass's instances, or those of views ``span`` (lo, hi).
        ``windows``: each view only inside its window (``Views.cone``, as clip
        distances 1-4, cleared first: a layered capture); ``scissor``: the size
        of a one-face target, drawn inside the view's ``Views.rect``."""
        ctx = self.ctx
        lo, hi = (0, len(data.views)) if span is None else span
        packed, rows = self._views_packed(data.views)
        inputs = self._pack_inputs
        assert inputs is not None  # (begin_frame made them)
        b = self._batches.get(
            (data, lo, hi, windows), inputs, self._frame_no,
            lambda: pack_pass(data, inputs, rows, (lo, hi), windows),
        )  # fmt: skip
        if lo == 0:  # every view of the pass (faces drawn one at a time share them)
            self.ssbo[Storage.VIEWS].write(packed)
        self.instances.write(b.instances)
        self.mirror_instances.write(b.mirror_instances)
        self._ensure_vaos()
        self._bind_samplers(data.target.pool)
        for binding, buf in self.ssbo.items():
            buf.buffer.bind_to_storage_buffer(int(binding))
        if scissor is not None:
            self._scissor(data.views.rect[lo], scissor)
        if windows:
            self._clear_windows(lo, hi)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.depth_func = "<"
        ctx.front_face = "cw" if data.mirrored else "ccw"
        for k in b.clips:
            gl.enable(gl.GL_CLIP_DISTANCE0 + k)
        if b.mirror_groups or b.curved_groups:  # first: the walls they hide are then not shaded
            ctx.disable(moderngl.CULL_FACE)  # two-sided: the back is drawn grey
            if b.mirror_groups:
                self.mirror_indirect.write(b.mirror_records)
            for k, g in enumerate(b.mirror_groups):  # one program per group
                self._mirror_vao(*group_parts(g)).render_indirect(
                    self.mirror_indirect.buffer, moderngl.TRIANGLES, 1, k
                )
            if b.curved_groups:  # a glDrawElementsIndirect record per run of one mesh
                self.curved_indirect.write(b.curved_records)
            for code, k, n in b.curved_groups:  # one multi-draw per program
                vao = self._mirror_vao(*group_parts(code - CURVED), curved=1)
                vao.render_indirect(self.curved_indirect.buffer, moderngl.TRIANGLES, n, k)
            self.stats.draw_calls += len(b.mirror_groups) + len(b.curved_groups)
            ctx.enable(moderngl.CULL_FACE)
        if b.runs:
            self.indirect.write(b.commands)
            one = "_one" if len(data.views) == 1 else ""
            for kind, k, n in b.runs:
                vao = self._vaos[("scene", "scene_matte", "scene_lit")[kind] + one]
                vao.render_indirect(self.indirect.buffer, moderngl.TRIANGLES, n, k)
            self.stats.draw_calls += len(b.runs)
            self.stats.instances += b.instance_count
        if data.draw_sky:
            ctx.depth_func = "<="
            uniform(self.programs["sky"], "u_view_offset").value = lo
            self._vaos["sky"].render(moderngl.TRIANGLES, vertices=3, instances=hi - lo)
            self.stats.draw_calls += 1
        for k in b.clips:
            gl.disable(gl.GL_CLIP_DISTANCE0 + k)
        if scissor is not None:
            gl.disable(gl.GL_SCISSOR_TEST)
        ctx.front_face = "ccw"

    def _scissor(self, rect: np.ndarray, size: tuple[int, int], clear: bool = False) -> None:
        """Limit drawing to ``rect`` (0..1 of the target); ``clear``: clear just that."""
        w, h = size
        x0, y0 = int(np.floor(rect[0] * w)), int(np.floor(rect[1] * h))
        x1, y1 = int(np.ceil(rect[2] * w)), int(np.ceil(rect[3] * h))
        gl.enable(gl.GL_SCISSOR_TEST)
        gl.scissor(x0, y0, max(x1 - x0, 0), max(y1 - y0, 0))
        if clear:
            gl.clear(*self._scene_clear)

    def _swap(self, data: SwapData) -> None:
        old_front = "rec1" if data.new_front == "rec0" else "rec0"
        src, dst = self.pools.get(old_front), self.pools.get(data.new_front)
        if src is None or dst is None:
            return
        self._copy_layers(src, dst, data.carry)

    def _copy_layers(self, src: LayeredPool, dst: LayeredPool, layers: list[int]) -> None:
        """GPU copies of cube layers between the recursive buffers, with their
        mips and depths (what depth parallax reads), one per run of layers."""
        cube = gl.GL_TEXTURE_CUBE_MAP_ARRAY
        for first, count in _runs(layers):
            for level in range(src.levels):
                size = src.level_size(level)
                gl.copy_layers(src.color, dst.color, cube, size, first, count, level)
            gl.copy_layers(src.depth, dst.depth, cube, src.size[0], first, count)

    def end_frame(self) -> None:
        pass

    def _collect_queries(self) -> None:
        if self._queries:
            times: dict[str, float] = {}
            for name, q in self._queries:
                times[name] = times.get(name, 0.0) + q.elapsed / 1e6
                self._spare_queries.append(q)
            self.last_pass_ms = times
            self._queries = []

    # -- output -----------------------------------------------------------------
    def _frame_target(self) -> FrameTarget:
        """The frame's target, which begin_frame makes before any pass runs."""
        assert self.frame is not None, "no frame begun"
        return self.frame

    def read_frame(self) -> np.ndarray:
        """The frame as (H, W, 4) uint8, top row first: a new array each call.

        Where the driver has GL_MESA_pack_invert (Mesa's, llvmpipe included) the
        rows come top first and land straight in the new array: 0.8-1.0 ms a
        frame at 1280x720 on this machine against 1.1-1.4 for reading into a
        kept buffer and flipping it in one copy (the bench reads every frame; a
        fresh ``bytes`` per read and a copy of it cost 2.4 ms)."""
        frame = self._frame_target()
        w, h = frame.size
        if self.pack_invert:
            out = np.empty((h, w, 4), np.uint8)
            gl.pixel_store(gl.GL_PACK_INVERT_MESA, 1)
            try:
                frame.fbo.read_into(out, components=4)
            finally:
                gl.pixel_store(gl.GL_PACK_INVERT_MESA, 0)  # read_cube wants GL's order
            return out
        if self._readback is None or len(self._readback) != w * h * 4:
            self._readback = bytearray(w * h * 4)
        frame.fbo.read_into(self._readback, components=4)
        return np.frombuffer(self._readback, np.uint8).reshape(h, w, 4)[::-1].copy()

    def reload_shaders(self) -> tuple[bool, str | None]:
        """Rebuild programs whose files changed; (changed, error of a broken edit)."""
        if not self.programs.changed():
            return False, None
        if not self.programs.reload_if_changed():
            return False, self.programs.error
        if self.scene_programs.defines:  # build this scene's variant now: its errors come with it
            self.programs.variant("scene", self.scene_programs.defines)
        return True, self.programs.error

    def read_cube(self, pool: str, slot: int, depth: bool = False) -> np.ndarray:
        """A mirror's six faces as (6, H, W, 4) uint8, rows as GL stores them, or
        with ``depth`` its depth buffer as (6, H, W) float32 0..1 (tests, tools)."""
        p = self.pools[pool]
        w, h = p.size
        layers: np.ndarray
        if depth:
            raw = gl.get_texture_image(p.depth, gl.GL_DEPTH_COMPONENT, gl.GL_FLOAT, w * h * 4 * p.layers)
            layers = np.frombuffer(raw, np.float32).reshape(p.layers, h, w)
        else:
            raw = gl.get_texture_image(p.color, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, w * h * 4 * p.layers)
            layers = np.frombuffer(raw, np.uint8).reshape(p.layers, h, w, 4)
        per = 6 if p.cube else 1
        return layers[slot * per : (slot + 1) * per].copy()

    # -- window ---------------------------------------------------------------
    def present(
        self,
        screen_size: tuple[int, int],
        overlay: np.ndarray | None = None,
        overlay_rect: tuple[int, int, int, int] | None = None,
    ) -> bool:
        """Draw the frame onto the window, then ``overlay`` (engine/gl/present.py)."""
        if self.frame is None:
            return False
        self.presenter.present(self.frame, screen_size, overlay, overlay_rect)
        return True

    def memory_report(self) -> dict[str, int]:
        out = {name: pool.bytes for name, pool in self.pools.items()}
        cubes = [p for p in self.pools.values() if p.cube]
        out["cube_mips"] = sum(p.mip_bytes for p in cubes)  # counted in the pools' bytes
        out["cube_distance"] = 0  # depth parallax reads the capture's own depth buffer
        if self.frame is not None:
            out["frame"] = self.frame.bytes
        return out

    def release(self) -> None:
        # moderngl re-binds the framebuffer it last used after creating a new one;
        # leave it holding the default one, not the frame target released below.
        self.ctx.detect_framebuffer(0).use()
        for pool in self.pools.values():
            pool.release()
        self.pools.clear()
        for v in (*self._vaos.values(), *self._mirror_vaos.values()):
            v.release()
        self._vaos.clear()
        self._mirror_vaos.clear()
        self.presenter.release()
        for b in (
            *self.ssbo.values(), self.instances, self.indirect, self.mirror_instances,
            self.mirror_indirect, self.curved_indirect,
        ):  # fmt: skip
            b.release()
        self.meshes.release()
        self.curved.release()
        self.images.release()
        for t in (self.frame, self.quad):
            if t is not None:
                t.release()
        self.programs.drop_variants()
        for p in self.programs.programs.values():
            p.release()


def _runs(layers: list[int]) -> list[tuple[int, int]]:
    """Sorted layer indices as (first, count) runs: one GPU copy per run."""
    out: list[tuple[int, int]] = []
    for layer in sorted(set(layers)):
        if out and out[-1][0] + out[-1][1] == layer:
            out[-1] = (out[-1][0], out[-1][1] + 1)
        else:
            out.append((layer, 1))
    return out


def _vertex_layout(prog: moderngl.Program) -> tuple[str, list[str]]:
    """The mesh buffer's layout for ``prog``: attributes a variant compiled
    away (no texture, no uv) become padding."""
    parts, names = [], []
    for name, size in (("in_pos", 3), ("in_normal", 3), ("in_uv", 2), ("in_color", 3)):
        if name in prog:
            parts.append(f"{size}f")
            names.append(name)
        else:
            parts.append(f"{4 * size}x")
    return " ".join(parts), names
