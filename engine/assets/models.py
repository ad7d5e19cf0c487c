"""Loading model files into :class:`MeshData` with trimesh.

Scenes (glTF, multi-object OBJ) are flattened with their node transforms
applied. Every failure is an :class:`AssetError` naming the file, because a
model path comes from a user's level.
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Sequence
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import AssetError
from ..files import ReadRefused, confine, read_regular
from ..text import shown
from .data import MeshData

MAX_MODEL_BYTES = 64 * 1024 * 1024
"""A model's files together (the file, its glTF buffers, OBJ materials...), each checked
before it is read."""
MAX_MODEL_TRIANGLES = 1_000_000
"""Triangles of a model once flattened (every instance of a mesh counted), checked
from the scene graph before any instance is copied."""
MAX_MODEL_VERTICES = 3_000_000
"""Vertices of a model once flattened, checked like the triangles."""
MODEL_EXTENSIONS = (".obj", ".glb", ".gltf", ".ply", ".stl", ".off")
_FLOAT32_MAX = float(np.finfo(np.float32).max)


@cache
def _resolver_class() -> type:
    """A trimesh resolver serving a model's files by the rules of every level file
    (built on first use: trimesh is slow to import)."""
    from trimesh.resolvers import Resolver

    class SafeResolver(Resolver):
        """Files next to the model: confined to the roots, regular files only, within
        the model's byte budget. A refusal is kept (trimesh swallows some errors)."""

        def __init__(self, folder: Path, roots: Sequence[Path], budget: int) -> None:
            self.folder = folder
            self.roots = list(roots)
            self.left = budget
            self.refused: ReadRefused | None = None

        def get(self, name: str) -> bytes:
            try:
                path = confine(self.folder / str(name).strip(), self.roots, "model")
                if not path.exists():  # a missing .mtl is skipped, as trimesh does
                    raise FileNotFoundError(name)
                data = read_regular(path, self.left)
            except ReadRefused as exc:
                reason = exc.reason
                if exc.size is not None:
                    reason = (
                        f"file too large ({exc.size / 1024**2:.1f} MiB; a model's files may "
                        f"hold at most {MAX_MODEL_BYTES >> 20} MiB together)"
                    )
                self.refused = self.refused or ReadRefused(shown(str(name)), reason)
                raise self.refused from None
            self.left -= len(data)
            return data

        def write(self, name: str, data: object) -> None:
            raise PermissionError("models are read only")

        def namespaced(self, namespace: str) -> SafeResolver:
            sub = SafeResolver(self.folder / namespace, self.roots, self.left)
            sub.refused = self.refused
            return sub

        def keys(self):  # noqa: ANN202 - trimesh's protocol
            return iter(())

    return SafeResolver


def _read(path: Path, real: Path, roots: Sequence[Path]):
    """trimesh's scene for the file (``real``: its resolved path), every file it names read
    through :func:`read_regular`."""
    import trimesh

    try:
        data = read_regular(real, MAX_MODEL_BYTES)
    except ReadRefused as exc:
        raise AssetError(f"{shown(str(path))}: {exc.reason}") from None
    resolver = _resolver_class()(real.parent, roots, MAX_MODEL_BYTES - len(data))
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            # process=False keeps the file's vertices: merging would smooth hard edges
            scene = trimesh.load_scene(
                io.BytesIO(data), file_type=path.suffix[1:].lower(), resolver=resolver,
                process=False,
            )  # fmt: skip
    finally:
        if resolver.refused is not None:  # whatever trimesh made of it
            raise AssetError(f"{shown(str(path))}: {resolver.refused}") from None
    return scene


