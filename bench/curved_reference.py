"""Curved mirrors against a ray tracer (issue 12): exact where it can be exact.

An empty box room with one flat colour per face (ambient 1, no lights, no texture:
every wall pixel is its colour) and one curved mirror with ``parallax: room``: then
the cube sampled toward where the reflected ray leaves the box is exact up to
resampling, whatever the shape. A small numpy ray tracer finds, per pixel, where
the camera's ray meets the mirror's analytic surface (a cylinder's circle, a
sphere), reflects it about the true normal and takes the colour of the face it
leaves the room by. The PSNR of the mirror's pixels (the analytic silhouette,
eroded by 2 pixels) against the engine's render is printed as a table.

    python bench/curved_reference.py                    # table on stdout
    python bench/curved_reference.py --size 640x360 --cube 256
    python bench/curved_reference.py --images DIR        # engine | tracer | |diff| strips

Importable: :func:`measure` returns the rows, :func:`trace` the reference image.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(ROOT))

from bench.accuracy import erode, psnr  # noqa: E402
from engine.level.loader import LoadedLevel, parse_level  # noqa: E402
from engine.math3d import rotation_ypr  # noqa: E402
from game.figures import gl_backend, render_frames, view_proj  # noqa: E402

ROOM_MIN, ROOM_MAX = np.array([-3.0, 0.0, -3.0]), np.array([3.0, 2.8, 3.0])
# Face colours in box-face order -x, +x, -y (floor), +y (ceiling), -z, +z.
COLORS = np.array(
    [[0.2, 0.35, 0.85], [0.85, 0.8, 0.2], [0.6, 0.6, 0.6], [0.95, 0.95, 0.95],
     [0.85, 0.25, 0.2], [0.25, 0.75, 0.3]]
)  # fmt: skip
REFLECTANCE = 0.9
# name -> mirror entry: a convex cylinder on the -z wall (its edges 0.4 m behind its
# centre), a concave one, and a chrome ball in the middle of the room.
MIRRORS = {
    "cylinder": {"position": [0, 1.4, -2.5], "size": [2.4, 1.8], "shape": "cylinder",
                 "curvature": 0.5},
    "concave": {"position": [0, 1.4, -2.9], "size": [2.4, 1.8], "shape": "cylinder",
                "curvature": -0.4},
    "ball": {"position": [0, 1.4, 0], "size": [1.2, 1.2], "shape": "ball"},
}  # fmt: skip
VIEWS = (
    ("front", (0.0, 1.6, 2.2), (0.0, 1.4, -2.5), 60.0),
    ("oblique", (2.2, 1.9, 1.8), (0.0, 1.4, -1.0), 60.0),
)


def level(name: str, cube: int, mirror: dict | None = None) -> LoadedLevel:
    """The reference room with mirror ``name`` (dynamic, ``parallax: room``), or
    with ``mirror`` (its keys over those) instead (tests)."""
    c = COLORS.tolist()
    colors = {"-x": c[0], "+x": c[1], "floor": c[2], "ceiling": c[3], "-z": c[4], "+z": c[5]}
    base = {"name": name, "reflection": "dynamic", "parallax": "room", "resolution": cube,
            "reflectance": REFLECTANCE}  # fmt: skip
    mirror = {**MIRRORS.get(name, {}), **base, **(mirror or {})}
    data = {
        "format": 1,
        "name": f"curved reference ({name})",
        "room": {"min": ROOM_MIN.tolist(), "max": ROOM_MAX.tolist(), "colors": colors},
        "ambient": 1.0,
        "player": {"position": [0, 0, 2.5], "model": None},
        "mirrors": [mirror],
    }
    return LoadedLevel(parse_level(json.dumps(data), "curved.json"), ROOT / "bench" / "c.json",
                       ROOT / "bench")  # fmt: skip


def camera_rays(eye, target, fov: float, size: tuple[int, int]) -> np.ndarray:
    """(H,W,3) unit directions through the pixel centres (top row first)."""
    w, h = size
    inv = np.linalg.inv(view_proj(eye, target, fov, size).astype(np.float64))
    x = (np.arange(w) + 0.5) / w * 2 - 1
    y = 1 - (np.arange(h) + 0.5) / h * 2
    gx, gy = np.meshgrid(x, y)
    far = np.stack([gx, gy, np.ones_like(gx), np.ones_like(gx)], -1) @ inv.T
    d = far[..., :3] / far[..., 3:4] - np.asarray(eye, np.float64)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _hit_surface(spec: dict, eye: np.ndarray, d: np.ndarray):
    """Per ray: the hit point, the unit normal (world) and whether it hits."""
    rot = rotation_ypr(np.float32(spec.get("rotation", (0, 0, 0)))).astype(np.float64)
    c = np.asarray(spec["position"], np.float64)
    o = (eye - c) @ rot  # into the mirror's frame (columns are its axes)
    ld = d @ rot
    if spec["shape"] == "ball":
        r = spec["size"][0] / 2
        b = ld @ o
        disc = b * b - (o @ o - r * r)
        t = -b - np.sqrt(np.maximum(disc, 0))
        ok = (disc > 0) & (t > 0)
        p = o + t[..., None] * ld
        n = p / r
    else:  # a vertical-axis cylinder: the circle x² + (z + 1/k)² = 1/k² in the xz plane
        k = spec["curvature"]
        hw, hh = spec["size"][0] / 2, spec["size"][1] / 2
        oc = np.array([o[0], o[2] + 1 / k])
        dx, dz = ld[..., 0], ld[..., 2]
        a = dx * dx + dz * dz
        b = dx * oc[0] + dz * oc[1]
        disc = b * b - a * (oc @ oc - 1 / k**2)
        root = np.sqrt(np.maximum(disc, 0))
        t, ok = np.full(d.shape[:-1], np.inf), np.zeros(d.shape[:-1], bool)
        for sign in (-1, 1):  # the nearest root on the mirror's branch, inside its rectangle
            ti = (-b + sign * root) / np.maximum(a, 1e-12)
            p = o + ti[..., None] * ld
            branch = (p[..., 2] + 1 / k) * np.sign(k) >= 0
            good = (disc > 0) & (ti > 0) & branch & (np.abs(p[..., 0]) <= hw)
            good &= np.abs(p[..., 1]) <= hh
            take = good & (ti < t)
            t, ok = np.where(take, ti, t), ok | good
        p = o + np.where(ok, t, 0)[..., None] * ld
        n = np.stack([k * p[..., 0], np.zeros_like(t), 1 + k * p[..., 2]], -1)
    return p @ rot.T + c, n @ rot.T, ok


def _wall_color(p: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The colour of the box face the ray p + t d (from inside) leaves by."""
    safe = np.where(np.abs(d) > 1e-12, d, 1e-12)
    t = np.maximum((ROOM_MAX - p) / safe, (ROOM_MIN - p) / safe)  # (…,3) far slabs
    axis = np.argmin(t, axis=-1)
    positive = np.take_along_axis(d, axis[..., None], -1)[..., 0] > 0
    return COLORS[2 * axis + positive]


