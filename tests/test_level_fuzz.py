"""Fuzzing the loader: whatever a level file holds, the only error is a LevelError.

Valid shipped levels are mutated (keys deleted or added, values swapped for
wrong types, NaN, huge numbers, odd strings; the text truncated or corrupted)
and every result must either load or fail with one-line problems naming the file.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import os
import random
import signal
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.assets.models import MAX_MODEL_BYTES
from engine.errors import LevelError
from engine.level import LoadedLevel, load_level, schema
from engine.level.messages import file_keys
from engine.paths import levels_dir

SHIPPED = [levels_dir() / "showcase.json", *sorted((levels_dir() / "examples").glob("*.json"))]
BASES = [json.loads(p.read_text(encoding="utf-8")) for p in SHIPPED]
KEYS = sorted(
    {
        key
        for model in (schema.Level, schema.Room, schema.RoomColors, schema.Sky, schema.Light)
        + (schema.PlayerSpec, schema.EntitySpec, schema.Spin, schema.MirrorSpec, schema.Bump)
        + (schema.AxisBox, schema.OrientedBox)
        for key in file_keys(model)
    }
)
REFS = [
    "builtin:box",
    "builtin:teapot",
    "builtin:",
    "builtin:default",
    "",
    " ",
    "../../../../etc/passwd",
    "/etc/passwd",
    "nothere.obj",
    "files/garbage.obj",
    "files/tri.obj",
    "files/garbage.png",
    "files",
    "files/",
    "a\x00b",
    "x" * 5000,
    "files/tri.OBJ",
    "~/model.obj",
    "C:\\model.obj",
    "\ud800.obj",
    "bad\nline.obj",
    "files/fifo",  # a FIFO: must not block
    "files/fifo.png",
    "files/fifo.obj",
    "files/leak.png",  # a symlink out of the level folder
    "files/leaky_sky",  # a sky folder whose faces link out of it
    "files/postscript.png",  # PostScript named .png: Pillow would run Ghostscript
    "files/fifo_mtl.obj",  # an OBJ whose mtllib is a FIFO
    "files/big_buffer.gltf",  # a glTF naming a buffer over the model limit
    "sphere",  # a builtin's name without builtin:
    "\x1b[31mred.obj",
    "y" * 100_000,
]

numbers = st.one_of(
    st.integers(-(10**30), 10**30),
    st.sampled_from([0, -1, 1, 10**9, 2**63, -(2**63), 10**400, 1e308, -1e308, 5e-324]),
    # float32's edges: what the schema must bound before the renderer sees them
    st.sampled_from([3.5e38, -3.5e38, 1e39, 1e-39, 1e-45, 1e-300, 1e-200, 1e6, 100_000.5]),
    st.floats(allow_nan=True, allow_infinity=True),
)
ODD_TEXT = ["\ud800", "a\udfff", "\x1b[2J\x1b[31m", "k" * 100_000]  # lone surrogates, escapes
scalars = st.one_of(
    st.none(),
    st.booleans(),
    numbers,
    st.text(max_size=12),
    st.sampled_from(KEYS + REFS + ODD_TEXT),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(
            st.one_of(st.sampled_from(KEYS + ODD_TEXT), st.text(max_size=6)), inner, max_size=3
        ),
    ),
    max_leaves=8,
)


def _slots(node: Any) -> list[tuple[Any, Any]]:
    """Every (container, key-or-index) in a document, the root's children included."""
    found: list[tuple[Any, Any]] = []
    stack = [node]
    while stack:
        current = stack.pop()
        items = current.items() if isinstance(current, dict) else enumerate(current)
        for key, value in list(items):
            found.append((current, key))
            if isinstance(value, (dict, list)):
                stack.append(value)
    return found


def _typo(key: str, draw: Any) -> str:
    if len(key) < 2:
        return key + "x"
    i = draw(st.integers(0, len(key) - 2))
    return key[:i] + key[i + 1] + key[i] + key[i + 2 :]


