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


# --- found by mutation testing (tools/mutate.py level) -------------------------------


def test_a_scale_number_is_bounded_as_docs_levels_md_says(tmp_path: Path) -> None:
    # docs/levels.md: numbers at most 100000 in magnitude, sizes and scales at least 0.0001;
    # both bounds themselves are allowed, a number for scale means all three axes
    def scale(value: str) -> Any:
        text = '{"format": 1, "entities": [{"mesh": "builtin:box", "scale": ' + value + "}]}"
        path = write(tmp_path, text)
        try:
            return load_level(path).level.entities[0].scale
        except LevelError as exc:
            assert len(exc.problems) == 1 and exc.problems[0].path == "entities[0].scale"
            return exc.problems[0].message

    assert scale("0.0001") == (0.0001, 0.0001, 0.0001)
    assert scale("100000") == (100000, 100000, 100000)
    assert scale("0.00009999") == "must be >= 0.0001, got 9.999e-05"
    assert scale("100000.5") == "must be <= 100000, got 100000.5"
    assert scale("Infinity") == "must be a finite number, got Infinity"  # Python's json reads it
    assert scale("-1e400") == "must be a finite number, got -Infinity"


def test_a_direction_along_one_axis_is_not_zero(tmp_path: Path) -> None:
    axes = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]
    data = {
        "format": 1,
        "lights": [{"kind": "directional", "direction": a} for a in axes],
        "entities": [{"mesh": "builtin:box", "spin": {"axis": a, "speed": 10}} for a in axes],
    }
    level = load_level(write(tmp_path, data)).level
    assert [light.direction for light in level.lights] == [tuple(a) for a in axes]
    assert [e.spin.axis for e in level.entities if e.spin] == [tuple(a) for a in axes]
    data = {
        "format": 1,
        "entities": [{"mesh": "builtin:box", "spin": {"axis": [0, 0, 0], "speed": 1}}],
    }
    p = only(write(tmp_path, data))
    assert (p.path, p.message) == ("entities[0].spin.axis", "must not be zero")


def test_a_partial_parallax_box_names_the_key_its_kind_is_missing(tmp_path: Path) -> None:
    # any one key of a kind of box picks that kind, so the message names what to add
    cases = [
        ({"center": [0, 1, 0]}, ["size"]),
        ({"size": [1, 1, 1]}, ["center"]),
        ({"rotation": [0, 0, 0]}, ["center", "size"]),
        ({"min": [0, 0, 0]}, ["max"]),
        ({"max": [1, 1, 1]}, ["min"]),
    ]
    for box, missing in cases:
        found = problems(write(tmp_path, {"format": 1, "mirrors": [mirror(parallax=box)]}))
        assert [(p.path, p.message) for p in found] == [
            (f"mirrors[0].parallax.{key}", "required key is missing") for key in missing
        ], box


def test_a_box_parallax_built_in_code_is_kept_and_saved(tmp_path: Path) -> None:
    from engine.level.schema import AxisBox, OrientedBox

    axis = AxisBox(min=(-1, 0, -1), max=(1, 2, 1))
    oriented = OrientedBox(center=(0, 1, 0), size=(2, 2, 2), rotation=(30, 0, 0))
    mirrors = [
        MirrorSpec(position=(0, 1, -3), size=(1, 1), parallax=axis),
        MirrorSpec(position=(0, 1, 3), size=(1, 1), parallax=oriented),
    ]
    assert [m.parallax for m in mirrors] == [axis, oriented]
    save_level(Level(format=1, mirrors=mirrors), tmp_path / "code.json")
    saved = json.loads((tmp_path / "code.json").read_text(encoding="utf-8"))
    assert [m["parallax"] for m in saved["mirrors"]] == [
        {"min": [-1, 0, -1], "max": [1, 2, 1]},
        {"center": [0, 1, 0], "size": [2, 2, 2], "rotation": [30, 0, 0]},
    ]


def test_a_long_unsupported_format_is_cut_to_40_characters(tmp_path: Path) -> None:
    for value, shown in (
        ("x" * 38, '"' + "x" * 38 + '"'),  # 40 characters as JSON: shown whole
        ("x" * 39, '"' + "x" * 36 + "..."),  # 41: cut to 37 and "..."
        ("y" * 500, '"' + "y" * 36 + "..."),
    ):
        p = only(write(tmp_path, {"format": value}))
        assert (p.path, p.message) == (
            "format",
            f"unsupported format {shown} (this engine reads format 1)",
        )


def test_a_box_exactly_the_smallest_extent_deep_is_allowed(tmp_path: Path) -> None:
    # the message says "by >= 0.0001": a room or parallax box that thin is allowed
    thin = {"min": [0, 0, 0], "max": [0.0001, 3, 4]}
    data = {"format": 1, "room": thin, "mirrors": [mirror(parallax=thin)]}
    level = load_level(write(tmp_path, data)).level
    assert level.room is not None and level.room.max == (0.0001, 3, 4)
    assert level.mirrors[0].parallax.max == (0.0001, 3, 4)  # type: ignore[union-attr]


def test_saved_text_is_written_as_authors_write_it(tmp_path: Path) -> None:
    # engine/level/save.py: 2-space indents, vectors and colours on one line, 4 rather than
    # 4.0, text as UTF-8 (not \u escapes), only the keys the file set, an empty object or
    # list as {} and []; the keys in the format's order (docs/levels.md's tables)
    source = (
        '{"format": 1, "name": "Caf\u00e9 \u2603", "room": {"min": [-4, 0, -4], "max": [4.0, 3, 4],'
        ' "colors": {"floor": [0.5, 0.5, 0.5]}}, "lights": [], "player": {},'
        ' "entities": [{"mesh": "builtin:box", "position": [0, 0.5, -2]}]}'
    )
    path = write(tmp_path, source)
    save_level(load_level(path).level, path)
    assert path.read_text(encoding="utf-8") == (
        "{\n"
        '  "format": 1,\n'
        '  "name": "Caf\u00e9 \u2603",\n'
        '  "room": {\n'
        '    "min": [-4, 0, -4],\n'
        '    "max": [4, 3, 4],\n'
        '    "colors": {\n'
        '      "floor": [0.5, 0.5, 0.5]\n'
        "    }\n"
        "  },\n"
        '  "lights": [],\n'
        '  "player": {},\n'
        '  "entities": [\n'
        "    {\n"
        '      "mesh": "builtin:box",\n'
        '      "position": [0, 0.5, -2]\n'
        "    }\n"
        "  ]\n"
        "}\n"
    )


