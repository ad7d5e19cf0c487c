"""Level format v1 as pydantic models: the single source of truth for the file.

Every model forbids unknown keys (a typo must not be silently ignored), numbers
are strict (no ``"1"`` -> 1.0, no ``true`` -> 1.0, ints are fine where floats are
expected) and finite (Python's ``json`` reads ``NaN``/``Infinity``, so they reach
us). The limits below are checked during validation, i.e. before the renderer
allocates anything from a level.

Field types are normalised: vectors are tuples of floats, ``EntitySpec.scale`` is
always a ``Vec3``. Files use the aliases (``"-x"``, ``"$schema"``); Python code may
construct models by field name.
"""

from __future__ import annotations

import json
import math
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Strict,
    Tag,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from engine.gpu_memory import MIRROR_BUDGET_BYTES, mirror_bytes
from engine.shapes import AXES, CURVED_SHAPES, SHAPES, curvature_limit, effective
from engine.text import shown

MAX_FILE_BYTES = 16 * 1024 * 1024
"""A level file larger than this is refused before it is read (16 MiB)."""
MAX_CUBE_RESOLUTION = 2048
"""Largest ``mirrors[].resolution`` (cube face edge in pixels)."""
MIN_CUBE_RESOLUTION = 16
"""Smallest ``mirrors[].resolution``."""
MAX_MIRRORS = 64
"""Most mirrors in one level."""
MAX_ENTITIES = 10_000
"""Most entities in one level."""
MAX_LIGHTS = 16
"""Most lights in one level (the shaders' light array size)."""
CUBEMAP_BUDGET_BYTES = MIRROR_BUDGET_BYTES
"""GPU memory all mirrors' pools may take together; counted by engine/gpu_memory.py's rule."""
MAX_MAGNITUDE = 100_000.0
"""Largest magnitude of any number in a level (metres, degrees, per second...): far inside
float32, whose products and sums the renderer and the simulation take of them."""
MIN_CAPTURE_BUDGET_MS, MAX_CAPTURE_BUDGET_MS = 0.1, 1000.0
"""Bounds of ``capture_budget_ms``."""
DEFAULT_CAPTURE_BUDGET_MS = 4.0
"""``capture_budget_ms`` when a level does not say."""
MIN_POSITIVE = 0.0001
"""Smallest value of a length, size, scale or other positive quantity (and of a room's or
box's extent): smaller ones round to 0 in float32 products (a singular matrix)."""
MAX_SPEED = 100.0
"""Fastest ``player.speed`` (m/s): what movement's capped sub-steps still resolve."""


class Expect:
    """Annotation metadata: how to describe the expected value in error messages."""

    def __init__(self, text: str):
        self.text = text


def _custom(message: str, at: str | None = None, **ctx: Any) -> PydanticCustomError:
    """A validation error with our own message; ``at`` names a sub-key for the path."""
    if at is not None:
        ctx["at"] = at
    return PydanticCustomError("funhouse", message, ctx or None)


Float = Annotated[float, Strict(), AllowInfNan(False), Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
PositiveFloat = Annotated[
    float, Strict(), AllowInfNan(False), Field(ge=MIN_POSITIVE, le=MAX_MAGNITUDE)
]
NonNegFloat = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=MAX_MAGNITUDE)]
UnitFloat = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=1)]
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]


