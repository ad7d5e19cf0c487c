"""How close are cubemap mirrors to the exact reflection? (issue 3, item 7)

A box room with grid-textured, differently coloured walls and one flat mirror
on the -z wall is rendered from several viewpoints with the mirror as
``planar`` (the exact mirrored camera: ground truth), ``dynamic`` with
``parallax: depth``, ``parallax: room`` and ``parallax: none``; everything
else is the same. The PSNR of the mirror's pixels (the projected quad less what
objects hide of it, eroded so edge pixels do not count) against planar is
printed as a table. Then objects
are added, nearer to the mirror and more of them: the room box no longer
describes what the cube sees, and only depth follows them; last the player
stands in front of the mirror, seen from their own eyes.

    python bench/accuracy.py                      # table on stdout
    python bench/accuracy.py --docs docs          # also docs/accuracy.md + docs/img/
    python bench/accuracy.py --size 640x360 --cube 256 --quality high
    python bench/accuracy.py --sweep 256,512,1024,2048   # empty box per cube size (high)

Importable: :func:`measure` returns the rows, :func:`accuracy_level` the level.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image, ImageFilter

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(ROOT))

from engine.level.loader import LoadedLevel, parse_level  # noqa: E402
from engine.render.quality import CHOICES as QUALITY_CHOICES  # noqa: E402
from game.figures import gl_backend, mirror_mask, render_frames, view_proj  # noqa: E402

ROOM_MIN, ROOM_MAX = (-3.0, 0.0, -3.0), (3.0, 2.8, 3.0)
MIRROR = {"name": "mirror", "position": [0, 1.4, -2.98], "size": [2.4, 1.8]}
METHODS = (
    ("planar", {"reflection": "planar"}),
    ("depth", {"reflection": "dynamic", "parallax": "depth"}),
    ("room", {"reflection": "dynamic", "parallax": "room"}),
    ("none", {"reflection": "dynamic", "parallax": "none"}),
)
CUBE_METHODS = ("depth", "room", "none")  # what is compared with planar, column order
CURVED_SECTION = "## Curved mirrors against a ray tracer"  # docs/accuracy.md's tail, kept

# Viewpoints: name, eye, target, vertical fov (all see the whole mirror).
# fmt: off
VIEWS = (
    ("front",   (0.0, 1.6, 2.0),   (0.0, 1.4, -3.0), 60.0),
    ("oblique", (2.2, 1.5, 0.4),   (0.0, 1.4, -3.0), 60.0),
    ("close",   (-0.7, 1.1, -1.2), (0.0, 1.4, -3.0), 75.0),
    ("high",    (-2.3, 2.4, 2.4),  (0.0, 1.3, -3.0), 50.0),
)
# fmt: on
# The player 2.5 m in front of the mirror, seen from their own eyes (their body,
# hidden in their own view, shows only in the mirror), looking 6 degrees down.
PLAYER_PITCH = -6.0
PLAYER = {"position": [0.0, 0.0, -0.48], "yaw": 0.0, "pitch": PLAYER_PITCH, "eye_height": 1.7}
PLAYER_EYE = (0.0, 1.7, -0.48)
_LOOK = np.radians(PLAYER_PITCH)
PLAYER_TARGET = (0.0, 1.7 + 2.5 * float(np.sin(_LOOK)), -0.48 - 2.5 * float(np.cos(_LOOK)))
PLAYER_VIEWS = (("eyes", PLAYER_EYE, PLAYER_TARGET, 60.0),)


@dataclass(frozen=True)
class Scene:
    """Objects in the accuracy room, and the player (with their own view) or not."""

    key: str
    label: str
    objects: list
    player: dict | None = None  # the player's spec, seen from their eyes; else no body
    views: tuple | None = None  # this scene's viewpoints, instead of measure()'s


def _obj(mesh, pos, color, scale=1.0, rot=0.0):
    return {"mesh": f"builtin:{mesh}", "position": list(pos), "scale": scale,
            "rotation": [rot, 0, 0], "color": list(color), "specular": 0.0}  # fmt: skip


RED, GREEN, BLUE, ORANGE, WHITE, PURPLE = (
    (0.9, 0.2, 0.15), (0.2, 0.8, 0.3), (0.2, 0.4, 0.95),
    (0.95, 0.6, 0.2), (0.9, 0.9, 0.9), (0.6, 0.25, 0.8),
)  # fmt: skip

# Scenes: the empty box, one ball ever nearer to the mirror, more objects, the player.
SCENES: tuple[Scene, ...] = (
    Scene("empty", "empty box", []),
    Scene("ball_5.0m", "ball 5.0 m from the mirror", [_obj("sphere", (0.3, 0.5, 2.0), RED)]),
    Scene("ball_3.0m", "ball 3.0 m from the mirror", [_obj("sphere", (0.3, 0.5, 0.0), RED)]),
    Scene("ball_1.5m", "ball 1.5 m from the mirror", [_obj("sphere", (0.3, 0.5, -1.5), RED)]),
    Scene("ball_0.7m", "ball 0.7 m from the mirror", [_obj("sphere", (0.3, 0.5, -2.3), RED)]),
    Scene("3_objects", "3 objects, 1.5-4 m away", [
        _obj("sphere", (-1.2, 0.5, 1.0), RED),
        _obj("box", (1.2, 0.5, 0.0), ORANGE, 1.0, 25),
        _obj("cylinder", (0.0, 1.0, -1.5), BLUE, [0.5, 2.0, 0.5]),
    ]),
    Scene("6_objects", "6 objects, 0.6-5 m away", [
        _obj("sphere", (-1.2, 0.5, 1.0), RED),
        _obj("box", (1.2, 0.5, 0.0), ORANGE, 1.0, 25),
        _obj("cylinder", (0.0, 1.0, -1.5), BLUE, [0.5, 2.0, 0.5]),
        _obj("capsule", (-2.0, 0.9, 2.2), GREEN, 1.6),
        _obj("box", (1.6, 0.3, -2.3), WHITE, 0.6, 40),
        _obj("sphere", (-0.8, 1.6, -2.3), PURPLE, 0.5),
    ]),
    Scene("player", "player 2.5 m in front of the mirror", [], PLAYER, PLAYER_VIEWS),
    Scene("player_ball", "player and a ball", [_obj("sphere", (1.0, 0.5, -1.3), RED)],
          PLAYER, PLAYER_VIEWS),
)  # fmt: skip


def accuracy_level(
    method: str, objects: list | None = None, cube: int = 512, player: dict | None = None
) -> LoadedLevel:
    """The accuracy room with its mirror as ``method`` (planar, depth, room or none);
    ``player``: their spec (with the default body), else a bodiless player behind the eye.

    ``black``: a mirror that reflects nothing (static, reflectance 0), for masks.
    """
    black = {"reflection": "static", "reflectance": 0.0}
    mirror = dict(MIRROR, **(black if method == "black" else dict(METHODS)[method]))
    if mirror["reflection"] != "planar":
        mirror["resolution"] = cube
    data = {
        "format": 1,
        "name": f"accuracy ({method})",
        "room": {"min": list(ROOM_MIN), "max": list(ROOM_MAX), "texture": "builtin:grid"},
        "ambient": 0.5,
        "lights": [{"kind": "point", "position": [0.5, 2.6, 0.5], "intensity": 0.9, "range": 12}],
        "player": dict(player) if player else {"position": [0, 0, 2.5], "model": None},
        "entities": objects or [],
        "mirrors": [mirror],
    }
    level = parse_level(json.dumps(data), "accuracy.json")
    return LoadedLevel(level, ROOT / "bench" / "accuracy.json", ROOT / "bench")


def erode(mask: np.ndarray, pixels: int) -> np.ndarray:
    img = Image.fromarray(mask.astype(np.uint8) * 255)
    return np.asarray(img.filter(ImageFilter.MinFilter(2 * pixels + 1))) > 127


def psnr(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float:
    """PSNR in dB (peak 255) of ``a`` against ``b`` over the pixels in ``mask``."""
    d = a[mask].astype(np.float64) - b[mask].astype(np.float64)
    mse = float(np.mean(d * d))
    return float("inf") if mse == 0 else 10.0 * np.log10(255.0**2 / mse)


@dataclass
class Row:
    scene: str
    view: str
    psnr_room: float
    psnr_none: float
    pixels: int
    images: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    mask: np.ndarray | None = field(default=None, repr=False)
    psnr_depth: float = float("nan")

    def psnr(self, method: str) -> float:
        return {"depth": self.psnr_depth, "room": self.psnr_room, "none": self.psnr_none}[method]


def measure(
    size: tuple[int, int] = (960, 540),
    cube: int = 512,
    scenes=SCENES,
    views=VIEWS,
    keep_images: bool = False,
    backend=None,
    quality: str = "auto",
) -> list[Row]:
    """Render every scene x view x method; PSNR of depth, room and none against planar.

    A scene with its own views (the player's eyes) is seen from those instead.
    """
    if backend is None:
        with gl_backend(quality) as b:
            return measure(size, cube, scenes, views, keep_images, b)
    del quality  # the backend's
    rows = []
    for sc in scenes:
        key, objects, player = sc.key, sc.objects, sc.player
        levels = {m: accuracy_level(m, objects, cube, player) for m, _ in METHODS}
        # The mirror drawn black: which of its pixels no object hides.
        levels["black"] = accuracy_level("black", objects, cube, player)
        mirror = levels["planar"].level.mirrors[0]
        for vname, eye, target, fov in sc.views or views:
            quad = mirror_mask(mirror, view_proj(eye, target, fov, size), size, erode=0)
            if player:  # their own eyes (the same camera as eye -> target)
                eye = None
            black = render_frames(backend, levels["black"], eye, target, fov, size, 1)[-1]
            mask = erode(quad & (black.max(axis=2) == 0), 2)
            img = {
                m: render_frames(backend, lv, eye, target, fov, size, 1)[-1]
                for m, lv in levels.items()
                if m != "black"
            }
            rows.append(
                Row(
                    key, vname,
                    psnr(img["room"], img["planar"], mask),
                    psnr(img["none"], img["planar"], mask),
                    int(mask.sum()),
                    img if keep_images else {},
                    mask if keep_images else None,
                    psnr(img["depth"], img["planar"], mask),
                )
            )  # fmt: skip
    return rows


def _cell(values: list[float]) -> str:
    return " / ".join(f"{v:4.1f}" for v in values)


def table(rows: list[Row], markdown: bool = False) -> str:
    """PSNR (dB) per scene and view: ``depth / room / none`` in each cell (a view
    the scene is not seen from: ``-``; the player's rows have their own)."""
    views = list(dict.fromkeys(r.view for r in rows))
    scenes = list(dict.fromkeys(r.scene for r in rows))
    label = {sc.key: sc.label for sc in SCENES}
    cell = {(r.scene, r.view): r for r in rows}
    tag = " / ".join(CUBE_METHODS)
    head = ["scene", *[f"{v} {tag}" for v in views], f"mean {tag}"]
    lines = []
    for s in scenes:
        rs = [cell.get((s, v)) for v in views]
        seen = [r for r in rs if r is not None]
        means = [float(np.mean([r.psnr(m) for r in seen])) for m in CUBE_METHODS]
        lines.append(
            [label.get(s, s)]
            + [_cell([r.psnr(m) for m in CUBE_METHODS]) if r else "-" for r in rs]
            + [_cell(means)]
        )
    if markdown:
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(line) + " |" for line in lines]
        return "\n".join(out)
    widths = [max(len(x) for x in col) for col in zip(head, *lines)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head), *(fmt.format(*line) for line in lines)])


