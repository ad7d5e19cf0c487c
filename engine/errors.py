"""The engine's own error types.

Every failure a user can cause (a bad level, a missing model, a broken shader,
no usable OpenGL) is raised as a :class:`FunhouseError`, whose ``str`` is the one
line the command line prints. Anything else escaping is a bug.
"""

from __future__ import annotations

from dataclasses import dataclass


class FunhouseError(Exception):
    """An error caused by input or environment; its message is user-facing."""


@dataclass(frozen=True)
class Problem:
    """One problem in a file: ``FILE: json.path: message``."""

    file: str
    path: str
    message: str

    def __str__(self) -> str:
        """One printable line: a file name may hold escape codes or not be UTF-8."""
        from .text import shown

        where = f"{self.path}: " if self.path else ""
        return shown(f"{self.file or repr('')}: {where}{self.message}", None)


class LevelError(FunhouseError):
    """A level file is invalid; carries one :class:`Problem` per mistake."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class AssetError(FunhouseError):
    """A model, texture or sky could not be loaded."""


class ShaderError(FunhouseError):
    """A shader failed to compile or link; the message names file and line."""


class GLUnavailableError(FunhouseError):
    """No OpenGL 4.x context could be created (or it lacks what we need)."""


class DisplayUnavailableError(FunhouseError):
    """No display for a window (``funhouse play`` on a headless machine)."""
