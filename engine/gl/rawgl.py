"""The few raw OpenGL calls moderngl does not wrap.

moderngl has no cube-map-array textures and cannot attach a cube face (or an
array layer) to a framebuffer. Mirrors need both: every captured mirror's six
faces live as layers of one ``GL_TEXTURE_CUBE_MAP_ARRAY``, attached *layered*
to one framebuffer, so a single instanced draw fills all faces of all mirrors
(the vertex shader picks the layer with ``gl_Layer``); pixels never go through
the CPU. The framebuffers made here are handed to moderngl through
``ctx.detect_framebuffer(glo)``, so viewport, clears and draws stay moderngl's.

Functions come from libglvnd's dispatch library, which forwards to whatever
context is current (EGL headless or GLX in a window).
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache

GL_TEXTURE_2D_ARRAY = 0x8C1A
GL_TEXTURE_CUBE_MAP_ARRAY = 0x9009
GL_TEXTURE_MIN_FILTER = 0x2801
GL_TEXTURE_MAG_FILTER = 0x2800
GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R = 0x2802, 0x2803, 0x8072
GL_LINEAR = 0x2601
GL_NEAREST = 0x2600
GL_LINEAR_MIPMAP_LINEAR = 0x2703
GL_CLAMP_TO_EDGE = 0x812F
GL_RGBA8 = 0x8058
GL_DEPTH_COMPONENT24 = 0x81A6
GL_FRAMEBUFFER = 0x8D40
GL_COLOR_ATTACHMENT0 = 0x8CE0
GL_DEPTH_ATTACHMENT = 0x8D00
GL_FRAMEBUFFER_COMPLETE = 0x8CD5
GL_TEXTURE0 = 0x84C0
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
GL_CLIP_DISTANCE0 = 0x3000
GL_FRAMEBUFFER_BINDING = 0x8CA6
GL_TEXTURE_BINDING_CUBE_MAP_ARRAY = 0x900A
GL_SCISSOR_TEST = 0x0C11
GL_DEPTH_COMPONENT = 0x1902
GL_RGBA = 0x1908
GL_RED = 0x1903
GL_UNSIGNED_BYTE = 0x1401
GL_FLOAT = 0x1406
GL_DEPTH_BUFFER_BIT, GL_COLOR_BUFFER_BIT = 0x00000100, 0x00004000
GL_PACK_INVERT_MESA = 0x8758  # GL_MESA_pack_invert: glReadPixels returns the top row first


@cache
def _lib() -> ctypes.CDLL:
    for name in ("OpenGL", "GL"):
        path = ctypes.util.find_library(name)
        if path:
            try:
                return ctypes.CDLL(path)
            except OSError:
                continue
    for path in ("libOpenGL.so.0", "libGL.so.1"):
        try:
            return ctypes.CDLL(path)
        except OSError:
            continue
    raise OSError("no OpenGL library (libOpenGL.so.0 or libGL.so.1) found")


@cache
def _fn(name: str, *argtypes, restype=None):
    """The GL function ``name`` with its argument and result types set, once
    (the frame calls a few dozen of these; setting the types each time cost more
    than the calls). ``lib[name]`` is a new function object each time, so one
    name typed two ways would not share one."""
    f = _lib()[name]
    f.argtypes = list(argtypes)
    f.restype = restype
    return f


_U, _I, _P = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p


def gen_texture() -> int:
    out = ctypes.c_uint(0)
    _fn("glGenTextures", _I, ctypes.POINTER(ctypes.c_uint))(1, ctypes.byref(out))
    return out.value


def delete_texture(tex: int) -> None:
    arr = ctypes.c_uint(tex)
    _fn("glDeleteTextures", _I, ctypes.POINTER(ctypes.c_uint))(1, ctypes.byref(arr))


def bind_texture(unit: int, target: int, tex: int) -> None:
    _fn("glActiveTexture", _U)(GL_TEXTURE0 + unit)
    _fn("glBindTexture", _U, _U)(target, tex)


def layered_texture(
    target: int,
    internal_format: int,
    size: int,
    layers: int,
    height: int = 0,
    levels: int = 1,
    filter: int = GL_LINEAR,
) -> int:
    """An immutable layered texture (cube-map array or 2-D array), clamped.

    ``levels`` > 1 gives it a mip chain sampled trilinearly (filled on the GPU
    by :func:`generate_mipmap`); ``filter`` is the one-level filter otherwise.
    """
    tex = gen_texture()
    unit = 0
    bind_texture(unit, target, tex)
    _fn("glTexStorage3D", _U, _I, _U, _I, _I, _I)(
        target, levels, internal_format, size, height or size, layers
    )
    param = _fn("glTexParameteri", _U, _U, _I)
    for pname, value in (
        (GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR if levels > 1 else filter),
        (GL_TEXTURE_MAG_FILTER, filter),
        (GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE),
        (GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE),
        (GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE),
    ):
        param(target, pname, value)
    bind_texture(unit, target, 0)
    return tex


def framebuffer(color: int, depth: int, layer: int | None = None) -> int:
    """A framebuffer on layered textures: all layers (``layer=None``) or one."""
    out = ctypes.c_uint(0)
    _fn("glGenFramebuffers", _I, ctypes.POINTER(ctypes.c_uint))(1, ctypes.byref(out))
    fbo = out.value
    prev = get_integer(GL_FRAMEBUFFER_BINDING)
    _fn("glBindFramebuffer", _U, _U)(GL_FRAMEBUFFER, fbo)
    if layer is None:
        attach = _fn("glFramebufferTexture", _U, _U, _U, _I)
        attach(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, color, 0)
        attach(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, depth, 0)
    else:
        attach = _fn("glFramebufferTextureLayer", _U, _U, _U, _I, _I)
        attach(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, color, 0, layer)
        attach(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, depth, 0, layer)
    status = _fn("glCheckFramebufferStatus", _U, restype=_U)(GL_FRAMEBUFFER)
    _fn("glBindFramebuffer", _U, _U)(GL_FRAMEBUFFER, prev)
    if status != GL_FRAMEBUFFER_COMPLETE:
        delete_framebuffer(fbo)
        raise RuntimeError(f"layered framebuffer incomplete (status 0x{status:x})")
    return fbo


def delete_framebuffer(fbo: int) -> None:
    arr = ctypes.c_uint(fbo)
    _fn("glDeleteFramebuffers", _I, ctypes.POINTER(ctypes.c_uint))(1, ctypes.byref(arr))


def get_integer(pname: int) -> int:
    out = ctypes.c_int(0)
    _fn("glGetIntegerv", _U, ctypes.POINTER(ctypes.c_int))(pname, ctypes.byref(out))
    return out.value


def enable(cap: int) -> None:
    _fn("glEnable", _U)(cap)


def disable(cap: int) -> None:
    _fn("glDisable", _U)(cap)


def copy_layers(
    src: int, dst: int, target: int, size: int, first_layer: int, count: int, level: int = 0
) -> None:
    """GPU-side copy of ``count`` layers of mip ``level`` (``size`` there) from
    ``src`` to ``dst`` (same layer index)."""
    _fn("glCopyImageSubData", _U, _U, _I, _I, _I, _I, _U, _U, _I, _I, _I, _I, _I, _I, _I)(
        src, target, level, 0, 0, first_layer, dst, target, level, 0, 0, first_layer, size, size,
        count,
    )


def generate_mipmap(tex: int) -> None:
    """Fill a texture's mip chain from its level 0, on the GPU (GL 4.5, no binding)."""
    _fn("glGenerateTextureMipmap", _U)(tex)


