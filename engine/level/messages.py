"""Turn pydantic's errors into ``FILE: json.path: message`` problems.

Pydantic's raw messages ("Input should be a valid tuple") name neither what was
expected nor what was given, and a union dumps one error per branch. Here each
error's ``loc`` is walked through the models to find the field's type, which
gives the JSON path (with aliases, union tags dropped), a description of the
expected value, and the valid keys for "did you mean" suggestions.
"""

from __future__ import annotations

import difflib
import json
import re
import types
import typing
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, Discriminator, Tag
from pydantic_core import ErrorDetails

from engine.errors import Problem
from engine.level.schema import Expect, Level
from engine.text import SHOWN_CHARS, shown

MAX_PROBLEMS = 200
"""At most this many problems are listed per file (then one line says how many more)."""

_TYPE_ERRORS = {
    "float_type",
    "float_parsing",
    "int_type",
    "int_parsing",
    "int_from_float",
    "bool_type",
    "bool_parsing",
    "string_type",
    "tuple_type",
    "list_type",
    "model_type",
    "model_attributes_type",
    "dict_type",
    "too_short",
    "too_long",
    "is_instance_of",
}

_OPS = {
    "greater_than": (">", "gt"),
    "greater_than_equal": (">=", "ge"),
    "less_than": ("<", "lt"),
    "less_than_equal": ("<=", "le"),
}


@dataclass
class _Spot:
    """What the walk through the models found at an error's location."""

    path: str = ""
    annotation: Any = Level
    metadata: list[Any] = field(default_factory=list)
    parent_model: type[BaseModel] | None = None
    union_message: str | None = None  # set when the location is a union's member itself
    sequence: tuple[Any, list[Any]] | None = None  # (type, metadata) when last step indexed


def short(value: Any, limit: int = 40) -> str:
    """A value as JSON text for a message: short, and never a whole object."""
    if isinstance(value, dict):
        return "an object"
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError, OverflowError, RecursionError):
        text = repr(value)
    if isinstance(value, list) and len(text) > limit:
        return f"a list of {len(value)} items"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _unwrap(tp: Any, meta: list[Any]) -> tuple[Any, list[Any]]:
    """Strip ``Annotated`` (collecting metadata) and ``Optional``."""
    while True:
        if get_origin(tp) is Annotated:
            args = get_args(tp)
            meta = [*meta, *args[1:]]
            tp = args[0]
            continue
        if _is_union(tp):
            members = [a for a in get_args(tp) if a is not type(None)]
            if len(members) == 1:
                tp = members[0]
                continue
        return tp, meta


def _is_union(tp: Any) -> bool:
    return get_origin(tp) in (Union, types.UnionType)


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _key_of(model: type[BaseModel], key: str) -> tuple[str, Any, list[Any]] | None:
    """The field a file key names (files use aliases), as (key, annotation, metadata)."""
    for name, info in model.model_fields.items():
        if key == (info.alias or name):
            return key, info.annotation, list(info.metadata)
    return None


def file_keys(model: type[BaseModel]) -> list[str]:
    """The keys a model accepts in a file."""
    return [info.alias or name for name, info in model.model_fields.items()]


def _walk(loc: tuple[int | str, ...]) -> _Spot:
    spot = _Spot()
    tp: Any = Level
    meta: list[Any] = []
    for i, elem in enumerate(loc):
        tp, meta = _unwrap(tp, meta)
        spot.union_message = None
        if _is_union(tp):
            member = _union_member(tp, elem)
            if member is not None:
                tp, meta = member, [m for m in meta if not isinstance(m, Discriminator)]
                if i == len(loc) - 1:
                    spot.union_message = _expect_text(meta)
                tp, meta = _unwrap(tp, meta)
                continue
        if isinstance(elem, int):
            spot.sequence = (tp, meta) if i == len(loc) - 1 else None
            spot.path += f"[{elem}]"
            origin, args = get_origin(tp), get_args(tp)
            if origin is list and args:
                tp, meta = args[0], []
            elif origin is tuple and args:
                tp, meta = (args[elem] if elem < len(args) else None), []
            else:
                tp, meta = None, []
            continue
        key = str(elem)
        spot.path = join_key(spot.path, key)
        if _is_model(tp):
            spot.parent_model = tp
            found = _key_of(tp, key)
            if found is not None:
                tp, meta = found[1], found[2]
                continue
        tp, meta = None, []
    spot.annotation, spot.metadata = _unwrap(tp, meta)
    return spot


def _union_member(tp: Any, elem: int | str) -> Any:
    """The member of a tagged union that ``elem`` (a pydantic union tag) names."""
    for member in get_args(tp):
        if get_origin(member) is Annotated:
            for m in get_args(member)[1:]:
                if isinstance(m, Tag) and m.tag == elem:
                    return member
    return None


def _expect_text(meta: list[Any]) -> str | None:
    for m in meta:
        if isinstance(m, Expect):
            return m.text
    return None


