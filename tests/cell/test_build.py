"""open_cell: the spec's controller and task, clear errors for what cannot be built."""

import dataclasses

import numpy as np
import pytest

from safecobot.cell import ControllerSpec, RobotSpec
from safecobot.cell.build import make_controller, open_cell
from safecobot.cell.spec import robot_model
from safecobot.control import AvoidanceController
from safecobot.control.newton import NewtonAvoidanceController
from safecobot.errors import ConfigurationError

from .conftest import line_cell


def test_controllers_of_the_spec_with_their_parameters():
    spec = line_cell()
    model = robot_model(spec.robot)
    ctrl = make_controller(
        dataclasses.replace(spec, controller=ControllerSpec("avoidance", (("v_max", 0.2),))), model, 1e-3
    )
    assert isinstance(ctrl, AvoidanceController) and ctrl.config.v_max == 0.2
    newton = make_controller(dataclasses.replace(spec, controller=ControllerSpec("newton")), model, 1e-3)
    assert isinstance(newton, NewtonAvoidanceController)


@pytest.mark.parametrize(
    "controller,match",
    [
        (ControllerSpec("potential"), "must be 'avoidance' or 'newton'"),
        (ControllerSpec("avoidance", (("speed", 1.0),)), "unknown parameter 'speed'"),
        (ControllerSpec("newton", (("k_rep", 1.0), ("bogus", 2))), "unknown parameter 'bogus'"),
    ],
)
def test_bad_controllers_name_what_is_wrong(controller, match):
    spec = dataclasses.replace(line_cell(), controller=controller)
    with pytest.raises(ConfigurationError, match=match):
        make_controller(spec, robot_model(spec.robot), 1e-3)


def test_a_cell_is_all_twin_or_all_real():
    spec = dataclasses.replace(line_cell(), robot=RobotSpec(kind="kst", host="127.0.0.1", port=30001))
    with pytest.raises(ConfigurationError, match="all on the twin or all on real devices"):
        open_cell(spec)


def test_the_twin_cell_has_ground_truth_and_its_controller(cell_spec):
    with open_cell(cell_spec, seed=0, snapshots=3) as cell:
        assert cell.world is not None and cell.truth is not None
        assert isinstance(cell.loop.controller, AvoidanceController)
        cell.loop.run(1.0)
        assert len(cell.truth.cols["t"]) == 100 and len(cell.truth.states) == 1  # every 2.5 s / 3


def test_the_shield_of_each_mode_and_a_pfl_cell_that_runs():
    import tomllib

    from safecobot.cell import ShieldSpec, files
    from safecobot.cell.build import cell_metrics, make_shield
    from safecobot.cell.spec import SHIELD_MODES
    from safecobot.safety import SafetyShield
    from safecobot.safety.pfl_shield import PflShield
    from safecobot.safety.shield import MODES

    spec = line_cell(2.0)
    model = robot_model(spec.robot)
    assert SHIELD_MODES == ("off", "ssm", "pfl")
    assert make_shield(spec, model, 0.01) is None
    ssm = make_shield(dataclasses.replace(spec, shield=ShieldSpec("ssm")), model, 0.01)
    assert type(ssm) is SafetyShield
    spec = dataclasses.replace(spec, shield=ShieldSpec("pfl", (("arm_speed", 1.8),)))
    pfl = make_shield(spec, model, 0.01)
    assert files.parse_cell(tomllib.loads(files.dump_cell(spec)), "again").shield == spec.shield  # a cell file
    assert isinstance(pfl, PflShield) and pfl.config.occupancy.arm_speed == 1.8 and pfl.dt == 0.01
    with open_cell(spec, seed=6, snapshots=0) as cell:
        rec = cell.loop.run(spec.duration)
        assert isinstance(cell.loop.shield, PflShield)
        sm = rec.column("shield_mode")
        assert np.all(sm < len(MODES)) and np.any(sm >= 0)
        m = cell_metrics(cell)
    assert m["shield"] == "pfl" and 0.0 <= m["alpha_mean"] <= 1.0
