"""The level format's JSON Schema, generated from the models.

``levels/level.schema.json`` is this schema, written by
``python -c "from engine.level.jsonschema import main; main()"`` (a test checks
it is up to date), so
editors validate and complete level files that say ``"$schema": "level.schema.json"``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from engine.level.schema import Level

SCHEMA_ID = "https://funhouse.invalid/schema/level-1.schema.json"
SCHEMA_FILE = "level.schema.json"


def level_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of level format 1, keys as files spell them."""
    generated = Level.model_json_schema(by_alias=True)
    generated.pop("title", None)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "Funhouse level (format 1)",
        **generated,
    }


def schema_text() -> str:
    """The schema as the shipped file stores it."""
    return json.dumps(level_json_schema(), indent=2) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write the schema file (default: the shipped ``levels/level.schema.json``)."""
    from engine.paths import levels_dir

    args = sys.argv[1:] if argv is None else argv
    target = Path(args[0]) if args else levels_dir() / SCHEMA_FILE
    target.write_text(schema_text(), encoding="utf-8")
    print(target)
    return 0