# -- images for the docs ---------------------------------------------------------
def crop_box(mask: np.ndarray, pad: int = 4) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(mask)
    h, w = mask.shape
    return (max(xs.min() - pad, 0), max(ys.min() - pad, 0),
            min(xs.max() + pad + 1, w), min(ys.max() + pad + 1, h))  # fmt: skip


def heat_map(a: np.ndarray, b: np.ndarray, mask: np.ndarray, full: float = 64.0) -> Image.Image:
    """Per-pixel error (mean absolute over RGB), black 0 to white ``full``; outside grey-blue."""
    err = np.abs(a.astype(np.float32) - b.astype(np.float32)).mean(axis=2)
    t = np.clip(err / full, 0, 1)
    rgb = np.stack([np.clip(3 * t, 0, 1), np.clip(3 * t - 1, 0, 1), np.clip(3 * t - 2, 0, 1)], -1)
    rgb = (rgb * 255).astype(np.uint8)
    rgb[~mask] = (40, 50, 70)
    return Image.fromarray(rgb)


def strip(row: Row, with_heat: bool = True) -> Image.Image:
    """Mirror crops: planar | depth | room | none (| the error of each against planar)."""
    box = crop_box(row.mask)
    img = row.images
    tiles = [Image.fromarray(img[m]).crop(box) for m in ("planar", *CUBE_METHODS)]
    if with_heat:
        tiles += [heat_map(img[m], img["planar"], row.mask).crop(box) for m in CUBE_METHODS]
    gap = 4
    w, h = tiles[0].size
    out = Image.new("RGB", (len(tiles) * w + (len(tiles) - 1) * gap, h), "white")
    for i, t in enumerate(tiles):
        out.paste(t, (i * (w + gap), 0))
    return out


