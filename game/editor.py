"""The in-game level editor: place, select, move, turn, resize, delete and save mirrors.

Logic only, driven by key names, so it is tested without a window; the window
hands it keys through :class:`GameKeys`. Saving rebuilds the level from the
file's own :class:`Level` plus the mirrors as they are now: entities, lights,
room colours, ``$schema`` and even which keys the author wrote stay as they were,
and a mirror the editor did not touch is written back exactly as it was read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import esper
import numpy as np

from engine.app import Engine
from engine.components import Mirror, Name, Player, Transform
from engine.errors import FunhouseError
from engine.level.loader import LoadedLevel, parse_level
from engine.level.save import level_text, save_level
from engine.level.schema import MAX_MIRRORS, AxisBox, Level, MirrorSpec, OrientedBox
from engine.math3d import rotation_ypr, ypr_from_rotation
from game import controls
from game.controls import Authored, commit, mirror_name

F32 = np.float32
PLACE_DISTANCE = 1.5  # metres in front of the player
NEW_SIZE = (1.2, 2.0)  # width, height of a placed mirror (metres)
MOVE_STEP = 0.1  # metres per key press (Shift: x5)
TURN_STEP = 15.0  # degrees per key press
SIZE_STEP = 1.1  # factor per key press
MIN_SIZE, MAX_SIZE = 0.1, 20.0


def _round(values, digits: int) -> tuple[float, ...]:
    return tuple(round(float(v), digits) + 0.0 for v in values)  # + 0.0: no "-0"


def _angles(rotation: np.ndarray) -> tuple[float, ...]:
    """[yaw, pitch, roll] of a rotation matrix, rounded, yaw in (-180, 180]."""
    yaw, pitch, roll = (float(a) for a in ypr_from_rotation(rotation))
    yaw = (yaw + 180.0) % 360.0 - 180.0
    yaw = 180.0 if yaw == -180.0 else yaw
    return _round((yaw, pitch, roll), 3)


def _player(engine: Engine) -> tuple[Player, Transform] | None:
    engine.world.activate()
    for _, (p, t) in esper.get_components(Player, Transform):
        return p, t
    return None


def _axes(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The player's forward and right on the floor plane (yaw 0 looks toward -Z)."""
    y = np.radians(yaw)
    return F32([-np.sin(y), 0, -np.cos(y)]), F32([np.cos(y), 0, -np.sin(y)])


