"""Cell files: the packaged cells are the scenarios' tasks exactly; every key is checked and every error
is one line naming the file, the key and the value; a dumped spec loads back equal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safecobot.cell import files

SCENARIO_MODULES = {
    "assembly": "safecobot.apps.scenarios.assembly",
    "avoid-arm": "safecobot.apps.scenarios.avoid_arm",
    "avoid-approach": "safecobot.apps.scenarios.avoid_approach",
    "newton-iiwa": "safecobot.apps.scenarios.newton_iiwa",
}


# ----------------------------------------------------------------------------------- the scenarios
def _reference(name: str, duration=None, human_speed=None):
    """The cell each scenario module built in Python before the cell files (frozen here as the oracle):
    the same numbers, the same expressions, the same options (duration, human_speed)."""
    from safecobot.cell import CellSpec, ControllerSpec, CoworkerSpec, TaskSpec, TwinSpec
    from safecobot.control import TaskPath
    from safecobot.sim import Box, CellLayout, LowerArm, Reach, Stand, Walk

    cal = 1.0
    if name == "assembly":
        a, b, c = (0.35, 0.40, 0.45), (0.50, 0.15, 0.18), (0.50, -0.15, 0.18)
        far, near, sticker = (2.4, -1.4), (1.05, -0.55), (0.68, -0.32, 1.12)
        speed = 0.8 if human_speed is None else float(human_speed)
        leave = max(cal + 0.2, 11.5 - math.dist(far, near) / speed)
        script = (Stand(leave), Walk((near,), speed=speed), Reach("right", sticker, 1.0), Stand(2.0),
                  LowerArm("right", 0.8), Walk((far,), speed=speed), Stand(60.0))  # fmt: skip
        path = TaskPath.from_points((a, b, c, a), speeds=(0.12, 0.04, 0.12), avoidance=(True, False, True))
        return CellSpec(
            name="assembly",
            title="Test 3: the door-card assembly cell",
            summary="Clip insertion on a car door card (avoidance off on the insertion segment, on elsewhere) while "
            f"the coworker walks up at {speed:g} m/s, places a sticker on the card corner and leaves (Alg. 3.4).",
            duration=32.0 if duration is None else duration,
            task=TaskSpec(path=path, calibration=cal),
            twin=TwinSpec(
                layout=CellLayout(obstacles=(Box((0.55, -0.05, 1.01), (0.18, 0.38, 0.01), "door_card"),)),
                coworker=CoworkerSpec(start=(*far, math.pi * 0.8), script=script),
            ),
        )
    if name == "avoid-approach":
        from safecobot import kinematics, robots

        far, near = (2.6, -1.5), (0.8, -0.3)
        speed = 0.8 if human_speed is None else float(human_speed)
        script = (Stand(cal + 0.2), Walk((near,), speed=speed), Stand(2.5), Walk((far,), speed=speed), Stand(30.0))
        home = kinematics.tcp_pose(robots.iiwa14("media_flange_electric"), robots.HOME)[:3, 3]
        walk = 2 * math.dist(far, near) / speed
        return CellSpec(
            name="avoid-approach",
            title="Test 2: a person walks up to the robot at its home pose",
            summary=f"The coworker walks at {speed:g} m/s up to the robot holding its home pose, stays 2.5 s and "
            "leaves; the robot gives way and returns home. Perception: laser scanner and five IMUs.",
            duration=(cal + 0.2 + walk + 2.5 + 3.0) if duration is None else duration,
            task=TaskSpec(hold_point=tuple(float(x) for x in home), calibration=cal),
            twin=TwinSpec(coworker=CoworkerSpec(start=(*far, math.pi * 0.8), script=script)),
        )
    reach = 1.0 if human_speed is None else max(0.3, 0.6 / float(human_speed))
    if name == "avoid-arm":
        line = ((0.55, -0.5, 0.40), (0.55, 0.55, 0.40))
        script = (Stand(cal + 0.2), Reach("left", (0.5, -0.05, 1.40), reach), Stand(30.0))
        return CellSpec(
            name="avoid-arm",
            title="Test 1: a forearm held across a straight-line path",
            summary="TCP along base y at 0.26 m/s (thesis test 1); the coworker holds the left forearm across the "
            "line. The controller sees the coworker through the laser scanner and five IMUs only.",
            duration=14.0 if duration is None else duration,
            task=TaskSpec(path=TaskPath.from_points(line, speed=0.26, avoidance=[True]), goal_pauses=False),
            twin=TwinSpec(coworker=CoworkerSpec(start=(1.0, 0.0, math.pi), script=script)),
        )
    assert name == "newton-iiwa"
    a, b = (0.55, -0.45, 0.35), (0.55, 0.45, 0.35)
    script = (Stand(cal + 0.2), Reach("left", (0.50, 0.22, 1.42), reach), Stand(4.0), LowerArm("left", reach),
              Stand(60.0))  # fmt: skip
    return CellSpec(
        name="newton-iiwa",
        title="Newton-method avoidance on the iiwa: a post beside the path and a forearm across it",
        summary="TCP along base y and back at 0.15 m/s; a fixed post (radius 4 cm) stands beside the line, "
        "where the forearm would hit it, and the coworker holds the left forearm across its far half for "
        "4 s, then lowers it. Controller: damped Newton step (3.37) on the potential field (3.36, 3.40, "
        "3.41) with the Hessian (3.38), the coworker seen through the laser scanner and five IMUs only.",
        duration=24.0 if duration is None else duration,
        task=TaskSpec(path=TaskPath.from_points((a, b, a), speed=0.15, avoidance=[True, True]), goal_pauses=False),
        controller=ControllerSpec("newton"),
        twin=TwinSpec(
            fixtures=np.array([[0.70, -0.15, 0.0, 0.70, -0.15, 0.45, 0.04]]),
            coworker=CoworkerSpec(start=(1.05, 0.22, math.pi), script=script),
        ),
    )


def _path_points(path):
    return [(s.start.tolist(), s.end.tolist(), s.speed, s.avoidance, s.name) for s in path.segments], path.speed


@pytest.mark.parametrize("name", list(SCENARIO_MODULES))
def test_each_packaged_cell_is_the_scenario_cell_field_by_field(name):
    spec, ref = files.packaged(name), _reference(name)
    for f in ("name", "title", "summary", "duration", "robot", "scanner", "imus", "controller", "logging"):
        assert getattr(spec, f) == getattr(ref, f), f
    for f in ("hold_point", "goal_pauses", "reach_tolerance", "calibration", "calibration_heading", "start"):
        assert getattr(spec.task, f) == getattr(ref.task, f), f
    assert (spec.task.path is None) == (ref.task.path is None)
    if ref.task.path is not None:
        assert _path_points(spec.task.path) == _path_points(ref.task.path)
    assert spec.twin.layout == ref.twin.layout
    assert spec.twin.coworker == ref.twin.coworker
    assert (spec.twin.fixtures is None) == (ref.twin.fixtures is None)
    if ref.twin.fixtures is not None:
        assert np.array_equal(spec.twin.fixtures, ref.twin.fixtures)
    assert spec == ref


OPTIONS = [(None, None), (5.0, None), (None, 1.3), (7.5, 0.4), (None, 2.0), (None, 0.05), (None, 0.8)]


@pytest.mark.parametrize("name", list(SCENARIO_MODULES))
@pytest.mark.parametrize("duration, human_speed", OPTIONS)
def test_the_scenario_options_keep_their_meaning(name, duration, human_speed):
    """``safecobot run NAME --duration S --human-speed V``: the packaged cell with the options applied
    is the cell the scenario built before (coworker timing, walking speeds, durations, summary)."""
    import importlib

    spec = importlib.import_module(SCENARIO_MODULES[name]).task(duration, human_speed)
    assert spec == _reference(name, duration, human_speed)
    assert spec.summary == _reference(name, duration, human_speed).summary


def test_the_package_ships_every_avoidance_scenario():
    assert set(files.packaged_names()) >= set(SCENARIO_MODULES)


@pytest.mark.parametrize("name", list(SCENARIO_MODULES))
def test_a_dumped_cell_loads_back_equal(name, tmp_path):
    spec = files.packaged(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(files.dump_cell(spec))
    again = files.load_cell_file(path)
    assert again == spec
    assert files.dump_cell(again) == files.dump_cell(spec)
    assert again.source == str(path)
    assert math.isfinite(again.duration)
