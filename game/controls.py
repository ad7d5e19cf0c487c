"""Game keys on top of the engine: the mirror toggles P (none / room / depth), B,
R and the kind cycle M.

P, B and R are *view* toggles for every mirror at once. Before one changes a
mirror it records the level's own setting in an :class:`Authored` component,
so the next press restores it and the editor saves the level's setting rather
than a toggle left on. M changes one mirror's kind for good (the editor saves
it). Each function takes the :class:`Engine` and returns one status line for
the HUD and the console; none needs a window.

Changed components are added again (``esper.add_component``): that is what tells
the ECS, and so the render system's cached queries, that the mirror changed.
"""

from __future__ import annotations

from dataclasses import dataclass

import esper
import numpy as np

from engine.app import Engine
from engine.components import REFLECTIONS, Mirror, Name, Player, Reflection, RoomBounds, Transform
from engine.render.frame import CUBE_KIND_NAMES
from engine.shapes import effective


@dataclass
class Authored:
    """A mirror's settings as its level has them, while a view toggle overrides them."""

    reflection: str
    parallax_mode: str


def mirrors(engine: Engine) -> list[tuple[int, Transform, Mirror]]:
    """Every mirror as (entity, transform, mirror), in creation (file) order."""
    engine.world.activate()
    rows = esper.get_components(Transform, Mirror)
    return sorted(((e, t, m) for e, (t, m) in rows), key=lambda r: r[0])


def mirror_name(entity: int) -> str:
    name = esper.try_component(entity, Name)
    return name.value if name else f"mirror{entity}"


def authored(entity: int, mirror: Mirror) -> Authored:
    """The level's settings of a mirror (recorded now if no toggle has touched it yet)."""
    found = esper.try_component(entity, Authored)
    if found is None:
        found = Authored(mirror.reflection, mirror.parallax_mode)
        esper.add_component(entity, found)
    return found


def commit(entity: int, mirror: Mirror) -> None:
    """Re-add a changed Mirror so the render system sees the change."""
    esper.add_component(entity, mirror)


def has_room(engine: Engine) -> bool:
    engine.world.activate()
    return bool(esper.get_component(RoomBounds))


# -- P: parallax ----------------------------------------------------------------
PARALLAX_CYCLE = ("none", "room", "depth")  # what P steps through, in order


def parallax_state(engine: Engine) -> str:
    """``none`` (every mirror off), ``depth`` (any marches depths) or ``room``."""
    modes = {m.parallax_mode for _, _, m in mirrors(engine)}
    if "depth" in modes:
        return "depth"
    return "room" if modes - {"none"} else "none"


def parallax_on(engine: Engine) -> bool:
    return parallax_state(engine) != "none"


def toggle_parallax(engine: Engine) -> str:
    """Cycle every mirror's parallax: none, room (each to its level's box, else
    the room), depth (dynamic and recursive mirrors march their cubes' depths,
    against the room; the others stay as in room), then none again."""
    rows = mirrors(engine)
    if not rows:
        return "parallax: no mirrors"
    now = parallax_state(engine)
    want = PARALLAX_CYCLE[(PARALLAX_CYCLE.index(now) + 1) % len(PARALLAX_CYCLE)]
    room = has_room(engine)
    if want == "depth" and not (room and any(m.reflection in CUBE_KIND_NAMES for _, _, m in rows)):
        want = "none"  # nothing could march: skip the step
    for e, _, m in rows:
        authored(e, m)
        mode = "none"
        if want != "none":
            level = esper.try_component(e, Authored)
            mode = level.parallax_mode if level else m.parallax_mode
            if mode in ("none", "depth"):
                mode = "box" if m.parallax is not None else ("room" if room else "none")
            if want == "depth" and room and m.reflection in CUBE_KIND_NAMES:
                mode = "depth"
        m.parallax_mode = mode
        commit(e, m)
    state = parallax_state(engine)
    if state != "none":
        return f"parallax on ({state})"
    if want != "none":
        return "parallax: no box to correct against (the level has no room)"
    return "parallax off"


# -- B: bump ----------------------------------------------------------------------
def bumpy(engine: Engine) -> list[tuple[int, Mirror]]:
    return [(e, m) for e, _, m in mirrors(engine) if m.bump is not None and m.bump.amplitude > 0]


