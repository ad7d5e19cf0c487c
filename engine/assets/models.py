"""Loading model files into :class:`MeshData` with trimesh.

Scenes (glTF, multi-object OBJ) are flattened with their node transforms
applied. Every failure is an :class:`AssetError` naming the file, because a
model path comes from a user's level.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..errors import AssetError
from .data import MeshData

MAX_MODEL_BYTES = 64 * 1024 * 1024  # checked before reading
MODEL_EXTENSIONS = (".obj", ".glb", ".gltf", ".ply", ".stl", ".off")


def _read(path: Path):
    """trimesh's scene for the file (trimesh is imported lazily: it is slow to import)."""
    import trimesh

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # process=False keeps the file's vertices: merging would smooth hard edges
        return trimesh.load_scene(str(path), file_type=path.suffix[1:].lower(), process=False)


def _colors(geom, n: int) -> np.ndarray:
    """Vertex colours, else a material's flat colour, else white (RGB 0..1)."""
    visual = getattr(geom, "visual", None)
    kind = getattr(visual, "kind", None)
    if kind in ("vertex", "face"):
        rgba = np.asarray(visual.vertex_colors)
        if rgba.shape[0] == n:
            return rgba[:, :3].astype(np.float64) / 255.0
    if kind == "texture":
        color = getattr(getattr(visual, "material", None), "main_color", None)
        if color is not None and len(color) >= 3:
            return np.tile(np.asarray(color[:3], np.float64) / 255.0, (n, 1))
    return np.ones((n, 3))


def _uvs(geom, n: int) -> np.ndarray:
    uv = getattr(getattr(geom, "visual", None), "uv", None)
    if uv is not None and np.shape(uv) == (n, 2):
        return np.asarray(uv, np.float64)
    return np.zeros((n, 2))


def _unit(v: np.ndarray) -> np.ndarray:
    """Normalised rows; zero or non-finite ones become +Y (the contract wants unit normals)."""
    length = np.linalg.norm(v, axis=1)
    ok = np.isfinite(length) & (length > 1e-12)
    out = np.tile((0.0, 1.0, 0.0), (len(v), 1))
    out[ok] = v[ok] / length[ok, None]
    return out


def _normals(geom, positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The file's vertex normals if it has them, else area-weighted face normals.

    Computed here rather than by trimesh: without scipy its fallback is a
    per-vertex Python loop (minutes for a large model).
    """
    try:
        if "vertex_normals" in geom._cache:  # only present when the file supplied them
            normals = np.asarray(geom.vertex_normals, np.float64)
            if normals.shape == positions.shape:
                return normals
    except Exception:  # private API; fall through to computing them
        pass
    a, b, c = (positions[faces[:, i]] for i in range(3))
    face_n = np.cross(b - a, c - a)
    summed = np.zeros_like(positions)
    for i in range(3):
        for k in range(3):
            summed[:, k] += np.bincount(faces[:, i], face_n[:, k], minlength=len(positions))
    return summed


def _part(path: Path, geom, transform: np.ndarray) -> tuple:
    """One scene instance as arrays, moved by its node transform."""
    positions = np.asarray(geom.vertices, np.float64).reshape(-1, 3)
    faces = np.asarray(geom.faces, np.int64).reshape(-1, 3)
    n = len(positions)
    if not np.isfinite(positions).all():
        raise AssetError(f"{path}: model has non-finite vertex positions")
    if len(faces) and (faces.min() < 0 or faces.max() >= n):
        raise AssetError(f"{path}: model has face indices out of range")
    normals = _normals(geom, positions, faces)
    m = np.asarray(transform, np.float64)[:3]
    positions = positions @ m[:, :3].T + m[:, 3]
    normals = normals @ np.linalg.inv(m[:, :3])  # inverse transpose, row vectors
    if np.linalg.det(m[:, :3]) < 0:  # a mirroring transform flips the winding
        faces = faces[:, ::-1]
    return positions, _unit(normals), _uvs(geom, n), _colors(geom, n), faces


def _flatten(path: Path, scene) -> tuple:
    """Concatenate every mesh instance of the scene (what ``Scene.to_mesh`` does,
    but keeping per-part normals and colours, which that drops)."""
    parts = []
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if hasattr(geom, "faces") and len(geom.faces):
            parts.append(_part(path, geom, transform))
    if not parts:
        raise AssetError(f"{path}: no triangles in the model (not a mesh or empty)")
    offsets = np.cumsum([0] + [len(p[0]) for p in parts[:-1]])
    faces = np.concatenate([p[4] + o for p, o in zip(parts, offsets, strict=True)])
    return (*(np.concatenate([p[i] for p in parts]) for i in range(4)), faces)


def load_model(path: Path | str) -> MeshData:
    """Load one model file as a single mesh (positions, vertex normals, uvs, colours)."""
    path = Path(path)
    name = path.name
    if path.suffix.lower() not in MODEL_EXTENSIONS:
        raise AssetError(f"{path}: unsupported model type (use {', '.join(MODEL_EXTENSIONS)})")
    try:
        size = path.stat().st_size
    except OSError:
        raise AssetError(f"{path}: model file not found") from None
    if not path.is_file():
        raise AssetError(f"{path}: not a file")
    if size > MAX_MODEL_BYTES:
        raise AssetError(f"{path}: model file too large ({size >> 20} MiB > 64 MiB)")
    try:
        positions, normals, uvs, colors, faces = _flatten(path, _read(path))
        return MeshData(name, positions, normals, uvs, colors, faces)
    except AssetError:
        raise
    except MemoryError:
        raise AssetError(f"{path}: model too large to load") from None
    except Exception as exc:  # trimesh and its parsers raise anything
        text = str(exc).splitlines()[0][:120] if str(exc).strip() else ""
        reason = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
        raise AssetError(f"{path}: not a valid {path.suffix} model ({reason})") from None