@st.composite
def mutated_levels(draw: Any) -> str:
    """The text of a shipped level with one to four mistakes, maybe truncated or corrupted."""
    doc: Any = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 4))):
        slots = _slots(doc) if isinstance(doc, (dict, list)) else []
        op = draw(st.sampled_from(["delete", "insert", "replace", "replace", "typo", "root"]))
        if op == "root" or not slots:
            if draw(st.integers(0, 9)) == 0:
                doc = draw(values)
            continue
        container, key = draw(st.sampled_from(slots))
        if op == "delete":
            del container[key]
        elif op == "insert":
            if isinstance(container, dict):
                new_key = draw(st.one_of(st.sampled_from(KEYS + ODD_TEXT), st.text(max_size=8)))
                container[new_key] = draw(values)
            else:
                container.insert(key, draw(values))
        elif op == "typo" and isinstance(container, dict):
            container[_typo(str(key), draw)] = container.pop(key)
        else:
            container[key] = draw(values)
    text = json.dumps(doc, allow_nan=True)
    cut = draw(st.integers(0, 19))
    if cut == 0:
        text = text[: draw(st.integers(1, max(1, len(text) - 1)))]
    elif cut == 1 and text:
        i = draw(st.integers(0, len(text) - 1))
        text = (
            text[:i]
            + draw(st.sampled_from(list('{}[],:"\\\x00\ufffd') + ["NaN", "-"]))
            + text[i + 1 :]
        )
    return text


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("fuzz")
    files = root / "files"
    files.mkdir()
    (files / "garbage.obj").write_bytes(b"\x00\xffnot a model\n" * 20)
    (files / "garbage.png").write_bytes(b"not a png")
    (files / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    os.mkfifo(files / "fifo")
    for name in ("fifo.png", "fifo.obj"):
        os.symlink(files / "fifo", files / name)
    (root / "outside.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    os.symlink(root / "outside.png", files / "leak.png")
    (files / "leaky_sky").mkdir()
    for face in ("px", "nx", "py", "ny", "pz", "nz"):
        os.symlink(root / "outside.png", files / "leaky_sky" / f"{face}.png")
    (files / "postscript.png").write_bytes(b"%!PS-Adobe-3.0 EPSF-3.0\n%%BoundingBox: 0 0 8 8\n")
    (files / "fifo_mtl.obj").write_text("mtllib fifo\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with open(files / "big.bin", "wb") as f:
        f.truncate(MAX_MODEL_BYTES + 1)  # sparse
    (files / "big_buffer.gltf").write_text(
        json.dumps({"asset": {"version": "2.0"}, "buffers": [{"uri": "big.bin", "byteLength": 9}]})
    )
    return root


def _numbers(value: Any) -> list[float]:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return []
    if isinstance(value, (int, float)):
        return [value]
    items = value.values() if isinstance(value, dict) else value
    return [x for v in items for x in _numbers(v)]


def assert_within_limits(loaded: LoadedLevel, path: Path) -> None:
    """What was accepted keeps every limit engine/level/schema.py documents."""
    lv = loaded.level
    assert path.stat().st_size <= schema.MAX_FILE_BYTES
    for x in _numbers(lv.model_dump()):
        assert math.isfinite(x) and abs(x) <= schema.MAX_MAGNITUDE, x
    assert len(lv.mirrors) <= schema.MAX_MIRRORS and len(lv.entities) <= schema.MAX_ENTITIES
    assert len(lv.lights) <= schema.MAX_LIGHTS
    assert schema.mirrors_gpu_bytes(lv.mirrors) <= schema.CUBEMAP_BUDGET_BYTES
    assert schema.MIN_CAPTURE_BUDGET_MS <= lv.capture_budget_ms <= schema.MAX_CAPTURE_BUDGET_MS
    assert 0 < lv.player.speed <= schema.MAX_SPEED and abs(lv.player.pitch) <= 89
    positive = [lv.player.eye_height, lv.player.radius]
    colours = [lv.ambient]
    boxes = [(lv.room.min, lv.room.max)] if lv.room else []
    if lv.room:
        colours += _numbers(lv.room.colors.model_dump())
    for light in lv.lights:
        positive.append(light.range)
        colours += light.color
    for e in lv.entities:
        positive += [*e.scale, e.texture_repeat, e.shininess]
        colours += [*e.color, e.specular]
    for m in lv.mirrors:
        assert schema.MIN_CUBE_RESOLUTION <= m.resolution <= schema.MAX_CUBE_RESOLUTION
        positive += [*m.size, *m.scale]
        colours += [*m.tint, m.reflectance]
        if m.bump is not None:
            assert 0 <= m.bump.amplitude <= 0.5
        if isinstance(m.parallax, schema.AxisBox):
            boxes.append((m.parallax.min, m.parallax.max))
        elif isinstance(m.parallax, schema.OrientedBox):
            positive += m.parallax.size
    assert all(x >= schema.MIN_POSITIVE for x in positive), positive
    assert all(0 <= x <= 1 for x in colours), colours
    for lo, hi in boxes:
        assert all(h - low >= schema.MIN_POSITIVE for low, h in zip(lo, hi)), (lo, hi)


def _blocked(signum: int, frame: Any) -> None:
    raise TimeoutError("the loader blocked (a FIFO?)")


def _check(path: Path, check_files: bool) -> None:
    old = signal.signal(signal.SIGALRM, _blocked)
    signal.alarm(30)
    try:
        loaded = load_level(path, check_files=check_files)
    except LevelError as exc:
        assert exc.problems
        for problem in exc.problems:
            line = str(problem)
            assert problem.file == str(path)
            assert problem.message
            assert line.isprintable(), line  # no newline, escape code or lone surrogate
            line.encode("utf-8")
            assert len(line) < 1000, line[:200]  # long values are cut
    else:
        assert isinstance(loaded, LoadedLevel)
        assert_within_limits(loaded, path)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@settings(
    max_examples=1000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(text=mutated_levels())
def test_malformed_levels_only_raise_level_error(workdir: Path, text: str) -> None:
    path = workdir / "fuzz.json"
    path.write_text(text, encoding="utf-8")
    _check(path, check_files=False)


def _refs_changed(doc: dict[str, Any], draw: Any) -> dict[str, Any]:
    doc = copy.deepcopy(doc)
    ref = st.one_of(st.sampled_from(REFS), st.text(max_size=10))
    for entity in doc.get("entities", []):
        if draw(st.booleans()):
            entity["mesh"] = draw(ref)
        if draw(st.integers(0, 3)) == 0:
            entity["texture"] = draw(ref)
    if draw(st.booleans()):
        doc.setdefault("player", {})["model"] = draw(ref)
    if draw(st.booleans()):
        doc["sky"] = {"cubemap": draw(ref)}
    return doc


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_bad_asset_references_only_raise_level_error(workdir: Path, data: st.DataObject) -> None:
    doc = _refs_changed(data.draw(st.sampled_from(BASES)), data.draw)
    path = workdir / "refs.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    _check(path, check_files=True)


@settings(max_examples=100, deadline=None)
@given(blob=st.binary(max_size=200))
def test_binary_garbage_only_raises_level_error(workdir: Path, blob: bytes) -> None:
    path = workdir / "blob.json"
    path.write_bytes(blob)
    _check(path, check_files=False)


# Numbers at and just past the documented limits, put where numbers are: the
# level stays well-typed, so whether it is accepted depends on the limits alone,
# and what is accepted must keep them (a dropped bound lets 100000.5 through).
_M, _P = schema.MAX_MAGNITUDE, schema.MIN_POSITIVE
EDGES = [_M, -_M, _M * 1.000001, -_M * 1.000001, _P, _P * 0.99, 0.0, -0.0, 1.0, 1.0001,
         -0.0001, 89.0, 89.001, schema.MAX_SPEED, schema.MAX_SPEED + 0.01,
         schema.MIN_CAPTURE_BUDGET_MS * 0.99, schema.MAX_CAPTURE_BUDGET_MS * 1.001, 0.5, 0.5001,
         schema.MIN_CUBE_RESOLUTION - 1, schema.MIN_CUBE_RESOLUTION, schema.MAX_CUBE_RESOLUTION,
         schema.MAX_CUBE_RESOLUTION + 1, 3.5e38, 1e-39]  # fmt: skip


def _numeric_slots(node: Any, name: str = "") -> list[tuple[str, Any, Any]]:
    """(name, container, key) of every number; a list's items take the list's name."""
    found = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        here = key if isinstance(node, dict) else name
        if type(value) in (int, float):
            found.append((here, node, key))
        elif isinstance(value, (dict, list)):
            found += _numeric_slots(value, here)
    return found


def _with_defaults(doc: dict[str, Any]) -> dict[str, Any]:
    """A level with the limited keys it leaves at their defaults written out."""
    doc = copy.deepcopy(doc)
    doc.setdefault("capture_budget_ms", schema.DEFAULT_CAPTURE_BUDGET_MS)
    player = doc.setdefault("player", {})
    player.setdefault("speed", 3.0)
    player.setdefault("pitch", 0.0)
    return doc


def test_numbers_at_the_limits_are_accepted_only_within_them(workdir: Path) -> None:
    # Every (key name, edge value) pair, in one slot of that name of every shipped
    # level that has one (picked at random, seeded).
    rng = random.Random(15)
    path = workdir / "edge.json"
    tried = 0
    for base in map(_with_defaults, BASES):
        names = sorted({n for n, _, _ in _numeric_slots(base)})
        for name, edge in itertools.product(names, EDGES):
            doc = copy.deepcopy(base)
            _, container, key = rng.choice([s for s in _numeric_slots(doc) if s[0] == name])
            container[key] = edge
            path.write_text(json.dumps(doc), encoding="utf-8")
            _check(path, check_files=False)
            tried += 1
        for extra in (0, 1):  # as many lights as allowed, and one more
            if base.get("lights"):
                doc = {**base, "lights": (base["lights"] * 17)[: schema.MAX_LIGHTS + extra]}
                path.write_text(json.dumps(doc), encoding="utf-8")
                _check(path, check_files=False)
    assert tried > 1000
