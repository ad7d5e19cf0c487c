"""Loading a pre-rendered cubemap: six images ``px nx py ny pz nz`` in a folder.

Faces stay top row first, as files store them: GL cube maps take them
unflipped (the first row uploaded is t = 0, the top of each face).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from ..errors import AssetError
from ..paths import assets_dir
from ..text import shown
from .data import ImageData, SkyData
from .resolve import BUILTIN_PREFIX, resolve_ref
from .textures import load_image

FACE_NAMES = ("px", "nx", "py", "ny", "pz", "nz")  # GL order +X, -X, +Y, -Y, +Z, -Z
EXTENSIONS = (".png", ".jpg", ".jpeg")


def sky_folder(ref: str, base_dir: Path, allowed_roots: Sequence[Path] = ()) -> Path:
    """The folder a sky reference names (checked like any other asset path)."""
    resolved = resolve_ref(ref, base_dir, allowed_roots, kind="sky")
    if isinstance(resolved, str):
        return assets_dir() / "sky" / resolved[len(BUILTIN_PREFIX) :]
    if not resolved.is_dir():
        raise AssetError(f"{shown(ref)}: a sky must be a folder with px nx py ny pz nz images")
    return resolved


def _face_file(folder: Path, name: str) -> Path:
    """The face's file as named in the folder (not yet resolved: :func:`load_image` confines it)."""
    for ext in EXTENSIONS:
        for candidate in (folder / f"{name}{ext}", folder / f"{name}{ext.upper()}"):
            if os.path.lexists(candidate):
                return candidate
    where = shown(str(folder / name))
    raise AssetError(f"{where}.png: sky face missing (need {name}.png or {name}.jpg)")


def load_sky_folder(folder: Path, roots: Sequence[Path] | None = None) -> SkyData:
    """Read and check the six faces: square and all the same size.

    Each face's real path must lie in ``roots`` (default: the sky folder itself),
    so a face that is a symlink out of the level's folder is refused.
    """
    roots = [folder] if roots is None else roots
    faces: list[ImageData] = []
    for name in FACE_NAMES:
        path = _face_file(folder, name)
        image = load_image(path, roots)
        w, h = image.size
        if w != h:
            raise AssetError(f"{path}: sky face must be square, is {w}x{h}")
        if faces and image.size != faces[0].size:
            size = faces[0].size[0]
            raise AssetError(f"{path}: sky face is {w}x{h}, the other faces are {size}x{size}")
        faces.append(image)
    return SkyData(folder.name, faces)


def load_sky(ref: str, base_dir: Path, allowed_roots: Sequence[Path] = ()) -> SkyData:
    """Load ``builtin:NAME`` (e.g. ``builtin:default``) or a folder relative to ``base_dir``."""
    folder = sky_folder(ref, base_dir, allowed_roots)
    return load_sky_folder(folder, sky_roots(ref, base_dir, allowed_roots))


def sky_roots(ref: str, base_dir: Path, allowed_roots: Sequence[Path] = ()) -> list[Path]:
    """Where a sky's face files may really be: the shipped skies for a builtin, else the
    level's folder and the allowed roots (as for every other file a level names)."""
    if ref.startswith(BUILTIN_PREFIX):
        return [assets_dir() / "sky"]
    return [Path(base_dir), *allowed_roots]