def test_a_saved_level_keeps_the_files_permissions(tmp_path: Path) -> None:
    old_umask = os.umask(0o022)
    try:
        new = tmp_path / "new.json"
        save_level(Level(format=1), new)
        assert new.stat().st_mode & 0o777 == 0o644  # 0o666 less the umask: never executable
        private = write(tmp_path, {"format": 1, "name": "first"}, "private.json")
        private.chmod(0o600)
        save_level(Level(format=1, name="second"), private)
        assert private.stat().st_mode & 0o777 == 0o600  # a private level stays private
        backup = tmp_path / "private.json.bak"
        assert backup.stat().st_mode & 0o777 == 0o600  # and so does its backup
        assert json.loads(backup.read_text())["name"] == "first"
    finally:
        os.umask(old_umask)


def test_a_save_error_names_the_file_and_the_reason(tmp_path: Path) -> None:
    missing = tmp_path / ("a-long-folder-name-" * 6) / "level.json"  # longer than a value's cut
    with pytest.raises(FunhouseError) as info:
        save_level(Level(format=1), missing)
    assert str(info.value) == f"{missing}: cannot save: No such file or directory"
    loop = tmp_path / "loop.json"
    loop.symlink_to(tmp_path / "other.json")
    (tmp_path / "other.json").symlink_to(loop)
    with pytest.raises(FunhouseError) as info:  # Python says RuntimeError, not OSError
        save_level(Level(format=1), loop)
    assert str(info.value).startswith(f"{loop}: cannot save: ") and "\n" not in str(info.value)


def test_values_in_messages_are_cut_to_40_characters(tmp_path: Path) -> None:
    # a value as JSON, at most 40 characters: a longer string is cut to 37 and "...",
    # a longer list is counted instead
    data = {"format": 1, "mirrors": [mirror(reflection="d" * 100)]}
    p = only(write(tmp_path, data))
    assert p.message.endswith(', got "' + "d" * 36 + "...")
    forty = [10] + [1] * 12  # "[10, 1, ..., 1]": 40 characters
    assert len(json.dumps(forty)) == 40
    p = only(write(tmp_path, {"format": 1, "player": {"position": forty}}))
    assert (p.path, p.message) == (
        "player.position",
        f"expected 3 numbers, got {json.dumps(forty)}",
    )
    p = only(write(tmp_path, {"format": 1, "player": {"position": [10, *forty]}}))
    assert (p.path, p.message) == ("player.position", "expected 3 numbers, got a list of 14 items")


def test_an_integer_too_large_for_a_number_says_so(tmp_path: Path) -> None:
    p = only(write(tmp_path, '{"format": 1, "ambient": 1' + "0" * 400 + "}"))
    assert (p.path, p.message) == (
        "ambient",
        "must be a finite number, got an integer too large for one",
    )


def test_an_edited_mirror_gets_new_keys_in_its_own_style() -> None:
    # docs/controls.md: only what was edited changes; an added key follows the entry's
    # own layout (one line: ", "; one key a line: a new line at the keys' indentation,
    # its value in the saved style, 2 spaces a level, under it)
    from engine.level.splice import Entry, splice_mirrors

    text = (
        '{\n    "format": 1,\n    "mirrors": [\n'
        '        {"position": [0, 1, -3.9], "size": [2, 2]},\n'
        '        {\n            "position": [1, 1, -3.9],\n            "size": [1, 1]\n        }\n'
        "    ]\n}\n"
    )
    old = [{"position": [0, 1, -3.9], "size": [2, 2]}, {"position": [1, 1, -3.9], "size": [1, 1]}]
    bump = {"amplitude": 0.1, "frequency": [2, 2]}
    entries = [
        Entry(0, {"position": [0, 1, -3.9], "size": [3, 3], "name": "left"}),
        Entry(1, {**old[1], "bump": bump}),
    ]
    assert splice_mirrors(text, old, entries) == (
        '{\n    "format": 1,\n    "mirrors": [\n'
        '        {"position": [0, 1, -3.9], "size": [3, 3], "name": "left"},\n'
        '        {\n            "position": [1, 1, -3.9],\n            "size": [1, 1],\n'
        '            "bump": {\n              "amplitude": 0.1,\n'
        '              "frequency": [2, 2]\n            }\n        }\n'
        "    ]\n}\n"
    )


def test_a_level_without_mirrors_gets_them_appended_in_its_own_style() -> None:
    from engine.level.splice import Entry, splice_mirrors

    new = [Entry(None, {"position": [0, 1, 0], "size": [1, 1]})]
    cases = {
        '{\n    "format": 1,\n    "name": "bare"\n}\n': (
            '{\n    "format": 1,\n    "name": "bare",\n    "mirrors": [\n      {\n'
            '        "position": [0, 1, 0],\n        "size": [1, 1]\n      }\n    ]\n}\n'
        ),
        '\ufeff{"format": 1}': (
            '\ufeff{"format": 1, "mirrors": [\n  {\n    "position": [0, 1, 0],\n'
            '    "size": [1, 1]\n  }\n]}'
        ),
        "{}": '{\n  "mirrors": [\n    {\n      "position": [0, 1, 0],\n      "size": [1, 1]\n    }\n  ]\n}',
    }
    for text, expected in cases.items():
        assert splice_mirrors(text, [], new) == expected, text
        assert json.loads(expected.removeprefix("\ufeff"))["mirrors"] == [new[0].value]