def _unicode(value: str) -> str:
    """Refuse lone surrogates (``"\\ud800"`` is legal JSON): no caption, key or file can
    hold them."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as exc:
        bad = shown(value[exc.start])
        message = f"not valid Unicode text (a lone surrogate {bad} at character {exc.start})"
        raise _custom(message) from None
    return value


Str = Annotated[str, Strict(), AfterValidator(_unicode)]
Ref = Annotated[str, Strict(), Field(min_length=1), AfterValidator(_unicode)]
"""A mesh/texture/sky reference: ``builtin:NAME`` or a path relative to the level."""

Vec3 = tuple[Float, Float, Float]
"""A point or direction; normalised type ``tuple[float, float, float]``."""
PositiveVec3 = tuple[PositiveFloat, PositiveFloat, PositiveFloat]
Color = tuple[UnitFloat, UnitFloat, UnitFloat]
"""Linear RGB, each channel in [0, 1]."""


def _scalar_to_vec3(value: Any) -> Any:
    """``scale: 2`` means ``[2, 2, 2]``; anything else is validated as a Vec3."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if isinstance(value, float) and not math.isfinite(value):
            raise _custom(f"must be a finite number, got {_short(value)}")
        if not value >= MIN_POSITIVE:
            raise _custom(f"must be >= {MIN_POSITIVE}, got {_short(value)}")
        if not value <= MAX_MAGNITUDE:
            raise _custom(f"must be <= {MAX_MAGNITUDE:.0f}, got {_short(value)}")
        return (value, value, value)
    return value


Scale = Annotated[
    PositiveVec3,
    BeforeValidator(_scalar_to_vec3, json_schema_input_type=PositiveFloat | PositiveVec3),
    Expect("a number or 3 numbers"),
]


def _check_extent(lo: tuple[float, ...], hi: tuple[float, ...]) -> None:
    """A box's ``max`` must exceed its ``min`` by :data:`MIN_POSITIVE` on every axis."""
    if any(h - low < MIN_POSITIVE for low, h in zip(lo, hi)):
        raise _custom(f"must be greater than min on every axis (by >= {MIN_POSITIVE})", at="max")


def _is_zero(v: tuple[float, float, float]) -> bool:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < 1e-9


class _Model(BaseModel):
    """Base: unknown keys are errors; files use aliases, code may use field names."""

    model_config = ConfigDict(
        extra="forbid",
        validate_by_name=True,
        validate_by_alias=True,
        use_attribute_docstrings=True,  # field docstrings become schema descriptions
    )


class RoomColors(_Model):
    """Colours of the room's six faces; walls are named by the side they are on."""

    floor: Color = (0.7, 0.7, 0.7)
    ceiling: Color = (0.9, 0.9, 0.9)
    minus_x: Color = Field(default=(0.3, 0.3, 0.8), alias="-x")
    plus_x: Color = Field(default=(0.8, 0.8, 0.3), alias="+x")
    minus_z: Color = Field(default=(0.8, 0.3, 0.3), alias="-z")
    plus_z: Color = Field(default=(0.3, 0.8, 0.3), alias="+z")


class Room(_Model):
    """A box seen from inside, solid to the player; also the default parallax box."""

    min: Vec3
    """The corner with the smallest x, y, z (metres)."""
    max: Vec3
    """The opposite corner; greater than ``min`` on every axis."""
    colors: RoomColors = Field(default_factory=RoomColors)
    texture: Ref | None = None
    """Texture on every face (``builtin:grid`` tiles one per metre), multiplied by the colours."""
    ceiling: Bool = True
    """``false`` leaves the room open to the sky (a courtyard)."""

    @model_validator(mode="after")
    def _box(self) -> Room:
        _check_extent(self.min, self.max)
        return self


class Sky(_Model):
    """The pre-rendered cubemap: a folder of six images or ``builtin:NAME``."""

    cubemap: Ref
    """A folder with ``px nx py ny pz nz`` .png/.jpg images, or ``builtin:default``."""


class Light(_Model):
    """A directional light (``direction`` points toward the light) or a point light."""

    kind: Literal["directional", "point"]
    direction: Vec3 | None = None
    """Directional lights: points toward the light; need not be unit length."""
    position: Vec3 | None = None
    """Point lights: where the light is."""
    color: Color = (1.0, 1.0, 1.0)
    intensity: NonNegFloat = 1.0
    range: PositiveFloat = 20.0
    """Point light falloff distance in metres."""

    @model_validator(mode="after")
    def _needs(self) -> Light:
        if self.kind == "directional":
            if self.direction is None:
                raise _custom("required for a directional light", at="direction")
            if _is_zero(self.direction):
                raise _custom("must not be zero", at="direction")
        elif self.position is None:
            raise _custom("required for a point light", at="position")
        return self


