"""The CPU-side asset layer: builtin meshes and textures, files, skies, one cache.

Everything here is numpy data (see :mod:`engine.assets.data`); backends upload
it. :class:`AssetCache` is the one entry point levels use, so each file is read
once and every path goes through :func:`resolve_ref`'s safety checks.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .data import ImageData, MeshData, SkyData
from .models import MAX_MODEL_BYTES, load_model
from .primitives import BUILTIN_MESHES, room_box, room_faces
from .resolve import BUILTIN_PREFIX, resolve_ref
from .sky import load_sky, load_sky_folder, sky_folder, sky_roots
from .textures import BUILTIN_TEXTURES, load_image

__all__ = [
    "BUILTIN_MESHES",
    "BUILTIN_TEXTURES",
    "MAX_MODEL_BYTES",
    "AssetCache",
    "ImageData",
    "MeshData",
    "SkyData",
    "load_image",
    "load_model",
    "load_sky",
    "resolve_ref",
    "room_box",
    "room_faces",
]


class AssetCache:
    """Loads meshes, textures and skies by reference, once per resolved key.

    ``allowed_roots`` are folders besides each level's own that paths may
    point into (e.g. a shared asset library).
    """

    def __init__(self, allowed_roots: Sequence[Path] = ()) -> None:
        self.allowed_roots = tuple(Path(r) for r in allowed_roots)
        self._meshes: dict[str | Path, MeshData] = {}
        self._textures: dict[str | Path, ImageData] = {}
        self._skies: dict[Path, SkyData] = {}

    def _key(self, ref: str, base_dir: Path, kind) -> str | Path:
        return resolve_ref(ref, Path(base_dir), self.allowed_roots, kind=kind)

    def _roots(self, base_dir: Path) -> list[Path]:
        """Where files a level names may really be: its folder and the allowed roots."""
        return [Path(base_dir), *self.allowed_roots]

    def mesh(self, ref: str, base_dir: Path) -> MeshData:
        key = self._key(ref, base_dir, "mesh")
        if key not in self._meshes:
            if isinstance(key, str):
                self._meshes[key] = BUILTIN_MESHES[key[len(BUILTIN_PREFIX) :]]()
            else:
                self._meshes[key] = load_model(key, self._roots(base_dir))
        return self._meshes[key]

    def texture(self, ref: str, base_dir: Path) -> ImageData:
        key = self._key(ref, base_dir, "texture")
        if key not in self._textures:
            if isinstance(key, str):
                self._textures[key] = BUILTIN_TEXTURES[key[len(BUILTIN_PREFIX) :]]()
            else:
                self._textures[key] = load_image(key, self._roots(base_dir))
        return self._textures[key]

    def sky(self, ref: str, base_dir: Path) -> SkyData:
        folder = sky_folder(ref, Path(base_dir), self.allowed_roots).resolve()
        if folder not in self._skies:
            roots = sky_roots(ref, Path(base_dir), self.allowed_roots)
            self._skies[folder] = load_sky_folder(folder, roots)
        return self._skies[folder]

    def clear(self) -> None:
        """Forget everything (e.g. when a level is reloaded after files changed)."""
        self._meshes.clear()
        self._textures.clear()
        self._skies.clear()