def bind_framebuffer(fbo: int, width: int, height: int) -> None:
    """Bind one of our framebuffers for drawing and set the viewport to it.

    (moderngl's ``detect_framebuffer`` assumes 2-D attachments and fails on
    cube-map arrays, so these framebuffers are bound here; moderngl draws into
    whatever is bound.)
    """
    _fn("glBindFramebuffer", _U, _U)(GL_FRAMEBUFFER, fbo)
    _fn("glViewport", _I, _I, _I, _I)(0, 0, width, height)


def pixel_store(pname: int, value: int) -> None:
    _fn("glPixelStorei", _U, _I)(pname, value)


def scissor(x: int, y: int, w: int, h: int) -> None:
    _fn("glScissor", _I, _I, _I, _I)(x, y, w, h)


def clear(r: float, g: float, b: float, a: float, depth: float = 1.0) -> None:
    _fn("glClearColor", ctypes.c_float, ctypes.c_float, ctypes.c_float, ctypes.c_float)(r, g, b, a)
    _fn("glClearDepth", ctypes.c_double)(depth)
    _fn("glDepthMask", ctypes.c_ubyte)(1)
    _fn("glColorMask", ctypes.c_ubyte, ctypes.c_ubyte, ctypes.c_ubyte, ctypes.c_ubyte)(1, 1, 1, 1)
    _fn("glClear", _U)(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT)


def get_texture_image(tex: int, fmt: int, typ: int, nbytes: int) -> bytes:
    """Read a whole texture level back (tests and tools only; never on the frame path)."""
    buf = (ctypes.c_ubyte * nbytes)()
    _fn("glGetTextureImage", _U, _I, _U, _U, _I, _P)(tex, 0, fmt, typ, nbytes, buf)
    return bytes(buf)


def live_objects() -> dict[str, int]:
    """How many textures, buffers, framebuffers and vertex arrays exist now.

    Counted by asking ``glIs*`` of every name given out so far (Mesa never
    reuses names). For the soak test; never on the frame path.
    """
    out = {}
    for kind, gen, delete, is_ in (
        ("textures", "glGenTextures", "glDeleteTextures", "glIsTexture"),
        ("buffers", "glGenBuffers", "glDeleteBuffers", "glIsBuffer"),
        ("framebuffers", "glGenFramebuffers", "glDeleteFramebuffers", "glIsFramebuffer"),
        ("vertex_arrays", "glGenVertexArrays", "glDeleteVertexArrays", "glIsVertexArray"),
    ):
        name = ctypes.c_uint(0)
        _fn(gen, _I, ctypes.POINTER(ctypes.c_uint))(1, ctypes.byref(name))
        _fn(delete, _I, ctypes.POINTER(ctypes.c_uint))(1, ctypes.byref(name))
        check = _fn(is_, _U, restype=ctypes.c_ubyte)
        out[kind] = sum(check(n) for n in range(1, name.value))
    return out


def write_layers(tex: int, w: int, h: int, layers: int, fmt: int, typ: int, data: bytes) -> None:
    """Upload all layers of level 0 of a layered texture (tests and tools only)."""
    buf = ctypes.create_string_buffer(data, len(data))
    _fn("glTextureSubImage3D", _U, _I, _I, _I, _I, _I, _I, _I, _U, _U, _P)(
        tex, 0, 0, 0, 0, w, h, layers, fmt, typ, ctypes.cast(buf, _P)
    )
