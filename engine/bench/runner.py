"""``funhouse bench``: times the bench room (docs/bench-room.md) headless.

The room is built once per mirror count M and method, each in its own engine
(so each keeps its own recursive front/back parity and caches), all on one GL
context and all at once. After the warm-up, frames are timed *interleaved*:
frame i of every (M, method), then frame i + 1 in the reverse order, so drift
and neighbour noise on a shared machine hit every configuration alike; the
figures compare t(M) with t(0) as well as one method with the other.

A timed frame is ``engine.step()`` (every capture pass and the main pass)
plus a synchronous read-back of the whole frame (``--finish``: one
``ctx.finish()`` instead), timed with ``time.perf_counter``. Besides that
wall time each frame records:

* ``cpu_ms``: the Python time before the backend is called (input, movement,
  animation, the ECS -> table work, visibility and planning, the graph);
* ``submit_ms``: wall time inside the backend's calls (Python packing + GL
  calls; llvmpipe also shades vertices and bins triangles in this thread);
* ``thread_cpu_ms`` / ``process_cpu_ms``: CPU time of the main thread / of
  the whole process (the latter includes llvmpipe's rasteriser threads).

``--passes`` then runs extra, untimed frames with GL timer queries
(``GLBackend(profile=True)``) and with a ``ctx.finish()`` after each pass, and
reports per-pass-group medians. ``--cpu`` is the Python-CPU target: the null
backend, 1000 drawable objects and 8 mirrors, no GL at all.
"""

from __future__ import annotations

import cProfile
import io
import json
import pstats
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, cast

import numpy as np

from engine.app import Engine
from engine.bench.progress import Progress
from engine.bench.room import MAX_MIRRORS, BenchRoom, build_bench_room, scene_counts
from engine.components import UpdateMode
from engine.errors import FunhouseError
from engine.level.schema import MAX_CAPTURE_BUDGET_MS, MIN_CAPTURE_BUDGET_MS
from engine.render.quality import CHOICES as QUALITY_CHOICES

if TYPE_CHECKING:  # moderngl is imported only when a GL bench runs
    from engine.gl.backend import GLBackend
    from engine.render.backend import Backend

METHODS = ("naive", "default")
UPDATES = ("always", "auto", "budget")
PARALLAX_MODES = ("none", "room", "depth")  # the bench room's mirrors, against its box
BENCH_SHAPES = ("flat", "cylinder")  # the bench room's mirrors: flat, or convex cylinders
CPU_OBJECTS = 1000  # drawable objects of the --cpu scene (bench room + extra boxes)
CPU_TARGET_MS = 1.0


