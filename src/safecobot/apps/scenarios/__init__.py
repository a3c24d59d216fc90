"""Scenarios run by ``safecobot run NAME``: each writes metrics.json, report.html and figures.

Each scenario is a module here with ``run(out: Path, seed: int, duration: float | None, console) -> dict``
(some take more options, see :data:`OPTIONS`) and a one-line ``SUMMARY``.

The tables below are static on purpose: ``safecobot run --help`` lists the scenarios without
importing them (a scenario module imports Numba and MuJoCo, seconds of start-up). A test checks that
they match the modules.
"""

#: Scenario name -> module.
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
    "lunge": "safecobot.apps.scenarios.lunge",
    "crossing": "safecobot.apps.scenarios.crossing",
}

#: Scenario name -> what it runs, in one line (each module's ``SUMMARY``).
SUMMARIES = {
    "idle-cell": "the robot holds its pose while the coworker walks laps: twin speed, sensor rates, distance",
    "human-pose": "the coworker's pose from the laser scanner and five IMUs among furniture, against ground truth",
    "avoid-arm": "thesis test 1: the TCP's straight line bends around a forearm held across it",
    "avoid-approach": "thesis test 2: a person walks up to the robot at its home pose; the robot gives way",
    "assembly": "thesis test 3: door-card clip insertion while the coworker places a sticker (make demo)",
    "newton-planar": "damped Newton against gradient descent, 15-DoF planar arm among 10 circles (no twin)",
    "newton-iiwa": "Newton-method avoidance on the iiwa: a post beside the path and a forearm across it",
    "handguide-line": "precision hand-guiding: three 200 mm strokes against a joint-level baseline",
    "handguide-contact": "hand-guiding while the upper arm slides along a box (null-space contact navigation)",
    "palletize": "minimum-time palletising with the payload changing on the fly (re-planned per box)",
    "lunge": "the coworker works beside the cell, then lunges at the robot at 1.6 m/s walking, 2.0 m/s arm (seeded)",
    "crossing": "the coworker walks through the cell at 1.6 m/s across the robot's path, there and back",
}

#: Scenario name -> the options of ``safecobot run`` its ``run()`` takes besides ``out``, ``seed`` and ``console``.
OPTIONS = {
    "idle-cell": ("duration",),
    "human-pose": ("duration",),
    "avoid-arm": ("duration", "human_speed"),
    "avoid-approach": ("duration", "human_speed"),
    "assembly": ("duration", "human_speed"),
    "newton-planar": ("scene",),
    "newton-iiwa": ("duration", "human_speed"),
    "handguide-line": ("duration",),
    "handguide-contact": ("duration",),
    "palletize": ("duration",),
    "lunge": ("duration", "human_speed"),
    "crossing": ("duration", "human_speed"),
}

#: Scenario name -> its ``--scene`` variants (the module's ``SCENES``), the default first.
SCENES = {"newton-planar": ("cluttered-start", "open")}

#: Scenarios with a live view (``safecobot view NAME``): those that run the avoidance cell.
LIVE = ("avoid-arm", "avoid-approach", "assembly", "newton-iiwa", "lunge", "crossing")