class PlayerSpec(_Model):
    """Where the player starts and how it moves; yaw 0 looks toward -Z."""

    position: Vec3 = (0.0, 0.0, 0.0)
    yaw: Float = 0.0
    """Degrees about +Y, counter-clockwise seen from above; 0 looks toward -Z."""
    pitch: Annotated[float, Strict(), AllowInfNan(False), Field(ge=-89, le=89)] = 0.0
    eye_height: PositiveFloat = 1.7
    speed: Annotated[float, Strict(), AllowInfNan(False), Field(ge=MIN_POSITIVE, le=MAX_SPEED)] = (
        3.0
    )
    """Walking speed in metres per second."""
    model: Ref | None = "builtin:player"
    """The player's body as mirrors see it (never drawn in the player's own view)."""
    radius: PositiveFloat = 0.3
    """Collision radius in metres."""


class Spin(_Model):
    """Constant rotation about ``axis`` at ``speed`` degrees per second."""

    axis: Vec3
    speed: Float
    """Degrees per second (counter-clockwise about ``axis``)."""

    @field_validator("axis")
    @classmethod
    def _axis(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if _is_zero(v):
            raise _custom("must not be zero")
        return v


class EntitySpec(_Model):
    """A drawn object; ``rotation`` is [yaw, pitch, roll] in degrees."""

    name: Str | None = None
    mesh: Ref
    """``builtin:box|sphere|plane|cylinder|capsule|player|quad`` or a model file."""
    position: Vec3 = (0.0, 0.0, 0.0)
    rotation: Vec3 = (0.0, 0.0, 0.0)
    """[yaw, pitch, roll] in degrees."""
    scale: Scale = (1.0, 1.0, 1.0)
    """One number or [x, y, z]; always a 3-tuple once loaded."""
    color: Color = (0.8, 0.8, 0.8)
    texture: Ref | None = None
    texture_repeat: PositiveFloat = 1.0
    """How many times the texture repeats across the mesh's UV range (a 40 m
    ``builtin:plane`` with 40 shows it once a metre, as a room's texture)."""
    specular: UnitFloat = 0.2
    shininess: PositiveFloat = 32.0
    collide: Bool = False
    """Solid to the player."""
    spin: Spin | None = None


class Bump(_Model):
    """Funhouse distortion: the normal bent by sines of the surface position."""

    amplitude: Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=0.5)]
    """How far the normal is bent."""
    frequency: tuple[NonNegFloat, NonNegFloat]
    """Radians per metre along the mirror's local x and y (the phase of the sines)."""
    speed: Float = 0.0
    """Phase speed; 0 keeps the distortion still."""


class AxisBox(_Model):
    """An axis-aligned parallax box."""

    min: Vec3
    max: Vec3

    @model_validator(mode="after")
    def _box(self) -> AxisBox:
        _check_extent(self.min, self.max)
        return self


class OrientedBox(_Model):
    """An oriented parallax box: centre, edge lengths and [yaw, pitch, roll]."""

    center: Vec3
    size: PositiveVec3
    rotation: Vec3 = (0.0, 0.0, 0.0)


Resolution = Annotated[int, Strict(), Field(ge=MIN_CUBE_RESOLUTION, le=MAX_CUBE_RESOLUTION)]

PARALLAX_MESSAGE = "must be 'none', 'room', 'depth', {min,max} or {center,size,rotation}"
DEPTH_KINDS = ("dynamic", "recursive")  # mirrors with a live cube, whose depths 'depth' marches


