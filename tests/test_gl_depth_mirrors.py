"""Depth parallax rendered for real: reflections land where the planar mirror puts
them (a ball, the player), cube mips do not alias, recursion settles."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import save_failure
from tests.helpers import engine_for

SIZE = (320, 180)
ROOM = {
    "min": [-3, 0, -3], "max": [3, 2.8, 3], "texture": "builtin:grid",
    "colors": {"floor": [0.6, 0.6, 0.6], "ceiling": [0.7, 0.7, 0.7], "-x": [0.2, 0.3, 0.8],
               "+x": [0.8, 0.8, 0.2], "-z": [0.5, 0.5, 0.5], "+z": [0.2, 0.7, 0.3]},
}  # fmt: skip
LIGHT = {"ambient": 0.5, "lights": [{"kind": "point", "position": [0, 2.5, 0]}]}
BALL = {"mesh": "builtin:sphere", "position": [0.9, 0.9, -1.2], "scale": 0.6,
        "color": [1.0, 0.05, 0.05]}  # fmt: skip
EYE, TARGET = (0.2, 1.5, 0.8), (0.0, 1.3, -3.0)


def mirror(reflection="dynamic", parallax="depth", **extra):
    return {"name": "m", "position": [0, 1.4, -2.98], "size": [2.4, 1.8],
            "reflection": reflection, "parallax": parallax, "resolution": 256, **extra}  # fmt: skip


def shot(tmp_path, backend, level, eye=EYE, target=TARGET, frames=2, fov=60.0):
    e = engine_for(tmp_path, level, backend, size=SIZE)
    try:
        if eye is not None:
            e.set_view(eye, target, fov)
        for _ in range(frames):
            e.step()
        return backend.read_frame()[..., :3].astype(float)
    finally:
        e.close()


def mirror_mask(tmp_path, backend, level, **kw) -> np.ndarray:
    """The mirror's pixels: where a black-tinted mirror is black."""
    dark = {**level, "mirrors": [{**level["mirrors"][0], "tint": [0, 0, 0]}]}
    return shot(tmp_path, backend, dark, **kw).sum(axis=-1) < 3


def red_centroid(img, mask):
    red = mask & (img[..., 0] > 110) & (img[..., 1] < 70) & (img[..., 2] < 70)
    assert red.sum() > 20, "the ball must show in the mirror"
    ys, xs = np.nonzero(red)
    return np.array([xs.mean(), ys.mean()])


def level_with(m, entities=(BALL,), player=None):
    return {**LIGHT, "room": ROOM, "entities": list(entities), "mirrors": [m],
            "player": player or {"position": [-2.5, 0, 2.5], "model": None}}  # fmt: skip


def test_a_balls_reflection_lands_where_the_planar_mirror_puts_it(tmp_path, gl_backend):
    mask = mirror_mask(tmp_path, gl_backend, level_with(mirror("planar", "none")))
    at = {}
    for label, m in (("planar", mirror("planar", "none")), ("depth", mirror()),
                     ("room", mirror(parallax="room"))):  # fmt: skip
        img = shot(tmp_path, gl_backend, level_with(m))
        at[label] = red_centroid(img, mask)
    off = {k: float(np.linalg.norm(v - at["planar"])) for k, v in at.items()}
    if off["depth"] > 2:
        save_failure("depth-ball", mask=mask.astype(np.uint8) * 255)
    assert off["depth"] <= 2.0, off
    assert off["room"] > 2.0, off  # the box puts the ball on the wall behind it


