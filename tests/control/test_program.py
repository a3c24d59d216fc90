"""The taught-program file format: round trip, readable JSON, and a clear error for every bad file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from safecobot import kinematics, robots
from safecobot.control.program import (
    FORMAT,
    VERSION,
    GripperStep,
    MoveStep,
    Program,
    load_program,
    program_from_dict,
    save_program,
)
from safecobot.errors import ProgramFileError, SafecobotError


def _program() -> Program:
    model = robots.iiwa14()
    q = robots.HOME
    T = kinematics.tcp_pose(model, q)
    return Program(
        (MoveStep.from_pose(T, q, "P1"), GripperStep(False), MoveStep.from_pose(T, q, "P2"), GripperStep(True, 3)),
        "iiwa14",
        7,
    )


def test_round_trip_is_exact(tmp_path):
    prog = _program()
    path = save_program(prog, tmp_path / "sub" / "p.json")
    assert load_program(path) == prog
    data = json.loads(path.read_text())
    assert data["format"] == FORMAT and data["version"] == VERSION
    assert data["steps"][0]["kind"] == "move" and len(data["steps"][0]["q"]) == 7
    assert data["steps"][1] == {"kind": "gripper", "open": False, "output": 0}
    assert "\n  " in path.read_text()  # indented: readable and diffable


def test_pose_survives_the_file(tmp_path):
    model = robots.iiwa14()
    q = robots.HOME + 0.1
    T = kinematics.tcp_pose(model, q)
    step = load_program(save_program(Program((MoveStep.from_pose(T, q),), "", 7), tmp_path / "p.json")).steps[0]
    np.testing.assert_allclose(step.pose(), T, atol=1e-12)
    np.testing.assert_allclose(step.q, q, atol=0)


def _bad(data: dict, where: str, tmp_path) -> ProgramFileError:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ProgramFileError) as exc:
        load_program(path)
    assert exc.value.where == where, str(exc.value)
    assert str(path) in str(exc.value)
    assert isinstance(exc.value, SafecobotError) and isinstance(exc.value, ValueError)
    return exc.value


@pytest.mark.parametrize(
    "mutate, where",
    [
        (lambda d: d.update(format="other"), "format"),
        (lambda d: d.update(version=2), "version"),
        (lambda d: d.update(robot={"name": "iiwa14", "n": 0}), "robot.n"),
        (lambda d: d.update(steps={}), "steps"),
        (lambda d: d["steps"][0].pop("q"), "steps[0].q"),
        (lambda d: d["steps"][0].update(position=[0.1, 0.2]), "steps[0].position"),
        (lambda d: d["steps"][0].update(position=[0.1, "a", 0.2]), "steps[0].position[1]"),
        (lambda d: d["steps"][0].update(quaternion_wxyz=[2.0, 0.0, 0.0, 0.0]), "steps[0].quaternion_wxyz"),
        (lambda d: d["steps"][0].update(q=[0.0] * 6), "steps[0].q"),
        (lambda d: d["steps"][1].update(open="yes"), "steps[1].open"),
        (lambda d: d["steps"][1].update(output=-1), "steps[1].output"),
        (lambda d: d["steps"][1].update(kind="weld"), "steps[1].kind"),
        (lambda d: d["steps"].append(3), "steps[4]"),
    ],
)
def test_bad_fields_are_named(mutate, where, tmp_path):
    data = _program().to_dict()
    mutate(data)
    _bad(data, where, tmp_path)


def test_nan_is_refused(tmp_path):
    path = tmp_path / "nan.json"
    data = _program().to_dict()
    text = json.dumps(data).replace(str(data["steps"][0]["position"][0]), "NaN", 1)
    path.write_text(text)
    with pytest.raises(ProgramFileError, match="finite"):
        load_program(path)


def test_not_json_and_missing_file(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    with pytest.raises(ProgramFileError, match="not valid JSON"):
        load_program(p)
    with pytest.raises(ProgramFileError, match="cannot read"):
        load_program(tmp_path / "missing.json")
    with pytest.raises(ProgramFileError, match="top level"):
        program_from_dict([1, 2])


def test_program_is_immutable_and_checked():
    prog = Program((), "iiwa14", 7)
    longer = prog.append(GripperStep(True))
    assert len(prog.steps) == 0 and len(longer.steps) == 1
    with pytest.raises(ProgramFileError):
        Program((MoveStep((0, 0, 0), (1, 0, 0, 0), (0.0,) * 6),), "", 7)
    with pytest.raises(ProgramFileError):
        Program(("move",), "", 7)
