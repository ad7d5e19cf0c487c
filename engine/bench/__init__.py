"""The bench room (docs/bench-room.md) and the ``funhouse bench`` runner."""
