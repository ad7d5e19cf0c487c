"""Funhouse engine: ECS core, level loading, render graph and backends.

The engine never imports :mod:`game`; the game is built on top of it.
"""

__version__ = "0.1.0"