def reflection_rows(tmp_path, backend, m, eye_height=1.7):
    """Rows the player's reflection spans, seen from their own eyes 2.5 m away."""
    player = {"position": [0, 0, -0.48], "yaw": 0, "pitch": -5, "eye_height": eye_height}
    body = shot(tmp_path, backend, level_with(m, (), player), eye=None)
    none = shot(tmp_path, backend, level_with(m, (), {**player, "model": None}), eye=None)
    # The body's dark clothes and hair, where the room behind is light: what the
    # capture point cannot see around the body (a streaked halo) is not body.
    diff = (np.abs(body - none).max(axis=-1) > 25) & (body.max(axis=-1) < 100)
    rows = np.flatnonzero(diff.sum(axis=1) >= 3)
    assert len(rows) > 10, "the player must show in the mirror"
    return rows.min(), rows.max(), diff


def test_the_players_reflection_is_as_tall_as_in_the_planar_mirror(tmp_path, gl_backend):
    top, bottom, _ = reflection_rows(tmp_path, gl_backend, mirror("planar", "none"))
    d_top, d_bottom, diff = reflection_rows(tmp_path, gl_backend, mirror())
    height, d_height = bottom - top, d_bottom - d_top
    if abs(d_height - height) > 0.05 * height:
        save_failure("depth-player", diff=diff.astype(np.uint8) * 255)
    assert abs(d_height - height) <= 0.05 * height, (height, d_height)
    assert abs((d_top + d_bottom) / 2 - (top + bottom) / 2) <= 0.05 * height  # and upright there
    r_top, r_bottom, _ = reflection_rows(tmp_path, gl_backend, mirror(parallax="room"))
    assert abs((r_bottom - r_top) - height) > 0.05 * height  # the box gets it wrong


def test_a_wall_hidden_from_the_capture_behind_an_object_is_drawn_as_the_planar_mirror_does(
    tmp_path, gl_backend
):
    """A column 0.9 m before the mirror hides a strip of the far wall from the
    capture point, which the mirrored eye sees beside the column's reflection.
    The depth mirror shades that wall itself (the level's room: its colour, grid
    and light), so there it shows what the planar mirror shows; guessing from
    the capture instead (``room_fill`` off) gives the wall's colour without its
    grid, and the floor's smeared."""
    column = {"mesh": "builtin:box", "position": [0.0, 1.3, -2.1], "scale": [0.35, 2.6, 0.35],
              "color": [0.1, 0.1, 1.0]}  # fmt: skip
    view = {"eye": (1.0, 1.5, -0.2), "target": (0.0, 1.4, -3.0)}
    planar_level = level_with(mirror("planar", "none"), (column,))
    mask = mirror_mask(tmp_path, gl_backend, planar_level, **view)
    planar = shot(tmp_path, gl_backend, planar_level, **view)
    got = {}
    for fill in (True, False):
        gl_backend.room_fill = fill
        got[fill] = shot(tmp_path, gl_backend, level_with(mirror(), (column,)), **view)

    def blue(img):
        return (img[..., 2] > 150) & (img[..., 0] < 80)

    # The band: mirror pixels, not the column, where the two ways differ.
    band = mask & ~blue(planar) & ~blue(got[True])
    band &= np.abs(got[True] - got[False]).max(axis=-1) > 8
    assert band.sum() > 800, band.sum()  # ~2000 at 320x180
    err = {f: np.abs(got[f] - planar).max(axis=-1)[band] for f in got}
    if np.median(err[True]) > 2 or err[True].mean() > err[False].mean() / 3:
        save_failure("depth-room-fill", planar=planar, fill=got[True], guess=got[False])
    assert np.median(err[True]) <= 2, np.median(err[True])  # measured 0
    assert err[True].mean() <= err[False].mean() / 3, (err[True].mean(), err[False].mean())


MIPS_QUALITY = "high"  # the preset with cube mip chains (auto on llvmpipe has none)