def _parallax_tag(value: Any) -> str | None:
    """Pick the one branch to validate, so errors come from that branch only."""
    if isinstance(value, str):
        return "name"
    if isinstance(value, AxisBox):
        return "axis"
    if isinstance(value, OrientedBox):
        return "oriented"
    if isinstance(value, dict):
        if "center" in value or "size" in value or "rotation" in value:
            return "oriented"
        if "min" in value or "max" in value:
            return "axis"
    return None


Parallax = Annotated[
    Annotated[Literal["none", "room", "depth"], Tag("name")]
    | Annotated[AxisBox, Tag("axis")]
    | Annotated[OrientedBox, Tag("oriented")],
    Discriminator(
        _parallax_tag,
        custom_error_type="parallax",
        custom_error_message=PARALLAX_MESSAGE,
    ),
    Expect(PARALLAX_MESSAGE),
]


class MirrorSpec(_Model):
    """A rectangle in its local XY plane whose front faces +Z."""

    name: Str | None = None
    position: Vec3
    rotation: Vec3 = (0.0, 0.0, 0.0)
    size: tuple[PositiveFloat, PositiveFloat]
    """Width and height in metres."""
    reflection: Literal["static", "dynamic", "recursive", "planar"] = "dynamic"
    resolution: Resolution = 256
    """Cube face edge in pixels."""
    parallax: Parallax = "none"
    """Box the reflection is corrected against; ``room`` is the level's room;
    ``depth`` marches the capture's depths, falling back to the room."""
    bump: Bump | None = None
    update: Literal["always", "once", "auto", "budget"] = "always"
    """Re-render every frame, once at load, only when what it sees has changed, or
    face by face within the level's ``capture_budget_ms``, chosen by what each
    face is worth."""
    tint: Color = (1.0, 1.0, 1.0)
    reflectance: UnitFloat = 0.9
    """Damps each bounce: multiplies the reflected colour."""
    shape: Literal[SHAPES] = "flat"  # type: ignore[valid-type]
    """``flat`` (the rectangle), ``cylinder`` or ``sphere`` (the rectangle bent by
    ``curvature``), ``ball`` (a sphere of diameter ``size[0]``) or ``mesh``."""
    curvature: Float = 0.0
    """Cylinders and spheres: 1/radius in 1/m; positive bulges toward the front
    (convex), negative curves in (concave), 0 is flat. The radius may not be
    smaller than half the bent extent of ``size``."""
    axis: Literal[AXES] = "vertical"  # type: ignore[valid-type]
    """Cylinders: ``vertical`` bends the mirror left-right, ``horizontal`` top-bottom."""
    mesh: Ref | None = None
    """Mesh mirrors: ``builtin:NAME`` or a model file, as entities take."""
    scale: Scale = (1.0, 1.0, 1.0)
    """Mesh mirrors: one number or [x, y, z]."""

    @model_validator(mode="after")
    def _shape(self) -> MirrorSpec:
        given = self.model_fields_set
        if "curvature" in given and self.shape not in CURVED_SHAPES:
            raise _custom("only a 'cylinder' or 'sphere' mirror has a curvature", at="curvature")
        if "axis" in given and self.shape != "cylinder":
            raise _custom("only a 'cylinder' mirror has an axis", at="axis")
        for key in ("mesh", "scale"):
            if key in given and self.shape != "mesh":
                raise _custom(f"only a 'mesh' mirror has a {key}", at=key)
        if self.shape == "mesh" and self.mesh is None:
            raise _custom("required for a 'mesh' mirror", at="mesh")
        if self.shape in CURVED_SHAPES:
            limit = curvature_limit(self.shape, self.axis, self.size)
            if abs(self.curvature) > limit * (1 + 1e-9):
                raise _custom(
                    f"radius {1 / abs(self.curvature):.4g} m is smaller than half the mirror "
                    f"({1 / limit:.4g} m): |curvature| at most {limit:.4g}",
                    at="curvature",
                )
        drawn = effective(self.shape, self.curvature)
        if self.reflection == "planar" and drawn != "flat":
            raise _custom(
                f"'planar' is for flat mirrors only (this one is a {drawn}); use 'dynamic'",
                at="reflection",
            )
        return self


