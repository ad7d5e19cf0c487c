"""The in-game level editor: place, select, move, turn, resize, delete and save mirrors.

Logic only, driven by key names, so it is tested without a window; the window
hands it keys through :class:`GameKeys`. Saving rebuilds the level from the
file's own :class:`Level` plus the mirrors as they are now: entities, lights,
room colours, ``$schema`` and even which keys the author wrote stay as they were,
and a mirror the editor did not touch is written back exactly as it was read.
"""

from __future__ import annotations

import contextlib
import copy
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import esper
import numpy as np

from engine.app import Engine
from engine.components import Mirror, Name, Player, Transform
from engine.errors import AssetError, FunhouseError, LevelError
from engine.files import read_regular
from engine.level.loader import LoadedLevel, load_level, parse_level
from engine.level.save import level_text, save_text
from engine.level.schema import MAX_FILE_BYTES, MAX_MIRRORS, AxisBox, Level, MirrorSpec, OrientedBox
from engine.level.splice import Entry, splice_mirrors
from engine.math3d import rotation_ypr, ypr_from_rotation
from engine.shapes import CURVED_SHAPES, EDITOR_SHAPES, curvature_limit, effective
from engine.text import shown
from game import controls
from game.controls import Authored, commit, mirror_name

F32 = np.float32
PLACE_DISTANCE = 1.5  # metres in front of the player
NEW_SIZE = (1.2, 2.0)  # width, height of a placed mirror (metres)
MOVE_STEP = 0.1  # metres per key press (Shift: x5)
TURN_STEP = 15.0  # degrees per key press
SIZE_STEP = 1.1  # factor per key press
BEND_STEP = 0.1  # curvature (1/m) per key press (Shift: x5)
NEW_CURVATURE = 0.3  # a mirror turned into a cylinder or a sphere bulges this much (1/m)
MIN_SIZE, MAX_SIZE = 0.1, 20.0
AUTOSAVE_S = 3.0  # seconds after the last edit that the autosave is written
MAX_UNDO = 500  # edits kept for undo


def _round(values, digits: int) -> tuple[float, ...]:
    return tuple(round(float(v), digits) + 0.0 for v in values)  # + 0.0: no "-0"


def _round3(values, digits: int) -> tuple[float, float, float]:
    """:func:`_round` of a 3-vector, typed as one (what OrientedBox takes)."""
    x, y, z = _round(values, digits)
    return x, y, z


def _angles(rotation: np.ndarray) -> tuple[float, float, float]:
    """[yaw, pitch, roll] of a rotation matrix, rounded, yaw in (-180, 180]."""
    yaw, pitch, roll = (float(a) for a in ypr_from_rotation(rotation))
    yaw = (yaw + 180.0) % 360.0 - 180.0
    yaw = 180.0 if yaw == -180.0 else yaw
    return _round3((yaw, pitch, roll), 3)


def _player(engine: Engine) -> tuple[Player, Transform] | None:
    engine.world.activate()
    for _, (p, t) in esper.get_components(Player, Transform):
        return p, t
    return None


