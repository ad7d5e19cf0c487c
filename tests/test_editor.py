"""The level editor: placing and editing mirrors, and saving the level without losing anything."""

from __future__ import annotations

import json
import shutil

import esper
import numpy as np
import pytest

from engine.app import Engine
from engine.components import Mirror, Transform
from engine.errors import FunhouseError
from engine.level.loader import load_level
from engine.paths import levels_dir
from engine.render.null_backend import NullBackend
from game import controls
from game.editor import NEW_SIZE, PLACE_DISTANCE, Editor, GameKeys, mirror_spec

SHOWCASE = levels_dir() / "showcase.json"


def open_level(path) -> Engine:
    engine = Engine(NullBackend(), size=(160, 90))
    engine.load(load_level(path))
    return engine


@pytest.fixture
def level_copy(tmp_path):
    path = tmp_path / "showcase.json"
    shutil.copy(SHOWCASE, path)
    return path


@pytest.fixture
def engine(level_copy):
    engine = open_level(level_copy)
    yield engine
    engine.close()


def by_name(engine: Engine) -> dict[str, tuple[Transform, Mirror]]:
    return {controls.mirror_name(e): (t, m) for e, t, m in controls.mirrors(engine)}


def face_player(engine: Engine, yaw: float) -> None:
    engine.world.activate()
    for _, p in esper.get_component(controls.Player):
        p.yaw = yaw
    engine.step()


def test_n_places_a_mirror_in_front_of_the_player_facing_them(engine):
    face_player(engine, 90.0)  # looking toward -X
    editor = Editor(engine)
    text = editor.place()
    assert text.startswith("placed mirror 1: dynamic")
    t, m = by_name(engine)["mirror 1"]
    feet = engine.player_transform().position
    np.testing.assert_allclose(t.position[[0, 2]], feet[[0, 2]] + [-PLACE_DISTANCE, 0], atol=1e-5)
    assert t.position[1] == pytest.approx(NEW_SIZE[1] / 2 + 0.05)
    normal = t.rotation[:, 2]
    np.testing.assert_allclose(normal, [1, 0, 0], atol=1e-6)  # its front faces the player
    assert m.parallax_mode == "room" and m.size == NEW_SIZE
    engine.step()
    report = engine.render.report
    assert "mirror 1" in report.visible and "mirror 1" in report.captured
    assert editor.selected is not None and editor.unsaved


def test_tab_cycles_through_the_mirrors_then_none(engine):
    editor = Editor(engine)
    names = [editor.select_next().split(":")[0] for _ in range(6)]
    assert names == ["west", "east", "funhouse", "planar", "sky window", "selection cleared"]
    assert editor.selected is None
    assert editor.select_next(-1).startswith("sky window")


def test_move_turn_resize_and_delete_the_selected_mirror(engine):
    editor = Editor(engine)
    assert "no mirror selected" in editor.move(forward=1)
    editor.select_next()  # west: at x=-5.92 facing +X; the player looks toward -Z
    t, m = by_name(engine)["west"]
    start = t.position.copy()
    editor.move(forward=0.5, right=0.25, up=-0.1)
    np.testing.assert_allclose(t.position - start, [0.25, -0.1, -0.5], atol=1e-5)
    editor.turn(15)
    np.testing.assert_allclose(
        t.rotation[:, 2], [np.sin(np.radians(105)), 0, np.cos(np.radians(105))], atol=1e-5
    )
    editor.resize(1.1)
    assert m.size == pytest.approx((3.3, 2.64))
    for _ in range(100):
        editor.resize(1 / 1.1)
    assert min(m.size) == pytest.approx(0.1)
    assert editor.delete() == "deleted west"
    assert "west" not in by_name(engine)
    engine.step()
    assert "west" not in engine.render.report.visible and editor.selected is None


