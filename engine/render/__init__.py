"""Render graph, frame description and the backend protocol (no GL here)."""