def trace(name: str, eye, target, fov: float, size: tuple[int, int]):
    """The exact image of the mirror ``name`` (uint8, (H,W,3)) and its pixels (H,W)."""
    eye = np.asarray(eye, np.float64)
    d = camera_rays(eye, target, fov, size)
    p, n, ok = _hit_surface(MIRRORS[name], eye, d)
    r = d - 2 * np.sum(d * n, -1, keepdims=True) * n
    color = _wall_color(p, r) * REFLECTANCE
    img = np.clip(np.rint(color * 255), 0, 255).astype(np.uint8)
    return img, ok


def measure(size=(640, 360), cube: int = 512, keep: bool = False, quality: str = "auto"):
    """Rows (mirror, view, PSNR dB, pixels[, engine, tracer, mask])."""
    rows = []
    with gl_backend(quality) as backend:
        for name in MIRRORS:
            lv = level(name, cube)
            for vname, eye, target, fov in VIEWS:
                ref, hit = trace(name, eye, target, fov, size)
                got = render_frames(backend, lv, eye, target, fov, size, 1)[-1][..., :3]
                mask = erode(hit, 2)
                row = [name, vname, psnr(got, ref, mask), int(mask.sum())]
                rows.append(row + ([got, ref, mask] if keep else []))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--cube", type=int, default=512)
    ap.add_argument("--quality", default="auto")
    ap.add_argument("--images", type=Path, help="write engine | tracer | diff x4 strips here")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    rows = measure(size, args.cube, keep=args.images is not None, quality=args.quality)
    print("| mirror | view | PSNR (dB) | pixels |")
    print("| --- | --- | --- | --- |")
    for row in rows:
        print(f"| {row[0]} | {row[1]} | {row[2]:.1f} | {row[3]} |")
    if args.images:
        args.images.mkdir(parents=True, exist_ok=True)
        for name, view, _, _, got, ref, mask in rows:
            diff = np.clip(np.abs(got.astype(int) - ref.astype(int)) * 4, 0, 255) * mask[..., None]
            strip = np.hstack([got, np.where(mask[..., None], ref, got), diff.astype(np.uint8)])
            Image.fromarray(strip).save(args.images / f"{name}_{view}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
