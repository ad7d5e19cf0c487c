"""The sky is drawn only by views that may see it (engine/render/sky.py): the rule
on its own, and the pixels of views that skip it against views that draw it."""

from __future__ import annotations

import numpy as np
import pytest

import engine.render.planner as planner
from engine.math3d import look_at, perspective, reflect_matrix
from engine.render.frame import RoomShade
from engine.render.planner import make_views
from engine.render.sky import sky_hidden
from tests.helpers import engine_for

ROOM = RoomShade(np.array([-6.0, 0, -6]), np.array([6.0, 4, 6]), np.zeros((6, 3)), np.zeros(4))


def view(eye, target, near=0.05, far=100.0):
    """One view, as the planner makes it."""
    eye = np.float32(eye)
    proj = perspective(70.0, 16 / 9, near, far)
    return make_views(look_at(eye, np.float32(target))[None], proj, eye[None], [0], -1)


def test_only_a_view_inside_a_closed_room_that_reaches_its_far_walls_hides_the_sky():
    middle = view((0, 1.7, 4), (0, 1.7, -6))
    assert sky_hidden(ROOM, middle).tolist() == [True]
    # the near rectangle cut by the wall ahead: the sky shows where it is cut
    assert sky_hidden(ROOM, view((0, 1.7, -5.98), (0, 1.7, -6))).tolist() == [False]
    assert sky_hidden(ROOM, view((0, 1.7, -5.9), (0, 1.7, -6))).tolist() == [True]
    # the far plane before the farthest corner: beyond it the sky shows
    assert sky_hidden(ROOM, view((0, 1.7, 4), (0, 1.7, -6), far=9.5)).tolist() == [False]
    assert sky_hidden(ROOM, view((0, 1.7, 4), (0, 1.7, -6), far=10.5)).tolist() == [True]
    outside = view((0, 1.7, 9), (0, 1.7, 0))
    both = make_views(
        np.concatenate([middle.view, outside.view]), middle.proj[0],
        np.concatenate([middle.eye, outside.eye]), [0, 1], -1,
    )  # fmt: skip
    assert sky_hidden(ROOM, both).tolist() == [True, False]
    # a planar mirror's camera: the eye mirrored out of the room, behind the glass
    flip = reflect_matrix(np.float32([0, 0, -5.9]), np.float32([0, 0, 1]))
    glass = make_views(middle.view @ flip, middle.proj[0], [[0, 1.7, -15.8]], [0], -1)
    assert sky_hidden(ROOM, glass).tolist() == [False]
    open_top = RoomShade(ROOM.min, ROOM.max, ROOM.colors, ROOM.material, ceiling=False)
    assert sky_hidden(open_top, middle).tolist() == [False]
    assert sky_hidden(None, middle).tolist() == [False]


LEVEL = {
    "room": {"min": [-6, 0, -6], "max": [6, 4, 6], "texture": "builtin:grid"},
    "sky": {"cubemap": "builtin:axes"},
    "player": {"position": [0, 0, 4], "model": None},
    "entities": [{"mesh": "builtin:box", "position": [0, 0.5, 0], "color": [0.8, 0.3, 0.2]}],
    "mirrors": [{"position": [0, 1.6, -5.92], "size": [2, 2], "reflection": "dynamic"}],
}


@pytest.mark.parametrize(
    "eye, target",
    [((0, 1.7, 4), (0, 1.6, -6)), ((0, 1.7, -5.98), (0, 1.6, -6)), ((5.97, 3.97, 5.97), (6, 4, 6))],
    ids=["middle", "against the wall", "in a corner"],
)
def test_a_pass_that_skips_the_sky_draws_what_drawing_it_draws(
    tmp_path, gl_backend, monkeypatch, eye, target
):
    shots = {}
    for rule in ("always", "never", "as it may"):  # the sky drawn by every pass, by none
        with monkeypatch.context() as patch:
            if rule != "as it may":
                patch.setattr(planner, "draws_sky", lambda scene, views, on=rule == "always": on)
            folder = tmp_path / rule
            folder.mkdir()
            e = engine_for(folder, LEVEL, gl_backend, size=(160, 90))
            try:
                e.set_view(eye, target)
                e.step()
                shots[rule] = e.backend.read_frame().astype(int)
            finally:
                e.close()
    assert np.array_equal(shots["as it may"], shots["always"])
    sky_seen = (np.abs(shots["never"] - shots["always"]).max(axis=-1) > 8).sum()
    assert (sky_seen > 0) == (eye != (0, 1.7, 4))  # (the test sees a sky left out)