def _axes(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The player's forward and right on the floor plane (yaw 0 looks toward -Z)."""
    y = np.radians(yaw)
    return np.array([-np.sin(y), 0, -np.cos(y)], F32), np.array([np.cos(y), 0, -np.sin(y)], F32)


@dataclass
class Origin:
    """A mirror's identity across undo, redo and saves (entities are recreated)."""

    key: int


def autosave_path(level: Path) -> Path:
    """``.NAME.autosave.json`` beside the level: unsaved edits survive a quit or a crash."""
    return level.with_name(f".{level.stem}.autosave.json")


def save_as_path(level: Path) -> Path:
    """``NAME-2.json`` (or the next free number) beside the level."""
    n = 2
    while (path := level.with_name(f"{level.stem}-{n}{level.suffix}")).exists():
        n += 1
    return path


Snapshot = tuple[list[tuple], int | None]  # every mirror's components, the selected index


@dataclass
class Editor:
    """Edits the mirrors of a running level; ``selected`` is a mirror entity or None.

    Every edit is undoable (a snapshot of the mirrors before it) and checked as
    the level check would: an edit the level check refuses (e.g. past the GPU
    budget) is undone at once. Saving splices the edited mirrors into the
    file's own text (engine/level/splice.py), so nothing else in it changes.
    """

    engine: Engine
    selected: int | None = None
    autosave_s: float = AUTOSAVE_S

    def __post_init__(self) -> None:
        self.undo_stack: list[Snapshot] = []
        self.redo_stack: list[Snapshot] = []
        self._keys = itertools.count()
        self._restored = False  # the world came from the autosave: unsaved until saved
        self._since_edit: float | None = None  # seconds since an edit not yet autosaved
        loaded = self.engine.level
        self._disk = loaded.text if loaded is not None else None  # the file as last read/written
        self._rebase([e for e in self.engine.spawned.mirrors if self._is_mirror(e)])
        self.offer = self._autosave_offer()

    def _is_mirror(self, e: int) -> bool:
        self.engine.world.activate()
        return esper.entity_exists(e) and esper.has_component(e, Mirror)

    def _rebase(self, entities: list[int]) -> None:
        """The level as loaded or saved is the baseline: its mirrors, in order."""
        loaded = self.engine.level
        specs = loaded.level.mirrors if loaded is not None else []
        if not hasattr(self, "_known"):
            self._known: dict[
                int, MirrorSpec
            ] = {}  # key -> its entry at the last baseline it was in
        self._at: dict[int, int] = {}  # key -> its index in the baseline text
        for i, (e, spec) in enumerate(zip(entities, specs)):
            key = self._key(e)
            self._known[key], self._at[key] = spec, i
        self._baseline = self._entries()

    def _key(self, e: int) -> int:
        origin = esper.try_component(e, Origin)
        if origin is None:
            origin = Origin(next(self._keys))
            esper.add_component(e, origin)
        return origin.key

    # -- state ---------------------------------------------------------------------
    @property
    def unsaved(self) -> bool:
        return self._restored or self._entries() != self._baseline

    def _entries(self) -> list[tuple[int, MirrorSpec]]:
        """(key, file entry) of every mirror, in file order."""
        return [
            (k, mirror_spec(e, tf, m, self._known.get(k)))
            for e, tf, m in controls.mirrors(self.engine)
            for k in (self._key(e),)
        ]

    def _snapshot(self) -> Snapshot:
        rows = controls.mirrors(self.engine)
        comps: list[tuple] = [copy.deepcopy(esper.components_for_entity(e)) for e, _, _ in rows]
        ids = [e for e, _, _ in rows]
        return comps, ids.index(self.selected) if self.selected in ids else None

    def _restore(self, snap: Snapshot) -> None:
        self.engine.world.activate()
        for e, _, _ in controls.mirrors(self.engine):
            esper.delete_entity(e, immediate=True)
        comps, sel = snap
        made = [esper.create_entity(*copy.deepcopy(c)) for c in comps]
        self.selected = made[sel] if sel is not None else None

    def _edit(self, action: Callable[[], str]) -> str:
        """Run an edit: undoable, refused (and undone) when the level check fails."""
        before = self._snapshot()
        entries = self._entries()
        text = action()
        if self._entries() == entries:
            return text  # nothing that is saved changed (e.g. nothing selected)
        problem = self._problem()
        if problem is not None:
            self._restore(before)
            return f"refused: {problem}"
        self.undo_stack.append(before)
        del self.undo_stack[:-MAX_UNDO]
        self.redo_stack.clear()
        self._since_edit = 0.0
        return text

    def _problem(self) -> str | None:
        """The first problem the level check finds with the mirrors as they are."""
        try:
            parse_level(level_text(self.level()), "level")
        except LevelError as exc:
            first = exc.problems[0] if exc.problems else exc
            return str(first).removeprefix("level: ")
        except (ValueError, FunhouseError) as exc:
            return str(exc).splitlines()[0]
        return None

    def undo(self) -> str:
        """Ctrl+Z: the mirrors as they were before the last edit."""
        if not self.undo_stack:
            return "nothing to undo"
        self.redo_stack.append(self._snapshot())
        self._restore(self.undo_stack.pop())
        self._since_edit = 0.0
        return f"undone ({len(self.undo_stack)} more to undo)"

    def redo(self) -> str:
        """Ctrl+Shift+Z / Ctrl+Y: the edit undone last, again."""
        if not self.redo_stack:
            return "nothing to redo"
        self.undo_stack.append(self._snapshot())
        self._restore(self.redo_stack.pop())
        self._since_edit = 0.0
        return f"redone ({len(self.redo_stack)} more to redo)"

    # -- selection ---------------------------------------------------------------
    def current(self) -> tuple[int, Transform, Mirror] | None:
        self.engine.world.activate()
        e = self.selected
        if e is None or not esper.entity_exists(e) or not esper.has_component(e, Mirror):
            self.selected = None
            return None
        return e, esper.component_for_entity(e, Transform), esper.component_for_entity(e, Mirror)

    def select_next(self, step: int = 1) -> str:
        """Tab: the next mirror in file order; past the last, none."""
        ids = [e for e, _, _ in controls.mirrors(self.engine)]
        if not ids:
            self.selected = None
            return "no mirrors to select (N places one)"
        order: list[int | None] = [*ids, None]
        at = order.index(self.selected) if self.selected in order else len(order) - 1
        self.selected = order[(at + step) % len(order)]
        return self.describe() if self.selected is not None else "selection cleared"

    # -- edits -------------------------------------------------------------------
    def place(self) -> str:
        """N: a new dynamic mirror 1.5 m in front of the player, facing them, selected."""
        return self._edit(self._place)

    def _place(self) -> str:
        found = _player(self.engine)
        if found is None:
            return "no player to place a mirror in front of"
        if len(controls.mirrors(self.engine)) >= MAX_MIRRORS:
            return f"a level holds at most {MAX_MIRRORS} mirrors"
        player, tf = found
        forward, _ = _axes(player.yaw)
        pos = tf.position + forward * PLACE_DISTANCE
        pos[1] = tf.position[1] + NEW_SIZE[1] / 2 + 0.05
        room = controls.has_room(self.engine)
        taken = {mirror_name(e) for e, _, _ in controls.mirrors(self.engine)}
        name = next(f"mirror {i}" for i in range(1, MAX_MIRRORS + 2) if f"mirror {i}" not in taken)
        self.selected = esper.create_entity(
            Name(name),
            Transform(pos.astype(F32), rotation_ypr([player.yaw, 0, 0]), np.array([1, 1, 1], F32)),
            Mirror(size=NEW_SIZE, reflection="dynamic", parallax_mode="room" if room else "none"),
        )
        return f"placed {self.describe()}"

    def move(self, right: float = 0.0, forward: float = 0.0, up: float = 0.0) -> str:
        """Move the selected mirror, relative to where the player looks, in metres."""

        def action() -> str:
            cur = self.current()
            found = _player(self.engine)
            if cur is None:
                return _NOTHING
            e, tf, _ = cur
            ahead, side = _axes(found[0].yaw if found else 0.0)
            lift = np.array([0, up, 0], F32)
            tf.position[:] = tf.position + side * right + ahead * forward + lift
            esper.add_component(e, tf)
            return self.describe()

        return self._edit(action)

    def turn(self, degrees: float) -> str:
        """Yaw the selected mirror (counter-clockwise seen from above for positive)."""

        def action() -> str:
            cur = self.current()
            if cur is None:
                return _NOTHING
            e, tf, _ = cur
            tf.rotation[:] = rotation_ypr([degrees, 0, 0]) @ tf.rotation
            esper.add_component(e, tf)
            return self.describe()

        return self._edit(action)

    def resize(self, factor: float) -> str:
        """Scale the selected mirror's width and height (kept between 0.1 and 20 m)."""

        def action() -> str:
            cur = self.current()
            if cur is None:
                return _NOTHING
            e, _, m = cur
            w, h = m.size
            k = (
                min(factor, MAX_SIZE / max(w, h))
                if factor > 1
                else max(factor, MIN_SIZE / min(w, h))
            )
            m.size = (round(w * k, 4), round(h * k, 4))
            m.curvature = _bent(m, m.curvature)  # a larger mirror may bend less
            commit(e, m)
            return self.describe()

        return self._edit(action)

    def delete(self) -> str:
        def action() -> str:
            cur = self.current()
            if cur is None:
                return _NOTHING
            name = mirror_name(cur[0])
            esper.delete_entity(cur[0], immediate=True)
            self.selected = None
            return f"deleted {name}"

        return self._edit(action)

    def cycle_shape(self) -> str:
        """C: the selected mirror's next shape, flat -> cylinder -> sphere -> ball
        (a curved one bulges NEW_CURVATURE; a planar one becomes dynamic)."""

        def action() -> str:
            cur = self.current()
            if cur is None:
                return _NOTHING
            e, _, m = cur
            m.shape = EDITOR_SHAPES[(_index(EDITOR_SHAPES, m.shape) + 1) % len(EDITOR_SHAPES)]
            if m.shape in CURVED_SHAPES:
                m.curvature = _bent(m, m.curvature or NEW_CURVATURE)
            if m.reflection == "planar" and effective(m.shape, m.curvature) != "flat":
                m.reflection = "dynamic"  # planar is flat only
                level = esper.try_component(e, Authored)
                if level is not None:
                    level.reflection = m.reflection
            commit(e, m)
            return self.describe()

        return self._edit(action)

    def bend(self, step: float) -> str:
        """, / .: the selected cylinder's or sphere's curvature, within its limit."""

        def action() -> str:
            cur = self.current()
            if cur is None:
                return _NOTHING
            e, _, m = cur
            if m.shape not in CURVED_SHAPES:
                return f"{mirror_name(e)}: a {m.shape} mirror does not bend (C: shape)"
            if m.reflection == "planar":
                return f"{mirror_name(e)}: a planar mirror stays flat (M: kind)"
            m.curvature = _bent(m, round(m.curvature + step, 4))
            commit(e, m)
            return self.describe()

        return self._edit(action)

    def cycle_kind(self) -> str:
        """M: the selected mirror's (or else the nearest one's) next reflection kind."""

        def action() -> str:
            cur = self.current()
            return controls.cycle_kind(self.engine, cur[0] if cur else None)

        return self._edit(action)

    # -- saving --------------------------------------------------------------------
    def level(self) -> Level:
        """The level file's model with the mirrors as they are now."""
        loaded = self._loaded()
        return loaded.level.model_copy(update={"mirrors": [s for _, s in self._entries()]})

    def text(self) -> str:
        """The file's text with the mirrors as they are now: only edited entries
        change (the whole model is written only if the text cannot be spliced)."""
        loaded = self._loaded()
        level = self.level()
        if loaded.text is None:
            return level_text(level)
        old: list = [None] * len(self._at)
        for k, i in self._at.items():
            old[i] = _dump(self._known[k])
        entries = [Entry(self._at.get(k), _dump(spec)) for k, spec in self._entries()]
        text = splice_mirrors(loaded.text, old, entries) if None not in old else None
        if text is None or not _same_level(text, level):
            return level_text(level)
        return text

    def save(self, path: str | Path | None = None) -> str:
        """Ctrl+S: validate, then write atomically (the old file becomes ``.bak``).

        Saving to the level's own file makes it the new baseline (later saves and
        the window's reload compare against it); another path is an exported copy.
        A level file changed on disk since it was read is not overwritten.
        """
        loaded = self._loaded()
        target = Path(path) if path is not None else loaded.path
        own = path is None or _same_file(target, loaded.path)
        if own and self._changed_on_disk():
            raise FunhouseError(
                f"{shown(loaded.path.name)} changed on disk since it was loaded: not saved "
                f"(Ctrl+Shift+S saves your edits as {shown(save_as_path(loaded.path).name)}; "
                "F5 loads the file's version)"
            )
        text = self.text()
        parse_level(text.removeprefix("\ufeff"), str(target))  # LevelError: one line per problem
        save_text(text, target)
        level = self.level()
        if own:
            self.engine.level = LoadedLevel(level, loaded.path, loaded.base_dir, text)
            self._disk = text
            self._restored = False
            self._rebase([e for e, _, _ in controls.mirrors(self.engine)])
            self._since_edit = None
            with contextlib.suppress(OSError):
                autosave_path(loaded.path).unlink()
        return f"saved {shown(str(target), None)} ({len(level.mirrors)} mirrors)"

    def save_as(self) -> str:
        """Ctrl+Shift+S: the edits as ``NAME-2.json`` beside the level (the level
        file is left as it is, e.g. after someone else changed it)."""
        target = save_as_path(self._loaded().path)
        return self.save(target)

    def _changed_on_disk(self) -> bool:
        loaded = self._loaded()
        if self._disk is None:
            return False
        try:
            now = read_regular(loaded.path, MAX_FILE_BYTES).decode("utf-8", "replace")
        except FileNotFoundError:
            return False  # gone: writing it loses nothing
        except (OSError, AssetError):
            return True
        return now != self._disk

    def _loaded(self) -> LoadedLevel:
        if self.engine.level is None:
            raise FunhouseError("no level loaded: nothing to save")
        return self.engine.level

    # -- autosave --------------------------------------------------------------------
    def tick(self, dt: float) -> str | None:
        """Once a frame: the autosave, ``autosave_s`` after the last edit."""
        if self._since_edit is None:
            return None
        self._since_edit += dt
        if self._since_edit < self.autosave_s:
            return None
        return self.autosave()

    def autosave(self) -> str | None:
        """Write the unsaved edits beside the level now (atomically); None if none."""
        self._since_edit = None
        loaded = self.engine.level
        if loaded is None:
            return None
        path = autosave_path(loaded.path)
        if not self.unsaved:
            with contextlib.suppress(OSError):
                path.unlink()
            return None
        try:
            save_text(self.text(), path, backup=False)
        except FunhouseError as exc:
            return f"autosave failed: {exc}"
        return None

    def _autosave_offer(self) -> str | None:
        """The autosave's file name when one holds edits this level does not have."""
        loaded = self.engine.level
        if loaded is None:
            return None
        path = autosave_path(loaded.path)
        try:
            text = read_regular(path, MAX_FILE_BYTES).decode("utf-8")
        except (OSError, AssetError, UnicodeDecodeError):
            return None
        return path.name if text != loaded.text else None

    def restore(self) -> str:
        """Ctrl+R: the autosave's edits, unsaved (the level file is not touched)."""
        loaded = self._loaded()
        if self.offer is None:
            return "no autosave to restore"
        path = autosave_path(loaded.path)
        try:
            found = load_level(path)
        except LevelError as exc:
            self.offer = None
            first = exc.problems[0] if exc.problems else exc
            return f"autosave not restored: {first}"
        self.engine.reload(LoadedLevel(found.level, loaded.path, loaded.base_dir, found.text))
        self._disk = loaded.text
        self.undo_stack.clear()
        self.redo_stack.clear()
        self.selected = None
        self._rebase(list(self.engine.spawned.mirrors))
        self._restored = True
        self.offer = None
        return f"restored the unsaved edits from {shown(path.name)} (Ctrl+S saves them)"

    def discard(self) -> str:
        """Ctrl+D: drop the autosave offered at start."""
        if self.offer is None:
            return "no autosave to discard"
        with contextlib.suppress(OSError):
            autosave_path(self._loaded().path).unlink()
        name, self.offer = self.offer, None
        return f"discarded {shown(name)}"

    # -- what quitting and reloading would lose ---------------------------------------
    def quit_hold(self) -> str | None:
        if not self.unsaved:
            return None
        self.autosave()
        name = autosave_path(self._loaded().path).name
        return f"unsaved edits (kept in {shown(name)}): quit again to drop them, Ctrl+S saves"

    def on_quit(self) -> None:
        if self.unsaved:
            self.autosave()

    def reload_hold(self) -> str | None:
        if not self.unsaved:
            return None
        path = self._loaded().path
        return (
            f"{shown(path.name)} changed on disk and you have unsaved edits: F5 reloads it "
            f"(dropping them), Ctrl+Shift+S saves yours as {shown(save_as_path(path).name)}"
        )

    # -- display --------------------------------------------------------------------
    def describe(self) -> str:
        cur = self.current()
        if cur is None:
            return "no mirror selected"
        e, tf, m = cur
        x, y, z = tf.position
        yaw = _angles(tf.rotation)[0]
        shape = "" if m.shape == "flat" else f"{m.shape} "
        if m.shape in CURVED_SHAPES:
            shape = f"{m.shape} {m.curvature:+.2f}/m "
        return (
            f"{mirror_name(e)}: {m.reflection} {shape}{m.size[0]:.2f}x{m.size[1]:.2f} m"
            f" at ({x:.2f}, {y:.2f}, {z:.2f}) yaw {yaw:.0f}"
        )

    def status(self) -> str:
        if self.offer is not None:
            return (
                f"autosave {shown(self.offer)} has unsaved edits: Ctrl+R restores, Ctrl+D discards"
            )
        mark = "  (unsaved: Ctrl+S)" if self.unsaved else ""
        if self.current() is None:
            return f"editor: N place, Tab select{mark}"
        return f"editor: {self.describe()}{mark}"

    def outlines(self) -> list[np.ndarray]:
        """The selected mirror's corners in world space, for the HUD's outline."""
        cur = self.current()
        if cur is None:
            return []
        _, tf, m = cur
        right = tf.rotation[:, 0] * m.size[0] * tf.scale[0] / 2
        up = tf.rotation[:, 1] * m.size[1] * tf.scale[1] / 2
        c = tf.position
        return [np.stack([c - right - up, c + right - up, c + right + up, c - right + up])]


def _index(names: tuple[str, ...], name: str) -> int:
    return names.index(name) if name in names else -1


def _bent(m: Mirror, curvature: float) -> float:
    """``curvature`` kept within the shape's limit (engine/shapes.py) for the mirror's size."""
    if m.shape not in CURVED_SHAPES:
        return curvature
    limit = round(curvature_limit(m.shape, m.axis, m.size) - 5e-4, 3)
    return float(min(max(curvature, -limit), limit))


def _shape_update(m: Mirror, original: MirrorSpec | None) -> dict:
    """The shape keys of a mirror's entry that differ from ``original`` (all that
    differ from the defaults for a new entry)."""
    was = original or MirrorSpec(position=(0, 0, 0), size=(1, 1))
    out: dict = {}
    if m.shape != was.shape:
        out["shape"] = m.shape
    if m.shape in CURVED_SHAPES and (m.curvature != was.curvature or "shape" in out):
        out["curvature"] = m.curvature
    return out


def _dump(spec: MirrorSpec) -> dict:
    return spec.model_dump(mode="json", by_alias=True, exclude_unset=True)


def _same_level(text: str, level: Level) -> bool:
    """Whether the spliced text reads back as the level meant (else write the model)."""
    try:
        back = parse_level(text.removeprefix("\ufeff"))
    except LevelError:
        return False
    return back == level


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except (OSError, RuntimeError):
        return False


_NOTHING = "no mirror selected (Tab selects, N places one)"


def mirror_spec(
    entity: int, tf: Transform, m: Mirror, original: MirrorSpec | None = None
) -> MirrorSpec:
    """A mirror's file entry: the original with what changed, or a new entry.

    View toggles (P, R) are not saved: the :class:`Authored` settings are.
    """
    level = esper.try_component(entity, Authored)
    reflection = level.reflection if level else m.reflection
    mode = level.parallax_mode if level else m.parallax_mode
    parallax = _parallax(mode, m, original)
    if original is None:
        fields = {
            "name": mirror_name(entity),
            "position": _round(tf.position, 4),
            "rotation": _angles(tf.rotation),
            "size": _round(m.size, 4),
            "reflection": reflection,
            "parallax": parallax,
        }
        extra = {"resolution": m.resolution, "update": m.update, "reflectance": m.reflectance,
                 "tint": _round(m.tint, 4)}  # fmt: skip
        for key, value in extra.items():
            if value != MirrorSpec.model_fields[key].default:
                fields[key] = value
        return MirrorSpec(**fields, **_shape_update(m, None))
    update: dict = {}
    if not np.allclose(np.array(original.position, F32), tf.position, atol=1e-4):
        update["position"] = _round(tf.position, 4)
    if not np.allclose(rotation_ypr(original.rotation), tf.rotation, atol=1e-4):
        update["rotation"] = _angles(tf.rotation)
    if not np.allclose(original.size, m.size, atol=1e-6):
        update["size"] = _round(m.size, 4)
    if reflection != original.reflection:
        update["reflection"] = reflection
    if parallax != original.parallax:
        update["parallax"] = parallax
    shaped = _shape_update(m, original)
    if not shaped:
        return original.model_copy(update=update)
    # A new shape may drop keys the old one had (a ball has no curvature): validate again.
    data = {**_dump(original.model_copy(update=update)), **shaped}
    if m.shape not in CURVED_SHAPES:
        data.pop("curvature", None)
    if m.shape != "cylinder":
        data.pop("axis", None)
    return MirrorSpec.model_validate(data)


def _parallax(mode: str, m: Mirror, original: MirrorSpec | None):
    if mode in ("none", "room", "depth"):
        return mode
    if original is not None and isinstance(original.parallax, (AxisBox, OrientedBox)):
        return original.parallax
    box = m.parallax
    if box is None:
        return "none"
    return OrientedBox(
        center=_round3(box.center, 4),
        size=_round3(box.half_size * 2, 4),
        rotation=_angles(box.rotation),
    )


# -- keys ---------------------------------------------------------------------------
def editor_keys(editor: Editor, key: str, shift: bool) -> str | None:
    """The editor's keys (see docs/controls.md); None for a key it does not use."""
    step = MOVE_STEP * (5 if shift else 1)
    actions = {
        "n": editor.place,
        "tab": lambda: editor.select_next(-1 if shift else 1),
        "i": lambda: editor.move(forward=step),
        "k": lambda: editor.move(forward=-step),
        "j": lambda: editor.move(right=-step),
        "l": lambda: editor.move(right=step),
        "u": lambda: editor.move(up=step),
        "o": lambda: editor.move(up=-step),
        "bracketleft": lambda: editor.turn(TURN_STEP),
        "bracketright": lambda: editor.turn(-TURN_STEP),
        "minus": lambda: editor.resize(1 / SIZE_STEP),
        "num_subtract": lambda: editor.resize(1 / SIZE_STEP),
        "equal": lambda: editor.resize(SIZE_STEP),
        "num_add": lambda: editor.resize(SIZE_STEP),
        "delete": editor.delete,
        "backspace": editor.delete,
        "m": editor.cycle_kind,
        "c": editor.cycle_shape,
        "comma": lambda: editor.bend(-BEND_STEP * (5 if shift else 1)),
        "period": lambda: editor.bend(BEND_STEP * (5 if shift else 1)),
    }
    action = actions.get(key)
    return action() if action else None


class GameKeys:
    """The game's keys in the window: mirror toggles (:mod:`game.controls`) and the editor."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.editor = Editor(engine)

    def on_key(self, key: str, ctrl: bool, shift: bool) -> str | None:
        if ctrl:
            ed = self.editor
            actions = {
                "s": ed.save_as if shift else ed.save,
                "z": ed.redo if shift else ed.undo,
                "y": ed.redo,
                "r": ed.restore,
                "d": ed.discard,
            }
            action = actions.get(key)
            return action() if action else None
        if key in ("p", "b", "r"):
            return controls.KEYS[key](self.engine)
        return editor_keys(self.editor, key, shift)

    # what the window asks before quitting or reloading (engine/platform/window.py)
    def quit_hold(self) -> str | None:
        return self.editor.quit_hold()

    def reload_hold(self) -> str | None:
        return self.editor.reload_hold()

    def on_quit(self) -> None:
        self.editor.on_quit()

    def tick(self, dt: float) -> str | None:
        return self.editor.tick(dt)

    def hud_lines(self) -> list[str]:
        return [controls.toggles_line(self.engine), self.editor.status()]

    def outlines(self) -> list[np.ndarray]:
        return self.editor.outlines()
