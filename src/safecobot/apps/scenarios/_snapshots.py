"""Offscreen pictures of the twin for the reports, or none where no OpenGL context can be made."""

from __future__ import annotations

from rich.console import Console

from ...errors import SafecobotError


def renderer_or_none(mj, console: Console, **view):
    """A 480 x 360 :class:`~safecobot.sim.CellRenderer` of model ``mj`` with camera ``view`` (``lookat``,
    ``distance``, ``elevation``, ``azimuth``), or None (said on ``console``) when rendering is unavailable:
    the scenario then runs and reports without snapshots."""
    from ...sim import CellRenderer

    try:
        return CellRenderer(mj, 480, 360, **view)
    except (SafecobotError, TypeError) as exc:  # no OpenGL context here (the renderer says how to get one)
        console.print(f"[yellow]no offscreen rendering ({exc}); the report will have no snapshots[/yellow]")
        return None