def describe(tp: Any, meta: list[Any]) -> str:
    """What a value of this type looks like, in words."""
    custom = _expect_text(meta)
    if custom:
        return custom
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    origin, args = get_origin(tp), get_args(tp)
    if origin is tuple and args and args[-1] is not Ellipsis:
        if all(_unwrap(a, [])[0] is float for a in args):
            return f"{len(args)} numbers"
        return f"{len(args)} values"
    if origin is list:
        return "a list"
    if origin is Literal:
        return "one of " + ", ".join(short(a) for a in args)
    if _is_model(tp):
        return "an object"
    return "a different value"


def _literal_message(tp: Any, value: Any) -> str:
    options = [a for a in get_args(tp)]
    text = "must be one of " + ", ".join(f"'{o}'" for o in options) + f", got {short(value)}"
    return text + _close(value, [str(o) for o in options])


def _close(value: Any, options: list[str]) -> str:
    """`` (did you mean 'x'?)`` when a string is close to one of the options."""
    if isinstance(value, str):
        close = difflib.get_close_matches(value, options, n=1, cutoff=0.5)
        if close:
            return f" (did you mean '{close[0]}'?)"
    return ""


def _unknown_key(key: str, model: type[BaseModel] | None) -> str:
    if model is None:
        return "unknown key"
    keys = file_keys(model)
    close = difflib.get_close_matches(key[:SHOWN_CHARS], keys, n=1, cutoff=0.7)
    if close:
        return f"unknown key (did you mean '{close[0]}'?)"
    return "unknown key (expected one of: " + ", ".join(keys) + ")"


def _number(x: Any) -> str:
    if isinstance(x, float) and x.is_integer():
        return str(int(x))
    return str(x)


def _message(err: ErrorDetails, spot: _Spot) -> str:
    kind = err["type"]
    value = err.get("input")
    ctx = err.get("ctx") or {}
    if spot.union_message and (kind in _TYPE_ERRORS or kind == "literal_error"):
        message = f"{spot.union_message}, got {short(value)}"
        if kind == "literal_error" and get_origin(spot.annotation) is Literal:
            close = _close(value, [str(o) for o in get_args(spot.annotation)])
            message += close
        return message
    if kind == "missing":
        if spot.sequence is not None:  # a tuple with too few items: say so at the tuple
            tp, meta = spot.sequence
            return f"expected {describe(tp, meta)}, got {short(value)}"
        return "required key is missing"
    if kind == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        return "must be a finite number, got an integer too large for one"
    if kind == "extra_forbidden":
        return _unknown_key(str(err["loc"][-1]), spot.parent_model)
    if kind == "finite_number":
        return f"must be a finite number, got {short(value)}"
    if kind in _OPS:
        op, key = _OPS[kind]
        limit = ctx.get(key)
        return f"must be {op} {_number(limit)}, got {short(value)}"
    if kind == "literal_error" and get_origin(spot.annotation) is Literal:
        return _literal_message(spot.annotation, value)
    if kind == "string_too_short":
        return "must not be empty"
    if kind == "parallax":
        return f"{err['msg']}, got {short(value)}"
    if kind in _TYPE_ERRORS:
        return f"expected {describe(spot.annotation, spot.metadata)}, got {short(value)}"
    msg = err["msg"]
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix) :]
    return msg


def _join(path: str, sub: str) -> str:
    return f"{path}.{sub}" if path else sub


_PLAIN_KEY = re.compile(r"[A-Za-z0-9_$+\-]+")


def join_key(path: str, key: str) -> str:
    """``path.key``; a key with odd characters is quoted (``path["a b"]``) to keep one line."""
    if len(key) <= SHOWN_CHARS and _PLAIN_KEY.fullmatch(key):
        return f"{path}.{key}" if path else key
    return f"{path}[{shown(json.dumps(key[: SHOWN_CHARS + 1]))}]"


def convert(file: str, errors: typing.Iterable[ErrorDetails]) -> list[Problem]:
    """One :class:`Problem` per pydantic error (more for our multi-item errors)."""
    problems: list[Problem] = []
    for err in errors:
        ctx = err.get("ctx") or {}
        spot = _walk(tuple(err["loc"]))
        if err["type"] == "funhouse_multi":
            for path, message in ctx.get("items", []):
                problems.append(Problem(file, _join(spot.path, path), message))
            continue
        path = spot.path
        if err["type"] == "missing" and spot.sequence is not None:
            path = path[: path.rindex("[")]
        if err["type"] == "funhouse" and ctx.get("at"):
            path = _join(path, str(ctx["at"]))
        problems.append(Problem(file, path, _message(err, spot)))
    return list(dict.fromkeys(problems))  # a short tuple is one problem, not one per item


def capped(problems: list[Problem]) -> list[Problem]:
    """At most :data:`MAX_PROBLEMS`, plus one line saying how many were left out."""
    if len(problems) <= MAX_PROBLEMS:
        return problems
    extra = len(problems) - MAX_PROBLEMS
    file = problems[0].file
    return [*problems[:MAX_PROBLEMS], Problem(file, "", f"... and {extra} more problems")]