def test_mirrors_deleted_added_and_rewritten_keep_the_rest_of_the_file() -> None:
    from engine.level.splice import Entry, splice_mirrors

    one = {"position": [0, 1, 0], "size": [1, 1]}
    two = {"position": [1, 1, 0], "size": [2, 2]}
    empty = '{\n  "format": 1,\n  "mirrors": [],\n  "name": "x"\n}\n'
    assert splice_mirrors(empty, [], [Entry(None, one), Entry(None, two)]) == (
        '{\n  "format": 1,\n  "mirrors": [\n'
        '    {\n      "position": [0, 1, 0],\n      "size": [1, 1]\n    },\n'
        '    {\n      "position": [1, 1, 0],\n      "size": [2, 2]\n    }\n'
        '  ],\n  "name": "x"\n}\n'
    )
    full = '\ufeff{"format": 1,\n "mirrors": [\n    {"position": [0, 1, 0],\n     "size": [1, 1]}],\n "name": "x"}'
    assert splice_mirrors(full, [one], []) == '\ufeff{"format": 1,\n "mirrors": [],\n "name": "x"}'
    # a member removed: the whole entry is written again, at the entry's indentation
    named = full.replace('"size": [1, 1]}', '"size": [1, 1], "name": "m"}')
    assert splice_mirrors(named, [{**one, "name": "m"}], [Entry(0, one)]) == (
        '\ufeff{"format": 1,\n "mirrors": [\n    {\n      "position": [0, 1, 0],\n'
        '      "size": [1, 1]\n    }],\n "name": "x"}'
    )
    # the original mirrors keep their order; an index past the array is refused
    texts = '{"mirrors": [{"position": [0, 1, 0], "size": [1, 1]}, {"position": [1, 1, 0], "size": [2, 2]}]}'
    assert splice_mirrors(texts, [one, two], [Entry(1, two), Entry(0, one)]) is None
    assert splice_mirrors(texts, [one, two], [Entry(0, one), Entry(2, two)]) is None
    assert splice_mirrors(
        texts, [one, two], [Entry(0, one), Entry(1, {**two, "size": [3, 3]})]
    ) == (texts.replace("[2, 2]", "[3, 3]"))


def test_parse_level_and_check_assets_name_their_file(tmp_path: Path) -> None:
    from engine.level import parse_level

    with pytest.raises(LevelError) as info:
        parse_level('{"format": 1, "ambient": 2}', "mine.json")
    assert [str(p) for p in info.value.problems] == ["mine.json: ambient: must be <= 1, got 2"]
    path = write(tmp_path, {"format": 1, "entities": [{"mesh": "gone.obj"}]})
    found = check_assets(load_level(path, check_files=False))
    assert [(p.file, p.path) for p in found] == [(str(path), "entities[0].mesh")]


def test_a_top_level_value_that_is_not_an_object_is_named(tmp_path: Path) -> None:
    assert only(write(tmp_path, "null")).message == "expected a JSON object at the top, got null"
    assert only(write(tmp_path, "5")).message == "expected a JSON object at the top, got 5"


