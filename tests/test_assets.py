"""Tests of the CPU-side asset layer: builtin meshes, loaders, path safety, skies."""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.assets import (
    BUILTIN_MESHES,
    BUILTIN_TEXTURES,
    AssetCache,
    load_image,
    load_model,
    load_sky,
    resolve_ref,
    room_box,
)
from engine.assets import models as models_module
from engine.assets.data import MeshData
from engine.errors import AssetError
from engine.paths import assets_dir
from engine.resources import Resources

ROOT = Path(__file__).resolve().parent.parent
FACES = ("px", "nx", "py", "ny", "pz", "nz")


# ----------------------------------------------------------------- helpers


def winding_agreement(mesh: MeshData) -> float:
    """Fraction of triangles whose CCW normal agrees with their vertex normals."""
    p = mesh.positions.astype(np.float64)
    a, b, c = (p[mesh.indices[:, i]] for i in range(3))
    geometric = np.cross(b - a, c - a)
    average = mesh.normals[mesh.indices].sum(axis=1)
    return float(np.mean(np.einsum("ij,ij->i", geometric, average) > 0))


def cube_texel(d: np.ndarray, size: int) -> tuple[int, int, int]:
    """Direction -> (face, row, col), straight from OpenGL 4.6 table 8.19.

    t = 0 is the first row uploaded, i.e. the top row of the image file.
    """
    x, y, z = d
    axis = int(np.argmax(np.abs(d)))
    if axis == 0:
        face, sc, tc, ma = (0, -z, -y, x) if x > 0 else (1, z, -y, x)
    elif axis == 1:
        face, sc, tc, ma = (2, x, z, y) if y > 0 else (3, x, -z, y)
    else:
        face, sc, tc, ma = (4, x, -y, z) if z > 0 else (5, -x, -y, z)
    s = (sc / abs(ma) + 1) / 2
    t = (tc / abs(ma) + 1) / 2
    return face, min(int(t * size), size - 1), min(int(s * size), size - 1)


def cube_edges(samples: int = 64, eps: float = 1e-3):
    """For each of the 12 cube edges, pairs of directions just either side of it."""
    for i in range(3):
        for j in range(i + 1, 3):
            k = 3 - i - j
            for si in (1.0, -1.0):
                for sj in (1.0, -1.0):
                    pairs = []
                    for v in np.linspace(-0.95, 0.95, samples):
                        p = np.zeros(3)
                        p[i], p[j], p[k] = si, sj, v
                        pa, pb = p.copy(), p.copy()
                        pa[j] *= 1 - eps  # major axis i
                        pb[i] *= 1 - eps  # major axis j
                        pairs.append((pa, pb))
                    yield (i, si), (j, sj), pairs


def sample(faces: list[np.ndarray], d: np.ndarray) -> np.ndarray:
    face, row, col = cube_texel(d, faces[0].shape[0])
    return faces[face][row, col, :3].astype(np.float64)