@dataclass
class BenchOptions:
    mirrors: tuple[int, ...] = (0, 1, 2, 4, 8)
    methods: tuple[str, ...] = METHODS
    frames: int = 200
    warmup: int = 30
    size: tuple[int, int] = (1280, 720)
    cube: int = 256
    update: UpdateMode = "always"  # checked against UPDATES below
    moving: bool = False
    sway: bool = False  # the camera turns every frame (see sway_camera)
    walk: bool = False  # the levels' player walks and turns, seen from their eyes (walk_player)
    passes: bool = False
    pass_frames: int = 10
    finish: bool = False
    cpu: bool = False
    profile: bool = False  # cProfile the timed frames, top functions to stderr
    levels: tuple[str, ...] = ()  # level files timed beside (or instead of) the bench room
    eye: tuple[float, float, float] | None = None  # the levels' camera (default: player's eyes)
    target: tuple[float, float, float] | None = None
    quality: tuple[str, ...] = ("auto",)  # every configuration runs at each of these
    parallax: tuple[str, ...] = ("none",)  # the bench room's mirrors, each mode a configuration
    shape: tuple[str, ...] = ("flat",)  # the bench room's mirrors' shapes, each a configuration
    budget_ms: float | None = None  # with update "budget": the room's capture_budget_ms

    def check(self) -> None:
        if not self.mirrors and not self.levels:
            raise FunhouseError("--mirrors needs at least one count")
        if (self.eye is None) != (self.target is None):
            raise FunhouseError("--eye and --target go together")
        if self.walk and (self.eye is not None or not self.levels):
            raise FunhouseError("--walk moves the player of each --level, seen from their eyes "
                                "(not with --eye)")  # fmt: skip
        if self.levels and self.cpu:
            raise FunhouseError("--cpu times the bench room only, not --level")
        bad_q = [q for q in self.quality if q not in QUALITY_CHOICES]
        if bad_q or not self.quality:
            raise FunhouseError(
                f"unknown --quality {bad_q[0] if bad_q else ''!r} (use {', '.join(QUALITY_CHOICES)})"
            )
        bad = [m for m in self.mirrors if not 0 <= m <= MAX_MIRRORS]
        if bad:
            raise FunhouseError(f"--mirrors must be between 0 and {MAX_MIRRORS}, got {bad[0]}")
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            raise FunhouseError(
                f"unknown --method {unknown[0] if unknown else ''!r} (use naive, default)"
            )
        bad_p = [p for p in self.parallax if p not in PARALLAX_MODES]
        if bad_p or not self.parallax or len(set(self.parallax)) != len(self.parallax):
            raise FunhouseError(
                f"--parallax takes distinct modes of {', '.join(PARALLAX_MODES)}"
                + (f", not {bad_p[0]!r}" if bad_p else "")
            )
        bad_s = [p for p in self.shape if p not in BENCH_SHAPES]
        if bad_s or not self.shape or len(set(self.shape)) != len(self.shape):
            raise FunhouseError(
                f"--shape takes distinct shapes of {', '.join(BENCH_SHAPES)}"
                + (f", not {bad_s[0]!r}" if bad_s else "")
            )
        if len(set(self.methods)) != len(self.methods):
            raise FunhouseError("--method lists a method twice")
        if self.frames < 1:
            raise FunhouseError(f"--frames must be at least 1, got {self.frames}")
        if self.warmup < 0:
            raise FunhouseError(f"--warmup must be 0 or more, got {self.warmup}")
        if not 1 <= self.cube <= 4096:
            raise FunhouseError(f"--cube must be between 1 and 4096, got {self.cube}")
        if self.update not in UPDATES:
            raise FunhouseError(f"--update must be {', '.join(UPDATES)}, got {self.update!r}")
        if self.budget_ms is not None and self.update != "budget":
            raise FunhouseError("--budget-ms goes with --update budget")
        if self.budget_ms is not None and not (
            MIN_CAPTURE_BUDGET_MS <= self.budget_ms <= MAX_CAPTURE_BUDGET_MS
        ):
            raise FunhouseError(
                f"--budget-ms must be between {MIN_CAPTURE_BUDGET_MS:g} and "
                f"{MAX_CAPTURE_BUDGET_MS:g}, got {self.budget_ms:g}"
            )


class FrameProbe:
    """Wraps a backend: when its part of each frame starts and ends, and per pass."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.begin = self.end = 0.0
        self.time_passes = False
        self.sync_passes = False  # ctx.finish() after every pass (serialised costs)
        self.pass_wall: dict[str, float] = {}

    def begin_frame(self, scene, resources) -> None:
        self.begin = time.perf_counter()
        self.pass_wall = {}
        self.inner.begin_frame(scene, resources)

    def execute(self, render_pass, scene) -> None:
        if not self.time_passes:
            self.inner.execute(render_pass, scene)
            return
        t = time.perf_counter()
        self.inner.execute(render_pass, scene)
        if self.sync_passes:
            self.inner.ctx.finish()
        name = render_pass.name
        self.pass_wall[name] = self.pass_wall.get(name, 0.0) + time.perf_counter() - t

    def end_frame(self) -> None:
        self.inner.end_frame()
        self.end = time.perf_counter()

    def __getattr__(self, name: str):
        return getattr(self.inner, name)


@dataclass
class _Run:
    """One method's engine for one mirror count, and what its frames measured."""

    method: str
    engine: Engine
    probe: FrameProbe
    backend: Backend
    samples: dict[str, list[float]] = field(default_factory=dict)
    stale: list[int] = field(default_factory=list)  # budget mirrors' face ages, every frame
    pass_gpu: list[dict[str, float]] = field(default_factory=list)
    pass_submit: list[dict[str, float]] = field(default_factory=list)
    pass_sync: list[dict[str, float]] = field(default_factory=list)
    profiler: cProfile.Profile | None = None
    room: BenchRoom | None = None  # its camera entity; None for a level
    ident: dict = field(default_factory=dict)  # what names this run in its JSON line
    sway: bool = False
    walk: tuple[np.ndarray, float] | None = None  # the player's start (position, yaw), walking
    frame: int = 0

    def add(self, **values: float) -> None:
        for k, v in values.items():
            self.samples.setdefault(k, []).append(v)