@pytest.mark.parametrize("parallax", ["room", "depth"])
def test_a_far_checkerboard_through_a_mirror_does_not_alias(tmp_path, gl_context, parallax):
    # Fine checks on the walls, a 1024 px cube, a wide mirror seen small from
    # afar: each screen pixel covers ~4 cube texels, so without mips the cube
    # is minified unfiltered and the checks alias into noise (measured at
    # "medium": error ~9, noise ~10). ``update: auto`` captures the whole cube
    # (an ``always`` room mirror is captured in windows and reads level 0).
    from engine.gl.backend import GLBackend

    gl_context.error  # noqa: B018 - clears what a previous test left (as gl_backend does)
    backend = GLBackend(gl_context, quality=MIPS_QUALITY)
    assert backend.quality.cube_mips == (MIPS_QUALITY == "high")
    room = {**ROOM, "texture": "builtin:checker", "max": [3, 2.8, 12]}
    m = {**mirror(parallax=parallax), "resolution": 1024, "size": [4.4, 2.4], "update": "auto"}
    level = {
        **LIGHT,
        "room": room,
        "mirrors": [m],
        "player": {"position": [0, 0, 11], "model": None},
    }
    view = {"eye": (0.0, 1.5, 10.0), "target": (0.0, 1.4, -3.0), "fov": 45.0}
    try:
        mask = mirror_mask(tmp_path, backend, level, **view)
        img = shot(tmp_path, backend, level, **view)
        # The truth: the planar mirror, supersampled 4x4 and averaged down.
        planar = {**level, "mirrors": [{**m, "reflection": "planar", "parallax": "none"}]}
        e = engine_for(tmp_path, planar, backend, size=(SIZE[0] * 4, SIZE[1] * 4))
        try:
            e.set_view(view["eye"], view["target"], view["fov"])
            e.step()
            big = backend.read_frame()[..., :3].astype(float)
        finally:
            e.close()
    finally:
        backend.release()
    assert gl_context.error == "GL_NO_ERROR"
    truth = big.reshape(SIZE[1], 4, SIZE[0], 4, 3).mean(axis=(1, 3))
    inner = (
        mask
        & np.roll(mask, 2, 0)
        & np.roll(mask, -2, 0)
        & np.roll(mask, 2, 1)
        & np.roll(mask, -2, 1)
    )
    assert inner.sum() > 1000
    err = np.abs(img - truth)[inner].mean()
    noise = np.abs(img - truth)[inner].std()
    if err > 5:
        save_failure(f"depth-mips-{parallax}", img=img, truth=truth)
    assert err <= 5 and noise <= 6, (err, noise)  # with mips: ~2.3 and ~2.5


@pytest.mark.parametrize("quality", ["medium", "high"])
def test_recursive_depth_mirrors_settle_and_stay_bounded(tmp_path, gl_context, quality):
    # medium: a depth mirror seen inside the other's capture uses the box
    # (Quality.capture_march); high: it marches the other's depths too.
    from engine.gl.backend import GLBackend

    gl_backend = GLBackend(gl_context, quality=quality)
    assert gl_backend.quality.capture_march == (quality == "high")
    a = {**mirror("recursive"), "name": "a"}
    b = {**mirror("recursive"), "name": "b", "position": [0, 1.4, 2.98], "rotation": [180, 0, 0]}
    level = {**LIGHT, "room": ROOM, "entities": [BALL], "mirrors": [a, b],
             "player": {"position": [-2.5, 0, 0], "model": None}}  # fmt: skip
    e = engine_for(tmp_path, level, gl_backend, size=SIZE)
    try:
        e.set_view((0.4, 1.5, 1.5), (0.0, 1.4, -3.0), 60.0)
        frames = []
        for _ in range(14):
            e.step()
            frames.append(gl_backend.read_frame()[..., :3].astype(float))
    finally:
        e.close()
        gl_backend.release()
    change = [np.abs(frames[k + 1] - frames[k]).max() for k in range(len(frames) - 1)]
    assert max(change[:4]) > 10  # bounces arrive over the first frames...
    assert max(change[-3:]) <= 2, change  # ...then the image stops changing
    assert frames[-1].mean() <= frames[0].mean() + 20  # damped: no runaway brightening
