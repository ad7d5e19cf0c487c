"""Funhouse, the game: the command line, the window's controls, the figures.

Built on :mod:`engine`; nothing in the engine imports this package.
"""
