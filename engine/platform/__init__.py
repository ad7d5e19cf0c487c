"""The platform layer: the game window (pyglet), its input and its HUD.

The only part of the engine that imports pyglet's window; everything below it
(systems, renderer, level code) runs the same headless, in tests and in the window.
"""