def test_outline_is_the_selected_mirrors_corners(engine):
    editor = Editor(engine)
    assert editor.outlines() == []
    editor.select_next(-1)  # sky window: 2 x 2 at (3, 1.6, 5.92)
    (corners,) = editor.outlines()
    np.testing.assert_allclose(corners.mean(axis=0), [3, 1.6, 5.92], atol=1e-5)
    np.testing.assert_allclose(np.ptp(corners, axis=0), [2, 2, 0], atol=1e-5)


def test_round_trip_keeps_the_edits_and_everything_else(engine, level_copy, tmp_path):
    original_json = json.loads(level_copy.read_text())
    face_player(engine, 0.0)
    editor = Editor(engine)
    editor.place()
    editor.move(forward=0.3, right=-0.2, up=0.1)
    editor.resize(1.1)
    editor.turn(-15)
    editor.cycle_kind()  # the new mirror: dynamic -> recursive
    while not editor.select_next().startswith("funhouse"):
        pass
    editor.move(right=0.5)
    controls.toggle_recursion(engine)  # view toggles are not saved
    controls.toggle_parallax(engine)
    controls.toggle_bump(engine)

    out = tmp_path / "saved.json"
    assert editor.save(out) == f"saved {out} (6 mirrors)"
    expected = {
        name: (t.position.copy(), m.size, t.rotation.copy())
        for name, (t, m) in by_name(engine).items()
    }

    again = open_level(out)
    try:
        got = by_name(again)
        assert list(got) == ["west", "east", "funhouse", "planar", "sky window", "mirror 1"]
        for name, (pos, size, rot) in expected.items():
            t, m = got[name]
            np.testing.assert_allclose(t.position, pos, atol=1e-4)
            np.testing.assert_allclose(m.size, size, atol=1e-4)
            np.testing.assert_allclose(t.rotation, rot, atol=1e-4)
        assert {n: m.reflection for n, (_, m) in got.items()} == {
            "west": "recursive", "east": "recursive", "funhouse": "dynamic", "planar": "planar",
            "sky window": "static", "mirror 1": "recursive",
        }  # fmt: skip
        assert got["funhouse"][1].parallax_mode == "room" and got["funhouse"][1].bump_enabled
        assert got["planar"][1].parallax_mode == "none"
        assert got["funhouse"][1].bump is not None
    finally:
        again.close()

    saved_json = json.loads(out.read_text())
    assert set(saved_json) == set(original_json)
    for key in ("$schema", "name", "room", "sky", "ambient", "lights", "player"):
        assert saved_json[key] == original_json[key], key  # room colours and all, verbatim
    saved, first = load_level(out).level, load_level(level_copy).level
    assert saved.entities == first.entities  # same models ("scale": 0.5 may come back as 3 numbers)
    assert saved.model_copy(update={"mirrors": []}) == first.model_copy(update={"mirrors": []})
    before, after = original_json["mirrors"], saved_json["mirrors"]
    for i in (0, 1, 3, 4):  # untouched mirrors are written exactly as they were read
        assert after[i] == before[i]
    assert {**after[2], "position": before[2]["position"]} == before[2]
    assert after[2]["position"] == [0.5, 1.6, -5.92]  # moved 0.5 m right of the player
    assert after[5]["name"] == "mirror 1" and after[5]["reflection"] == "recursive"
    assert after[5]["parallax"] == "room"


def test_saving_over_the_file_keeps_a_backup_and_becomes_the_baseline(engine, level_copy):
    old_text = level_copy.read_text()
    editor = Editor(engine)
    editor.place()
    assert editor.save().startswith(f"saved {level_copy}")
    assert (level_copy.parent / "showcase.json.bak").read_text() == old_text
    assert not editor.unsaved
    saved = level_copy.read_text()
    editor.save()  # no changes since: the same text
    assert level_copy.read_text() == saved
    assert len(load_level(level_copy).level.mirrors) == 6


