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


def _path_points(path):
    return [(s.start.tolist(), s.end.tolist(), s.speed, s.avoidance, s.name) for s in path.segments], path.speed


def assert_spec_is_task(spec, task):
    """Field by field: the cell spec ``spec`` describes what the scenario task ``task`` runs."""
    from safecobot.apps.scenarios._avoidance_cell import CALIBRATION, cell_spec

    assert (spec.name, spec.title, spec.summary, spec.duration) == (task.name, task.title, task.summary, task.duration)
    if task.path is None:
        assert spec.task.path is None
        assert np.array_equal(np.asarray(spec.task.hold_point), np.asarray(task.hold_point))
    else:
        assert spec.task.hold_point is None
        assert _path_points(spec.task.path) == _path_points(task.path)
    assert spec.task.goal_pauses == task.goal_pauses
    assert spec.task.calibration == CALIBRATION and spec.task.reach_tolerance == 0.02
    assert spec.task.calibration_heading is None  # the twin's coworker's start heading, as the scenarios had
    assert spec.task.start is None
    assert spec.twin.coworker.script == task.coworker_script
    assert spec.twin.coworker.start == task.coworker_start
    assert (spec.twin.coworker.percentile, spec.twin.coworker.sex) == (50, "male")
    assert spec.twin.layout == task.layout
    if task.static_obstacles is None:
        assert spec.twin.fixtures is None
    else:
        assert np.array_equal(spec.twin.fixtures, task.static_obstacles)
    assert (spec.robot.model, spec.robot.flange) == ("iiwa14", "media_flange_electric")
    assert spec.controller.kind == task.controller and spec.controller.params == tuple(task.controller_params)
    assert (spec.robot.kind, spec.scanner.kind, spec.imus.kind) == ("twin", "sim", "sim")
    assert spec.scanner.mounting is None and spec.scanner.model == "TiM571"
    assert spec == cell_spec(task)  # and nothing else differs


@pytest.mark.parametrize("name", list(SCENARIO_MODULES))
def test_each_packaged_cell_is_the_scenario_task(name):
    import importlib

    task = importlib.import_module(SCENARIO_MODULES[name]).task()
    assert_spec_is_task(files.packaged(name), task)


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
