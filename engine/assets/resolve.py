"""Turning a level's asset reference into a builtin name or a safe file path.

A level is untrusted input: a reference may not reach outside the level's
folder (or an explicitly allowed root), e.g. ``../../etc/passwd``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

from ..errors import AssetError
from ..paths import assets_dir
from .primitives import BUILTIN_MESHES
from .textures import BUILTIN_TEXTURES

Kind = Literal["mesh", "texture", "sky"]
BUILTIN_PREFIX = "builtin:"


def builtin_skies() -> list[str]:
    """Names of the skies shipped in ``assets/sky`` (folders holding px.png)."""
    root = assets_dir() / "sky"
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if (p / "px.png").is_file())


def builtin_names(kind: Kind) -> list[str]:
    if kind == "mesh":
        return sorted(BUILTIN_MESHES)
    if kind == "texture":
        return sorted(BUILTIN_TEXTURES)
    return builtin_skies()


def resolve_ref(
    ref: str,
    base_dir: Path,
    allowed_roots: Sequence[Path] = (),
    *,
    kind: Kind,
) -> str | Path:
    """``builtin:NAME`` unchanged (if NAME exists), else the real path of a file or folder.

    Raises :class:`AssetError` for an unknown builtin, a path leaving ``base_dir``
    and every allowed root, or a path that does not exist.
    """
    if not isinstance(ref, str) or not ref.strip():
        raise AssetError(f"empty {kind} reference")
    if ref.startswith(BUILTIN_PREFIX):
        name = ref[len(BUILTIN_PREFIX) :]
        known = builtin_names(kind)
        if name not in known:
            raise AssetError(f"unknown builtin {kind} {ref!r} (known: {', '.join(known)})")
        return ref
    try:
        base = Path(base_dir).resolve()
        path = (base / ref).resolve()
        roots = [base, *(Path(r).resolve() for r in allowed_roots)]
    except (OSError, ValueError, RuntimeError) as exc:  # NUL bytes, symlink loops
        raise AssetError(f"{ref}: invalid {kind} path ({exc})") from None
    if not any(path.is_relative_to(root) for root in roots):
        raise AssetError(f"{ref}: {kind} path leaves the level folder {base} (refused)")
    if not path.exists():
        raise AssetError(f"{ref}: {kind} file not found ({path})")
    return path
