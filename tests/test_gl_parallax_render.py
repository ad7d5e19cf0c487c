"""Parallax boxes and bumps rendered for real, against their numpy twin.

A mirror in a box room whose six faces have flat colours: per mirror pixel the
twin (engine/parallax.py's ``corrected_direction``, the shader's bump formula)
predicts the reflected direction, hence which face the captured cube shows
there. The rendered image must agree on >= 98 % of the mirror's pixels; the
same twin with the box rotation transposed, or the bump 40 % too strong, must
not (so the test can tell those bugs apart from the truth).
"""

from __future__ import annotations

import numpy as np

from engine.math3d import rotation_ypr
from engine.parallax import corrected_direction
from game.figures import view_proj
from tests.conftest import save_failure
from tests.helpers import engine_for

SIZE = (320, 180)
ROOM_MIN, ROOM_MAX = np.array([-3.0, 0.0, -4.0]), np.array([3.0, 3.0, 4.0])
# Room faces, in the twin's order: -x, +x, floor, ceiling, -z, +z.
FACE_KEYS = ["-x", "+x", "floor", "ceiling", "-z", "+z"]
FACE_COLOURS = np.array(
    [[0.9, 0.1, 0.1], [0.1, 0.9, 0.1], [0.9, 0.9, 0.9], [0.1, 0.1, 0.1], [0.1, 0.1, 0.9],
     [0.9, 0.9, 0.1]]
)  # fmt: skip
EYE, TARGET, FOV = (0.6, 1.6, 1.5), (0.0, 1.5, -3.2), 55.0
MIRROR = {"name": "m", "position": [0.0, 1.5, -3.2], "rotation": [15.0, 0.0, 0.0],
          "size": [3.6, 2.2], "reflection": "dynamic", "resolution": 256, "reflectance": 1.0}  # fmt: skip


def level(mirror: dict) -> dict:
    room = {"min": ROOM_MIN.tolist(), "max": ROOM_MAX.tolist(),
            "colors": {k: c.tolist() for k, c in zip(FACE_KEYS, FACE_COLOURS)}}  # fmt: skip
    return {"ambient": 1.0, "lights": [], "room": room, "mirrors": [mirror],
            "player": {"position": [0, 0, 3.5], "model": None}}  # fmt: skip


def render(tmp_path, backend, mirror: dict) -> np.ndarray:
    e = engine_for(tmp_path, level(mirror), backend, size=SIZE)
    e.set_view(EYE, TARGET, FOV)
    e.step()
    e.step()
    img = backend.read_frame()[..., :3].astype(float) / 255
    e.close()
    return img


def face_of(img: np.ndarray) -> np.ndarray:
    """(H,W) index of the room face colour nearest each pixel."""
    d = np.linalg.norm(img[..., None, :] - FACE_COLOURS, axis=-1)
    return d.argmin(axis=-1)


def predict(mirror: dict, box=None, amplitude=0.0, frequency=(0.0, 0.0)):
    """(inside (H,W) bool, face (H,W) int): the mirror's pixels (1 px in from its
    edge) and the room face the twin says each shows. ``box`` is (center, half, R)."""
    w, h = SIZE
    inv = np.linalg.inv(view_proj(EYE, TARGET, FOV, SIZE).astype(np.float64))
    xs, ys = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, 1 - (np.arange(h) + 0.5) / h * 2)
    ndc = np.stack([xs, ys, np.ones_like(xs), np.ones_like(xs)], axis=-1)
    far = ndc @ inv.T
    eye = np.array(EYE)
    d = far[..., :3] / far[..., 3:] - eye
    rot = rotation_ypr(mirror["rotation"])
    right, up, n = rot[:, 0], rot[:, 1], rot[:, 2]
    c = np.array(mirror["position"])
    t = ((c - eye) @ n) / (d @ n)
    p = eye + d * t[..., None]
    lx, ly = (p - c) @ right, (p - c) @ up
    hw, hh = mirror["size"][0] / 2, mirror["size"][1] / 2
    inside = (np.abs(lx) < hw - 0.03) & (np.abs(ly) < hh - 0.03) & (t > 0)
    nb = n + amplitude * np.sin(frequency[0] * lx)[..., None] * right
    nb = nb + amplitude * np.sin(frequency[1] * ly)[..., None] * up
    nb /= np.linalg.norm(nb, axis=-1, keepdims=True)
    v = d / np.linalg.norm(d, axis=-1, keepdims=True)
    r = v - 2 * np.einsum("...i,...i->...", v, nb)[..., None] * nb
    if box is not None:
        r = corrected_direction(p, r, c, *box)
    # What the cube captured at c shows along r: the room face its ray leaves by.
    safe = np.where(np.abs(r) > 1e-9, r, 1e-9)
    t_far = np.maximum((ROOM_MAX - c) / safe, (ROOM_MIN - c) / safe)
    axis = t_far.argmin(axis=-1)
    sign = np.take_along_axis(r, axis[..., None], -1)[..., 0] > 0
    return inside, axis * 2 + sign


def agreement(img, inside, face) -> float:
    return float((face_of(img)[inside] == face[inside]).mean())


def check(name, img, inside, face, wrong):
    """The image agrees with the twin; a twin with the bug named by ``wrong`` does not."""
    assert inside.sum() > 4000, "the mirror must fill a good part of the frame"
    good, bad = agreement(img, inside, face), agreement(img, inside, wrong)
    if good < 0.98:
        shown = (FACE_COLOURS[face] * inside[..., None] * 255).astype(np.uint8)
        save_failure(name, actual=img * 255, predicted=shown)
    assert good >= 0.98, f"{name}: image agrees with the twin on {good:.1%} of the mirror"
    assert bad < 0.95, f"{name}: the wrong twin agrees on {bad:.1%}: the test cannot tell"


def test_an_oriented_parallax_box_renders_as_its_numpy_twin_predicts(tmp_path, gl_backend):
    center, size, ypr = [0.0, 1.5, 0.0], [6.0, 3.0, 8.0], [30.0, 20.0, 10.0]
    mirror = {**MIRROR, "parallax": {"center": center, "size": size, "rotation": ypr}}
    img = render(tmp_path, gl_backend, mirror)
    rot = rotation_ypr(ypr)
    half = np.array(size) / 2
    inside, face = predict(mirror, (center, half, rot))
    _, transposed = predict(mirror, (center, half, rot.T))
    check("oriented-box", img, inside, face, transposed)


def test_a_bumped_mirror_bends_its_reflection_by_the_amplitude_it_was_given(tmp_path, gl_backend):
    # The bump's size, not only its presence: a bump 40 % too strong moves the
    # face boundaries of the reflection visibly.
    amp, freq = 0.12, (5.0, 4.0)
    box = {"min": ROOM_MIN.tolist(), "max": ROOM_MAX.tolist()}
    mirror = {**MIRROR, "parallax": box, "bump": {"amplitude": amp, "frequency": list(freq)}}
    img = render(tmp_path, gl_backend, mirror)
    aabb = ((ROOM_MIN + ROOM_MAX) / 2, (ROOM_MAX - ROOM_MIN) / 2, np.eye(3))
    inside, face = predict(mirror, aabb, amp, freq)
    _, strong = predict(mirror, aabb, amp * 1.4, freq)
    check("bump-size", img, inside, face, strong)