def make_sky_module():
    spec = importlib.util.spec_from_file_location("make_sky", ROOT / "tools" / "make_sky.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def default_faces() -> list[np.ndarray]:
    return [f.pixels for f in load_sky("builtin:default", ROOT).faces]


# ----------------------------------------------------------------- builtin meshes


def test_box_and_sphere_counts():
    box, sphere = BUILTIN_MESHES["box"](), BUILTIN_MESHES["sphere"]()
    assert (len(box.positions), box.triangle_count) == (24, 12)
    assert (len(sphere.positions), sphere.triangle_count) == (561, 960)
    assert np.allclose(np.abs(box.positions), 0.5)
    assert np.allclose(np.linalg.norm(sphere.positions, axis=1), 0.5, atol=1e-6)


@pytest.mark.parametrize("name", sorted(BUILTIN_MESHES))
def test_builtin_mesh_is_well_formed(name):
    mesh = BUILTIN_MESHES[name]()
    n = len(mesh.positions)
    assert mesh.triangle_count > 0 and mesh.indices.max() < n
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    assert mesh.uvs.shape == (n, 2) and mesh.colors.shape == (n, 3)
    assert np.all((mesh.colors >= 0) & (mesh.colors <= 1))
    assert winding_agreement(mesh) == 1.0
    p = mesh.positions[mesh.indices]
    areas = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    assert areas.min() > 0, "degenerate triangles"


def test_closed_meshes_face_outward():
    for name in ("box", "sphere", "cylinder", "capsule"):
        mesh = BUILTIN_MESHES[name]()
        outward = np.einsum("ij,ij->i", mesh.normals, mesh.positions)
        assert np.all(outward > 0), name


def test_flat_meshes_face_the_documented_way():
    assert np.allclose(BUILTIN_MESHES["plane"]().normals, (0, 1, 0))
    quad = BUILTIN_MESHES["quad"]()
    assert np.allclose(quad.normals, (0, 0, 1))
    assert np.allclose(quad.positions.min(0), (-0.5, -0.5, 0))
    assert np.allclose(quad.positions.max(0), (0.5, 0.5, 0))


def test_capsule_and_cylinder_sizes():
    cap, cyl = BUILTIN_MESHES["capsule"](), BUILTIN_MESHES["cylinder"]()
    assert np.allclose(cap.positions.min(0), (-0.25, -0.5, -0.25), atol=1e-6)
    assert np.allclose(cap.positions.max(0), (0.25, 0.5, 0.25), atol=1e-6)
    assert np.allclose(cyl.positions.min(0), (-0.5, -0.5, -0.5), atol=1e-6)
    assert np.allclose(cyl.positions.max(0), (0.5, 0.5, 0.5), atol=1e-6)


def test_player_is_a_coloured_figure_facing_minus_z():
    player = BUILTIN_MESHES["player"]()
    lo, hi = player.positions.min(0), player.positions.max(0)
    assert abs(lo[1]) < 1e-6, "feet on y = 0"
    assert 1.7 < hi[1] < 1.9
    assert len(np.unique(player.colors.round(3), axis=0)) >= 4
    # the nose/visor sticks out further toward -Z than anything toward +Z
    head = player.positions[:, 1] > 1.55
    assert -player.positions[head, 2].min() > player.positions[head, 2].max()


def test_room_box_faces_inward_with_metre_uvs():
    colors = {"floor": (0.7, 0.7, 0.7), "-x": (1, 0, 0), "+z": (0, 1, 0)}
    room = room_box((-6, 0, -6), (6, 4, 6), colors)
    assert room.triangle_count == 12
    assert winding_agreement(room) == 1.0
    centre = np.array([0.0, 2.0, 0.0])
    assert np.all(np.einsum("ij,ij->i", room.normals, centre - room.positions) > 0)
    floor = np.all(np.isclose(room.normals, (0, 1, 0)), axis=1)
    assert np.ptp(room.uvs[floor], axis=0).tolist() == [12.0, 12.0]
    west = np.all(np.isclose(room.normals, (1, 0, 0)), axis=1)
    assert np.allclose(room.colors[west], (1, 0, 0))
    assert np.ptp(room.uvs[west], axis=0).tolist() == [12.0, 4.0]

    open_top = room_box((-6, 0, -6), (6, 4, 6), colors, ceiling_on=False, tiles=True)
    assert not np.any(np.all(np.isclose(open_top.normals, (0, -1, 0)), axis=1))
    assert open_top.triangle_count == 2 * (12 * 12 + 4 * 12 * 4)
    assert winding_agreement(open_top) == 1.0


# ----------------------------------------------------------------- textures


def test_builtin_textures():
    for name, make in BUILTIN_TEXTURES.items():
        image = make()
        assert image.pixels.dtype == np.uint8 and image.pixels.shape[2] == 4, name
    grid = BUILTIN_TEXTURES["grid"]().pixels
    assert grid.shape == (256, 256, 4)
    assert grid[0, 128, 0] < grid[64 + 32, 64 + 32, 0], "lines darker than tiles"
    # seamless: opposite borders match so it repeats every metre
    assert np.array_equal(grid[0], grid[-1]) and np.array_equal(grid[:, 0], grid[:, -1])
    checker = BUILTIN_TEXTURES["checker"]().pixels
    assert checker[0, 0, 0] != checker[0, 32, 0] and checker[0, 0, 0] == checker[32, 32, 0]


def test_load_image_and_bad_images(tmp_path):
    good = tmp_path / "good.png"
    Image.new("RGB", (8, 4), (255, 0, 0)).save(good)
    image = load_image(good)
    assert image.size == (8, 4) and image.pixels[0, 0].tolist() == [255, 0, 0, 255]

    fake = tmp_path / "fake.png"
    fake.write_text("this is not an image")
    with pytest.raises(AssetError, match="fake.png"):
        load_image(fake)
    with pytest.raises(AssetError, match="missing.png"):
        load_image(tmp_path / "missing.png")


# ----------------------------------------------------------------- models


def test_load_obj_and_ply(tmp_path):
    import trimesh

    box = trimesh.creation.box(extents=(2, 1, 1))
    box.export(tmp_path / "box.obj")
    sphere = trimesh.creation.icosphere(subdivisions=2)
    sphere.visual.vertex_colors = (255, 0, 0, 255)
    sphere.export(tmp_path / "ball.ply")

    obj = load_model(tmp_path / "box.obj")
    assert obj.triangle_count == 12
    assert np.allclose(obj.positions.max(0), (1, 0.5, 0.5))
    assert np.allclose(obj.colors, 1.0)
    ply = load_model(tmp_path / "ball.ply")
    assert ply.triangle_count == len(sphere.faces)
    assert np.allclose(ply.colors, (1, 0, 0))
    for mesh in (obj, ply):
        assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
        assert winding_agreement(mesh) > 0.99


def test_scene_transforms_are_applied(tmp_path):
    import trimesh

    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(), transform=np.diag([1.0, 1, 1, 1]) + _move(5))
    scene.add_geometry(trimesh.creation.box(), transform=np.diag([1.0, 1, 1, 1]) + _move(-5))
    scene.export(tmp_path / "two.glb")
    mesh = load_model(tmp_path / "two.glb")
    assert mesh.triangle_count == 24
    assert np.allclose(mesh.positions.min(0), (-5.5, -0.5, -0.5))
    assert np.allclose(mesh.positions.max(0), (5.5, 0.5, 0.5))


