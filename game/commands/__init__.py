"""Sub-commands of ``funhouse``; each module has ``register(subparsers)``."""