def percentiles(values: Iterable[float]) -> tuple[float, float, float]:
    """p10, median, p90 (numpy's linear interpolation between order statistics)."""
    p10, p50, p90 = np.percentile(np.asarray(list(values), np.float64), [10, 50, 90])
    return float(p10), float(p50), float(p90)


def _group(name: str) -> str:
    """Pass group: capture, main, swap, planar (naive capture names carry mirror:face)."""
    return name.split(":", 1)[0]


def _grouped_median(frames: list[dict[str, float]]) -> dict[str, float]:
    """Median over frames of each pass group's per-frame sum (ms)."""
    if not frames:
        return {}
    groups = sorted({_group(n) for f in frames for n in f})
    out = {}
    for g in groups:
        out[g] = round(float(np.median([sum(v for n, v in f.items() if _group(n) == g)
                                        for f in frames])), 3)  # fmt: skip
    out["total"] = round(float(np.median([sum(f.values()) for f in frames])), 3)
    return out


def _new_run(
    method: str,
    mirrors: int,
    opts: BenchOptions,
    backend: Backend,
    extra_boxes: int = 0,
    parallax: str = "none",
    shape: str = "flat",
) -> _Run:
    probe = FrameProbe(backend)
    engine = Engine(probe, size=opts.size, method=method)
    room = build_bench_room(
        mirrors,
        moving=opts.moving,
        resources=engine.resources,
        cube=opts.cube,
        update=opts.update,
        extra_boxes=extra_boxes,
        parallax=parallax,
        shape=shape,
    )
    ident = {"method": method, "mirrors": mirrors, "update": opts.update,
             "moving": opts.moving, "sway": opts.sway, "parallax": parallax}  # fmt: skip
    if shape != "flat":  # (lines of flat mirrors stay as they were)
        ident["shape"] = shape
    if opts.budget_ms is not None:
        import esper

        from engine.components import Environment

        esper.component_for_entity(room.environment, Environment).capture_budget_ms = opts.budget_ms
        ident["budget_ms"] = opts.budget_ms
    return _Run(method, engine, probe, backend, room=room, sway=opts.sway, ident=ident)


def _new_level_run(path: str, method: str, opts: BenchOptions, backend: Backend) -> _Run:
    """A level file in its own engine, seen from the player's eyes or ``opts.eye``."""
    from engine.level.loader import load_level

    probe = FrameProbe(backend)
    engine = Engine(probe, size=opts.size, method=method)
    engine.load(load_level(path))
    if opts.eye is not None:
        engine.set_view(opts.eye, opts.target)
    mirrors = len(engine.level.level.mirrors) if engine.level is not None else 0
    ident = {"level": str(path), "method": method, "mirrors": mirrors, "walk": opts.walk}
    walk = None
    if opts.walk:
        import esper

        from engine.components import Player, Transform

        engine.world.activate()
        _, (player, body) = next(iter(esper.get_components(Player, Transform)))
        walk = (np.array(body.position, np.float32), float(player.yaw))
    return _Run(method, engine, probe, backend, ident=ident, walk=walk)


WALK_RADIUS, WALK_FRAMES, WALK_TURN = 1.0, 240, 30.0  # --walk: metres, frames a lap, degrees


