"""The rectangle a planar mirror's mirrored pass draws (engine/render/planar_windows.py),
checked on the numbers: a mirror straight ahead of a camera at the origin, worked out by
hand from the projection (x_ndc = x / (z tan(fov/2) aspect), y_ndc = y / (z tan(fov/2)))."""

from __future__ import annotations

import math

import numpy as np

from engine.math3d import perspective
from engine.render.frame import FULL_RECT, NO_PLANE
from engine.render.planar_windows import MARGIN_PX, planar_windows

SIZE = (320, 180)
FOV, ASPECT = 60.0, SIZE[0] / SIZE[1]
PROJ = perspective(FOV, ASPECT, 0.1, 100.0)  # a camera at the origin looking down -Z
T = math.tan(math.radians(FOV / 2))


def quad(x0, x1, y0, y1, z=-5.0):
    return np.array([[[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]], np.float32)


def ndc(x, y, z=-5.0):
    return x / (-z * T * ASPECT), y / (-z * T)


def test_the_rect_is_the_projected_quad_padded_by_the_margin_in_pixels():
    cone, rect = planar_windows(quad(-1.0, 0.5, -0.4, 0.8), PROJ, PROJ[None], SIZE, [False])
    (lx, ly), (hx, hy) = ndc(-1.0, -0.4), ndc(0.5, 0.8)
    px, py = 2 * MARGIN_PX / SIZE[0], 2 * MARGIN_PX / SIZE[1]  # the margin in NDC
    want = [(lx - px + 1) / 2, (ly - py + 1) / 2, (hx + px + 1) / 2, (hy + py + 1) / 2]
    np.testing.assert_allclose(rect[0], want, atol=1e-5)
    assert rect[0, 2] - rect[0, 0] < 0.5  # a fraction of the screen, not all of it
    assert not np.array_equal(cone[0], np.tile(NO_PLANE, (4, 1)))


def test_its_planes_keep_what_projects_inside_the_rect_and_cut_what_projects_outside():
    cone, rect = planar_windows(quad(-1.0, 0.5, -0.4, 0.8), PROJ, PROJ[None], SIZE, [False])

    def drawn(p):  # every plane: dot((p, 1), plane) >= 0
        return bool((cone[0] @ np.append(np.asarray(p, np.float32), 1.0) >= 0).all())

    assert drawn([-0.25, 0.2, -5.0])  # the quad's middle
    assert drawn([-0.5, 0.4, -20.0])  # far behind it, on the same line of sight
    # Just inside and just outside each side of the padded rect, at another depth.
    z = -9.0
    for side, (u, v) in enumerate([(0, 0.5), (1, 0.5), (0.5, 0), (0.5, 1)]):
        x0, y0, x1, y1 = rect[0]
        nx = 2 * (x0 + (x1 - x0) * u) - 1
        ny = 2 * (y0 + (y1 - y0) * v) - 1
        step = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]][side]) * 1e-3
        for inside, s in ((True, -step), (False, step)):
            mx, my = nx + s[0], ny + s[1]
            p = [mx * -z * T * ASPECT, my * -z * T, z]
            assert drawn(p) is inside, (side, inside)


def test_the_rect_is_cut_to_the_screen():
    _, rect = planar_windows(quad(-50.0, 1.0, -0.5, 40.0), PROJ, PROJ[None], SIZE, [False])
    x0, y0, x1, y1 = rect[0]
    assert x0 == 0.0 and y1 == 1.0 and 0.5 < x1 < 1.0 and 0.0 < y0 < 0.5


def test_a_bumped_mirror_and_one_with_a_corner_behind_the_camera_keep_the_whole_screen():
    both = np.concatenate([quad(-1.0, 1.0, -0.5, 0.5), quad(-1.0, 1.0, -0.5, 0.5)])
    behind = both.copy()
    behind[1, 0, 2] = 1.0  # one corner behind the eye: its projection is unbounded
    cone, rect = planar_windows(both, PROJ, np.stack([PROJ, PROJ]), SIZE, [True, False])
    assert np.array_equal(rect[0], FULL_RECT) and np.array_equal(cone[0], np.tile(NO_PLANE, (4, 1)))
    assert not np.array_equal(rect[1], FULL_RECT)  # the flat one beside it: its rect
    cone, rect = planar_windows(behind, PROJ, np.stack([PROJ, PROJ]), SIZE, [False, False])
    assert np.array_equal(rect[1], FULL_RECT) and np.array_equal(cone[1], np.tile(NO_PLANE, (4, 1)))
    assert not np.array_equal(rect[0], FULL_RECT)


def test_the_planes_are_those_of_the_mirrored_view_not_the_main_one():
    # The mirrored pass draws world points where the main view shows their mirror
    # images: its planes come from its own view_proj. A view turned half round
    # (x and z negated) keeps a point only where that view sees it inside the rect.
    flip = np.diag([-1.0, 1.0, -1.0, 1.0]).astype(np.float32)
    mirrored = PROJ @ flip
    cone, _ = planar_windows(quad(-1.0, 0.5, -0.4, 0.8), PROJ, mirrored[None], SIZE, [False])
    inside = np.array([0.25, 0.2, 5.0, 1.0], np.float32)  # the middle, seen from behind
    assert (cone[0] @ inside >= 0).all()
    assert not (cone[0] @ np.array([-0.25, 0.2, -5.0, 1.0], np.float32) >= 0).all()


def test_a_mirror_less_than_a_metre_ahead_gets_its_own_rect():
    # w (the depth) 0.6 m: projected like any other, not the whole screen
    _, rect = planar_windows(quad(-0.1, 0.05, -0.04, 0.08, z=-0.6), PROJ, PROJ[None], SIZE, [False])
    (lx, ly), (hx, hy) = ndc(-0.1, -0.04, -0.6), ndc(0.05, 0.08, -0.6)
    px, py = 2 * MARGIN_PX / SIZE[0], 2 * MARGIN_PX / SIZE[1]
    want = [(lx - px + 1) / 2, (ly - py + 1) / 2, (hx + px + 1) / 2, (hy + py + 1) / 2]
    np.testing.assert_allclose(rect[0], want, atol=1e-5)


def test_a_quad_wholly_beside_the_screen_gets_an_empty_rect_on_its_edge():
    # its bounding sphere may be in view while the quad is not: nothing to draw
    both = np.concatenate([quad(20.0, 21.0, -0.5, 0.5), quad(-21.0, -20.0, -0.5, 0.5)])
    _, rect = planar_windows(both, PROJ, np.stack([PROJ, PROJ]), SIZE, [False, False])
    assert rect[0, 0] == rect[0, 2] == 1.0 and rect[1, 0] == rect[1, 2] == 0.0
