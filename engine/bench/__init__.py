"""The bench room (design/bench-room.md) and the ``funhouse bench`` runner."""