def walk_player(run: _Run) -> None:
    """Walk a level's player round a circle of WALK_RADIUS from their start
    (one lap in WALK_FRAMES, about 1.6 m/s at 60 frames a second) while they
    look WALK_TURN degrees either way: what a player runs, their own body seen
    in the mirrors, and the camera at their eyes (nothing of its view reused)."""
    import esper

    from engine.components import Player, Transform

    assert run.walk is not None
    start, yaw = run.walk
    run.engine.world.activate()
    run.frame += 1
    a = 2.0 * np.pi * run.frame / WALK_FRAMES
    for _, (player, body) in esper.get_components(Player, Transform):
        body.position = start + WALK_RADIUS * np.array([np.sin(a), 0.0, 1.0 - np.cos(a)], np.float32)
        player.yaw = yaw + WALK_TURN * float(np.sin(2.0 * a))


SWAY_DEGREES = 3.0  # --sway: the camera's yaw swings this far either side of -Z


def sway_camera(run: _Run) -> None:
    """Turn the bench camera a little (a different view every frame, the same
    sequence for every method): camera-dependent work cannot be reused."""
    import esper

    from engine.components import Camera

    run.engine.world.activate()
    run.frame += 1
    yaw = np.radians(SWAY_DEGREES) * np.sin(run.frame * 0.37)
    assert run.room is not None  # swaying is for the bench room
    cam = esper.component_for_entity(run.room.camera, Camera)
    cam.target = cam.position + np.array([np.sin(yaw), 0.0, -np.cos(yaw)], np.float32)


def _interleaved(
    runs: list[_Run], count: int, frame: Callable[[_Run], None], bar: Progress | None = None
) -> None:
    for i in range(count):
        for run in runs if i % 2 == 0 else runs[::-1]:
            frame(run)
            if bar is not None:
                bar.step()


def move_scripted(run: _Run) -> None:
    """This frame's scripted motion, before its step: the bench camera's sway
    (``--sway``), a level's player walking (``--walk``)."""
    if run.sway:
        sway_camera(run)
    if run.walk is not None:
        walk_player(run)


def _frame(run: _Run, record: bool, sync: Callable[[], object] | None = None) -> None:
    """One frame, timed; ``sync`` (the read-back or a finish) ends it on the GPU."""
    move_scripted(run)
    if run.profiler is not None and record:
        run.profiler.enable()
    c0, p0 = time.thread_time(), time.process_time()
    t0 = time.perf_counter()
    run.engine.step()
    t1 = time.perf_counter()
    if sync is not None:
        sync()
    t2 = time.perf_counter()
    c1, p1 = time.thread_time(), time.process_time()
    if run.profiler is not None and record:
        run.profiler.disable()
    if record:
        run.add(
            ms=(t2 - t0) * 1e3,
            cpu_ms=(run.probe.begin - t0) * 1e3,
            submit_ms=(run.probe.end - run.probe.begin) * 1e3,
            sync_ms=(t2 - t1) * 1e3,
            thread_cpu_ms=(c1 - c0) * 1e3,
            process_cpu_ms=(p1 - p0) * 1e3,
        )
        budget = run.engine.render.budget_report
        if budget is not None:  # frames since each face of a seen budget mirror was drawn
            run.stale.extend(budget.ages.tolist())
            run.add(budget_spent_ms=budget.spent_ms, budget_faces=float(budget.faces))


def _gl(run: _Run) -> GLBackend:
    """The run's backend as the GL one (the GL-only measurements)."""
    return cast("GLBackend", run.backend)


def _gl_frame(run: _Run, finish: bool, record: bool) -> None:
    gl = _gl(run)
    _frame(run, record, gl.ctx.finish if finish else gl.read_frame)