def test_a_level_without_mirrors_or_room_round_trips(tmp_path):
    path = tmp_path / "bare.json"
    path.write_text('{"format": 1, "name": "bare"}\n')
    engine = open_level(path)
    try:
        editor = Editor(engine)
        editor.place()
        editor.save()
        data = json.loads(path.read_text())
        assert set(data) == {"format", "name", "mirrors"}
        (m,) = data["mirrors"]
        assert m["parallax"] == "none"  # no room to correct against
        assert m["position"] == [0, 1.05, -1.5]
    finally:
        engine.close()


def test_save_errors_are_one_line(engine, tmp_path):
    with pytest.raises(FunhouseError, match="cannot save"):
        Editor(engine).save(tmp_path / "missing-folder" / "x.json")


def test_mirror_spec_writes_a_box_parallax_back(tmp_path):
    path = tmp_path / "box.json"
    box = {"center": [0, 1, -2], "size": [2, 2, 4], "rotation": [10, 0, 0]}
    path.write_text(
        json.dumps(
            {"format": 1, "mirrors": [{"position": [0, 1, -3.9], "size": [1, 1], "parallax": box}]}
        )
    )
    engine = open_level(path)
    try:
        e, t, m = controls.mirrors(engine)[0]
        spec = mirror_spec(e, t, m, engine.level.level.mirrors[0])
        assert spec.model_dump(mode="json")["parallax"] == box
        fresh = mirror_spec(e, t, m, None)  # as if placed in the game: rebuilt from the component
        assert fresh.parallax.center == (0, 1, -2) and fresh.parallax.rotation[0] == pytest.approx(
            10
        )
    finally:
        engine.close()


def test_game_keys_drive_the_toggles_and_the_editor(engine, level_copy):
    keys = GameKeys(engine)
    assert keys.on_key("w", False, False) is None  # movement is the window's
    assert keys.on_key("r", False, False).startswith("recursion off")
    assert keys.on_key("n", False, False).startswith("placed mirror 1")
    assert keys.on_key("equal", False, False).startswith("mirror 1: dynamic 1.32x2.20")
    assert keys.on_key("bracketleft", False, False).endswith("yaw 15")
    assert keys.on_key("i", False, True).startswith("mirror 1")  # Shift: 0.5 m
    assert keys.on_key("m", False, False) == "mirror 1: recursive"
    assert "unsaved" in keys.hud_lines()[1]
    assert len(keys.outlines()) == 1
    assert keys.on_key("s", True, False).startswith("saved")
    assert "unsaved" not in keys.hud_lines()[1]
    assert keys.on_key("delete", False, False) == "deleted mirror 1"
    assert keys.on_key("s", False, False) is None  # plain S walks back; only Ctrl+S saves
    assert len(load_level(level_copy).level.mirrors) == 6


# -- issue 14: saving keeps the author's text, undo, autosave, outside edits ---------------
SHIPPED = sorted(
    [SHOWCASE, *levels_dir().glob("examples/*.json"), *levels_dir().glob("figures/*.json")]
)


@pytest.mark.parametrize("shipped", SHIPPED, ids=lambda p: p.name)
def test_saving_a_shipped_level_without_edits_is_byte_identical(shipped, tmp_path):
    path = tmp_path / shipped.name
    shutil.copy(shipped, path)
    before = path.read_bytes()
    engine = open_level(path)
    try:
        Editor(engine).save()
    finally:
        engine.close()
    assert path.read_bytes() == before


