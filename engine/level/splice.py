"""Saving edits into the author's own text: only what was edited changes.

A level file is hand-written: compact objects, ``1.0``, ``"scale": 0.5``,
comments-by-key-order. Rewriting it from the model would reformat all of it,
so a save takes the text the level was read from and replaces, by JSON span,
only the entries of the ``mirrors`` array that changed (and inside an edited
entry only the members that changed), removes deleted entries and appends new
ones in the file's own indentation. :func:`splice_mirrors` returns None when
the text is not shaped as expected; the caller then writes the whole model.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from engine.level.save import dump_json

_WS = " \t\n\r"
_DECODER = json.JSONDecoder()


@dataclass
class Span:
    """A JSON value's place in the text; objects know their members, arrays their items."""

    start: int
    end: int
    members: dict[str, tuple[int, Span]] = field(default_factory=dict)  # key -> (key start, value)
    items: list[Span] = field(default_factory=list)


def _skip(text: str, i: int) -> int:
    while i < len(text) and text[i] in _WS:
        i += 1
    return i


def scan(text: str, i: int, depth: int = 2) -> Span:
    """The value at ``i`` (after whitespace); objects and arrays are opened
    ``depth`` levels down, deeper values are skipped whole by the json module."""
    i = _skip(text, i)
    if depth <= 0 or text[i] not in "[{":
        _, end = _DECODER.raw_decode(text, i)
        return Span(i, end)
    span = Span(i, i)
    closing = "}" if text[i] == "{" else "]"
    i = _skip(text, i + 1)
    if text[i] == closing:
        span.end = i + 1
        return span
    while True:
        if closing == "}":
            key_at = i
            key, i = _DECODER.raw_decode(text, i)
            i = _skip(text, i)
            if text[i] != ":":
                raise ValueError(f"expected ':' at {i}")
            value = scan(text, i + 1, depth - 1)
            span.members[key] = (key_at, value)
        else:
            value = scan(text, i, depth - 1)
            span.items.append(value)
        i = _skip(text, value.end)
        if text[i] == ",":
            i = _skip(text, i + 1)
            continue
        if text[i] != closing:
            raise ValueError(f"expected ',' or {closing!r} at {i}")
        span.end = i + 1
        return span


@dataclass(frozen=True)
class Entry:
    """One mirror of the saved array: ``index`` into the original array (None:
    new), and its JSON object as it should be now."""

    index: int | None
    value: dict[str, Any]


def _indent_at(text: str, i: int) -> str:
    """The whitespace that starts the line holding position ``i``."""
    line = text.rfind("\n", 0, i) + 1
    end = line
    while end < len(text) and text[end] in " \t":
        end += 1
    return text[line:end]


def _emit(value: Any, indent: str) -> str:
    """A value in the file's style (save.dump_json), its inner lines indented to ``indent``."""
    return dump_json(value, 0).replace("\n", "\n" + indent)


def _separator(text: str, spans: list[tuple[int, int]], opener: int) -> tuple[str, str]:
    """(before the first element, between two elements) as the file writes them."""
    if len(spans) >= 2:
        return text[opener + 1 : spans[0][0]], text[spans[0][1] : spans[1][0]]
    if spans:
        lead = text[opener + 1 : spans[0][0]]
        return lead, ("," + lead if "\n" in lead else ", ")
    return "", ""


def _edit_object(text: str, span: Span, old: dict, new: dict) -> str | None:
    """The object's text with only the members whose values changed replaced,
    new members appended; None when its members are not ``old``'s (re-emit it)."""
    if set(span.members) != set(old) or set(old) - set(new):
        return None
    out, at = [], span.start
    ordered = sorted(span.members.items(), key=lambda kv: kv[1][0])
    for key, (_, value) in ordered:
        if new[key] != old[key]:
            out.append(text[at : value.start])
            out.append(_emit(new[key], _indent_at(text, value.start)))
            at = value.end
    added = [k for k in new if k not in old]
    if not added:
        out.append(text[at : span.end])
        return "".join(out)
    if not ordered:
        return None
    spans = [(k_at, v.end) for _, (k_at, v) in ordered]
    lead, sep = _separator(text, spans, span.start)
    last = spans[-1][1]
    out.append(text[at:last])
    indent = _indent_at(text, spans[-1][0]) if "\n" in lead else ""
    for key in added:
        out.append(sep + f"{json.dumps(key, ensure_ascii=False)}: {_emit(new[key], indent)}")
    out.append(text[last : span.end])
    return "".join(out)


def splice_mirrors(text: str, old: list[dict], entries: list[Entry]) -> str | None:
    """``text`` with its ``mirrors`` array changed to ``entries``; ``old`` is the
    array's entries as the model dumps them (the text holds them so). None when
    the text is not shaped so or the entries reorder the original mirrors."""
    kept = [e.index for e in entries if e.index is not None]
    if kept != sorted(set(kept)) or any(not 0 <= i < len(old) for i in kept):
        return None
    body = 1 if text.startswith("\ufeff") else 0
    try:
        root = scan(text, body, depth=2)
    except (ValueError, IndexError):
        return None
    if text[root.start] != "{":
        return None
    if "mirrors" not in root.members:
        return _add_member(text, root, "mirrors", [e.value for e in entries]) if entries else text
    key_at, array = root.members["mirrors"]
    if text[array.start] != "[" or len(array.items) != len(old):
        return None
    if not entries:
        return text[: array.start] + "[]" + text[array.end :]
    spans = [(s.start, s.end) for s in array.items]
    if spans:
        lead, sep = _separator(text, spans, array.start)
        tail = text[spans[-1][1] : array.end - 1]
    else:
        outer = _indent_at(text, key_at)
        lead, sep, tail = "\n" + outer + "  ", ",\n" + outer + "  ", "\n" + outer
    indent = lead[lead.rfind("\n") + 1 :] if "\n" in lead else ""
    pieces: list[str] = []
    prev: int | None = None
    for n, entry in enumerate(entries):
        k = entry.index
        if k is None:
            piece = _emit(entry.value, indent)
        elif entry.value == old[k]:
            piece = text[spans[k][0] : spans[k][1]]
        else:
            edited = None
            if text[spans[k][0]] == "{":
                edited = _edit_object(text, scan(text, spans[k][0], 1), old[k], entry.value)
            if edited is None:
                edited = _emit(entry.value, _indent_at(text, spans[k][0]))
            piece = edited
        if n == 0:
            pieces.append(lead)
        elif k is not None and prev is not None and k == prev + 1:
            pieces.append(text[spans[prev][1] : spans[k][0]])  # as the file separates them
        else:
            pieces.append(sep)
        pieces.append(piece)
        prev = k
    return text[: array.start] + "[" + "".join(pieces) + tail + "]" + text[array.end :]


def _add_member(text: str, root: Span, key: str, value: Any) -> str:
    """``text`` with ``"key": value`` appended to the top-level object."""
    members = sorted(root.members.values(), key=lambda kv: kv[0])
    if not members:
        inner = f'\n  "{key}": {_emit(value, "  ")}\n'
        return text[: root.start] + "{" + inner + "}" + text[root.end :]
    key_at, last = members[-1]
    indent = _indent_at(text, key_at)
    multiline = "\n" in text[root.start : key_at]
    sep = ",\n" + indent if multiline else ", "
    member = f"{json.dumps(key)}: {_emit(value, indent if multiline else '')}"
    return text[: last.end] + sep + member + text[last.end :]
