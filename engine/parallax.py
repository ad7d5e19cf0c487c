"""Parallax correction, in numpy: the same math as shaders/parallax.glsl.

A cube captured at ``capture`` is sampled along a direction that depends on
where the reflected ray ``p + t d`` leaves the (oriented) box: the ray goes
into the box's frame, the exit point is the nearest of the three far slab
planes, and it comes back out. Vectorised over rays; used to test the shader
and by tools.
"""

from __future__ import annotations

import numpy as np

EPS = 1e-8


def box_exit(p: np.ndarray, d: np.ndarray, center, half_size, rotation=None) -> np.ndarray:
    """Where rays from ``p`` (inside, or slightly outside) along ``d`` leave the box.

    Shapes: ``p``, ``d`` (..., 3); ``rotation`` is 3x3 with the box axes as
    columns (identity for an AABB). Zero direction components never produce
    NaN or Inf: they are nudged to a tiny value, whose slab is then far away.
    """
    rot = np.eye(3) if rotation is None else np.asarray(rotation, np.float64)
    center = np.asarray(center, np.float64)
    half = np.asarray(half_size, np.float64)
    lp = (np.asarray(p, np.float64) - center) @ rot  # into the box frame
    ld = np.asarray(d, np.float64) @ rot
    safe = np.where(np.abs(ld) > EPS, ld, EPS)
    t_far = np.maximum((half - lp) / safe, (-half - lp) / safe)
    t = np.maximum(t_far.min(axis=-1, keepdims=True), 0.0)
    return center + (lp + ld * t) @ rot.T


def corrected_direction(p, d, capture, center, half_size, rotation=None) -> np.ndarray:
    """The cube lookup direction for reflected rays ``p + t d`` (parallax-corrected)."""
    hit = box_exit(p, d, center, half_size, rotation)
    out = hit - np.asarray(capture, np.float64)
    degenerate = np.einsum("...i,...i->...", out, out) <= 1e-12
    return np.where(degenerate[..., None], np.asarray(d, np.float64), out)
