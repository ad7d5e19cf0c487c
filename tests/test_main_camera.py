"""The main view's matrices on the null backend, checked against the coordinate
conventions (docs/conventions.md), not against the code that builds them.

Where a point lands on screen is worked out here from first principles: yaw
0 looks toward -Z, yaw 90 toward -X, positive pitch looks up, +Y is up; the
projection is GL's (clip z in -1..1) with a vertical field of view and the
frame's width over height as aspect.
"""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.components import VIEW_FAR, VIEW_NEAR, Camera, Player, Transform
from engine.math3d import rotation_ypr
from engine.render.null_backend import NullBackend
from engine.render.planner import ViewCamera
from tests.helpers import engine_for

SIZE = (160, 90)
ROOM = {"min": [-6, 0, -6], "max": [6, 4, 6]}


def expected_ndc(eye, yaw, pitch, fov_y, aspect, near, far, point) -> np.ndarray:
    """Where ``point`` must land (x right, y up, z depth; all -1..1 inside)."""
    y, p = np.radians(yaw), np.radians(pitch)
    forward = np.array([-np.sin(y) * np.cos(p), np.sin(p), -np.cos(y) * np.cos(p)])
    right = np.array([np.cos(y), 0.0, -np.sin(y)])
    up = np.cross(right, forward)
    off = np.asarray(point, float) - np.asarray(eye, float)
    d, u, v = off @ forward, off @ right, off @ up
    t = np.tan(np.radians(fov_y) / 2)
    z = (far + near) / (far - near) - 2 * far * near / ((far - near) * d)
    return np.array([u / (d * t * aspect), v / (d * t), z])


def ndc(camera: ViewCamera, point) -> np.ndarray:
    clip = camera.proj @ camera.view @ np.array([*point, 1.0])
    return clip[:3] / clip[3]


# points all over the view: ahead, off to each side, near and far
POINTS = [(0, 0, -3), (1.0, 0.5, -4), (-0.7, -0.4, -2), (2.0, -1.0, -9), (0.1, 0.05, -0.2)]


@pytest.fixture
def engine(tmp_path):
    made = []

    def build(player=None, size=SIZE):
        data = {"room": ROOM, "player": player or {"position": [0, 0, 3]}}
        e = engine_for(tmp_path, data, NullBackend(), size=size)
        made.append(e)
        return e

    yield build
    for e in made:
        e.close()


def main_pass(engine):
    engine.step()
    return next(p for p in engine.render.backend.last if p.name == "main")


@pytest.mark.parametrize(
    "yaw, pitch", [(0, 0), (90, 0), (-135, 0), (30, 40), (200, -60), (0, 89)]
)  # fmt: skip
def test_the_players_view_looks_from_their_eyes_by_yaw_and_pitch(engine, yaw, pitch):
    e = engine({"position": [1.5, 0.25, 2.0], "eye_height": 1.6})
    e.world.activate()
    p = esper.component_for_entity(e.spawned.player, Player)
    p.yaw, p.pitch = float(yaw), float(pitch)
    e.render.render_frame()  # no movement step: the angles as set
    camera = e.render.main_camera()
    eye = np.array([1.5, 0.25 + 1.6, 2.0])
    np.testing.assert_allclose(camera.eye, eye, atol=1e-6)
    assert camera.hide_for == e.spawned.player  # their own body is not drawn
    aspect = SIZE[0] / SIZE[1]
    yr, pr = np.radians(yaw), np.radians(pitch)
    forward = np.array([-np.sin(yr) * np.cos(pr), np.sin(pr), -np.cos(yr) * np.cos(pr)])
    right = np.array([np.cos(yr), 0.0, -np.sin(yr)])
    up = np.cross(right, forward)
    for a, b, c in POINTS:  # (right, up, -forward) offsets from the eye
        point = eye + a * right + b * up - c * forward
        want = expected_ndc(eye, yaw, pitch, 60.0, aspect, VIEW_NEAR, VIEW_FAR, point)
        np.testing.assert_allclose(ndc(camera, point), want, atol=2e-4, err_msg=f"{point}")