def sweep_table(sweep: dict[int, list[Row]], markdown: bool = False) -> str:
    """Empty-box PSNR of ``parallax: depth / room`` per cube resolution and view."""
    views = [r.view for r in next(iter(sweep.values()))]
    head = ["cube", *[f"{v} depth / room" for v in views], "mean depth / room"]
    lines = [
        [str(c)]
        + [f"{r.psnr_depth:.1f} / {r.psnr_room:.1f}" for r in rs]
        + [f"{np.mean([r.psnr_depth for r in rs]):.1f} / {np.mean([r.psnr_room for r in rs]):.1f}"]
        for c, rs in sweep.items()
    ]
    if markdown:
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        return "\n".join(out + ["| " + " | ".join(line) + " |" for line in lines])
    return "\n".join("  ".join(f"{x:>8}" for x in line) for line in [head, *lines])


def targets(rows: list[Row], sweep: dict | None) -> list[tuple[str, str, bool]]:
    """Issue 10's figures: (target, measured, met) from the rows and the sweep."""
    out = []
    by_scene: dict[str, list[Row]] = {}
    for r in rows:
        by_scene.setdefault(r.scene, []).append(r)
    label = {sc.key: sc.label for sc in SCENES}
    for key, rs in by_scene.items():
        if key == "empty":
            worst = min(r.psnr_depth - r.psnr_room for r in rs)
            out.append(("empty box: depth never below room (every view, within 0.05 dB)",
                        f"least depth - room: {worst:+.2f} dB", worst >= -0.05))  # fmt: skip
            continue
        mean = float(np.mean([r.psnr_depth for r in rs]))
        out.append((f"{label.get(key, key)}: depth mean >= 28 dB", f"{mean:.1f} dB", mean >= 28.0))
    if sweep and len(sweep) > 1:
        means = [float(np.mean([r.psnr_depth for r in rs])) for rs in sweep.values()]
        drop = max(max(means[: i + 1]) - m for i, m in enumerate(means))
        sizes = list(sweep)
        out.append((f"sweep {sizes[0]}-{sizes[-1]} px: depth rises or stays flat (within 0.5 dB)",
                    " -> ".join(f"{m:.1f}" for m in means) + f" (largest fall {drop:.1f} dB)",
                    drop <= 0.5))  # fmt: skip
    return out


