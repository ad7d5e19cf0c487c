"""Level format v1: shipped levels load, each kind of mistake gets its message, saving is safe."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from engine.errors import FunhouseError, LevelError, Problem
from engine.gpu_memory import cube_pool_bytes
from engine.level import Level, LoadedLevel, check_assets, load_level, save_level
from engine.level.jsonschema import SCHEMA_ID, level_json_schema
from engine.level.schema import (
    CUBEMAP_BUDGET_BYTES,
    MAX_CUBE_RESOLUTION,
    MAX_ENTITIES,
    MAX_FILE_BYTES,
    MAX_MIRRORS,
    EntitySpec,
    MirrorSpec,
    RoomColors,
    mirrors_gpu_bytes,
)
from engine.paths import levels_dir
from engine.shapes import sagitta

LEVELS = levels_dir()
SHIPPED = sorted(
    p
    for p in [*LEVELS.glob("*.json"), *LEVELS.glob("examples/*.json")]
    if p.name != "level.schema.json"
)
ROOM = {"min": [-4, 0, -4], "max": [4, 3, 4]}


def mirror(**extra: Any) -> dict[str, Any]:
    return {"position": [0, 1.5, -3.9], "size": [2, 2], **extra}


def write(tmp_path: Path, data: Any, name: str = "level.json") -> Path:
    path = tmp_path / name
    text = data if isinstance(data, str) else json.dumps(data)
    path.write_text(text, encoding="utf-8")
    return path


def problems(path: Path, check_files: bool = True) -> list[Problem]:
    with pytest.raises(LevelError) as info:
        load_level(path, check_files=check_files)
    found = info.value.problems
    assert found, "a LevelError must carry problems"
    assert str(info.value) == "\n".join(str(p) for p in found)
    assert all(p.file == str(path) for p in found)
    return found


def only(path: Path, check_files: bool = True) -> Problem:
    found = problems(path, check_files)
    assert len(found) == 1, [str(p) for p in found]
    return found[0]


# --- shipped levels ------------------------------------------------------------------


def test_levels_are_shipped() -> None:
    names = {p.relative_to(LEVELS).as_posix() for p in SHIPPED}
    assert {
        "showcase.json",
        "examples/empty_room.json",
        "examples/courtyard.json",
        "examples/one_mirror.json",
        "examples/recursive_pair.json",
        "examples/funhouse_bump.json",
        "examples/open_ground.json",
    } <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_level_loads_with_files(path: Path) -> None:
    loaded = load_level(path)
    assert isinstance(loaded, LoadedLevel)
    assert loaded.base_dir == path.resolve().parent
    assert loaded.level.schema_ref is not None
    assert loaded.level.schema_ref.endswith("level.schema.json")
    assert check_assets(loaded) == []


def test_showcase_shows_every_mirror_kind() -> None:
    level = load_level(LEVELS / "showcase.json").level
    assert level.room is not None and level.room.ceiling
    assert level.room.min == (-6, 0, -6) and level.room.max == (6, 4, 6)
    assert level.room.colors == RoomColors()  # the contract's colours are the defaults
    assert level.sky is not None and level.sky.cubemap == "builtin:default"
    assert level.ambient == 0.35
    assert {light.kind for light in level.lights} == {"directional", "point"}
    assert level.player.position == (0, 0, 4)
    assert {m.reflection for m in level.mirrors} == {"static", "dynamic", "recursive", "planar"}
    assert any(m.bump is not None and m.reflection == "dynamic" for m in level.mirrors)
    # the facing pair, corrected against the room (depth: its box refined by the captures' depths)
    corrected = [
        m.reflection == "recursive" and m.parallax in ("room", "depth") for m in level.mirrors
    ]
    assert sum(corrected) == 2
    meshes = {e.mesh for e in level.entities}
    assert {"builtin:box", "builtin:sphere", "builtin:cylinder", "builtin:capsule"} <= meshes
    assert any(e.spin is not None for e in level.entities)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_wall_mirrors_face_into_the_room(path: Path) -> None:
    """A mirror near a wall sits 0.05-0.1 m in front of it with its front toward the room."""
    level = load_level(path, check_files=False).level
    if level.room is None:
        return
    lo, hi = level.room.min, level.room.max
    facing = {(0, "min"): 90, (0, "max"): -90, (2, "min"): 0, (2, "max"): 180}
    for m in level.mirrors:
        for (axis, side), yaw in facing.items():
            wall = lo[axis] if side == "min" else hi[axis]
            # (a convex mirror's edges lie behind its centre: the gap is theirs)
            half = (m.size[0] / 2, m.size[1] / 2)
            bulge = sagitta(m.shape, max(m.curvature, 0.0), m.axis, half)
            gap = abs(m.position[axis] - wall) - bulge
            if gap < 0.5:
                assert 0.05 <= gap <= 0.1 + 1e-9, (m.name, gap)
                assert m.rotation[0] % 360 == yaw % 360, m.name


def test_defaults_and_normalised_types() -> None:
    level = Level.model_validate({"format": 1, "entities": [{"mesh": "builtin:box", "scale": 2}]})
    entity = level.entities[0]
    assert entity.scale == (2.0, 2.0, 2.0)
    assert all(isinstance(v, float) for v in entity.scale)
    assert entity.color == (0.8, 0.8, 0.8) and entity.specular == 0.2 and entity.shininess == 32
    assert (
        level.name == "Untitled" and level.ambient == 0.3 and level.player.model == "builtin:player"
    )
    m = MirrorSpec.model_validate(mirror())
    assert (m.reflection, m.resolution, m.parallax, m.update, m.reflectance) == (
        "dynamic",
        256,
        "none",
        "always",
        0.9,
    )
    assert RoomColors(minus_x=(1, 0, 0)).minus_x == (1, 0, 0)  # code may use field names


def test_files_must_use_aliases(tmp_path: Path) -> None:
    data = {"format": 1, "room": {**ROOM, "colors": {"minus_x": [1, 0, 0]}}}
    p = only(write(tmp_path, data), check_files=False)
    assert p.path == "room.colors.minus_x"
    assert "unknown key" in p.message


# --- one test per kind of mistake --------------------------------------------------


def test_not_found(tmp_path: Path) -> None:
    path = tmp_path / "nothere.json"
    p = only(path)
    assert str(p).startswith(f"{path}: cannot read: ")
    assert "No such file" in p.message


def test_directory_is_not_readable(tmp_path: Path) -> None:
    p = only(tmp_path)
    assert p.message.startswith("cannot read: ")


def test_not_json(tmp_path: Path) -> None:
    path = write(tmp_path, '{\n  "format": 1,\n  "name": "x"\n    "room": {}\n}\n')
    p = only(path)
    assert str(p) == f"{path}: line 4 column 5: invalid JSON: Expecting ',' delimiter"


def test_truncated_json(tmp_path: Path) -> None:
    p = only(write(tmp_path, '{"format": 1, "name": "x'))
    assert p.path.startswith("line 1 column ")
    assert p.message.startswith("invalid JSON: ")


def test_empty_file(tmp_path: Path) -> None:
    assert only(write(tmp_path, "  \n")).message == "empty file (expected a JSON object)"


def test_not_an_object(tmp_path: Path) -> None:
    p = only(write(tmp_path, "[1, 2, 3]"))
    assert (p.path, p.message) == ("", "expected a JSON object at the top, got a list")
    assert only(write(tmp_path, '"level"')).message.endswith("got a string")


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.json"
    path.write_bytes('{"format": 1,\n "name": "café"}'.encode("latin-1"))
    p = only(path)
    assert (p.path, p.message) == ("line 2 column 14", "not UTF-8 text (byte 0xe9)")


def test_utf8_bom_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + b'{"format": 1, "name": "caf\xc3\xa9"}')
    assert load_level(path).level.name == "café"


def test_deep_nesting(tmp_path: Path) -> None:
    p = only(write(tmp_path, '{"format": 1, "x": ' + "[" * 100_000 + "]" * 100_000 + "}"))
    assert "nested too deeply" in p.message


def test_huge_integer_literal(tmp_path: Path) -> None:
    p = only(write(tmp_path, '{"format": 1, "ambient": ' + "9" * 5000 + "}"))
    assert p.message.startswith("invalid JSON: ")


def test_wrong_type(tmp_path: Path) -> None:
    p = only(write(tmp_path, {"format": 1, "mirrors": [mirror(size="big")]}))
    assert str(p).endswith('mirrors[0].size: expected 2 numbers, got "big"')


def test_wrong_types_are_described(tmp_path: Path) -> None:
    data = {
        "format": 1,
        "name": 5,
        "room": [1],
        "ambient": "0.3",
        "entities": [{"mesh": "builtin:box", "collide": 1, "scale": [1, 2]}],
        "mirrors": [mirror(resolution=256.5, reflection=True)],
    }
    found = {p.path: p.message for p in problems(write(tmp_path, data), check_files=False)}
    assert found == {
        "name": "expected a string, got 5",
        "room": "expected an object, got [1]",
        "ambient": 'expected a number, got "0.3"',
        "entities[0].collide": "expected true or false, got 1",
        "entities[0].scale": "expected a number or 3 numbers, got [1, 2]",
        "mirrors[0].resolution": "expected an integer, got 256.5",
        "mirrors[0].reflection": (
            "must be one of 'static', 'dynamic', 'recursive', 'planar', got true"
        ),
    }


def test_missing_key(tmp_path: Path) -> None:
    found = problems(write(tmp_path, {"format": 1, "mirrors": [{"size": [1, 1]}]}))
    assert [(p.path, p.message) for p in found] == [
        ("mirrors[0].position", "required key is missing")
    ]
    p = only(write(tmp_path, {"name": "no format"}))
    assert (p.path, p.message) == ("format", "required key is missing")


def test_unknown_key_with_suggestion(tmp_path: Path) -> None:
    data = {
        "format": 1,
        "entities": [{"mesh": "builtin:box"}, {"mesh": "builtin:box", "colour": [1, 0, 0]}],
    }
    p = only(write(tmp_path, data))
    assert str(p).endswith("entities[1].colour: unknown key (did you mean 'color'?)")


def test_unknown_key_without_close_match_lists_keys(tmp_path: Path) -> None:
    p = only(write(tmp_path, {"format": 1, "sky": {"cubemap": "builtin:default", "zzz": 1}}))
    assert (p.path, p.message) == ("sky.zzz", "unknown key (expected one of: cubemap)")


def test_duplicate_key(tmp_path: Path) -> None:
    p = only(
        write(tmp_path, '{"format": 1, "room": {"min": [0,0,0], "max": [1,1,1], "max": [2,2,2]}}')
    )
    assert (p.path, p.message) == ("room.max", "duplicate key 'max' (each key may appear once)")


def test_nan(tmp_path: Path) -> None:
    path = write(tmp_path, '{"format": 1, "ambient": NaN, "player": {"position": [0, NaN, 0]}}')
    found = [str(p) for p in problems(path)]
    assert found == [
        f"{path}: ambient: must be a finite number, got NaN",
        f"{path}: player.position[1]: must be a finite number, got NaN",
    ]


def test_infinity(tmp_path: Path) -> None:
    text = '{"format": 1, "mirrors": [{"position": [Infinity, 0, 0], "size": [1, -Infinity]}]}'
    found = {p.path: p.message for p in problems(write(tmp_path, text))}
    assert found == {
        "mirrors[0].position[0]": "must be a finite number, got Infinity",
        "mirrors[0].size[1]": "must be a finite number, got -Infinity",
    }


def test_overflowing_number(tmp_path: Path) -> None:
    p = only(write(tmp_path, '{"format": 1, "player": {"yaw": 1e400}}'))
    assert (p.path, p.message) == ("player.yaw", "must be a finite number, got Infinity")
    p = only(write(tmp_path, '{"format": 1, "player": {"yaw": 1' + "0" * 400 + "}}"))
    assert p.path == "player.yaw" and "finite" in p.message


def test_zero_and_negative_size(tmp_path: Path) -> None:
    data = {
        "format": 1,
        "entities": [
            {"mesh": "builtin:box", "scale": 0},
            {"mesh": "builtin:box", "scale": [1, -2, 1]},
        ],
        "mirrors": [mirror(size=[0, 2])],
    }
    found = {p.path: p.message for p in problems(write(tmp_path, data))}
    assert found == {
        "entities[0].scale": "must be >= 0.0001, got 0",
        "entities[1].scale[1]": "must be >= 0.0001, got -2",
        "mirrors[0].size[0]": "must be >= 0.0001, got 0",
    }


def test_inverted_box(tmp_path: Path) -> None:
    data = {"format": 1, "room": {"min": [0, 0, 0], "max": [1, 0, 1]}}
    p = only(write(tmp_path, data))
    assert str(p).endswith("room.max: must be greater than min on every axis (by >= 0.0001)")
    box = {"min": [0, 0, 0], "max": [1, 1, -1]}
    p = only(write(tmp_path, {"format": 1, "mirrors": [mirror(parallax=box)]}))
    assert (p.path, p.message) == (
        "mirrors[0].parallax.max",
        "must be greater than min on every axis (by >= 0.0001)",
    )


def test_bad_parallax(tmp_path: Path) -> None:
    data = {
        "format": 1,
        "room": ROOM,
        "mirrors": [mirror(parallax="rom"), mirror(parallax={"x": 1})],
    }
    found = [(p.path, p.message) for p in problems(write(tmp_path, data))]
    expected = "must be 'none', 'room', 'depth', {min,max} or {center,size,rotation}"
    assert found == [
        ("mirrors[0].parallax", f"{expected}, got \"rom\" (did you mean 'room'?)"),
        ("mirrors[1].parallax", f"{expected}, got an object"),
    ]


def test_oriented_box_parallax(tmp_path: Path) -> None:
    box = {"center": [0, 1.5, 0], "size": [8, 3, 8], "rotation": [45, 0, 0]}
    level = load_level(write(tmp_path, {"format": 1, "mirrors": [mirror(parallax=box)]})).level
    assert level.mirrors[0].parallax.size == (8, 3, 8)  # type: ignore[union-attr]


def test_huge_resolution(tmp_path: Path) -> None:
    p = only(write(tmp_path, {"format": 1, "mirrors": [mirror(resolution=10**9)]}))
    assert (p.path, p.message) == (
        "mirrors[0].resolution",
        f"must be <= {MAX_CUBE_RESOLUTION}, got 1000000000",
    )


def test_too_many_mirrors(tmp_path: Path) -> None:
    data = {"format": 1, "mirrors": [mirror(reflection="static") for _ in range(MAX_MIRRORS + 1)]}
    p = only(write(tmp_path, data))
    assert (p.path, p.message) == ("mirrors", f"at most 64 mirrors allowed, got {MAX_MIRRORS + 1}")
    data["mirrors"] = data["mirrors"][:MAX_MIRRORS]
    assert len(load_level(write(tmp_path, data)).level.mirrors) == MAX_MIRRORS


def test_too_many_entities_is_refused_before_items_are_checked(tmp_path: Path) -> None:
    data = {"format": 1, "entities": [{"bad": 1}] * (MAX_ENTITIES + 1)}
    p = only(write(tmp_path, data))
    assert (p.path, p.message) == (
        "entities",
        f"at most 10000 entities allowed, got {MAX_ENTITIES + 1}",
    )


def test_file_too_large(tmp_path: Path) -> None:
    path = tmp_path / "huge.json"
    with open(path, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: costs no disk
    p = only(path)
    assert p.path == ""
    assert p.message.startswith("file too large (16.0 MiB; a level may be at most 16 MiB)")


def test_many_problems_are_all_reported(tmp_path: Path) -> None:
    data = {"format": 1, "entities": [{"mesh": "builtin:box", "colour": [1, 1, 1]}] * 150}
    found = problems(write(tmp_path, data), check_files=False)
    assert len(found) == 150
    data = {"format": 1, "entities": [{"mesh": "builtin:box", "colour": [1, 1, 1]}] * 500}
    found = problems(write(tmp_path, data), check_files=False)
    assert len(found) == 201 and found[-1].message == "... and 300 more problems"


def test_missing_model(tmp_path: Path) -> None:
    data = {"format": 1, "entities": [{"mesh": "builtin:box"}] * 3 + [{"mesh": "models/gone.obj"}]}
    p = only(write(tmp_path, data))
    assert p.path == "entities[3].mesh"
    assert p.message.startswith("models/gone.obj: mesh file not found")
    load_level(write(tmp_path, data), check_files=False)  # the schema alone is fine


def test_missing_texture(tmp_path: Path) -> None:
    data = {"format": 1, "room": {**ROOM, "texture": "tex/wall.png"}}
    p = only(write(tmp_path, data))
    assert (p.path, p.message.split(" (")[0]) == (
        "room.texture",
        "tex/wall.png: texture file not found",
    )


def test_unknown_builtin(tmp_path: Path) -> None:
    data = {
        "format": 1,
        "entities": [{"mesh": "builtin:teapot"}],
        "sky": {"cubemap": "builtin:mars"},
    }
    found = {p.path: p.message for p in problems(write(tmp_path, data))}
    assert found["entities[0].mesh"].startswith("unknown builtin mesh 'builtin:teapot'")
    assert found["sky.cubemap"].startswith("unknown builtin sky 'builtin:mars'")


def test_garbage_model_file(tmp_path: Path) -> None:
    (tmp_path / "junk.obj").write_text("hello\nthis is not a model\n")
    (tmp_path / "junk.glb").write_bytes(os.urandom(1000))
    data = {
        "format": 1,
        "entities": [{"mesh": "junk.obj"}, {"mesh": "junk.glb"}, {"mesh": "junk.obj"}],
    }
    found = problems(write(tmp_path, data))
    assert [p.path for p in found] == ["entities[0].mesh", "entities[1].mesh", "entities[2].mesh"]
    assert found[0].message.startswith("junk.obj: ")
    assert found[1].message.startswith("junk.glb: ")
    assert found[2].message == found[0].message  # loaded once, reported at each use


def test_garbage_texture_file(tmp_path: Path) -> None:
    (tmp_path / "fake.png").write_text("not an image")
    data = {"format": 1, "entities": [{"mesh": "builtin:box", "texture": "fake.png"}]}
    p = only(write(tmp_path, data))
    assert p.path == "entities[0].texture"
    assert p.message.startswith("fake.png: cannot read image")


def test_path_traversal(tmp_path: Path) -> None:
    level_dir = tmp_path / "levels"
    level_dir.mkdir()
    (tmp_path / "secret.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    data = {
        "format": 1,
        "entities": [{"mesh": "../secret.obj"}, {"mesh": "builtin:box", "texture": "/etc/passwd"}],
    }
    found = problems(write(level_dir, data))
    assert [p.path for p in found] == ["entities[0].mesh", "entities[1].texture"]
    assert all("leaves the level folder" in p.message for p in found)


def test_model_inside_level_folder_loads(tmp_path: Path) -> None:
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    data = {"format": 1, "entities": [{"mesh": "models/tri.obj"}]}
    assert load_level(write(tmp_path, data)).level.entities[0].mesh == "models/tri.obj"


def test_parallax_room_without_room(tmp_path: Path) -> None:
    data = {"format": 1, "mirrors": [mirror(), mirror(parallax="room"), mirror(parallax="room")]}
    found = [(p.path, p.message) for p in problems(write(tmp_path, data))]
    message = "'room' needs a room, and this level has none"
    assert found == [("mirrors[1].parallax", message), ("mirrors[2].parallax", message)]


def test_cubemap_budget(tmp_path: Path) -> None:
    per = cube_pool_bytes(2048, 1, mips=True)  # a pool of one 2048 px mirror, mips and all
    assert mirrors_gpu_bytes([MirrorSpec.model_validate(mirror(resolution=2048))]) == per
    recursive = MirrorSpec.model_validate(mirror(resolution=2048, reflection="recursive"))
    assert mirrors_gpu_bytes([recursive]) == 2 * per  # front and back
    assert mirrors_gpu_bytes([MirrorSpec.model_validate(mirror(reflection="static"))]) == 0
    n = CUBEMAP_BUDGET_BYTES // per + 1
    data = {"format": 1, "mirrors": [mirror(resolution=2048) for _ in range(n)]}
    p = only(write(tmp_path, data))
    assert p.path == "mirrors"
    total = cube_pool_bytes(2048, n, mips=True)
    assert p.message.startswith(
        f"the mirrors need {total / 2**20:.0f} MiB of GPU memory, over the 1024 MiB"
    )
    data = {"format": 1, "mirrors": [mirror(resolution=2048, reflection="static")] * MAX_MIRRORS}
    load_level(write(tmp_path, data))  # static mirrors need no cubemap of their own


def test_light_needs_its_vector(tmp_path: Path) -> None:
    lights = [
        {"kind": "directional"},
        {"kind": "point"},
        {"kind": "directional", "direction": [0, 0, 0]},
    ]
    found = [
        (p.path, p.message) for p in problems(write(tmp_path, {"format": 1, "lights": lights}))
    ]
    assert found == [
        ("lights[0].direction", "required for a directional light"),
        ("lights[1].position", "required for a point light"),
        ("lights[2].direction", "must not be zero"),
    ]


def test_unsupported_format(tmp_path: Path) -> None:
    for value, shown in ((2, "2"), (True, "true"), (1.0, "1.0"), ("1", '"1"')):
        p = only(write(tmp_path, {"format": value}))
        assert (p.path, p.message) == (
            "format",
            f"unsupported format {shown} (this engine reads format 1)",
        )


def test_unexpected_errors_are_wrapped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import engine.assets.models as models

    def broken(path: Any, roots: Any = None) -> None:
        raise ZeroDivisionError("loader bug")

    monkeypatch.setattr(models, "load_model", broken)
    (tmp_path / "a.obj").write_text("v 0 0 0\n")
    p = only(write(tmp_path, {"format": 1, "entities": [{"mesh": "a.obj"}]}))
    assert p.path == "entities[0].mesh"
    assert "ZeroDivisionError: loader bug" in p.message


def test_every_error_lists_all_problems_at_once(tmp_path: Path) -> None:
    data = {
        "format": 1,
        "ambient": 2,
        "player": {"eye_height": 0},
        "entities": [{"mesh": "models/missing.obj", "specular": -1}],
    }
    found = [p.path for p in problems(write(tmp_path, data))]
    assert found == ["ambient", "player.eye_height", "entities[0].specular"]  # schema first
    data = {
        "format": 1,
        "entities": [{"mesh": "a.obj"}, {"mesh": "builtin:nope"}],
        "sky": {"cubemap": "s"},
    }
    assert [p.path for p in problems(write(tmp_path, data))] == [
        "sky.cubemap",
        "entities[0].mesh",
        "entities[1].mesh",
    ]


# --- saving and the schema ---------------------------------------------------------


def test_round_trip(tmp_path: Path) -> None:
    original = load_level(LEVELS / "showcase.json")
    target = tmp_path / "copy.json"
    save_level(original.level, target)
    again = load_level(target, check_files=False)
    assert again.level == original.level
    text = target.read_text(encoding="utf-8")
    assert text.startswith('{\n  "$schema": "level.schema.json",\n  "format": 1,')
    assert '"player"' in text and '"reflectance"' in text  # every key the file had


def test_round_trip_keeps_files_small(tmp_path: Path) -> None:
    path = write(tmp_path, {"format": 1, "entities": [{"mesh": "builtin:box"}]})
    save_level(load_level(path).level, path)
    assert json.loads(path.read_text()) == {"format": 1, "entities": [{"mesh": "builtin:box"}]}


def test_save_keeps_a_backup(tmp_path: Path) -> None:
    path = write(tmp_path, {"format": 1, "name": "first"})
    old = path.read_text()
    level = load_level(path).level
    level.name = "second"
    save_level(level, path)
    assert (tmp_path / "level.json.bak").read_text() == old
    assert load_level(path).level.name == "second"
    level.name = "third"
    save_level(level, path)
    assert load_level(tmp_path / "level.json.bak").level.name == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["level.json", "level.json.bak"]


def test_save_new_file_has_no_backup(tmp_path: Path) -> None:
    save_level(Level(format=1), tmp_path / "new.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.json"]


def test_save_failure_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(FunhouseError) as info:
        save_level(Level(format=1), tmp_path / "no" / "such" / "dir.json")
    assert "cannot save" in str(info.value) and "\n" not in str(info.value)


def test_saved_entities_from_code(tmp_path: Path) -> None:
    level = Level(format=1, entities=[EntitySpec(mesh="builtin:sphere", scale=(1, 2, 3))])
    save_level(level, tmp_path / "code.json")
    assert load_level(tmp_path / "code.json").level == level


def test_json_schema() -> None:
    schema = level_json_schema()
    assert schema["$id"] == SCHEMA_ID
    assert schema["title"] == "Funhouse level (format 1)"
    assert schema["additionalProperties"] is False
    assert "$schema" in schema["properties"]
    colors = schema["$defs"]["RoomColors"]["properties"]
    assert {"-x", "+x", "-z", "+z", "floor", "ceiling"} == set(colors)


def test_shipped_schema_file_is_up_to_date() -> None:
    shipped = json.loads((LEVELS / "level.schema.json").read_text(encoding="utf-8"))
    assert shipped == level_json_schema(), (
        'regenerate: python -c "from engine.level.jsonschema import main; main()"'
    )


def test_file_is_named_as_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path, {"format": 1, "entities": [{"mesh": "gone.obj"}]})
    with pytest.raises(LevelError) as info:
        load_level("./level.json")
    assert str(info.value).startswith("./level.json: entities[0].mesh: gone.obj: ")


def test_nul_in_file_name() -> None:
    with pytest.raises(LevelError) as info:
        load_level("bad\x00name.json")
    assert "cannot read" in str(info.value)


def test_a_fifo_level_is_refused_without_blocking(tmp_path: Path) -> None:
    import signal

    def stop(signum: int, frame: Any) -> None:
        raise TimeoutError("blocked on a FIFO")

    fifo = tmp_path / "level.json"
    os.mkfifo(fifo)
    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(20)
    try:
        p = only(fifo)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert p.message == "cannot read: not a regular file (a FIFO)"


def test_an_empty_path_says_so() -> None:
    with pytest.raises(LevelError) as info:
        load_level("")
    assert str(info.value) == "'': empty path (expected a level file name)"


def test_a_builtin_name_without_its_prefix_is_suggested(tmp_path: Path) -> None:
    p = only(write(tmp_path, {"format": 1, "entities": [{"mesh": "sphere"}]}))
    assert p.message.endswith("did you mean 'builtin:sphere'?")
    p = only(write(tmp_path, {"format": 1, "room": {"min": [0, 0, 0], "max": [1, 1, 1],
                                                    "texture": "grid"}}))  # fmt: skip
    assert p.path == "room.texture" and p.message.endswith("did you mean 'builtin:grid'?")


def test_long_and_odd_values_are_cut_and_escaped(tmp_path: Path) -> None:
    path = tmp_path / "level.json"
    path.write_text(json.dumps({"format": 1, "k" * 10_000_000: 1}), encoding="utf-8")
    p = only(path)
    assert len(str(p)) < len(str(path)) + 300  # the key cut short, then the keys it may be
    assert p.path.startswith('["kkkk') and p.path.endswith("...]")
    data = {"format": 1, "entities": [{"mesh": "\x1b[2Jx.obj"}]}
    p = only(write(tmp_path, data))
    assert "\x1b" not in str(p) and p.message.startswith("\\x1b[2Jx.obj: mesh file not found")


def test_file_names_that_are_not_utf8_print(tmp_path: Path) -> None:
    name = os.fsdecode(b"caf\xe9\x1b.json")  # a lone surrogate in Python's view
    path = tmp_path / name
    path.write_text("{", encoding="utf-8")
    with pytest.raises(LevelError) as info:
        load_level(path)
    line = str(info.value.problems[0])
    line.encode("utf-8")  # printable
    assert "caf\\udce9\\x1b.json: line 1" in line


def test_levels_doc_states_the_number_bounds() -> None:
    from engine.level.schema import MAX_MAGNITUDE, MAX_SPEED, MIN_POSITIVE

    doc = " ".join((levels_dir().parent / "docs" / "levels.md").read_text().split())
    assert f"at most {MAX_MAGNITUDE:.0f} in magnitude" in doc
    assert f"at least {MIN_POSITIVE}" in doc
    assert f"`player.speed` is at most {MAX_SPEED:.0f} m/s" in doc