def test_an_edit_changes_only_what_was_edited(tmp_path):
    path = tmp_path / "hand.json"
    text = (
        '{"format": 1, "name": "hand",\n'
        '  "entities": [ {"mesh": "builtin:box", "position": [0, 0.5, -3], "scale": 0.5,'
        ' "color": [1.0, 0.5, 0]} ],\n'
        '  "mirrors": [\n'
        '    {"name": "a", "position": [1.0, 1, -2], "size": [1, 1.0]},\n'
        '    {"name": "b", "position": [-1, 1, -2], "size": [1, 1], "tint": [1.0, 1.0, 1.0]}\n'
        "  ]\n}\n"
    )
    path.write_text(text)
    engine = open_level(path)
    try:
        editor = Editor(engine)
        editor.select_next()  # a
        editor.move(up=0.5)
        editor.save()
        assert path.read_text() == text.replace(
            '"position": [1.0, 1, -2]', '"position": [1, 1.5, -2]'
        )
        editor.select_next()  # b
        editor.delete()
        editor.place()
        editor.save()
        saved = path.read_text()
        assert saved.startswith(text.split('"mirrors"')[0])  # entities as written: 0.5, 1.0
        assert '{"name": "b"' not in saved and '"name": "mirror 1"' in saved
        assert load_level(path).level.mirrors[1].name == "mirror 1"
    finally:
        engine.close()


def test_every_edit_undoes_and_redoes(engine, level_copy):
    original = level_copy.read_text()
    editor = Editor(engine)
    face_player(engine, 0.0)
    edits = [
        editor.place, lambda: editor.move(forward=0.3), lambda: editor.turn(15),
        lambda: editor.resize(1.1), editor.cycle_kind, editor.delete,
    ]  # fmt: skip
    texts = []
    for edit in edits:
        edit()
        texts.append(editor.text())
    editor.select_next()
    editor.delete()  # an original mirror (west)
    texts.append(editor.text())
    assert len(set(texts)) == len(texts)  # each edit changed the file to be
    for expected in reversed([original, *texts[:-1]]):
        assert editor.undo().startswith("undone")
        assert editor.text() == expected
    assert editor.undo() == "nothing to undo" and not editor.unsaved
    for expected in texts:
        assert editor.redo().startswith("redone")
        assert editor.text() == expected
    assert editor.redo() == "nothing to redo"
    editor.save()
    assert level_copy.read_text() == texts[-1]
    editor.undo()  # undo after a save: the west mirror comes back, unsaved
    assert editor.unsaved and "west" in by_name(engine)
    editor.save()
    assert json.loads(level_copy.read_text())["mirrors"][0] == json.loads(original)["mirrors"][0]


def test_an_edit_resets_redo(engine):
    editor = Editor(engine)
    editor.place()
    editor.undo()
    editor.place()
    assert editor.redo() == "nothing to redo"


def test_autosave_is_written_after_an_edit_and_removed_by_saving(engine, level_copy):
    from game.editor import AUTOSAVE_S, autosave_path

    editor = Editor(engine)
    autosave = autosave_path(level_copy)
    editor.tick(10.0)
    assert not autosave.exists()  # nothing edited
    editor.place()
    editor.tick(AUTOSAVE_S / 2)
    assert not autosave.exists()
    editor.tick(AUTOSAVE_S)
    assert autosave.is_file() and not list(level_copy.parent.glob("*.tmp"))
    assert json.loads(autosave.read_text())["mirrors"][-1]["name"] == "mirror 1"
    again = open_level(level_copy)
    try:
        offered = Editor(again)
        assert offered.offer == autosave.name and "Ctrl+R restores" in offered.status()
        assert offered.restore().startswith("restored")
        assert "mirror 1" in by_name(again) and offered.unsaved
    finally:
        again.close()
    editor.save()
    assert not autosave.exists()
    assert Editor(engine).offer is None


def test_discarding_the_autosave_removes_it(engine, level_copy):
    from game.editor import autosave_path

    editor = Editor(engine)
    editor.place()
    assert editor.quit_hold().startswith("unsaved edits (kept in .showcase.autosave.json)")
    again = open_level(level_copy)
    try:
        offered = Editor(again)
        assert offered.discard() == "discarded .showcase.autosave.json"
        assert not autosave_path(level_copy).exists() and "autosave" not in offered.status()
    finally:
        again.close()