def test_the_main_pass_is_handed_the_players_view(engine):
    e = engine({"position": [0, 0, 3], "yaw": 90, "pitch": 0})
    ahead = np.array([-2.0, 1.7, 3.0])  # 2 m toward -X at eye height
    got = main_pass(e).view_proj[0] @ np.array([*ahead, 1.0])
    np.testing.assert_allclose(got[:2] / got[3], [0, 0], atol=1e-5)


def test_the_aspect_is_the_frames_width_over_height_and_fov_is_vertical(engine):
    e = engine(size=(200, 50))
    e.world.activate()
    cam = esper.component_for_entity(e.spawned.camera, Camera)
    cam.fov_y, cam.near, cam.far = 50.0, 0.2, 30.0
    camera = e.render.main_camera()
    eye = camera.eye
    t = np.tan(np.radians(25.0))
    # the top edge of the view is tan(fov/2) up per metre ahead; the right edge 4x that
    np.testing.assert_allclose(ndc(camera, eye + [0, 2 * t, -2])[:2], [0, 1], atol=1e-5)
    np.testing.assert_allclose(ndc(camera, eye + [8 * t, 0, -2])[:2], [1, 0], atol=1e-5)
    # the camera's own clip planes: its near plane at depth -1, its far plane at +1
    assert ndc(camera, eye + [0, 0, -0.2])[2] == pytest.approx(-1, abs=1e-4)
    assert ndc(camera, eye + [0, 0, -30])[2] == pytest.approx(1, abs=1e-4)


def test_a_fixed_camera_looks_at_its_target_and_follows_a_moved_target(engine):
    """As the bench room's camera, which turns by moving its target each frame."""
    e = engine()
    e.world.activate()
    cam = esper.component_for_entity(e.spawned.camera, Camera)
    cam.follow, cam.fov_y = None, 60.0
    cam.position = np.float32([1, 2, 3])
    aspect = SIZE[0] / SIZE[1]
    for target, yaw, pitch in (((1, 2, -1), 0, 0), ((-3, 2, 3), 90, 0), ((1, 6, -1), 0, 45)):
        cam.target = np.float32(target)
        camera = main_camera_after_a_frame(e)
        np.testing.assert_allclose(camera.eye, [1, 2, 3])
        assert camera.hide_for == -1  # not a player's eyes
        for point in ((1.5, 2.5, 0), (0, 1.0, -2), (-1, 3, 1)):
            want = expected_ndc([1, 2, 3], yaw, pitch, 60, aspect, VIEW_NEAR, VIEW_FAR, point)
            np.testing.assert_allclose(ndc(camera, point), want, atol=2e-4)
        np.testing.assert_allclose(ndc(camera, target)[:2], [0, 0], atol=1e-5)


def main_camera_after_a_frame(e) -> ViewCamera:
    e.render.render_frame()
    return e.render.main_camera()


def test_a_fixed_camera_without_a_target_looks_toward_minus_z(engine):
    e = engine()
    e.world.activate()
    cam = esper.component_for_entity(e.spawned.camera, Camera)
    cam.follow, cam.target = None, None
    cam.position = np.float32([-2, 1, 4])
    camera = main_camera_after_a_frame(e)
    np.testing.assert_allclose(ndc(camera, (-2, 1, 1))[:2], [0, 0], atol=1e-5)
    # 1 m to the right at 3 m ahead, fov 60 vertical, 16:9
    right = 1 / (3 * np.tan(np.radians(30)) * SIZE[0] / SIZE[1])
    np.testing.assert_allclose(ndc(camera, (-1, 1, 1))[0], right, atol=1e-5)
    assert ndc(camera, (-2, 2, 1))[1] > 0  # +Y is up


def test_a_camera_whose_player_is_gone_looks_from_where_it_is(engine):
    e = engine()
    e.world.activate()
    cam = esper.component_for_entity(e.spawned.camera, Camera)
    cam.position, cam.target = np.float32([0, 1, 0]), np.float32([0, 1, -5])
    esper.delete_entity(e.spawned.player, immediate=True)
    camera = main_camera_after_a_frame(e)
    np.testing.assert_allclose(camera.eye, [0, 1, 0])
    np.testing.assert_allclose(ndc(camera, (0, 1, -5))[:2], [0, 0], atol=1e-5)


