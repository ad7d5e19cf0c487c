"""The CPU data a world's entities refer to by name: meshes and textures.

Components hold only references (``builtin:box``, a model path, or a name a
level registered such as the generated room box); this resolves them to numpy
data for the render system and the backends.
"""

from __future__ import annotations

from pathlib import Path

from engine.assets import AssetCache, ImageData, MeshData, SkyData
from engine.paths import assets_dir


class Resources:
    def __init__(self, base_dir: Path | str = ".", cache: AssetCache | None = None) -> None:
        self.base_dir = Path(base_dir)
        self.cache = cache or AssetCache(allowed_roots=[assets_dir()])
        self._generated: dict[str, MeshData] = {}

    def register_mesh(self, ref: str, mesh: MeshData) -> str:
        """Make a mesh built in code available under ``ref`` (e.g. ``room:...``)."""
        self._generated[ref] = mesh
        return ref

    def mesh(self, ref: str) -> MeshData:
        if ref in self._generated:
            return self._generated[ref]
        return self.cache.mesh(ref, self.base_dir)

    def texture(self, ref: str) -> ImageData:
        return self.cache.texture(ref, self.base_dir)

    def sky(self, ref: str) -> SkyData:
        return self.cache.sky(ref, self.base_dir)