def mirrors_gpu_bytes(mirrors: list[MirrorSpec]) -> int:
    """GPU memory the mirrors' pools take, as the GL backend allocates them
    (engine/gpu_memory.py: a pool at its largest mirror's size, mips, planar at
    PLANAR_BUDGET_SIZE); static mirrors sample the sky and need none."""
    return mirror_bytes((m.reflection, m.resolution) for m in mirrors)


def _limit(name: str, limit: int) -> Any:
    """A before-validator refusing long lists before any item is validated."""

    def check(value: Any) -> Any:
        if isinstance(value, list) and len(value) > limit:
            raise _custom(f"at most {limit} {name} allowed, got {len(value)}")
        return value

    return BeforeValidator(check)


def _format(value: Any) -> Any:
    if type(value) is not int or value != 1:
        raise _custom(
            f"unsupported format {_short(value)} (this engine reads format 1)",
        )
    return value


def _short(value: Any) -> str:
    """A value as JSON, cut to 40 characters, for messages."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _mib(n: int) -> str:
    return f"{n / 1024**2:.0f} MiB"


class Level(_Model):
    """A whole level file (format 1)."""

    format: Annotated[Literal[1], BeforeValidator(_format)]
    """Always 1."""
    name: Str = "Untitled"
    schema_ref: Str | None = Field(None, alias="$schema")
    """Lets editors point at the JSON Schema; ignored by the engine."""
    room: Room | None = None
    sky: Sky | None = None
    ambient: UnitFloat = 0.3
    lights: Annotated[list[Light], _limit("lights", MAX_LIGHTS)] = Field(default_factory=list)
    player: PlayerSpec = Field(default_factory=PlayerSpec)
    entities: Annotated[list[EntitySpec], _limit("entities", MAX_ENTITIES)] = Field(
        default_factory=list
    )
    mirrors: Annotated[list[MirrorSpec], _limit("mirrors", MAX_MIRRORS)] = Field(
        default_factory=list
    )
    capture_budget_ms: Annotated[
        float, Strict(), AllowInfNan(False), Field(ge=MIN_CAPTURE_BUDGET_MS, le=MAX_CAPTURE_BUDGET_MS)
    ] = DEFAULT_CAPTURE_BUDGET_MS
    """Capture work (estimated GPU milliseconds) each frame may spend on the
    cube faces of ``update: "budget"`` mirrors."""

    @model_validator(mode="after")
    def _cross_checks(self) -> Level:
        """Checks across keys; all found are reported together (see ``items``)."""
        items: list[tuple[str, str]] = []
        for i, m in enumerate(self.mirrors):
            if self.room is None and m.parallax in ("room", "depth"):
                items.append(
                    (
                        f"mirrors[{i}].parallax",
                        f"'{m.parallax}' needs a room, and this level has none",
                    )
                )
            elif m.parallax == "depth" and m.reflection not in DEPTH_KINDS:
                items.append(
                    (
                        f"mirrors[{i}].parallax",
                        f"'depth' needs a dynamic or recursive mirror (a {m.reflection} one "
                        "has no captured depths); use 'room'",
                    )
                )
        total = mirrors_gpu_bytes(self.mirrors)
        if total > CUBEMAP_BUDGET_BYTES:
            items.append(
                (
                    "mirrors",
                    f"the mirrors need {_mib(total)} of GPU memory, over the "
                    f"{_mib(CUBEMAP_BUDGET_BYTES)} budget (a pool is allocated at its largest "
                    "mirror's resolution: lower the resolutions or use fewer "
                    "dynamic/recursive/planar mirrors)",
                )
            )
        if items:
            text = "; ".join(f"{p}: {m}" for p, m in items)
            raise PydanticCustomError("funhouse_multi", text, {"items": items})
        return self