def test_a_world_without_a_camera_still_has_an_upright_view_toward_minus_z(engine):
    e = engine()
    e.world.activate()
    esper.delete_entity(e.spawned.camera, immediate=True)
    camera = main_camera_after_a_frame(e)
    eye = camera.eye.astype(float)
    aspect = SIZE[0] / SIZE[1]
    for point in POINTS:
        want = expected_ndc(eye, 0, 0, 60, aspect, VIEW_NEAR, VIEW_FAR, eye + point)
        np.testing.assert_allclose(ndc(camera, eye + point), want, atol=2e-4)


def test_a_free_camera_inside_the_players_body_does_not_draw_it(engine):
    """From inside the body one would see only its inside (render --eye at the
    player). The body (builtin:player) is 0.71 m wide along its own X, 0.31 m deep
    along its Z (-0.175..0.132), 1.81 m tall; turned and scaled with the player."""
    e = engine({"position": [0, 0, 3], "model": "builtin:player"})
    e.world.activate()
    body = e.spawned.player
    tf = esper.component_for_entity(body, Transform)

    def hidden(offset, yaw=0.0, scale=1.0) -> bool:
        tf.rotation[:] = rotation_ypr([yaw, 0, 0])
        tf.scale[:] = scale
        eye = np.float32([0, 0, 3]) + np.float32(offset)
        e.set_view(eye, eye + np.float32([0, 0, -5]))
        hide = e.render.main_camera().hide_for
        assert hide in (-1, body)
        return hide == body

    assert hidden((0.3, 1.0, 0.0))  # inside its width
    assert not hidden((0.0, 1.0, 0.3))  # in front of its chest
    assert not hidden((0.0, 1.9, 0.0))  # above its head
    assert not hidden((0.0, -0.1, 0.0))  # below its feet
    # turned 90 degrees: its X runs along world -Z, its Z along world +X
    assert not hidden((0.3, 1.0, 0.0), yaw=90)
    assert hidden((-0.15, 1.0, 0.0), yaw=90) and not hidden((0.15, 1.0, 0.0), yaw=90)
    # twice the size: twice as wide and tall
    assert hidden((0.6, 3.0, 0.0), scale=2.0) and not hidden((0.6, 1.0, 0.0), scale=0.5)
    assert hidden((0.0, 0.85, 0.0), scale=0.5) and not hidden((0.0, 0.95, 0.0), scale=0.5)
    # what the main pass draws: not the body from inside it, the body from outside
    tf.rotation[:], tf.scale[:] = rotation_ypr([0, 0, 0]), 1.0
    e.set_view((0, 1.0, 3), (0, 1.0, -5))
    drawn_inside = {int(x) for d in main_pass(e).draws for x in d.entities}
    e.set_view((0, 1.0, 5.5), (0, 1.0, -5))
    drawn_outside = {int(x) for d in main_pass(e).draws for x in d.entities}
    assert body not in drawn_inside and body in drawn_outside


def test_a_reloaded_body_model_is_measured_anew(engine, monkeypatch):
    """The body's box is cached per mesh; a reload that brings another model
    under the same name (a hot-reloaded file) must not keep the old box."""
    e = engine({"position": [0, 0, 3], "model": "builtin:player"})
    e.set_view((0, 1.2, 3), (0, 1.2, -5))  # chest height: inside the player model
    assert e.render.main_camera().hide_for == e.spawned.player
    box = e.resources.mesh("builtin:box")  # 1 m cube about the feet: up to 0.5 m
    real = e.resources.mesh
    monkeypatch.setattr(
        e.resources, "mesh", lambda ref: box if ref == "builtin:player" else real(ref)
    )
    e.world.activate()
    assert e.render.main_camera().hide_for == -1  # 1.2 m is above the new, smaller body
