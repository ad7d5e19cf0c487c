"""Generate the shipped skies: ``assets/sky/default`` and the debug ``assets/sky/axes``.

Each texel is coloured by its world direction, computed from the OpenGL cube
map convention (spec table 8.19), so the default sky is continuous across
face edges exactly when the orientation is right. Faces are written top row
first: the first row GL receives is t = 0.

Run: ``python tools/make_sky.py [--size 256] [--out assets/sky]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from PIL import Image

FACE_NAMES = ("px", "nx", "py", "ny", "pz", "nz")
SUN = np.array([0.4, 1.0, 0.3]) / np.linalg.norm([0.4, 1.0, 0.3])


def face_directions(face: int, size: int) -> np.ndarray:
    """Unit world directions (size, size, 3) of a face's texel centres, [row, col].

    Inverts table 8.19: with sc, tc in [-1, 1] (s across columns, t down rows),
    +X: (1, -tc, -sc)  -X: (-1, -tc, sc)  +Y: (sc, 1, tc)
    -Y: (sc, -1, -tc)  +Z: (sc, -tc, 1)   -Z: (-sc, -tc, -1)
    """
    c = (np.arange(size) + 0.5) / size * 2 - 1
    tc, sc = np.meshgrid(c, c, indexing="ij")  # tc varies by row, sc by column
    one = np.ones_like(sc)
    d = [
        (one, -tc, -sc),
        (-one, -tc, sc),
        (sc, one, tc),
        (sc, -one, -tc),
        (sc, -tc, one),
        (-sc, -tc, -one),
    ][face]
    d = np.stack(d, axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _value_noise(p: np.ndarray, period: int, seed: int) -> np.ndarray:
    """Smooth value noise in [0, 1] at 2D points ``p`` (..., 2), periodic in ``period``."""
    lattice = np.random.default_rng(seed).random((period, period))
    i = np.floor(p).astype(np.int64)
    f = p - i
    f = f * f * (3 - 2 * f)
    x0, y0 = i[..., 0] % period, i[..., 1] % period
    x1, y1 = (x0 + 1) % period, (y0 + 1) % period
    top = lattice[x0, y0] * (1 - f[..., 0]) + lattice[x1, y0] * f[..., 0]
    bottom = lattice[x0, y1] * (1 - f[..., 0]) + lattice[x1, y1] * f[..., 0]
    return top * (1 - f[..., 1]) + bottom * f[..., 1]


def _fbm(p: np.ndarray, octaves: int = 5, seed: int = 1) -> np.ndarray:
    total, amp, norm = np.zeros(p.shape[:-1]), 0.5, 0.0
    for o in range(octaves):
        total += amp * _value_noise(p * 2**o, 64, seed + o)
        norm += amp
        amp *= 0.5
    return total / norm


def _smoothstep(a: float, b: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - a) / (b - a), 0, 1)
    return t * t * (3 - 2 * t)


def sky_color(d: np.ndarray) -> np.ndarray:
    """Display (sRGB-ish) colour in [0, 1] for unit directions ``d`` (..., 3)."""
    y = d[..., 1]
    up = np.clip(y, 0, 1)[..., None]
    zenith, horizon = np.array([0.18, 0.38, 0.78]), np.array([0.72, 0.83, 0.95])
    sky = horizon + (zenith - horizon) * np.sqrt(up)

    # clouds: noise on a flat layer above, faded toward the horizon
    layer = d[..., [0, 2]] / np.maximum(y, 0.05)[..., None] * 1.5
    cover = _smoothstep(0.50, 0.75, _fbm(layer + 10.0))
    cover *= _smoothstep(0.02, 0.25, y)
    cloud = np.array([0.97, 0.97, 0.98]) - 0.18 * _fbm(layer * 2 + 3.0, 3, seed=20)[..., None]
    sky = sky + (cloud - sky) * (0.85 * cover)[..., None]

    # sun: a warm disc with a soft glow (drawn over the clouds)
    cos_sun = d @ SUN
    glow = np.exp((cos_sun - 1) * 40)[..., None] * 0.35 + np.exp((cos_sun - 1) * 400)[..., None]
    disc = _smoothstep(np.cos(np.radians(3.0)), np.cos(np.radians(2.5)), cos_sun)[..., None]
    sun_col = np.array([1.0, 0.93, 0.75])
    sky = sky + sun_col * glow * 0.5
    sky = sky + (sun_col - sky) * disc

    # ground: darker green-brown, with patches, hazy at the horizon
    down = np.clip(-y, 0, 1)[..., None]
    ground_uv = d[..., [0, 2]] / np.maximum(-y, 0.05)[..., None] * 2.0
    patch = _fbm(ground_uv, 4, seed=40)[..., None]
    near, far = np.array([0.22, 0.20, 0.12]), np.array([0.36, 0.42, 0.24])
    ground = far + (near - far) * np.sqrt(down)
    ground = ground * (0.8 + 0.4 * patch)
    haze = _smoothstep(0.0, 0.08, -y)[..., None]
    ground = horizon * 0.85 + (ground - horizon * 0.85) * haze

    above = _smoothstep(-0.005, 0.005, y)[..., None]
    return np.clip(ground + (sky - ground) * above, 0, 1)


AXIS_COLORS = [  # +X red, -X cyan, +Y green, -Y magenta, +Z blue, -Z yellow
    (0.85, 0.10, 0.10),
    (0.10, 0.80, 0.80),
    (0.10, 0.75, 0.15),
    (0.80, 0.10, 0.80),
    (0.10, 0.20, 0.85),
    (0.85, 0.80, 0.10),
]


def axes_face(face: int, size: int) -> np.ndarray:
    """A debug face: solid colour, a darker centre disc, a white top-left square, and
    the top quarter brighter, so direction, 'up' and mirroring can all be checked."""
    base = np.array(AXIS_COLORS[face])
    img = np.tile(base, (size, size, 1))
    rows = np.arange(size)[:, None]
    cols = np.arange(size)[None, :]
    img[: size // 4] = np.minimum(base * 1.15 + 0.05, 1.0)
    r = np.hypot(rows - size / 2 + 0.5, cols - size / 2 + 0.5)
    img[r < size * 0.3] *= 0.55
    corner = size // 8
    img[size // 16 : size // 16 + corner, size // 16 : size // 16 + corner] = 1.0
    return img


def _write(folder: Path, faces: list[np.ndarray]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, img in zip(FACE_NAMES, faces, strict=True):
        pixels = np.round(np.clip(img, 0, 1) * 255).astype(np.uint8)
        Image.fromarray(pixels, "RGB").save(folder / f"{name}.png", optimize=True)


def main(argv: list[str] | None = None) -> None:
    here = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--out", type=Path, default=here / "assets" / "sky")
    args = ap.parse_args(argv)
    _write(args.out / "default", [sky_color(face_directions(f, args.size)) for f in range(6)])
    _write(args.out / "axes", [axes_face(f, args.size) for f in range(6)])
    print(f"wrote {args.out / 'default'} and {args.out / 'axes'}")


if __name__ == "__main__":
    main()
