"""Turning a level's asset reference into a builtin name or a safe file path.

A level is untrusted input: a reference may not reach outside the level's
folder (or an explicitly allowed root), e.g. ``../../etc/passwd``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

from ..errors import AssetError
from ..files import ReadRefused, confine
from ..paths import assets_dir
from ..text import shown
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
            listed = ", ".join(known)
            raise AssetError(f"unknown builtin {kind} {shown(repr(ref))} (known: {listed})")
        return ref
    base = Path(base_dir)
    try:
        path = confine(base / ref, [base, *allowed_roots], kind)
    except ReadRefused as exc:
        raise AssetError(f"{shown(ref)}: {exc.reason}") from None
    if not path.exists():
        hint = ""
        if ref in builtin_names(kind):  # "sphere" for "builtin:sphere"
            hint = f"; did you mean '{BUILTIN_PREFIX}{ref}'?"
        raise AssetError(f"{shown(ref)}: {kind} file not found ({shown(str(path))}){hint}")
    return path
