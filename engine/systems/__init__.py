"""ECS systems (esper processors), each small and testable without OpenGL."""