def write_docs(
    rows: list[Row],
    docs: Path,
    command: str,
    size,
    cube: int,
    sweep: dict | None = None,
    qualities: tuple[str, str] = ("", ""),
) -> None:
    img_dir = docs / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    cell = {(r.scene, r.view): r for r in rows}
    label = {sc.key: sc.label for sc in SCENES}
    shots = []
    for scene, view in (("empty", "front"), ("empty", "close"), ("ball_1.5m", "front"),
                        ("6_objects", "front"), ("ball_0.7m", "oblique"),
                        ("player", "eyes"), ("player_ball", "eyes")):  # fmt: skip
        r = cell.get((scene, view))
        if r is None or not r.images:
            continue
        name = f"accuracy_{scene}_{view}.png"
        im = strip(r)
        if im.width > 1600:
            im = im.resize((1600, round(im.height * 1600 / im.width)), Image.Resampling.LANCZOS)
        im.save(img_dir / name, optimize=True)
        shots.append((label.get(scene, scene), view, name, r))
    big = (sweep or {}).get(2048)
    if big and big[0].images:  # an over-resolved cube: level 0 (room) against mips (depth)
        name = "accuracy_cube_2048_front.png"
        im = strip(big[0])
        if im.width > 1600:
            im = im.resize((1600, round(im.height * 1600 / im.width)), Image.Resampling.LANCZOS)
        im.save(img_dir / name, optimize=True)
        shots.append(("empty box, 2048 px cube", big[0].view, name, big[0]))
    text = [
        "# Mirror accuracy: cubemaps against the exact planar reflection",
        "",
        "Measured by `bench/accuracy.py` (issue 3, item 7; issue 10). A 6 x 2.8 x 6 m box room",
        "with `builtin:grid` walls in six different colours and one flat 2.4 x 1.8 m mirror on",
        "the -z wall is rendered with the mirror as `planar` (the exact mirrored camera: ground",
        "truth) and as `dynamic` with `parallax: depth`, `room` and `none`, everything else",
        f"equal ({size[0]}x{size[1]} frame, {cube} px cube faces, quality `{qualities[0]}`).",
        "Each cell is the PSNR (dB, peak 255, over RGB) of the mirror's pixels against planar:",
        "the mirror's four corners projected with the camera's view-projection and the polygon",
        "filled, less the pixels objects hide (found by rendering the mirror black), eroded by",
        "2 pixels so edge pixels do not count; the same mask for every method. Higher is",
        "better; each cell reads `depth / room / none`. The player rows are seen from the",
        "player's own eyes (their body is hidden there and shows only in the mirror), so they",
        "have one view, `eyes`.",
        "",
        "Command (a few minutes on 2 shared cores):",
        "",
        "```",
        command,
        "```",
        "",
        table(rows, markdown=True),
        "",
        "Viewpoints (eye -> target, vertical fov):",
        "",
    ]
    text += [f"- `{v}`: {e} -> {t}, {f:g} deg" for v, e, t, f in VIEWS]
    text += [f"- `{v}`: the player's eyes {e}, {PLAYER_PITCH:g} deg down (toward "
             f"{tuple(round(x, 2) for x in t)}), {f:g} deg; the player stands at "
             f"{tuple(PLAYER['position'])}, 2.5 m from the mirror" for v, e, t, f in PLAYER_VIEWS]  # fmt: skip
    text += ["", "## Targets (issue 10)", "", "| target | measured | met |", "|---|---|---|"]
    text += [f"| {t} | {m} | {'yes' if ok else 'no'} |" for t, m, ok in targets(rows, sweep)]
    text += [
        "",
        "## What it shows",
        "",
        "- In the empty box the room box *is* the scene: `room` is an exact reflection up to",
        "  resampling (the cube's texels, and the faint specular highlight the cube sees from",
        "  the mirror's centre instead of the mirrored eye), and `depth`, whose march finds",
        "  the box there, gives the same. Without correction the reflection is the room as",
        "  seen from infinitely far: the PSNR drops by 10-20 dB.",
        "- Objects inside the room are not on the box, so `room` puts them on the wall",
        "  behind them: the nearer an object is to the mirror, the larger its error. `depth`",
        "  marches the capture's own depths and puts a ball or the player where the planar",
        "  mirror does (6-8 dB above `room` on every ball and player row).",
        "- What `depth` cannot fix is what the mirror's centre did not see (see",
        "  [mirrors.md](mirrors.md#depth-parallax)): around each object a band that the",
        "  mirrored eye sees but the capture point does not. A ray less than 10 cm behind",
        "  an object's silhouette has met the object's hidden side (it takes the",
        "  silhouette's colour); one that passed farther behind, to a wall point the",
        "  capture did not see either, shades that wall itself (its colour, grid and",
        "  light: the level's room is known), so the wall behind an object is right. Left",
        "  wrong: an object that only the mirrored eye sees (the capsule behind the cylinder",
        "  in the 6-object `close` view), a thin one near the mirror that the march's steps",
        "  pass over, and the silhouette's colour where the ray passed just behind an",
        "  object's edge (the 10 cm rule is still the best trade: 5 or 20 cm take 0.8 and",
        "  1.4 dB off the 6-object row). With the earlier guess there (the",
        "  nearest point of the same wall that the capture saw: the wall's colour, not its",
        "  grid lines) the 3- and 6-object rows were 26.4 and 25.5 dB; before that guess",
        "  (the background beside the first silhouette the ray passed, often the object",
        "  itself: ghost copies of a ball), 23.6 and 22.5 dB.",
        "",
        *_sweep_section(sweep, qualities[1]),
        "## Mirror crops",
        "",
        "Each strip: planar (truth) | depth | room | none | error of depth | of room | of none",
        "(mean absolute RGB error, black = 0, white >= 64).",
        "",
    ]
    for title, view, name, r in shots:
        text += [
            f"**{title}, `{view}` view** (depth {r.psnr_depth:.1f} dB, room {r.psnr_room:.1f} dB,"
            f" none {r.psnr_none:.1f} dB)",
            "",
            f"![{title}, {view}](img/{name})",
            "",
        ]
    out = docs / "accuracy.md"
    # bench/curved_reference.py's section follows; it is that tool's to rewrite.
    kept = out.read_text().partition(CURVED_SECTION)[1:] if out.exists() else ("", "")
    out.write_text("\n".join(text) + ("\n" + "".join(kept) if kept[0] else ""))