def test_the_size_of_a_file_too_large_is_in_mib(tmp_path: Path) -> None:
    path = tmp_path / "huge.json"
    with open(path, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 3 * 1024 * 1024 // 2)  # 17.5 MiB, sparse
    assert only(path).message == "file too large (17.5 MiB; a level may be at most 16 MiB)"


def test_a_loader_bug_is_named_by_its_type_and_first_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import engine.assets.models as models

    raised: list[BaseException] = []

    def broken(path: Any, roots: Any = None) -> None:
        raise raised[-1]

    monkeypatch.setattr(models, "load_model", broken)
    (tmp_path / "a.obj").write_text("v 0 0 0\n")
    path = write(tmp_path, {"format": 1, "entities": [{"mesh": "a.obj"}]})
    for exc, described in (
        (ZeroDivisionError(), "ZeroDivisionError"),
        (ValueError("first line\nsecond line"), "ValueError: first line"),
        (ValueError("v" * 300), "ValueError: " + "v" * 197 + "..."),  # at most 200 characters
    ):
        raised.append(exc)
        assert only(path).message == f"cannot load 'a.obj': {described}"


def test_a_mirror_entry_becomes_the_component_it_describes(tmp_path: Path) -> None:
    import numpy as np

    from engine.level.builder import mirror_component
    from engine.level.schema import AxisBox, Bump, OrientedBox
    from engine.resources import Resources

    # an axis box {min, max} is its centre and half extents, no rotation
    m = mirror_component(
        MirrorSpec(
            position=(0, 1, 0), size=(1, 1), parallax=AxisBox(min=(-1, 0, -2), max=(3, 2, 2))
        )
    )
    assert m.parallax_mode == "box" and m.parallax is not None
    assert m.parallax.center.tolist() == [1, 1, 0] and m.parallax.half_size.tolist() == [2, 1, 2]
    assert np.allclose(m.parallax.rotation, np.eye(3))
    # an oriented box: half its size, its rotation (yaw 90: +x turns to -z)
    box = OrientedBox(center=(0, 1, -2), size=(2, 4, 6), rotation=(90, 0, 0))
    spec = MirrorSpec(position=(0, 1, 0), size=(1, 1), parallax=box, tint=(1, 0.5, 0.25))
    m = mirror_component(
        spec.model_copy(update={"bump": Bump(amplitude=0.1, frequency=(2, 3), speed=4)})
    )
    assert m.parallax_mode == "box" and m.parallax is not None
    assert m.parallax.center.tolist() == [0, 1, -2] and m.parallax.half_size.tolist() == [1, 2, 3]
    assert np.allclose(m.parallax.rotation @ [1, 0, 0], [0, 0, -1], atol=1e-6)
    assert m.bump is not None and (m.bump.amplitude, m.bump.frequency, m.bump.speed) == (
        0.1,
        (2, 3),
        4,
    )
    assert m.tint.tolist() == [1, 0.5, 0.25]
    for name in ("room", "depth", "none"):
        room = {"room": {"min": [-4, 0, -4], "max": [4, 3, 4]}} if name != "none" else {}
        level = Level.model_validate(
            {
                "format": 1,
                **room,
                "mirrors": [{"position": [0, 1, 0], "size": [1, 1], "parallax": name}],
            }
        )
        assert mirror_component(level.mirrors[0]).parallax_mode == name
    # a cylinder keeps its axis; a mesh mirror its mesh, scale and measured extent
    cylinder = MirrorSpec(
        position=(0, 1, 0), size=(1, 1), shape="cylinder", curvature=0.5, axis="horizontal",
        resolution=64,
    )  # fmt: skip
    m = mirror_component(cylinder)
    assert (m.shape, m.curvature, m.axis, m.resolution) == ("cylinder", 0.5, "horizontal", 64)
    ball = MirrorSpec(
        position=(0, 1, 0), size=(1, 1), shape="mesh", mesh="builtin:sphere", scale=(2, 1, 3)
    )
    m = mirror_component(ball, None, Resources())
    assert m.shape == "mesh" and m.mesh == "builtin:sphere" and m.mesh_scale.tolist() == [2, 1, 3]
    assert m.mesh_extent == pytest.approx((1.0, 0.5, 1.5))  # the sphere's radius 0.5, scaled
    # a model file is resolved against the level's folder
    (tmp_path / "m.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 0 2 0\nf 1 2 3\n")
    path = write(
        tmp_path,
        {
            "format": 1,
            "mirrors": [{"position": [0, 1, 0], "size": [1, 1], "shape": "mesh", "mesh": "m.obj"}],
        },
    )
    loaded = load_level(path)
    m = mirror_component(loaded.level.mirrors[0], loaded, Resources(tmp_path))
    assert Path(str(m.mesh)).resolve() == (tmp_path / "m.obj").resolve()
    assert m.mesh_extent == pytest.approx((1.0, 2.0, 2.0))


def test_a_built_level_resolves_its_files_and_measures_its_mesh_mirrors(tmp_path: Path) -> None:
    import esper

    from engine import components as c
    from engine.app import Engine
    from engine.render.null_backend import NullBackend

    (tmp_path / "m.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 0 2 0\nf 1 2 3\n")
    data = {
        "format": 1,
        "sky": {"cubemap": "skies/day"},
        "entities": [{"mesh": "builtin:box"}],
        "mirrors": [
            {"position": [0, 1, -3], "size": [1, 1], "shape": "mesh", "mesh": "m.obj", "scale": 2}
        ],
    }
    for sky, expected in (
        ("skies/day", str((tmp_path / "skies" / "day").resolve())),
        ("builtin:default", "builtin:default"),
    ):
        data["sky"] = {"cubemap": sky}
        engine = Engine(NullBackend((64, 36)), size=(64, 36))
        try:
            engine.load(load_level(write(tmp_path, data), check_files=False))
            ((_, env),) = esper.get_component(c.Environment)
            assert env.sky == expected
            assert [m.texture for _, m in esper.get_component(c.Material)] == [
                None,
                None,
            ]  # none named
            ((_, (transform, mirror)),) = esper.get_components(c.Transform, c.Mirror)
            assert transform.scale.tolist() == [1, 1, 1]  # the mesh's scale is the mirror's own
            assert mirror.mesh_scale.tolist() == [2, 2, 2]
            assert mirror.mesh_extent == pytest.approx((2.0, 4.0, 4.0))  # read from the file
            assert mirror.mesh == str((tmp_path / "m.obj").resolve())  # not left relative
        finally:
            engine.close()


def test_splicing_follows_compact_and_odd_layouts() -> None:
    from engine.level.splice import Entry, splice_mirrors

    a = {"position": [0, 1, 0], "size": [1, 1], "reflection": "static"}
    b = {"position": [1, 1, 0], "size": [2, 2]}
    c = {"position": [2, 1, 0], "size": [3, 3]}
    # no spaces anywhere; the middle mirror deleted, the first named, the last resized
    compact = '{"format":1,"mirrors":[{"position":[0,1,0],"size":[1,1],"reflection":"static"},{"position":[1,1,0],"size":[2,2]},{"position":[2,1,0],"size":[3,3]}]}'
    assert splice_mirrors(
        compact, [a, b, c], [Entry(0, {**a, "name": "m"}), Entry(2, {**c, "size": [4, 4]})]
    ) == (
        '{"format":1,"mirrors":[{"position":[0,1,0],"size":[1,1],"reflection":"static","name": "m"},'
        '{"position":[2,1,0],"size":[4, 4]}]}'
    )
    # one mirror, indented by 3: its new key at its keys' indentation, a new mirror after it
    odd = (
        '{\n   "format": 1,\n   "mirrors": [\n      {\n         "position": [0, 1, 0],\n'
        '         "size": [1, 1]\n      }\n   ]\n}\n'
    )
    one = {"position": [0, 1, 0], "size": [1, 1]}
    bump = {"amplitude": 0.1, "frequency": [2, 2]}
    assert splice_mirrors(odd, [one], [Entry(0, {**one, "bump": bump}), Entry(None, b)]) == (
        '{\n   "format": 1,\n   "mirrors": [\n      {\n         "position": [0, 1, 0],\n'
        '         "size": [1, 1],\n         "bump": {\n           "amplitude": 0.1,\n'
        '           "frequency": [2, 2]\n         }\n      },\n      {\n'
        '        "position": [1, 1, 0],\n        "size": [2, 2]\n      }\n   ]\n}\n'
    )
    # one mirror on one line: a new one follows after ", "
    line = '{"mirrors": [{"position": [0, 1, 0], "size": [1, 1]}]}'
    assert splice_mirrors(line, [one], [Entry(0, one), Entry(None, b)]) == (
        '{"mirrors": [{"position": [0, 1, 0], "size": [1, 1]}, {\n  "position": [1, 1, 0],\n'
        '  "size": [2, 2]\n}]}'
    )


def test_messages_name_a_wrong_item_and_list_the_keys_and_stop_at_200(tmp_path: Path) -> None:
    p = only(write(tmp_path, {"format": 1, "player": {"position": [0, "x", 0]}}))
    assert (p.path, p.message) == ("player.position[1]", 'expected a number, got "x"')
    p = only(write(tmp_path, {"format": 1, "player": {"qqqqqqq": 1}}))
    assert (p.path, p.message) == (
        "player.qqqqqqq",
        "unknown key (expected one of: position, yaw, pitch, eye_height, speed, model, radius)",
    )
    bad = {"mesh": "builtin:box", "color": "red"}
    found = problems(write(tmp_path, {"format": 1, "entities": [bad] * 200}))
    assert len(found) == 200 and found[-1].path == "entities[199].color"  # all 200, no "more" line
    found = problems(write(tmp_path, {"format": 1, "entities": [bad] * 201}))
    assert [(p.path, p.message) for p in found[-2:]] == [
        ("entities[199].color", 'expected 3 numbers, got "red"'),
        ("", "... and 1 more problems"),
    ]


def test_build_level_turns_every_entry_into_its_components(tmp_path: Path) -> None:
    import esper
    import numpy as np

    from engine import components as c
    from engine.level.builder import build_level
    from engine.math3d import rotation_ypr
    from engine.resources import Resources

    walls = {"floor": [0.1, 0.2, 0.3], "ceiling": [0.9, 0.9, 0.9], "-x": [0.4, 0, 0], "+x": [0, 0.4, 0],
             "-z": [0, 0, 0.4], "+z": [0.4, 0.4, 0]}  # fmt: skip
    data = {
        "format": 1,
        "ambient": 0.25,
        "capture_budget_ms": 6,
        "lights": [
            {
                "kind": "directional",
                "direction": [0, 2, 0],
                "color": [1, 0.5, 0.25],
                "intensity": 2,
            },
            {"kind": "point", "position": [1, 2, 3], "intensity": 0.5, "range": 7},
        ],
        "room": {
            "min": [-4, 0, -5],
            "max": [4, 3, 5],
            "colors": walls,
            "texture": "builtin:grid",
            "ceiling": False,
        },
        "player": {
            "position": [0, 0, 3],
            "yaw": 90,
            "pitch": 10,
            "eye_height": 1.5,
            "speed": 4,
            "radius": 0.4,
        },
        "entities": [
            {
                "name": "crate",
                "mesh": "builtin:box",
                "position": [1, 0.5, -2],
                "rotation": [90, 0, 0],
                "scale": [2, 1, 0.5],
                "color": [0.2, 0.4, 0.6],
                "texture": "builtin:grid",
                "texture_repeat": 4,
                "specular": 0.7,
                "shininess": 8,
                "collide": True,
                "spin": {"axis": [0, 1, 0], "speed": 30},
            },
            {"mesh": "builtin:sphere"},
            {"mesh": "m.obj", "texture": "t.png", "scale": 2, "collide": True},
        ],  # fmt: skip
        "mirrors": [{"position": [0, 1.5, -4.9], "size": [2, 2]}],
    }
    (tmp_path / "m.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 0 2 0\nf 1 2 3\n")  # x -1..1, y -1..2
    loaded = load_level(write(tmp_path, data), check_files=False)
    esper.switch_world("test_build_level")
    try:
        resources = Resources(tmp_path)
        out = build_level(loaded, resources)
        # files are named resolved against the level's folder
        model = esper.component_for_entity(out.entities[2], c.Mesh).ref
        assert Path(model).resolve() == (tmp_path / "m.obj").resolve()
        texture = esper.component_for_entity(out.entities[2], c.Material).texture
        assert texture is not None and Path(texture).resolve() == (tmp_path / "t.png").resolve()
        collider = esper.component_for_entity(
            out.entities[2], c.Collider
        )  # off-centre: y -1..2, x 2
        assert np.allclose(collider.half_extents, [2, 3, 0]) and np.allclose(
            collider.offset, [0, 1, 0]
        )
        ((_, env),) = esper.get_component(c.Environment)
        assert (env.ambient, env.sky, env.base_dir, env.capture_budget_ms) == (
            0.25,
            None,
            str(loaded.base_dir),
            6,
        )
        sun, lamp = (light for _, light in esper.get_component(c.Light))
        assert (sun.kind, sun.vector.tolist(), sun.color.tolist(), sun.intensity) == (
            "directional",
            [0, 1, 0],
            [1, 0.5, 0.25],
            2,
        )
        assert (lamp.kind, lamp.vector.tolist(), lamp.intensity, lamp.range) == (
            "point",
            [1, 2, 3],
            0.5,
            7,
        )
        # the room: its bounds, a white material carrying the texture, each face its colour
        assert esper.component_for_entity(out.room, c.Name).value == "room"
        assert esper.component_for_entity(out.room, c.Transform).position.tolist() == [0, 0, 0]
        assert esper.has_component(out.player, c.Intent)
        bounds = esper.component_for_entity(out.room, c.RoomBounds)
        assert bounds.min.tolist() == [-4, 0, -5] and bounds.max.tolist() == [4, 3, 5]
        material = esper.component_for_entity(out.room, c.Material)
        assert (material.color.tolist(), material.texture, material.specular) == (
            [1, 1, 1],
            "builtin:grid",
            0.05,
        )
        mesh = resources.mesh(esper.component_for_entity(out.room, c.Mesh).ref)
        face = {
            (0, 1, 0): "floor",
            (1, 0, 0): "-x",
            (-1, 0, 0): "+x",
            (0, 0, 1): "-z",
            (0, 0, -1): "+z",
        }
        seen = set()
        for normal, color in zip(np.round(mesh.normals).astype(int), mesh.colors):
            key = face[tuple(normal.tolist())]  # no ceiling face: "ceiling": false
            seen.add(key)
            assert np.allclose(color[:3], walls[key]), key
        assert seen == set(face.values())
        data["room"]["ceiling"] = True  # type: ignore[index]
        roofed = build_level(
            load_level(write(tmp_path, data, "roofed.json"), check_files=False), resources
        )
        mesh = resources.mesh(esper.component_for_entity(roofed.room, c.Mesh).ref)
        ceiling = [color for n, color in zip(np.round(mesh.normals), mesh.colors) if n[1] == -1]
        assert ceiling and np.allclose(np.array(ceiling)[:, :3], walls["ceiling"])
        # entities: name, transform, material, collider turned with them, spin
        crate, ball, _ = out.entities
        assert esper.component_for_entity(crate, c.Name).value == "crate"
        assert esper.component_for_entity(ball, c.Name).value == "entity1"
        t = esper.component_for_entity(crate, c.Transform)
        assert t.position.tolist() == [1, 0.5, -2] and t.scale.tolist() == [2, 1, 0.5]
        assert np.allclose(t.rotation, rotation_ypr([90, 0, 0]))
        m = esper.component_for_entity(crate, c.Material)
        assert np.allclose(m.color, [0.2, 0.4, 0.6]) and m.texture == "builtin:grid"
        assert (m.specular, m.shininess, m.uv_scale) == (pytest.approx(0.7), 8, 4)
        collider = esper.component_for_entity(
            crate, c.Collider
        )  # the unit box, 2 x 1 x 0.5, yaw 90
        assert np.allclose(collider.half_extents, [0.25, 0.5, 1]) and np.allclose(
            collider.offset, 0
        )
        spin = esper.component_for_entity(crate, c.Spin)
        assert (spin.axis.tolist(), spin.speed) == ([0, 1, 0], 30)
        assert not esper.has_component(ball, c.Collider) and not esper.has_component(ball, c.Spin)
        # the player, its body and the camera following it
        player = esper.component_for_entity(out.player, c.Player)
        assert (player.yaw, player.pitch, player.eye_height, player.speed, player.radius) == (
            90,
            10,
            1.5,
            4,
            0.4,
        )
        assert esper.component_for_entity(out.player, c.Name).value == "player"
        body = esper.component_for_entity(out.player, c.Transform)
        assert body.position.tolist() == [0, 0, 3] and np.allclose(
            body.rotation, rotation_ypr([90, 0, 0])
        )
        assert esper.component_for_entity(out.player, c.Mesh).ref == "builtin:player"
        skin = esper.component_for_entity(out.player, c.Material)
        assert (skin.color.tolist(), skin.specular) == ([1, 1, 1], pytest.approx(0.1))
        assert esper.component_for_entity(out.player, c.PlayerModel) is not None
        assert esper.component_for_entity(out.camera, c.Camera).follow == out.player
        (mirror,) = out.mirrors
        assert esper.component_for_entity(mirror, c.Name).value == "mirror0"
    finally:
        esper.switch_world("default")
        esper.delete_world("test_build_level")


def test_more_distinct_textures_than_layers_is_one_problem(tmp_path: Path) -> None:
    from engine.gpu_memory import MAX_TEXTURE_LAYERS

    def level(count: int, room_texture: bool) -> dict[str, Any]:
        entities = [{"mesh": "builtin:box", "texture": f"t{i}.png"} for i in range(count)]
        room = {**ROOM, "texture": "room.png"} if room_texture else ROOM
        return {"format": 1, "room": room, "entities": entities}

    too_many = (
        "entities",
        f"{MAX_TEXTURE_LAYERS + 1} distinct textures, at most {MAX_TEXTURE_LAYERS} (the GPU's "
        "texture array layers): share textures between entities",
    )
    for count, room_texture in ((MAX_TEXTURE_LAYERS, True), (MAX_TEXTURE_LAYERS + 1, False)):
        p = only(write(tmp_path, level(count, room_texture)))  # the files are not even looked for
        assert (p.path, p.message) == too_many
    found = problems(
        write(tmp_path, level(MAX_TEXTURE_LAYERS, False))
    )  # at the limit: each is looked for
    assert found[0].path == "entities[0].texture" and "not found" in found[0].message


def test_asset_problems_of_skies_and_mirror_meshes_are_named_as_the_level_names_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "mysky").mkdir()
    for face in ("px", "nx", "py", "ny", "pz", "nz"):
        (tmp_path / "mysky" / f"{face}.png").write_text("garbage")
    p = only(write(tmp_path, {"format": 1, "sky": {"cubemap": "mysky/"}}))
    assert (p.path, p.message) == (
        "sky.cubemap",
        "mysky/px.png: cannot read image (not a PNG or JPEG file, checked by content)",
    )
    data = {
        "format": 1,
        "player": {"model": None},
        "mirrors": [mirror(shape="mesh", mesh="gone.obj")],
    }
    p = only(write(tmp_path, data))
    assert p.path == "mirrors[0].mesh" and p.message.startswith("gone.obj: mesh file not found")
    import engine.assets.resolve as resolve

    def broken(*args: Any, **kwargs: Any) -> None:
        raise ZeroDivisionError("resolver bug")

    monkeypatch.setattr(resolve, "resolve_ref", broken)
    p = only(write(tmp_path, data))
    assert (p.path, p.message) == (
        "mirrors[0].mesh",
        "cannot load 'gone.obj': ZeroDivisionError: resolver bug",
    )