def _measure_passes(runs: list[_Run], frames: int, bar: Progress | None = None) -> None:
    """Untimed frames with timer queries, then with a finish after every pass."""
    for run in runs:
        _gl(run).profile = True
        run.probe.time_passes = True
    # Queries are collected one frame late: frame k's times appear after frame k + 1.
    _interleaved(runs, 1, lambda r: _gl_frame(r, False, False), bar)

    def profiled(run: _Run) -> None:
        _gl_frame(run, False, False)
        run.pass_gpu.append(dict(_gl(run).last_pass_ms))
        run.pass_submit.append({k: v * 1e3 for k, v in run.probe.pass_wall.items()})

    _interleaved(runs, frames, profiled, bar)
    for run in runs:
        _gl(run).profile = False
        run.probe.sync_passes = True

    def synced(run: _Run) -> None:
        _gl_frame(run, False, False)
        run.pass_sync.append({k: v * 1e3 for k, v in run.probe.pass_wall.items()})

    _interleaved(runs, frames, synced, bar)
    for run in runs:
        run.probe.time_passes = run.probe.sync_passes = False


def _summary(run: _Run, opts: BenchOptions, renderer: str) -> dict:
    s = run.samples
    p10, p50, p90 = percentiles(s["ms"])
    stats = run.backend.stats
    mem = run.backend.memory_report()
    cube_bytes = sum(v for k, v in mem.items() if k in ("dynamic", "rec0", "rec1"))
    report = run.engine.render.report
    mirrors = run.ident["mirrors"]
    out = {
        **run.ident,
        "quality": run.backend.quality.label,
        "ms_median": round(p50, 3),
        "ms_p10": round(p10, 3),
        "ms_p90": round(p90, 3),
        "scene_passes": stats.scene_passes,
        "draw_calls": stats.draw_calls,
        "faces": stats.faces,  # cube faces rendered into
        "views": stats.views,
        "instances": stats.instances,
        "captured": len(report.captured),
    }
    if run.stale:  # the capture budget: how old the faces people see are, in frames
        out["staleness_median"] = float(np.median(run.stale))
        out["staleness_worst"] = int(max(run.stale))
    for key in ("cpu_ms", "submit_ms", "sync_ms", "thread_cpu_ms", "process_cpu_ms",
                "budget_spent_ms", "budget_faces"):  # fmt: skip
        if key in s:
            out[f"{key}_median"] = round(float(np.median(s[key])), 3)
    out.update(
        {
            "renderer": renderer,
            "gpu_memory_bytes": cube_bytes,
            "gpu_memory_per_mirror": cube_bytes // mirrors if mirrors else 0,
            "mip_memory_bytes": mem.get("cube_mips", 0),  # in gpu_memory_bytes
            "distance_memory_bytes": mem.get("cube_distance", 0),  # what depth parallax adds
            "frame_memory_bytes": mem.get("frame", 0),
            "frames": opts.frames,
            "warmup": opts.warmup,
            "size": f"{opts.size[0]}x{opts.size[1]}",
            "cube": opts.cube,
            "sync": "finish" if opts.finish else "readback",
        }
    )
    if run.pass_gpu:
        out["pass_gpu_ms"] = _grouped_median(run.pass_gpu)
        out["pass_submit_ms"] = _grouped_median(run.pass_submit)
        out["pass_sync_ms"] = _grouped_median(run.pass_sync)
    return out


def _print_profile(run: _Run, label: str, stream=sys.stderr, top: int = 25) -> None:
    if run.profiler is None:
        return
    buf = io.StringIO()
    stats = pstats.Stats(run.profiler, stream=buf)
    stats.sort_stats("tottime").print_stats(top)
    print(f"--- cProfile {label} ({run.method}), sorted by own time ---", file=stream)
    print(buf.getvalue(), file=stream)


