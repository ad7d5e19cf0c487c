"""Creating and checking OpenGL contexts (headless EGL, or a window's)."""

from __future__ import annotations

import moderngl

from engine.errors import GLUnavailableError

REQUIRED = (4, 3)  # shader storage buffers, multi-draw indirect, texture views


def headless_context() -> moderngl.Context:
    """A standalone OpenGL 4.x core context through EGL (no display needed)."""
    try:
        # moderngl's stub types every **settings value as a dict; backend is a str
        ctx = moderngl.create_standalone_context(backend="egl", require=430)  # type: ignore[arg-type]
    except Exception as exc:  # moderngl raises plain Exception subclasses here
        raise GLUnavailableError(
            f"no OpenGL {REQUIRED[0]}.{REQUIRED[1]} context through EGL "
            f"({str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__}); "
            "Funhouse needs OpenGL 4.3 or newer (Mesa's llvmpipe works without a GPU)"
        ) from None
    return check(ctx)


def window_context() -> moderngl.Context:
    """Wrap the GL context a window made current (pyglet's) for moderngl.

    The window chose the pixel format; this only checks it is new enough, so a
    display offering just OpenGL 2.1 or 3.x says so in one line.
    """
    try:
        ctx = moderngl.create_context(require=430)
    except Exception as exc:  # moderngl raises ValueError / plain Exception subclasses
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise GLUnavailableError(
            f"the window's OpenGL context is not usable ({detail}); "
            f"Funhouse needs OpenGL {REQUIRED[0]}.{REQUIRED[1]} or newer"
        ) from None
    return check(ctx)


def check(ctx: moderngl.Context) -> moderngl.Context:
    """Refuse a context too old for the renderer, saying what was found."""
    major, minor = divmod(ctx.version_code, 100)
    minor //= 10
    if (major, minor) < REQUIRED:
        found = ctx.info.get("GL_VERSION", f"{major}.{minor}")
        raise GLUnavailableError(
            f"OpenGL {found} ({ctx.info.get('GL_RENDERER', '?')}) found; Funhouse needs "
            f"OpenGL {REQUIRED[0]}.{REQUIRED[1]} or newer"
        )
    return ctx


def has_layer_export(ctx: moderngl.Context) -> bool:
    """Whether a vertex shader may write ``gl_Layer`` (one-pass layered capture)."""
    ext = ctx.extensions
    return "GL_ARB_shader_viewport_layer_array" in ext or "GL_AMD_vertex_shader_layer" in ext