def _png_header(path: Path, width: int, height: int) -> None:
    """A PNG that says it is width x height (RGBA) and holds no pixels."""
    import struct
    import zlib

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))


def test_textures_over_the_decoded_budget_are_refused_before_decoding(tmp_path: Path) -> None:
    from engine.gpu_memory import TEXTURE_SIZE, TEXTURE_SOURCE_BUDGET_BYTES

    assert TEXTURE_SOURCE_BUDGET_BYTES == 4 * 8192 * 8192 * 4  # four 8192 px RGBA images fill it
    sizes = {
        "a.png": (8192, 8192),
        "b.png": (8192, 8192),
        "c.png": (8192, 8192),
        "d.png": (16384, 4096),
    }
    for name, (w, h) in sizes.items():
        _png_header(tmp_path / name, w, h)
    entities = [{"mesh": "builtin:box", "texture": name} for name in sizes]
    # exactly the budget: allowed, so the files are decoded (and these hold no pixels)
    found = problems(write(tmp_path, {"format": 1, "entities": entities}))
    assert [p.path for p in found] == [f"entities[{i}].texture" for i in range(4)]
    # a builtin texture more (decoded at TEXTURE_SIZE) is over it: one problem, nothing decoded
    more = [*entities, {"mesh": "builtin:box", "texture": "builtin:grid"}]
    p = only(write(tmp_path, {"format": 1, "entities": more}))
    assert (p.path, p.message) == (
        "entities",
        "the textures take 1024 MiB decoded, over the 1024 MiB budget: use smaller images "
        f"(each is resampled to {TEXTURE_SIZE}x{TEXTURE_SIZE} anyway)",
    )