def _move(x: float) -> np.ndarray:
    m = np.zeros((4, 4))
    m[0, 3] = x
    return m


@pytest.mark.parametrize("ext", models_module.MODEL_EXTENSIONS)
def test_garbage_model_is_an_asset_error(tmp_path, ext):
    for content in (b"", b"hello, this is just text\n", bytes(range(256)) * 4):
        path = tmp_path / f"junk{ext}"
        path.write_bytes(content)
        with pytest.raises(AssetError, match=f"junk\\{ext}"):
            load_model(path)


def test_model_errors_name_the_file(tmp_path, monkeypatch):
    with pytest.raises(AssetError, match="nothere.obj"):
        load_model(tmp_path / "nothere.obj")
    with pytest.raises(AssetError, match="unsupported"):
        load_model(tmp_path / "thing.fbx")
    import trimesh

    trimesh.creation.box().export(tmp_path / "big.stl")
    monkeypatch.setattr(models_module, "MAX_MODEL_BYTES", 100)
    with pytest.raises(AssetError, match="big.stl.*too large"):
        load_model(tmp_path / "big.stl")


# ----------------------------------------------------------------- references and cache


def test_resolve_builtins_and_paths(tmp_path):
    assert resolve_ref("builtin:box", tmp_path, kind="mesh") == "builtin:box"
    assert resolve_ref("builtin:grid", tmp_path, kind="texture") == "builtin:grid"
    assert resolve_ref("builtin:default", tmp_path, kind="sky") == "builtin:default"
    with pytest.raises(AssetError, match="builtin:nope"):
        resolve_ref("builtin:nope", tmp_path, kind="mesh")
    with pytest.raises(AssetError):
        resolve_ref("builtin:grid", tmp_path, kind="mesh")
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "a.obj").write_text("v 0 0 0\n")
    assert resolve_ref("models/a.obj", tmp_path, kind="mesh") == (tmp_path / "models/a.obj")
    with pytest.raises(AssetError, match="not found"):
        resolve_ref("models/b.obj", tmp_path, kind="mesh")


