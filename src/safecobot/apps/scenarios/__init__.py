"""Scenarios run by ``safecobot run NAME``: each writes metrics.json, report.html and figures.

Each scenario is a module here with ``run(out: Path, seed: int, duration: float | None, console) -> dict``.
"""

SCENARIOS = {
    "idle-cell": "safecobot.apps.scenarios.idle_cell",
    "human-pose": "safecobot.apps.scenarios.human_pose",
    "avoid-arm": "safecobot.apps.scenarios.avoid_arm",
    "avoid-approach": "safecobot.apps.scenarios.avoid_approach",
    "assembly": "safecobot.apps.scenarios.assembly",
    "newton-planar": "safecobot.apps.scenarios.newton_planar",
    "newton-iiwa": "safecobot.apps.scenarios.newton_iiwa",
    "handguide-line": "safecobot.apps.scenarios.handguide_line",
    "handguide-contact": "safecobot.apps.scenarios.handguide_contact",
    "palletize": "safecobot.apps.scenarios.palletize",
}
