"""Level format v1: the models (:mod:`.schema`), loading, saving and the JSON Schema."""

from engine.level.loader import (
    LoadedLevel,
    check_assets,
    level_json_schema,
    load_level,
    parse_level,
    save_level,
)
from engine.level.schema import Level

__all__ = [
    "Level",
    "LoadedLevel",
    "check_assets",
    "level_json_schema",
    "load_level",
    "parse_level",
    "save_level",
]