def test_path_traversal_is_refused(tmp_path):
    level_dir = tmp_path / "levels"
    level_dir.mkdir()
    for ref in ("../../etc/passwd", "/etc/passwd", "../outside.obj"):
        with pytest.raises(AssetError, match="leaves"):
            resolve_ref(ref, level_dir, kind="mesh")
    # a symlink inside the folder pointing out of it is refused too
    (tmp_path / "outside.obj").write_text("v 0 0 0\n")
    os.symlink(tmp_path / "outside.obj", level_dir / "link.obj")
    with pytest.raises(AssetError, match="leaves"):
        resolve_ref("link.obj", level_dir, kind="mesh")
    # ...unless its target lies in an allowed root
    assert resolve_ref("link.obj", level_dir, [tmp_path], kind="mesh") == tmp_path / "outside.obj"
    with pytest.raises(AssetError, match="leaves"):
        AssetCache().mesh("../outside.obj", level_dir)


def test_cache_loads_each_file_once(tmp_path, monkeypatch):
    import trimesh

    trimesh.creation.box().export(tmp_path / "box.obj")
    calls = []
    real = models_module.load_model

    def counting(path, *args):
        calls.append(path)
        return real(path, *args)

    monkeypatch.setattr("engine.assets.load_model", counting)
    cache = AssetCache()
    first = cache.mesh("box.obj", tmp_path)
    assert cache.mesh("./box.obj", tmp_path) is first
    assert len(calls) == 1
    assert cache.mesh("builtin:box", tmp_path) is cache.mesh("builtin:box", tmp_path)
    assert cache.texture("builtin:grid", tmp_path).size == (256, 256)
    assert cache.sky("builtin:default", tmp_path) is cache.sky("builtin:default", ROOT)


# ----------------------------------------------------------------- skies


def test_shipped_skies_load():
    for name in ("default", "axes"):
        sky = load_sky(f"builtin:{name}", ROOT)
        assert len(sky.faces) == 6
        sizes = {face.size for face in sky.faces}
        assert len(sizes) == 1 and sizes.pop() == (256, 256)


def test_sky_folder_checks(tmp_path):
    sky = tmp_path / "sky" / "day"
    sky.mkdir(parents=True)
    for name in FACES:
        Image.new("RGB", (16, 16), (10, 20, 30)).save(sky / f"{name}.jpg")
    assert load_sky("sky/day", tmp_path).size == 16
    Image.new("RGB", (16, 8)).save(sky / "pz.png")  # .png is preferred over .jpg
    with pytest.raises(AssetError, match="pz.png.*square"):
        load_sky("sky/day", tmp_path)
    Image.new("RGB", (32, 32)).save(sky / "pz.png")
    with pytest.raises(AssetError, match="pz.png.*32x32"):
        load_sky("sky/day", tmp_path)
    (sky / "pz.png").unlink()
    (sky / "nz.jpg").unlink()
    with pytest.raises(AssetError, match="nz"):
        load_sky("sky/day", tmp_path)
    with pytest.raises(AssetError, match="leaves"):
        load_sky("../../", tmp_path)


def test_generator_matches_the_gl_table():
    make_sky = make_sky_module()
    size = 8
    for face in range(6):
        dirs = make_sky.face_directions(face, size)
        for row in range(size):
            for col in range(size):
                assert cube_texel(dirs[row, col], size) == (face, row, col)


def test_default_sky_is_continuous_across_every_edge():
    faces = default_faces()
    for (i, si), (j, sj), pairs in cube_edges():
        diff = np.mean([np.abs(sample(faces, a) - sample(faces, b)).mean() for a, b in pairs])
        assert diff < 6.0, f"edge between axis {i}{si:+} and {j}{sj:+}: {diff:.1f}"


