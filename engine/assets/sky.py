"""Loading a pre-rendered cubemap: six images ``px nx py ny pz nz`` in a folder.

Faces stay top row first, as files store them: GL cube maps take them
unflipped (the first row uploaded is t = 0, the top of each face).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..errors import AssetError
from ..paths import assets_dir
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
        raise AssetError(f"{ref}: a sky must be a folder with px nx py ny pz nz images")
    return resolved


def _face_file(folder: Path, name: str) -> Path:
    for ext in EXTENSIONS:
        for candidate in (folder / f"{name}{ext}", folder / f"{name}{ext.upper()}"):
            if candidate.is_file():
                return candidate
    raise AssetError(f"{folder / name}.png: sky face missing (need {name}.png or {name}.jpg)")


def load_sky_folder(folder: Path) -> SkyData:
    """Read and check the six faces: square and all the same size."""
    faces: list[ImageData] = []
    for name in FACE_NAMES:
        path = _face_file(folder, name)
        image = load_image(path)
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
    return load_sky_folder(sky_folder(ref, base_dir, allowed_roots))
