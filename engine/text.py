"""Echoing untrusted text (keys, references, file names) in one-line messages.

A level may hold a 10 MB key, terminal escape codes or lone surrogates (legal
JSON); a file name may not be UTF-8. :func:`shown` is the one rule for what such
text looks like when printed: control characters, lone surrogates and other
unprintable characters escaped as ``repr`` writes them, and cut with an ellipsis.
"""

from __future__ import annotations

SHOWN_CHARS = 80
"""How many characters of an untrusted value a message echoes."""
ELLIPSIS = "..."


def _escaped(ch: str) -> str:
    if ch.isprintable() and not 0xD800 <= ord(ch) <= 0xDFFF:
        return ch
    return repr(ch)[1:-1]


def shown(text: str, limit: int | None = SHOWN_CHARS) -> str:
    """``text`` safe to print on one line: escaped, and at most ``limit`` characters.

    ``limit=None`` only escapes (for whole messages whose values were already cut).
    Never reads more of ``text`` than it needs (a value may be megabytes long).
    """
    if limit is None:
        return "".join(_escaped(ch) for ch in text)
    out: list[str] = []
    used = 0
    for ch in text[: limit + 1]:
        piece = _escaped(ch)
        out.append(piece)
        used += len(piece)
        if used > limit:
            break
    result = "".join(out)
    if used > limit:
        keep = max(limit - len(ELLIPSIS), 0)
        return result[:keep] + ELLIPSIS
    return result