def test_plus_x_plus_z_edge_columns_match():
    faces = default_faces()
    size = faces[0].shape[0]
    # derive where the edge direction (1, 0, 1) lands on each face
    fa, _, col_a = cube_texel(np.array([1.0, 0.0, 1.0 - 1e-6]), size)
    fb, _, col_b = cube_texel(np.array([1.0 - 1e-6, 0.0, 1.0]), size)
    assert (fa, fb) == (0, 4)
    edge_a = faces[fa][:, col_a, :3].astype(float)
    edge_b = faces[fb][:, col_b, :3].astype(float)
    assert np.abs(edge_a - edge_b).mean() < 6.0
    # control: the test can tell a wrong pairing (rows flipped) from the right one
    assert np.abs(edge_a - edge_b[::-1]).mean() > 30.0


def test_default_sky_looks_like_a_sky():
    faces = default_faces()
    up = sample(faces, np.array([0.0, 1.0, 0.0]))
    down = sample(faces, np.array([0.0, -1.0, 0.0]))
    sun = sample(faces, np.array([0.4, 1.0, 0.3]) / np.linalg.norm([0.4, 1.0, 0.3]))
    assert up[2] > up[0] and up[2] > 120, "blue overhead"
    assert down.sum() < up.sum(), "darker ground"
    assert sun[0] > 240 and sun.sum() > 600, "bright warm sun"


