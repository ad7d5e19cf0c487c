"""The level check's GPU memory is what the GL backend allocates (issue 14, items 17, 23)."""

from __future__ import annotations

import json
import shutil

import pytest
from PIL import Image

from engine.app import Engine
from engine.errors import LevelError
from engine.gpu_memory import (
    MAX_TEXTURE_LAYERS,
    MIRROR_BUDGET_BYTES,
    cube_pool_bytes,
    mirror_bytes,
)
from engine.level.loader import load_level
from engine.level.schema import mirrors_gpu_bytes
from engine.paths import levels_dir
from engine.render.null_backend import NullBackend
from tests.helpers import write_level

MIXED = [
    {"name": "big", "position": [0, 1.5, -3], "size": [1, 1], "resolution": 128},
    *({"name": f"small {i}", "position": [i - 2.0, 1.5, 3], "rotation": [180, 0, 0],
       "size": [0.5, 0.5], "resolution": 16} for i in range(3)),
    {"name": "rec a", "position": [-3, 1.5, 0], "rotation": [90, 0, 0], "size": [1, 1],
     "reflection": "recursive", "resolution": 32},
    {"name": "rec b", "position": [3, 1.5, 0], "rotation": [-90, 0, 0], "size": [1, 1],
     "reflection": "recursive", "resolution": 64},
    {"name": "flat", "position": [0, 3.5, 0], "rotation": [0, -90, 0], "size": [1, 1],
     "reflection": "planar"},
]  # fmt: skip


def test_the_checks_figure_is_what_the_gl_backend_allocates(tmp_path, gl_context):
    from engine.gl.backend import GLBackend

    room = {"min": [-4, 0, -4], "max": [4, 4, 4]}
    path = write_level(tmp_path, {"room": room, "mirrors": MIXED})
    level = load_level(path).level
    size = (64, 36)
    for quality in ("high", "medium"):  # mip chains at high only
        backend = GLBackend(gl_context, quality=quality)
        engine = Engine(backend, size=size)
        try:
            engine.load(load_level(path))
            engine.step()
            allocated = sum(pool.bytes for pool in backend.pools.values())
            mips = backend.quality.cube_mips
            counted = mirror_bytes(
                ((m.reflection, m.resolution) for m in level.mirrors), mips, size
            )
            assert allocated == counted, quality
            assert {p.size[0] for n, p in backend.pools.items() if p.cube} == {128, 64}
        finally:
            engine.close()
            backend.release()
    assert mirrors_gpu_bytes(level.mirrors) == mirror_bytes(
        ((m.reflection, m.resolution) for m in level.mirrors), True
    )  # the check: mips on, planar at PLANAR_BUDGET_SIZE


def test_one_big_mirror_makes_every_mirror_of_its_pool_big(tmp_path):
    mirrors = [{"position": [0, 1, -2], "size": [1, 1], "resolution": 2048}]
    mirrors += [
        {"position": [0, 1, 2 + i * 0.01], "size": [1, 1], "resolution": 16} for i in range(63)
    ]
    path = write_level(tmp_path, {"mirrors": mirrors})
    with pytest.raises(LevelError) as err:
        load_level(path)  # summed per mirror this was 193 MiB; allocated it is 64 x 2048 px
    (problem,) = err.value.problems
    assert problem.path == "mirrors" and "over the 1024 MiB budget" in problem.message
    assert f"{cube_pool_bytes(2048, 64, True) / 2**20:.0f} MiB" in problem.message


def test_planar_mirrors_are_budgeted(tmp_path):
    planar = {"position": [0, 1, -2], "size": [1, 1], "reflection": "planar"}
    level = load_level(write_level(tmp_path, {"mirrors": [planar]})).level
    assert mirrors_gpu_bytes(level.mirrors) == 1920 * 1080 * 8


def test_the_editor_refuses_an_edit_past_the_budget(tmp_path):
    from game.editor import Editor

    path = tmp_path / "big.json"
    data = json.loads((levels_dir() / "examples" / "one_mirror.json").read_text())
    data["mirrors"][0]["resolution"] = 2048
    path.write_text(json.dumps(data))
    engine = Engine(NullBackend(), size=(32, 18))
    engine.load(load_level(path))
    try:
        editor = Editor(engine)
        said = [editor.place() for _ in range(21)]
        placed = [s for s in said if s.startswith("placed")]
        refused = [s for s in said if s.startswith("refused")]
        assert placed and refused and len(placed) + len(refused) == 21
        assert "GPU memory, over the 1024 MiB budget" in refused[0]
        assert mirrors_gpu_bytes(editor.level().mirrors) <= MIRROR_BUDGET_BYTES
        editor.save()  # what is left saves (it is valid)
        assert len(load_level(path).level.mirrors) == 1 + len(placed)
    finally:
        engine.close()


# -- textures (item 23) ------------------------------------------------------------------
def test_more_textures_than_layers_is_one_problem_before_loading(tmp_path, monkeypatch):
    Image.new("RGB", (4, 4), (200, 10, 10)).save(tmp_path / "t0.png")
    for i in range(1, MAX_TEXTURE_LAYERS + 1):
        shutil.copy(tmp_path / "t0.png", tmp_path / f"t{i}.png")
    entities = [
        {"mesh": "builtin:box", "position": [0, 0, -i * 0.001], "texture": f"t{i}.png"}
        for i in range(MAX_TEXTURE_LAYERS + 1)
    ]
    path = write_level(tmp_path, {"entities": entities})
    loaded: list[str] = []
    monkeypatch.setattr("engine.assets.textures.load_image", lambda p, **k: loaded.append(p))
    with pytest.raises(LevelError) as err:
        load_level(path)
    (problem,) = err.value.problems
    assert problem.path == "entities"
    assert f"{MAX_TEXTURE_LAYERS + 1} distinct textures" in problem.message
    assert f"at most {MAX_TEXTURE_LAYERS}" in problem.message
    assert not loaded  # refused before decoding any


def test_texture_bytes_are_counted_before_decoding(tmp_path):
    Image.new("L", (8192, 8192)).save(tmp_path / "big0.png")  # a small file, 256 MiB decoded
    for i in range(1, 8):
        shutil.copy(tmp_path / "big0.png", tmp_path / f"big{i}.png")
    entities = [
        {"mesh": "builtin:box", "position": [0, 0, -i], "texture": f"big{i}.png"} for i in range(8)
    ]
    with pytest.raises(LevelError) as err:
        load_level(write_level(tmp_path, {"entities": entities}))
    (problem,) = err.value.problems
    assert problem.path == "entities" and "2048 MiB decoded" in problem.message