def test_unexpected_errors_while_loading_name_the_file_and_no_key(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import engine.level.loader as loader_module

    assert only(write(tmp_path, " ")).path == ""  # an empty file
    p = only(write(tmp_path, "[" * 100_000))
    assert (p.path, p.message) == ("", "invalid JSON: nested too deeply")
    assert only(write(tmp_path, '{"format": 1, "ambient": ' + "9" * 5000 + "}")).path == ""
    path = write(tmp_path, {"format": 1})

    class Deep:
        @staticmethod
        def model_validate(*args: Any, **kwargs: Any) -> None:
            raise RecursionError("deep")

    monkeypatch.setattr(loader_module, "Level", Deep)
    p = only(path)
    assert (p.file, p.path, p.message) == (str(path), "", "nested too deeply")
    monkeypatch.undo()
    for exc, message in (
        (ZeroDivisionError("bug"), "cannot load: ZeroDivisionError: bug"),
        (RecursionError("deep"), "level too complex to load (RecursionError: deep)"),
        (MemoryError(), "level too complex to load (MemoryError)"),
    ):

        def broken(*args: Any, exc: BaseException = exc) -> None:
            raise exc

        monkeypatch.setattr(loader_module, "_parse", broken)
        p = only(path)
        assert (p.file, p.path, p.message) == (str(path), "", message)


def test_files_in_the_engines_assets_folder_may_be_reached_from_a_level(tmp_path: Path) -> None:
    # docs/levels.md: files must really lie in the level's folder or the engine's `assets/`
    # once symlinks are followed; these lead from the level's folder into assets/sky/default
    from engine.paths import assets_dir

    shipped = assets_dir() / "sky" / "default"
    (tmp_path / "linked").symlink_to(shipped, target_is_directory=True)  # the folder a link
    (tmp_path / "faces").mkdir()  # a folder of its own, each face a link
    for face in ("px", "nx", "py", "ny", "pz", "nz"):
        (tmp_path / "faces" / f"{face}.png").symlink_to(shipped / f"{face}.png")
    (tmp_path / "tex.png").symlink_to(shipped / "px.png")
    for sky in ("linked", "faces/"):
        entities = [{"mesh": "builtin:box", "texture": "tex.png"}]
        data = {"format": 1, "sky": {"cubemap": sky}, "entities": entities}
        assert load_level(write(tmp_path, data)).level.sky.cubemap == sky
    # the control: the same links leaving for another folder are refused
    (tmp_path / "elsewhere").mkdir()
    _png_header(tmp_path / "elsewhere" / "x.png", 4, 4)
    level = tmp_path / "level"
    level.mkdir()
    (level / "tex.png").symlink_to(tmp_path / "elsewhere" / "x.png")
    p = only(
        write(level, {"format": 1, "entities": [{"mesh": "builtin:box", "texture": "tex.png"}]})
    )
    assert p.path == "entities[0].texture" and p.message.startswith("tex.png: ")


def test_a_sky_folder_ending_in_x_is_named_whole(tmp_path: Path) -> None:
    (tmp_path / "boX").mkdir()
    p = only(write(tmp_path, {"format": 1, "sky": {"cubemap": "boX/"}}))
    assert (p.path, p.message) == (
        "sky.cubemap",
        "boX/px.png: sky face missing (need px.png or px.jpg)",
    )


def test_a_broken_builtin_sky_names_the_engines_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import shutil
    import tempfile

    import engine.assets.resolve
    import engine.assets.sky
    import engine.paths

    engine_assets = Path(tempfile.mkdtemp(prefix="fa", dir="/tmp"))  # short: named whole
    try:
        (engine_assets / "sky" / "default").mkdir(parents=True)
        for face in ("px", "nx", "py", "ny", "pz", "nz"):
            (engine_assets / "sky" / "default" / f"{face}.png").write_text("garbage")
        for module in (engine.paths, engine.assets.sky, engine.assets.resolve):
            monkeypatch.setattr(module, "assets_dir", lambda: engine_assets)
        p = only(write(tmp_path, {"format": 1, "sky": {"cubemap": "builtin:default"}}))
        face = str(engine_assets / "sky" / "default" / "px.png")
        assert len(face) <= 40
        assert (p.path, p.message) == (
            "sky.cubemap",
            f"{face}: cannot read image (not a PNG or JPEG file, checked by content)",
        )
    finally:
        shutil.rmtree(engine_assets)


def test_a_value_half_like_an_option_gets_a_suggestion(tmp_path: Path) -> None:
    # difflib's ratio of "st" to "static": 2 x 2 matching / 8 characters = 0.5, the values'
    # cutoff; "s" (2 / 7) is too far from every option
    for value, hint in (("st", " (did you mean 'static'?)"), ("s", "")):
        p = only(write(tmp_path, {"format": 1, "mirrors": [mirror(reflection=value)]}))
        assert (p.path, p.message) == (
            "mirrors[0].reflection",
            f"must be one of 'static', 'dynamic', 'recursive', 'planar', got \"{value}\"{hint}",
        )


def test_the_texture_budget_counts_every_texture_found_and_a_builtin_at_its_size(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import engine.paths
    from engine.gpu_memory import TEXTURE_SIZE, TEXTURE_SOURCE_BUDGET_BYTES

    assert TEXTURE_SIZE == 256 and TEXTURE_SOURCE_BUDGET_BYTES == 4 * 8192 * 8192 * 4
    engine_assets = tmp_path / "engine-assets"  # one texture lies in the engine's assets/
    engine_assets.mkdir()
    monkeypatch.setattr(engine.paths, "assets_dir", lambda: engine_assets)
    level = tmp_path / "level"
    level.mkdir()
    for name in ("a.png", "b.png", "c.png"):
        _png_header(level / name, 8192, 8192)
    # 8192 x 8184 is 8192 x 8192 less 65536 pixels, a builtin's 256 x 256: exactly the budget
    _png_header(engine_assets / "d.png", 8192, 8184)
    refs = ["0-missing.png", "a.png", "b.png", "c.png", "../engine-assets/d.png", "builtin:grid"]
    entities = [{"mesh": "builtin:box", "texture": ref} for ref in refs]
    found = problems(write(level, {"format": 1, "entities": entities}))
    # within the budget, so every file is read: the missing one, and PNGs without pixels
    assert [p.path for p in found] == [f"entities[{i}].texture" for i in range(5)]
    assert found[0].message.startswith("0-missing.png: texture file not found")
    # one pixel more (e.png, 4 bytes) is over it, though the missing file sorts first
    _png_header(level / "e.png", 1, 1)
    entities.append({"mesh": "builtin:box", "texture": "e.png"})
    p = only(write(level, {"format": 1, "entities": entities}))
    assert (p.path, p.message) == (
        "entities",
        "the textures take 1024 MiB decoded, over the 1024 MiB budget: use smaller images "
        "(each is resampled to 256x256 anyway)",
    )


# --- found by mutation testing: the survivors not pinned down before ---------------------


def test_a_read_error_says_cannot_read_once(tmp_path: Path) -> None:
    import errno

    p = only(tmp_path / "nothere.json")
    assert p.message == f"cannot read: {os.strerror(errno.ENOENT)}"


def test_a_byte_not_utf8_on_the_third_line_is_placed_on_that_line(tmp_path: Path) -> None:
    path = tmp_path / "latin1.json"
    # line 3 is ` "n": "\xe9"}`: the byte is its 8th
    path.write_bytes(b'{"format": 1,\n "name": "x",\n "n": "\xe9"}')
    p = only(path)
    assert (p.path, p.message) == ("line 3 column 8", "not UTF-8 text (byte 0xe9)")


def test_an_unknown_key_gets_a_suggestion_only_from_seven_tenths_alike(tmp_path: Path) -> None:
    import difflib

    keys = "position, yaw, pitch, eye_height, speed, model, radius"
    # "spud" and "speed" share "sp" and "d": 2 x 3 / 9 = 0.67, under 0.7; "sped": 8/9
    assert difflib.SequenceMatcher(None, "spud", "speed").ratio() == pytest.approx(2 / 3)
    p = only(write(tmp_path, {"format": 1, "player": {"spud": 1}}))
    assert (p.path, p.message) == ("player.spud", f"unknown key (expected one of: {keys})")
    p = only(write(tmp_path, {"format": 1, "player": {"sped": 1}}))
    assert (p.path, p.message) == ("player.sped", "unknown key (did you mean 'speed'?)")


def test_a_save_where_folders_cannot_be_synced_still_saves(tmp_path: Path, monkeypatch) -> None:
    """Syncing the folder (making the rename durable) may fail on some file
    systems (fsync of a directory: EINVAL): the file is saved all the same."""
    import errno
    import stat

    from engine.level.save import save_text

    real = os.fsync

    def fsync(fd: int) -> None:
        if stat.S_ISDIR(os.fstat(fd).st_mode):
            raise OSError(errno.EINVAL, os.strerror(errno.EINVAL))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    path = tmp_path / "level.json"
    save_text('{"format": 1}\n', path)
    save_text('{"format": 2}\n', path)
    assert path.read_text() == '{"format": 2}\n'
    assert (tmp_path / "level.json.bak").read_text() == '{"format": 1}\n'


def test_splicing_keeps_each_gap_between_mirrors_as_the_file_has_it() -> None:
    from engine.level.splice import Entry, splice_mirrors

    a, b, c = ({"size": [k, k]} for k in (1, 2, 3))
    # three mirrors, the last two on one line: the first edited, the gaps kept
    text = '{"mirrors": [\n  {"size": [1, 1]},\n  {"size": [2, 2]}, {"size": [3, 3]}\n]}'
    new = [Entry(0, {"size": [5, 5]}), Entry(1, b), Entry(2, c)]
    assert splice_mirrors(text, [a, b, c], new) == text.replace("[1, 1]", "[5, 5]")
    # two on one line after a line break: a new one follows after ", " as they do
    text = '{"mirrors": [\n  {"size": [1, 1]}, {"size": [2, 2]}\n]}'
    assert splice_mirrors(text, [a, b], [Entry(0, a), Entry(1, b), Entry(None, c)]) == (
        '{"mirrors": [\n  {"size": [1, 1]}, {"size": [2, 2]}, {\n    "size": [3, 3]\n  }\n]}'
    )


def test_a_changed_or_added_value_is_indented_from_its_own_key() -> None:
    from engine.level.splice import Entry, splice_mirrors

    bump = {"amplitude": 0.1, "frequency": [2, 2]}
    one = {"size": [1, 1], "bump": bump}
    # an edited nested value: its inner lines two spaces in from its key's line
    text = ('{\n  "mirrors": [\n    {\n      "size": [1, 1],\n'
            '      "bump": {"amplitude": 0.1, "frequency": [2, 2]}\n    }\n  ]\n}\n')  # fmt: skip
    bigger = {**one, "bump": {**bump, "amplitude": 0.2}}
    assert splice_mirrors(text, [one], [Entry(0, bigger)]) == (
        '{\n  "mirrors": [\n    {\n      "size": [1, 1],\n      "bump": {\n'
        '        "amplitude": 0.2,\n        "frequency": [2, 2]\n      }\n    }\n  ]\n}\n'
    )
    # a file that starts with a blank line: the key's line is the second
    text = '\n  {"mirrors": [{"size": [1, 1], "bump": {"amplitude": 0.1, "frequency": [2, 2]}}]}'
    assert splice_mirrors(text, [one], [Entry(0, bigger)]) == (
        '\n  {"mirrors": [{"size": [1, 1], "bump": {\n    "amplitude": 0.2,\n'
        '    "frequency": [2, 2]\n  }}]}'
    )
    # a key added after the only one, whose value ends on a line indented otherwise
    text = '{"mirrors": [\n  {\n    "size": [1,\n      1]\n  }\n]}'
    size = {"size": [1, 1]}
    assert splice_mirrors(text, [size], [Entry(0, {**size, "bump": bump})]) == (
        '{"mirrors": [\n  {\n    "size": [1,\n      1],\n    "bump": {\n'
        '      "amplitude": 0.1,\n      "frequency": [2, 2]\n    }\n  }\n]}'
    )