def test_axes_sky_colours_and_orientation():
    faces = [f.pixels for f in load_sky("builtin:axes", ROOT).faces]
    expected = [(1, 0, 0), (0, 1, 1), (0, 1, 0), (1, 0, 1), (0, 0, 1), (1, 1, 0)]
    axes = np.eye(3)
    for face, colour in enumerate(expected):
        d = axes[face // 2] * (1 if face % 2 == 0 else -1)
        # sample outside the centre disc (radius 0.6 in face coordinates)
        rgb = sample(faces, d + 0.8 * axes[(face // 2 + 2) % 3])
        assert (rgb > 127).astype(int).tolist() == list(colour), face
        size = faces[face].shape[0]
        top = faces[face][: size // 4, size // 4 :, :3].mean()
        rest = faces[face][size // 4 :, size // 4 :, :3].mean()
        assert top > rest, f"face {FACES[face]}: top quarter must be brighter"
    # on a side face the top of the image is up (+Y)
    assert cube_texel(np.array([1.0, 0.9, 0.0]), 256)[1] < 32


def test_shipped_sky_files_are_in_assets():
    for name in ("default", "axes"):
        for face in FACES:
            assert (assets_dir() / "sky" / name / f"{face}.png").is_file()


# ----------------------------------------------------------------- hostile files

EPS = b"%!PS-Adobe-3.0 EPSF-3.0\n%%BoundingBox: 0 0 8 8\nshowpage\n"


@pytest.fixture
def fake_ghostscript(tmp_path, monkeypatch):
    """A ``gs`` on PATH that leaves a marker when run: Pillow runs it for EPS files."""
    from PIL import EpsImagePlugin

    marker = tmp_path / "ghostscript-ran"
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    gs = bin_dir / "gs"
    gs.write_text(f'#!/bin/sh\necho "$@" >> {marker}\n')
    gs.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}")
    monkeypatch.setattr(EpsImagePlugin, "gs_binary", None)  # look it up again
    return marker


def test_a_postscript_texture_runs_no_program(tmp_path, fake_ghostscript):
    evil = tmp_path / "evil.png"
    evil.write_bytes(EPS)
    with pytest.raises(AssetError, match="evil.png: cannot read image .*PNG or JPEG"):
        load_image(evil)
    assert not fake_ghostscript.exists()
    sky = tmp_path / "sky"
    sky.mkdir()
    for name in FACES:
        (sky / f"{name}.png").write_bytes(EPS)
    with pytest.raises(AssetError, match="px.png: cannot read image"):
        load_sky("sky", tmp_path)
    assert not fake_ghostscript.exists()


def test_images_are_checked_by_content_not_by_name(tmp_path):
    Image.new("RGB", (4, 4), (0, 255, 0)).save(tmp_path / "really.png", format="JPEG")
    assert load_image(tmp_path / "really.png").size == (4, 4)  # a JPEG named .png is fine
    Image.new("RGB", (4, 4)).save(tmp_path / "a.png", format="BMP")
    with pytest.raises(AssetError, match="a.png: cannot read image .*PNG or JPEG"):
        load_image(tmp_path / "a.png")


def test_postscript_images_inside_models_run_no_program(tmp_path, fake_ghostscript):
    import base64
    import json

    (tmp_path / "evil.png").write_bytes(EPS)
    (tmp_path / "m.mtl").write_text("newmtl m\nKd 1 0 0\nmap_Kd evil.png\n")
    (tmp_path / "m.obj").write_text(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n"
    )
    assert np.allclose(load_model(tmp_path / "m.obj").colors, (1, 0, 0))
    gltf = _triangle_gltf()
    gltf["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(EPS).decode()}]
    gltf["textures"] = [{"source": 0}]
    gltf["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    gltf["meshes"][0]["primitives"][0]["material"] = 0
    (tmp_path / "m.gltf").write_text(json.dumps(gltf))
    assert load_model(tmp_path / "m.gltf").triangle_count == 1
    assert not fake_ghostscript.exists()


def _triangle_gltf(nodes: list[dict] | None = None, uri: str | None = None) -> dict:
    """A glTF of one triangle (its buffer inline unless ``uri`` names a file)."""
    import base64

    data = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    data += np.array([0, 1, 2], np.uint16).tobytes() + b"\0\0"
    buffer = {"byteLength": len(data)}
    buffer["uri"] = uri or "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(range(len(nodes or [{}])))}],
        "nodes": nodes or [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [buffer],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
    }  # fmt: skip


def _write_gltf(path: Path, gltf: dict) -> Path:
    import json

    path.write_text(json.dumps(gltf))
    return path


def test_sky_faces_may_not_leave_the_level_folder(tmp_path):
    level_dir = tmp_path / "level"
    sky = level_dir / "sky"
    sky.mkdir(parents=True)
    for name in FACES:
        Image.new("RGB", (8, 8)).save(tmp_path / f"{name}.png")
        os.symlink(tmp_path / f"{name}.png", sky / f"{name}.png")
    with pytest.raises(AssetError, match="px.png: image path leaves the level folder"):
        load_sky("sky", level_dir)
    with pytest.raises(AssetError, match="leaves the level folder"):
        AssetCache().sky("sky", level_dir)
    assert load_sky("sky", level_dir, [tmp_path]).size == 8  # an allowed root


def test_files_a_model_names_may_not_leave_the_level_folder(tmp_path):
    level_dir = tmp_path / "level"
    level_dir.mkdir()
    (tmp_path / "secret.mtl").write_text("newmtl m\nKd 1 0 0\n")
    (level_dir / "m.obj").write_text(
        "mtllib ../secret.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    )
    with pytest.raises(AssetError, match="m.obj: .*leaves the level folder"):
        load_model(level_dir / "m.obj", [level_dir])
    with pytest.raises(AssetError, match="leaves the level folder"):
        AssetCache().mesh("m.obj", level_dir)
    (tmp_path / "tri.bin").write_bytes(b"\0" * 48)
    gltf = _write_gltf(level_dir / "t.gltf", _triangle_gltf(uri="../tri.bin"))
    with pytest.raises(AssetError, match="t.gltf: .*leaves the level folder"):
        load_model(gltf, [level_dir])
    os.symlink(tmp_path / "tri.bin", level_dir / "tri.bin")
    gltf = _write_gltf(level_dir / "t.gltf", _triangle_gltf(uri="tri.bin"))
    with pytest.raises(AssetError, match="t.gltf: .*leaves the level folder"):
        load_model(gltf, [level_dir])


@pytest.fixture
def no_hang():
    """Fail (instead of hanging the suite) if the test blocks for 20 s."""
    import signal

    def stop(signum, frame):
        raise TimeoutError("blocked on a file")

    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def test_fifos_are_refused_without_blocking(tmp_path, no_hang):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    os.symlink(fifo, tmp_path / "fifo.png")
    with pytest.raises(AssetError, match="fifo.png: not a regular file \\(a FIFO\\)"):
        load_image(tmp_path / "fifo.png")
    os.symlink(fifo, tmp_path / "fifo.obj")
    with pytest.raises(AssetError, match="fifo.obj: not a regular file"):
        load_model(tmp_path / "fifo.obj")
    gltf = _write_gltf(tmp_path / "t.gltf", _triangle_gltf(uri="fifo"))
    with pytest.raises(AssetError, match="t.gltf: fifo: not a regular file"):
        load_model(gltf)
    (tmp_path / "m.obj").write_text("mtllib fifo\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(AssetError, match="m.obj: fifo: not a regular file"):
        load_model(tmp_path / "m.obj")
    sky = tmp_path / "sky"
    sky.mkdir()
    os.symlink(fifo, sky / "px.png")
    with pytest.raises(AssetError, match="px.png: not a regular file"):
        load_sky("sky", tmp_path)


def test_read_regular_refuses_what_is_not_a_regular_file(tmp_path):
    from engine.files import ReadRefused, read_regular

    (tmp_path / "a").write_bytes(b"12345")
    assert read_regular(tmp_path / "a", 5) == b"12345"
    with pytest.raises(ReadRefused, match="too large") as info:
        read_regular(tmp_path / "a", 4)
    assert info.value.size == 5
    with pytest.raises(ReadRefused, match="a folder"):
        read_regular(tmp_path, 10)
    with pytest.raises(ReadRefused, match="a device"):
        read_regular("/dev/zero", 10)


def test_model_limits_count_triangles_after_instancing(tmp_path, monkeypatch):
    import trimesh

    scene = trimesh.Scene()
    mesh = trimesh.creation.icosphere(subdivisions=5)  # 20,480 triangles
    for i in range(60):
        scene.add_geometry(
            mesh, geom_name="ball", node_name=f"n{i}", transform=_move(i) + np.eye(4)
        )
    scene.export(tmp_path / "many.glb")
    assert (tmp_path / "many.glb").stat().st_size < 2 * 1024 * 1024
    monkeypatch.setattr(models_module, "MAX_MODEL_TRIANGLES", 1_000_000)
    with pytest.raises(AssetError, match="many.glb: model too large: 1,228,800 triangles"):
        load_model(tmp_path / "many.glb")
    monkeypatch.setattr(models_module, "MAX_MODEL_TRIANGLES", 2_000_000)
    monkeypatch.setattr(models_module, "MAX_MODEL_VERTICES", 100_000)
    with pytest.raises(AssetError, match="many.glb: model too large: .* vertices"):
        load_model(tmp_path / "many.glb")


def test_model_buffers_are_measured_before_they_are_read(tmp_path, monkeypatch):
    big = tmp_path / "big.bin"
    with open(big, "wb") as f:
        f.truncate(models_module.MAX_MODEL_BYTES + 1)  # sparse: costs no disk
    gltf = _write_gltf(tmp_path / "t.gltf", _triangle_gltf(uri="big.bin"))
    read = []
    real = os.read
    monkeypatch.setattr(os, "read", lambda fd, n: read.append(n) or real(fd, n))
    with pytest.raises(AssetError, match="t.gltf: big.bin: file too large .*at most 64 MiB"):
        load_model(gltf)
    assert max(read, default=0) < 1024 * 1024  # only the .gltf was read


def test_glb_node_transforms_are_checked_after_they_apply(tmp_path):
    nan = [float("nan")] * 16
    gltf = _write_gltf(tmp_path / "nan.gltf", _triangle_gltf([{"mesh": 0, "matrix": nan}]))
    with pytest.raises(AssetError, match="nan.gltf: .*not finite"):
        load_model(gltf)
    huge = [1e300, 0, 0, 0, 0, 1e300, 0, 0, 0, 0, 1e300, 0, 0, 0, 0, 1]
    gltf = _write_gltf(tmp_path / "huge.gltf", _triangle_gltf([{"mesh": 0, "matrix": huge}]))
    with pytest.raises(AssetError, match="huge.gltf: .*not finite"):
        load_model(gltf)
    hidden = [{"mesh": 0}, {"mesh": 0, "scale": [0, 0, 0], "translation": [5, 0, 0]}]
    mesh = load_model(_write_gltf(tmp_path / "hidden.gltf", _triangle_gltf(hidden)))
    assert mesh.triangle_count == 1  # the zero-scale node is dropped, not an error
    flat = [{"mesh": 0, "scale": [1, 1, 0]}]
    mesh = load_model(_write_gltf(tmp_path / "flat.gltf", _triangle_gltf(flat)))
    assert mesh.triangle_count == 1 and np.isfinite(mesh.normals).all()


def test_binary_stl_with_a_false_triangle_count_is_one_clear_line(tmp_path):
    import struct

    triangle = np.array([0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0], np.float32).tobytes() + b"\0\0"
    data = b"\0" * 80 + struct.pack("<I", 5) + triangle  # says 5, holds 1
    (tmp_path / "bad.stl").write_bytes(data)
    with pytest.raises(AssetError) as info:
        load_model(tmp_path / "bad.stl")
    message = str(info.value)
    assert message.startswith(f"{tmp_path / 'bad.stl'}: not a valid .stl model")
    assert "module" not in message.lower()


def test_levels_doc_states_the_limits_and_full_builtin_names():
    from engine.assets.textures import MAX_IMAGE_BYTES, MAX_IMAGE_PIXELS

    doc = (ROOT / "docs" / "levels.md").read_text(encoding="utf-8")
    mesh_row = next(line for line in doc.splitlines() if line.startswith("| `mesh` |"))
    for name in BUILTIN_MESHES:
        assert f"`builtin:{name}`" in mesh_row
        assert f"`{name}`" not in mesh_row.replace("a bare `sphere` is", "")
    flat = " ".join(doc.split())
    assert f"{models_module.MAX_MODEL_TRIANGLES:,} triangles" in flat
    assert f"{models_module.MAX_MODEL_VERTICES:,} vertices" in flat
    assert f"hold at most {models_module.MAX_MODEL_BYTES >> 20} MiB" in flat
    assert f"at most {MAX_IMAGE_BYTES >> 20} MiB and {int(MAX_IMAGE_PIXELS**0.5)}²" in flat


def test_a_sibling_folder_whose_name_starts_like_the_levels_is_refused(tmp_path, capsys):
    # levels/ and levels-evil/ share a prefix as strings, not as folders.
    from game.cli import main

    level_dir, evil = tmp_path / "levels", tmp_path / "levels-evil"
    level_dir.mkdir()
    evil.mkdir()
    (evil / "x.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    Image.new("RGB", (4, 4), (255, 0, 0)).save(evil / "t.png")
    for key, value in (("mesh", "../levels-evil/x.obj"), ("texture", "../levels-evil/t.png")):
        entity = {"mesh": "builtin:box", key: value}
        path = level_dir / f"{key}.json"
        path.write_text(json.dumps({"format": 1, "entities": [entity]}))
        assert main(["validate", str(path)]) == 1
        out = capsys.readouterr().out.strip().splitlines()
        assert len(out) == 1 and "leaves the level folder" in out[0] and "refused" in out[0], out


def test_a_mesh_is_flat_shaded_when_each_triangles_corners_share_a_normal(tmp_path):
    # What picks per-vertex lighting (the scene program's VERTEX_LIT): a box's
    # faces have their own corners, a sphere's corners are shared and smooth.
    res = Resources(tmp_path)
    box, sphere = res.mesh("builtin:box"), res.mesh("builtin:sphere")
    assert box.flat_shaded and not sphere.flat_shaded
    bent = MeshData("bent", box.positions, box.normals.copy(), box.uvs, box.colors, box.indices)
    bent.normals[box.indices[3, 1]] += np.float32(1e-3)  # one corner of one triangle
    assert not bent.flat_shaded
