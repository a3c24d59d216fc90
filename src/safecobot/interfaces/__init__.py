"""Interfaces between controllers and robots (the twin, the real iiwa) and sensor streams."""

from .robot import Robot

__all__ = ["Robot"]