def _colors(geom, n: int) -> np.ndarray:
    """Vertex colours, else a material's flat colour, else white (RGB 0..1)."""
    visual = getattr(geom, "visual", None)
    kind = getattr(visual, "kind", None)
    if visual is not None and kind in ("vertex", "face"):  # (kind is None without one)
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
        raise AssetError(f"{shown(str(path))}: model has non-finite vertex positions")
    if len(faces) and (faces.min() < 0 or faces.max() >= n):
        raise AssetError(f"{shown(str(path))}: model has face indices out of range")
    m = np.asarray(transform, np.float64)[:3]
    normals = _normals(geom, positions, faces)
    with np.errstate(all="ignore"):  # checked below: a NaN or huge matrix is an error
        positions = positions @ m[:, :3].T + m[:, 3]
        # normals by the cofactor matrix (the inverse transpose times det): defined for a
        # flattening transform too; the sign of det keeps them pointing out
        r0, r1, r2 = m[:, :3]
        cofactor = np.array([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)])
        det = float(np.dot(r0, cofactor[0]))
        normals = normals @ cofactor.T * (-1.0 if det < 0 else 1.0)
    if not (np.isfinite(positions).all() and np.abs(positions).max(initial=0) < _FLOAT32_MAX):
        raise AssetError(
            f"{shown(str(path))}: model has vertex positions that are not finite numbers "
            "once moved by their node's transform"
        )
    if det < 0:  # a mirroring transform flips the winding
        faces = faces[:, ::-1]
    return positions, _unit(normals), _uvs(geom, n), _colors(geom, n), faces


def _flatten(path: Path, scene) -> tuple:
    """Concatenate every mesh instance of the scene (what ``Scene.to_mesh`` does,
    but keeping per-part normals and colours, which that drops)."""
    instances = []
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if not (hasattr(geom, "faces") and len(geom.faces)):
            continue
        if not np.any(np.asarray(transform, np.float64)[:3, :3]):
            continue  # scaled to nothing: a glTF way to hide a node
        instances.append((geom, transform))
    _check_size(path, instances)
    parts = [_part(path, geom, transform) for geom, transform in instances]
    if not parts:
        raise AssetError(f"{shown(str(path))}: no triangles in the model (not a mesh or empty)")
    offsets = np.cumsum([0] + [len(p[0]) for p in parts[:-1]])
    faces = np.concatenate([p[4] + o for p, o in zip(parts, offsets, strict=True)])
    return (*(np.concatenate([p[i] for p in parts]) for i in range(4)), faces)


def _check_size(path: Path, instances: list[tuple]) -> None:
    """Refuse a model whose flattened mesh would pass the limits, before building it."""
    triangles = sum(len(geom.faces) for geom, _ in instances)
    vertices = sum(len(geom.vertices) for geom, _ in instances)
    for count, limit, what in (
        (triangles, MAX_MODEL_TRIANGLES, "triangles"),
        (vertices, MAX_MODEL_VERTICES, "vertices"),
    ):
        if count > limit:
            raise AssetError(
                f"{shown(str(path))}: model too large: {count:,} {what} once every instance "
                f"is counted (at most {limit:,})"
            )


def load_model(path: Path | str, roots: Sequence[Path] | None = None) -> MeshData:
    """Load one model file as a single mesh (positions, vertex normals, uvs, colours).

    Files the model names (glTF buffers and images, OBJ materials) must really lie
    in ``roots`` (default: the model's folder), as the model itself must.
    """
    path = Path(path)
    name = path.name
    if path.suffix.lower() not in MODEL_EXTENSIONS:
        raise AssetError(
            f"{shown(str(path))}: unsupported model type (use {', '.join(MODEL_EXTENSIONS)})"
        )
    roots = [path.parent] if roots is None else list(roots)
    try:
        real = confine(path, roots, "model")
        if not real.exists():
            raise AssetError(f"{shown(str(path))}: model file not found")
        with np.errstate(all="ignore"):  # trimesh's own arithmetic on a hostile file
            positions, normals, uvs, colors, faces = _flatten(path, _read(path, real, roots))
        return MeshData(name, positions, normals, uvs, colors, faces)
    except AssetError:
        raise
    except MemoryError:
        raise AssetError(f"{path}: model too large to load") from None
    except Exception as exc:  # trimesh and its parsers raise anything
        text = str(exc).splitlines()[0][:120] if str(exc).strip() else ""
        reason = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
        if isinstance(exc, ImportError):  # trimesh's fallback for a format it cannot parse
            reason = "unreadable or inconsistent file"
        where = shown(str(path))
        raise AssetError(
            f"{where}: not a valid {shown(path.suffix)} model ({shown(reason)})"
        ) from None