@dataclass
class Editor:
    """Edits the mirrors of a running level; ``selected`` is a mirror entity or None."""

    engine: Engine
    selected: int | None = None
    unsaved: bool = False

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
            Transform(pos.astype(F32), rotation_ypr([player.yaw, 0, 0]), F32([1, 1, 1])),
            Mirror(size=NEW_SIZE, reflection="dynamic", parallax_mode="room" if room else "none"),
        )
        self.unsaved = True
        return f"placed {self.describe()}"

    def move(self, right: float = 0.0, forward: float = 0.0, up: float = 0.0) -> str:
        """Move the selected mirror, relative to where the player looks, in metres."""
        cur = self.current()
        found = _player(self.engine)
        if cur is None:
            return _NOTHING
        e, tf, _ = cur
        ahead, side = _axes(found[0].yaw if found else 0.0)
        tf.position[:] = tf.position + side * right + ahead * forward + F32([0, up, 0])
        esper.add_component(e, tf)
        self.unsaved = True
        return self.describe()

    def turn(self, degrees: float) -> str:
        """Yaw the selected mirror (counter-clockwise seen from above for positive)."""
        cur = self.current()
        if cur is None:
            return _NOTHING
        e, tf, _ = cur
        tf.rotation[:] = rotation_ypr([degrees, 0, 0]) @ tf.rotation
        esper.add_component(e, tf)
        self.unsaved = True
        return self.describe()

    def resize(self, factor: float) -> str:
        """Scale the selected mirror's width and height (kept between 0.1 and 20 m)."""
        cur = self.current()
        if cur is None:
            return _NOTHING
        e, _, m = cur
        w, h = m.size
        k = min(factor, MAX_SIZE / max(w, h)) if factor > 1 else max(factor, MIN_SIZE / min(w, h))
        m.size = (round(w * k, 4), round(h * k, 4))
        commit(e, m)
        self.unsaved = True
        return self.describe()

    def delete(self) -> str:
        cur = self.current()
        if cur is None:
            return _NOTHING
        name = mirror_name(cur[0])
        esper.delete_entity(cur[0], immediate=True)
        self.selected = None
        self.unsaved = True
        return f"deleted {name}"

    def cycle_kind(self) -> str:
        """M: the selected mirror's (or else the nearest one's) next reflection kind."""
        cur = self.current()
        text = controls.cycle_kind(self.engine, cur[0] if cur else None)
        self.unsaved = True
        return text

    # -- saving --------------------------------------------------------------------
    def level(self) -> Level:
        """The level file's model with the mirrors as they are now."""
        loaded = self._loaded()
        originals = dict(zip(self.engine.spawned.mirrors, loaded.level.mirrors))
        specs = [
            mirror_spec(e, tf, m, originals.get(e)) for e, tf, m in controls.mirrors(self.engine)
        ]
        return loaded.level.model_copy(update={"mirrors": specs})

    def save(self, path: str | Path | None = None) -> str:
        """Ctrl+S: validate, then write atomically (the old file becomes ``.bak``).

        Saving to the level's own file makes it the new baseline (later saves and
        the window's reload compare against it); another path is an exported copy.
        """
        loaded = self._loaded()
        target = Path(path) if path is not None else loaded.path
        level = self.level()
        parse_level(level_text(level), str(target))  # LevelError: one line per problem
        save_level(level, target)
        if target.resolve() == loaded.path.resolve():
            self.engine.level = LoadedLevel(level, loaded.path, loaded.base_dir)
            self.engine.spawned.mirrors = [e for e, _, _ in controls.mirrors(self.engine)]
            self.unsaved = False
        return f"saved {target} ({len(level.mirrors)} mirrors)"

    def _loaded(self) -> LoadedLevel:
        if self.engine.level is None:
            raise FunhouseError("no level loaded: nothing to save")
        return self.engine.level

    # -- display --------------------------------------------------------------------
    def describe(self) -> str:
        cur = self.current()
        if cur is None:
            return "no mirror selected"
        e, tf, m = cur
        x, y, z = tf.position
        yaw = _angles(tf.rotation)[0]
        return (
            f"{mirror_name(e)}: {m.reflection} {m.size[0]:.2f}x{m.size[1]:.2f} m"
            f" at ({x:.2f}, {y:.2f}, {z:.2f}) yaw {yaw:.0f}"
        )

    def status(self) -> str:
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
        return MirrorSpec(**fields)
    update: dict = {}
    if not np.allclose(F32(original.position), tf.position, atol=1e-4):
        update["position"] = _round(tf.position, 4)
    if not np.allclose(rotation_ypr(original.rotation), tf.rotation, atol=1e-4):
        update["rotation"] = _angles(tf.rotation)
    if not np.allclose(original.size, m.size, atol=1e-6):
        update["size"] = _round(m.size, 4)
    if reflection != original.reflection:
        update["reflection"] = reflection
    if parallax != original.parallax:
        update["parallax"] = parallax
    return original.model_copy(update=update)


def _parallax(mode: str, m: Mirror, original: MirrorSpec | None):
    if mode in ("none", "room", "depth"):
        return mode
    if original is not None and isinstance(original.parallax, (AxisBox, OrientedBox)):
        return original.parallax
    box = m.parallax
    if box is None:
        return "none"
    return OrientedBox(
        center=_round(box.center, 4),
        size=_round(box.half_size * 2, 4),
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
            return self.editor.save() if key == "s" else None
        if key in ("p", "b", "r"):
            return controls.KEYS[key](self.engine)
        return editor_keys(self.editor, key, shift)

    def hud_lines(self) -> list[str]:
        return [controls.toggles_line(self.engine), self.editor.status()]

    def outlines(self) -> list[np.ndarray]:
        return self.editor.outlines()