def test_saving_refuses_a_file_changed_on_disk_and_offers_save_as(engine, level_copy):
    editor = Editor(engine)
    editor.place()
    outside = level_copy.read_text().replace('"Funhouse', '"Changed', 1)
    assert outside != level_copy.read_text()
    level_copy.write_text(outside)
    with pytest.raises(FunhouseError, match="changed on disk since it was loaded: not saved"):
        editor.save()
    assert level_copy.read_text() == outside
    assert "saves yours as showcase-2.json" in editor.reload_hold()
    assert editor.save_as().startswith(f"saved {level_copy.parent / 'showcase-2.json'}")
    assert len(load_level(level_copy.parent / "showcase-2.json").level.mirrors) == 6
    assert level_copy.read_text() == outside and editor.unsaved


def test_saving_a_symlinked_level_writes_its_target(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    target = real / "showcase.json"
    shutil.copy(SHOWCASE, target)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    engine = open_level(link)
    try:
        editor = Editor(engine)
        editor.place()
        editor.save()
    finally:
        engine.close()
    assert link.is_symlink() and link.resolve() == target
    assert len(load_level(target).level.mirrors) == 6
    assert (real / "showcase.json.bak").is_file()


def test_a_failed_write_leaves_the_old_file_and_no_temporary_files(engine, level_copy, monkeypatch):
    before = level_copy.read_bytes()
    editor = Editor(engine)
    editor.place()

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("engine.level.save.os.replace", full_disk)
    with pytest.raises(FunhouseError, match="cannot save: No space left on device"):
        editor.save()
    assert level_copy.read_bytes() == before
    assert not [p for p in level_copy.parent.iterdir() if p.name.endswith(".tmp")]
    assert editor.unsaved


def test_render_defaults_to_enough_frames_for_recursive_mirrors(capsys):
    from game.cli import main
    from game.headless import RECURSIVE_FRAMES, default_frames

    pair = load_level(levels_dir() / "examples" / "recursive_pair.json").level
    assert default_frames(pair) == RECURSIVE_FRAMES > 1
    assert default_frames(load_level(levels_dir() / "examples" / "one_mirror.json").level) == 1
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    assert "recursive mirrors" in " ".join(capsys.readouterr().out.split())


def test_a_write_failing_part_way_leaves_the_old_file_byte_identical(engine, level_copy):
    # The disk fills up half-way through the new text (a file size limit: every
    # write past it fails with EFBIG, whatever the code writes with). Only a save
    # that writes beside the file and renames keeps the old one whole.
    import resource
    import signal

    before = level_copy.read_bytes()
    editor = Editor(engine)
    editor.place()
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    old_handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (len(before) // 2, hard))
    try:
        with pytest.raises(FunhouseError, match="cannot save"):
            editor.save()
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, old_handler)
    assert level_copy.read_bytes() == before
    left = {p.name for p in level_copy.parent.iterdir()} - {"showcase.json", "showcase.json.bak"}
    assert not left, f"temporary files left: {left}"
    assert editor.unsaved
    assert editor.save().startswith(f"saved {level_copy}")  # and it saves once there is room


def test_turning_and_resizing_an_existing_mirror_survive_save_and_reload(engine, level_copy):
    editor = Editor(engine)
    while not editor.select_next().startswith("funhouse"):
        pass
    t, m = by_name(engine)["funhouse"]
    size, normal = np.array(m.size), t.rotation[:, 2].copy()
    editor.turn(20)
    editor.resize(1.25)
    editor.save()
    again = open_level(level_copy)
    try:
        t2, m2 = by_name(again)["funhouse"]
        np.testing.assert_allclose(m2.size, size * 1.25, atol=1e-4)
        c, s = np.cos(np.radians(20)), np.sin(np.radians(20))
        turned = [c * normal[0] + s * normal[2], normal[1], -s * normal[0] + c * normal[2]]
        np.testing.assert_allclose(t2.rotation[:, 2], turned, atol=1e-4)  # faces as turned
        np.testing.assert_allclose(t2.position, t.position, atol=1e-4)
    finally:
        again.close()