def _sweep_section(sweep: dict | None, quality: str = "") -> list[str]:
    if not sweep:
        return []
    return [
        f"## Cube resolution (empty box, quality `{quality}`)",
        "",
        sweep_table(sweep, markdown=True),
        "",
        "At `high` every cube has a mip chain, built on the GPU after each capture, and a",
        "`depth` mirror picks its level from the pixel's footprint: past the size where a",
        "cube texel matches a screen pixel (here about 512) the image stays as good instead",
        "of aliasing. A `room` mirror re-captured every frame is captured only in the",
        "windows its viewers sample (engine/render/cones.py), so its coarser mip levels",
        "would average in texels nobody drew: it reads level 0 only, and still falls past",
        "512 px as the minified grid lines alias (see the 2048 px strip below). Where a",
        "cube texel matches a screen pixel (512 px, the `front` and `close` views) trilinear",
        "mip filtering is blurrier than level 0, so there `depth` at `high` is below `room`;",
        "the main table (no mips at `auto` on llvmpipe) has them equal. At `auto` on",
        "a software renderer (`medium`) no cube has mips (they cost llvmpipe ~26 ms a frame",
        "in the showcase; engine/render/quality.py): there a cube near the screen's",
        "resolution is the best choice for either mode.",
        "",
    ]


