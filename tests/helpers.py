"""Test helpers: build small worlds and levels in code."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from engine.app import Engine
from engine.level.loader import load_level


def write_level(tmp_path: Path, data: dict, name: str = "level.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps({"format": 1, **data}), encoding="utf-8")
    return path


def engine_for(tmp_path: Path, data: dict, backend, size=(160, 90)) -> Engine:
    engine = Engine(backend, size=size)
    engine.load(load_level(write_level(tmp_path, data)))
    return engine


def pixel(img: np.ndarray, x: float, y: float) -> np.ndarray:
    """RGB at fractional image coordinates (0,0 top-left), as floats in [0,1]."""
    h, w = img.shape[:2]
    return img[min(int(y * h), h - 1), min(int(x * w), w - 1), :3].astype(float) / 255.0


def frames_rgb(engine: Engine, count: int) -> list[np.ndarray]:
    """``count`` frames of ``engine``, each read back as (H, W, 3) int16 (to subtract)."""
    shots = []
    for _ in range(count):
        engine.world.activate()
        engine.step()
        shots.append(engine.backend.read_frame()[..., :3].astype(np.int16))
    return shots