def run_gl(opts: BenchOptions, emit: Callable[[dict], None]) -> list[dict]:
    from engine.gl.backend import GLBackend
    from engine.gl.context import headless_context

    ctx = headless_context()
    renderer = ctx.info.get("GL_RENDERER", "?")
    results = []
    plan: list[Callable[[object], _Run]] = [
        partial(_new_run, method, mirrors, opts, parallax=parallax, shape=shape)
        for mirrors in opts.mirrors
        for parallax in opts.parallax
        for shape in opts.shape
        for method in opts.methods
    ]
    plan += [partial(_new_level_run, path, method, opts) for path in opts.levels
             for method in opts.methods]  # fmt: skip
    runs: list[_Run] = []
    try:
        # Every configuration at once: this machine's speed drifts by 10-20 %
        # over minutes, so t(8) / t(0) measured minutes apart would say little.
        for quality in opts.quality:
            runs += [make(GLBackend(ctx, quality=quality)) for make in plan]
        per_run = opts.warmup + opts.frames + (2 * opts.pass_frames + 1 if opts.passes else 0)
        with Progress(per_run * len(runs), "bench") as bar:
            _interleaved(runs, opts.warmup, lambda r: _gl_frame(r, opts.finish, False), bar)
            for run in runs:
                run.profiler = cProfile.Profile() if opts.profile else None
            _interleaved(runs, opts.frames, lambda r: _gl_frame(r, opts.finish, True), bar)
            if opts.passes:
                _measure_passes(runs, opts.pass_frames, bar)
        for run in runs:
            line = _summary(run, opts, renderer)
            results.append(line)
            emit(line)
            _print_profile(run, run.ident.get("level", f"M={run.ident['mirrors']}"))
    finally:
        for run in runs:
            run.engine.close()
            run.backend.release()
        ctx.release()
    return results


def _cpu_frame(run: _Run, record: bool) -> None:
    _frame(run, record)


def run_cpu(opts: BenchOptions, emit: Callable[[dict], None]) -> list[dict]:
    """The Python-CPU target: null backend, 1000 objects, ``opts.mirrors`` mirrors."""
    from engine.render.null_backend import NullBackend

    results = []
    for mirrors in opts.mirrors:
        extra = CPU_OBJECTS - 73
        runs = [_new_run(m, mirrors, opts, NullBackend(opts.size), extra, parallax=p)
                for p in opts.parallax for m in opts.methods]  # fmt: skip
        try:
            objects = scene_counts(runs[0].engine.resources, runs[0].engine.world)[1]
            _interleaved(runs, opts.warmup, lambda r: _cpu_frame(r, False))
            for run in runs:
                run.profiler = cProfile.Profile() if opts.profile else None
            _interleaved(runs, opts.frames, lambda r: _cpu_frame(r, True))
            for run in runs:
                s = run.samples
                p10, p50, p90 = percentiles(s["ms"])
                stats = run.backend.stats
                line = {
                    "method": run.method,
                    "mirrors": mirrors,
                    "parallax": run.ident["parallax"],
                    "update": opts.update,
                    "moving": opts.moving,
                    "sway": opts.sway,
                    "target": "cpu",
                    "objects": objects,
                    "ms_median": round(p50, 4),
                    "ms_p10": round(p10, 4),
                    "ms_p90": round(p90, 4),
                    # Python before the backend: ECS systems, tables, visibility, planning
                    "cpu_ms_median": round(float(np.median(s["cpu_ms"])), 4),
                    # the null backend recording the passes (test instrumentation)
                    "null_backend_ms_median": round(float(np.median(s["submit_ms"])), 4),
                    "thread_cpu_ms_median": round(float(np.median(s["thread_cpu_ms"])), 4),
                    "target_ms": CPU_TARGET_MS,
                    "scene_passes": stats.scene_passes,
                    "draw_calls": stats.draw_calls,
                    "faces": stats.faces,
                    "views": stats.views,
                    "instances": stats.instances,
                    "renderer": "null",
                    "frames": opts.frames,
                    "warmup": opts.warmup,
                }
                results.append(line)
                emit(line)
                _print_profile(run, f"--cpu M={mirrors}")
        finally:
            for run in runs:
                run.engine.close()
                run.backend.release()
    return results


def run_bench(opts: BenchOptions, emit: Callable[[dict], None] | None = None) -> list[dict]:
    """Run the bench; ``emit`` gets each result line as soon as it is measured."""
    opts.check()

    def default_emit(line: dict) -> None:
        print(json.dumps(line), flush=True)

    emit = emit or default_emit
    if opts.cpu:
        return run_cpu(opts, emit)
    from engine.level.loader import load_level

    for path in opts.levels:  # a bad level is one line, before any GL work
        load_level(path)
    return run_gl(opts, emit)