def _size(text: str) -> tuple[int, int]:
    w, h = (int(v) for v in text.lower().split("x"))
    return w, h


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=_size, default=(960, 540), help="WIDTHxHEIGHT (960x540)")
    p.add_argument("--cube", type=int, default=512, help="cube face resolution (512)")
    p.add_argument("--scenes", help="comma-separated scene keys (default: all)")
    p.add_argument("--docs", type=Path, help="write DOCS/accuracy.md and DOCS/img/accuracy_*.png")
    p.add_argument("--sweep", help="also measure the empty box at these cube sizes (256,512,...)")
    p.add_argument("--quality", choices=QUALITY_CHOICES, default="auto",
                   help="the table's quality preset (auto: medium on llvmpipe, no cube mips)")  # fmt: skip
    p.add_argument("--sweep-quality", choices=QUALITY_CHOICES, default="high",
                   help="the sweep's quality preset (high: cube mip chains)")  # fmt: skip
    args = p.parse_args(argv)
    scenes = SCENES
    if args.scenes:
        keep = args.scenes.split(",")
        scenes = tuple(s for s in SCENES if s.key in keep)
    with gl_backend(args.quality) as backend:
        quality = backend.quality.label
        rows = measure(args.size, args.cube, scenes, keep_images=args.docs is not None,
                       backend=backend)  # fmt: skip
    print(f"quality {quality}")
    print(table(rows))
    sweep = {}
    sweep_quality = ""
    if args.sweep:
        with gl_backend(args.sweep_quality) as backend:
            sweep_quality = backend.quality.label
            for c in (int(v) for v in args.sweep.split(",")):
                keep = args.docs is not None and c == 2048
                sweep[c] = measure(args.size, c, SCENES[:1], keep_images=keep, backend=backend)
        print()
        print(f"sweep quality {sweep_quality}")
        print(sweep_table(sweep))
    if args.docs is not None:
        args_text = " ".join(argv if argv is not None else sys.argv[1:])
        command = ".venv/bin/python bench/accuracy.py " + args_text
        write_docs(rows, args.docs, command.strip(), args.size, args.cube, sweep,
                   (quality, sweep_quality))  # fmt: skip
        print(f"wrote {args.docs / 'accuracy.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