def bump_on(engine: Engine) -> bool:
    return any(m.bump_enabled for _, m in bumpy(engine))


def toggle_bump(engine: Engine) -> str:
    """The funhouse distortion off for every bumpy mirror, or back on."""
    rows = bumpy(engine)
    if not rows:
        return "bump: no mirror has one"
    on = not bump_on(engine)
    for e, m in rows:
        m.bump_enabled = on
        commit(e, m)
    return f"bump {'on' if on else 'off'}"


# -- R: recursion -----------------------------------------------------------------
def cube_mirrors(engine: Engine) -> list[tuple[int, Mirror]]:
    return [(e, m) for e, _, m in mirrors(engine) if m.reflection in CUBE_KIND_NAMES]


def recursion_on(engine: Engine) -> bool:
    return any(m.reflection == "recursive" for _, m in cube_mirrors(engine))


def toggle_recursion(engine: Engine) -> str:
    """Recursive cube mirrors become dynamic (one bounce), or back.

    Turning it back on restores the mirrors the level made recursive; in a level
    with none, every dynamic mirror becomes recursive.
    """
    rows = cube_mirrors(engine)
    if not rows:
        return "recursion: no dynamic or recursive mirror"
    if recursion_on(engine):
        for e, m in rows:
            if m.reflection == "recursive":
                authored(e, m)
                m.reflection = "dynamic"
                commit(e, m)
        return "recursion off (recursive mirrors render as dynamic)"
    level = [(e, m) for e, m in rows if _authored_kind(e) == "recursive"]
    for e, m in level or rows:
        authored(e, m)
        m.reflection = "recursive"
        commit(e, m)
    return "recursion on"


def _authored_kind(entity: int) -> str | None:
    found = esper.try_component(entity, Authored)
    return found.reflection if found else None


# -- M: kind ----------------------------------------------------------------------
def nearest_mirror(engine: Engine) -> int | None:
    """The mirror whose centre is closest to the player's eyes."""
    rows = mirrors(engine)
    tf = engine.player_transform()
    if not rows or tf is None:
        return None
    player = next((p for _, p in esper.get_component(Player)), None)
    eye = tf.position + np.array([0, player.eye_height if player else 1.7, 0], np.float32)
    return min(rows, key=lambda r: float(np.linalg.norm(r[1].position - eye)))[0]


def next_kind(kind: Reflection) -> Reflection:
    """static -> dynamic -> recursive -> planar -> static."""
    return REFLECTIONS[(REFLECTIONS.index(kind) + 1) % len(REFLECTIONS)]


def cycle_kind(engine: Engine, entity: int | None = None) -> str:
    """Give a mirror (default: the nearest) the next reflection kind, for good."""
    engine.world.activate()
    if entity is None:
        entity = nearest_mirror(engine)
    if entity is None or not esper.entity_exists(entity):
        return "no mirror to change"
    m = esper.component_for_entity(entity, Mirror)
    m.reflection = next_kind(m.reflection)
    if m.reflection == "planar" and effective(m.shape, m.curvature) != "flat":
        m.reflection = next_kind(m.reflection)  # planar is for flat mirrors only
    level = esper.try_component(entity, Authored)
    if level is not None:
        level.reflection = m.reflection
    commit(entity, m)
    return f"{mirror_name(entity)}: {m.reflection}"


def toggles_line(engine: Engine) -> str:
    """The toggles' state for the HUD."""

    def state(on: bool, any_: bool) -> str:
        return ("on" if on else "off") if any_ else "-"

    depth = " (depth)" if parallax_state(engine) == "depth" else ""
    return (
        f"[P] parallax {state(parallax_on(engine), bool(mirrors(engine)))}{depth}"
        f"  [B] bump {state(bump_on(engine), bool(bumpy(engine)))}"
        f"  [R] recursion {state(recursion_on(engine), bool(cube_mirrors(engine)))}"
        "  [M] kind"
    )


KEYS = {"p": toggle_parallax, "b": toggle_bump, "r": toggle_recursion, "m": cycle_kind}
"""Key name (as :mod:`engine.input` names keys) -> action."""
