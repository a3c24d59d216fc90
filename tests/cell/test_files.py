"""Cell files: the packaged cells are the scenarios' tasks exactly; every key is checked and every error
is one line naming the file, the key and the value; a dumped spec loads back equal."""

from __future__ import annotations

import math
import re
import tomllib

import numpy as np
import pytest

from safecobot.cell import ControllerSpec, files
from safecobot.errors import ConfigurationError, FileFormatError, ProgramFileError
from safecobot.sim import CellLayout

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


# ----------------------------------------------------------------------------------- errors
MINIMAL = """\
[cell]
name = "mini"
duration = 5.0

[robot]
device = "twin"

[scanner]
device = "sim"

[imus]
device = "sim"

[task.path]
start = [0.5, -0.2, 0.4]
segments = [{ to = [0.5, 0.2, 0.4], speed = 0.1 }, { to = [0.5, 0.2, 0.3] }]

[twin.coworker]
start = [1.2, 0.0, 3.141592653589793]
script = [{ kind = "stand", duration = 10.0 }]
"""


def _load(tmp_path, text: str, name: str = "cell.toml"):
    path = tmp_path / name
    path.write_text(text)
    return files.load_cell_file(path)


def _error(tmp_path, text: str, *needles: str, exc=ConfigurationError) -> str:
    with pytest.raises(exc) as info:
        _load(tmp_path, text)
    message = str(info.value)
    assert "\n" not in message, message
    assert message.startswith(str(tmp_path / "cell.toml") + ": "), message
    for n in needles:
        assert n in message, message
    return message


def test_the_minimal_cell_loads(tmp_path):
    spec = _load(tmp_path, MINIMAL)
    assert spec.name == "mini" and spec.duration == 5.0 and spec.simulated
    assert len(spec.task.path) == 2 and spec.task.path.speed_of(1) == 0.1  # the path's default speed
    assert spec.task.calibration_heading is None and spec.imus.mapping == ()
    assert spec.controller == ControllerSpec() and spec.twin.layout == CellLayout() and spec.twin.fixtures is None


def test_the_example_of_the_module_docstring(tmp_path):
    """The message format: FILE: [table].key = VALUE: what is allowed."""
    text = files.dump_cell(files.packaged("assembly"))
    last = "{ to = [0.35, 0.4, 0.45], speed = 0.12, avoidance = true }"
    assert text.count(last) == 1
    text = text.replace(last, "{ to = [0.35, 0.4, 0.45], speed = -0.1 }")
    path = tmp_path / "assembly.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError) as info:
        files.load_cell_file(path)
    assert str(info.value) == f"{path}: [task.path].segments[2].speed = -0.1: must be a number > 0 m/s"


@pytest.mark.parametrize(
    "old, new, needles",
    [
        (
            'device = "twin"',
            'device = "twin"\nmodle = "iiwa7"',
            ("[robot].modle", "unknown key", "device, model, flange"),
        ),
        ("[cell]", "[celll]\nx = 1\n[cell]", ("[celll]", "unknown table", "[robot]")),
        ("duration = 5.0", "duration = 5.0\nfrobnicate = true", ("[cell].frobnicate", "unknown key")),
        (
            'script = [{ kind = "stand", duration = 10.0 }]',
            'script = [{ kind = "stand", duration = 10.0, side = "left" }]',
            ("[twin.coworker].script[0].side", "unknown key for a stand step", "duration, yaw, turn_time"),
        ),
        ("[task.path]", "[task.path]\nstrat = [0, 0, 0]", ("[task.path].strat", "unknown key")),
        ("[imus]", '[controller]\nkind = "newton"\nk1 = 0.1\n\n[imus]', ("[controller].k1", "unknown key", "k_att")),
    ],
    ids=["robot", "table", "cell", "script-step", "path", "controller-kind"],
)
def test_an_unknown_key_is_named(tmp_path, old, new, needles):
    _error(tmp_path, MINIMAL.replace(old, new, 1), *needles)


@pytest.mark.parametrize(
    "old, new, needles",
    [
        ("duration = 5.0", 'duration = "5"', ('[cell].duration = "5"', "must be a number > 0 s, not a string")),
        ("duration = 5.0", "duration = true", ("[cell].duration = true", "not a boolean")),
        ('device = "twin"', "device = 1", ("[robot].device = 1", '"twin" or an address kst://HOST:PORT')),
        (
            "start = [0.5, -0.2, 0.4]",
            "start = [0.5, -0.2]",
            ("[task.path].start = [0.5, -0.2]", "3 numbers", "2 items"),
        ),
        ("start = [0.5, -0.2, 0.4]", 'start = [0.5, "a", 0.4]', ('[task.path].start[1] = "a"', "a finite number")),
        ('[robot]\ndevice = "twin"\n', "", ("[robot] = 3", "must be a table")),
        (
            'script = [{ kind = "stand", duration = 10.0 }]',
            "script = 3",
            ("[twin.coworker].script = 3", "array of tables"),
        ),
        (
            'script = [{ kind = "stand", duration = 10.0 }]',
            'script = [{ kind = "jump" }]',
            ('[twin.coworker].script[0].kind = "jump"', '"walk", "stand"'),
        ),
        ("speed = 0.1 }", "speed = 0.1, avoidance = 1 }", ("[task.path].segments[0].avoidance = 1", "true or false")),
    ],
    ids=["string", "bool", "device", "vector-length", "vector-item", "table", "array", "kind", "flag"],
)
def test_a_wrong_type_is_named(tmp_path, old, new, needles):
    text = MINIMAL.replace(old, new, 1)
    _error(tmp_path, "robot = 3\n" + text if "[robot] = 3" in needles else text, *needles)


STAND = 'script = [{ kind = "stand", duration = 10.0 }]'
IDS = "mapping = { chest = 1, upper_arm_left = 1, forearm_left = 3, upper_arm_right = 4, forearm_right = 5 }"
OUT_OF_REACH = '{ kind = "reach", side = "left", target = [3.0, 0.0, 1.4], duration = 1.0 }'
THIN_BOX = "obstacles = [{ pos = [1, 0, 1], half = [0.1, 0, 0.1] }]"
NEGATIVE_CAPSULE = "fixtures = [{ start = [0, 0, 0], end = [0, 0, 1], radius = -0.1 }]"
TIM = '[scanner]\ndevice = "sim"'
OUT_OF_RANGE = {
    "duration-0": ("duration = 5.0", "duration = 0", ("[cell].duration = 0", "> 0 s")),
    "duration-inf": ("duration = 5.0", "duration = inf", ("[cell].duration = inf", "(finite)")),
    "speed-0": ("speed = 0.1 }", "speed = 0.0 }", ("[task.path].segments[0].speed = 0.0", "> 0 m/s")),
    "model": ('device = "twin"', 'device = "twin"\nmodel = "iiwa99"', ('[robot].model = "iiwa99"', '"iiwa7"')),
    "flange": ('device = "twin"', 'device = "twin"\nflange = "gold"', ('[robot].flange = "gold"', "media_flange")),
    "tim-model": (TIM, TIM + '\nmodel = "TiM9"', ('[scanner].model = "TiM9"', "TiM571")),
    "stale": (TIM, TIM + "\nstale_after = -1", ("[scanner].stale_after = -1",)),
    "k2": ("[imus]", "[controller]\nk2 = 1.5\n\n[imus]", ("[controller].k2 = 1.5", "AvoidanceConfig.k2 must lie in")),
    "l1-l2": ("[imus]", "[controller]\nl1 = 0.6\n\n[imus]", ("[controller].l1 = 0.6", "l1 < l2")),
    "dt": ("[imus]", "[controller]\ndt = 0.002\n\n[imus]", ("[controller].dt = 0.002", "the loop's cycle")),
    "controller": ("[imus]", '[controller]\nkind = "mpc"\n\n[imus]', ('[controller].kind = "mpc"', '"newton"')),
    "imu-ids": ('[imus]\ndevice = "sim"', f'[imus]\ndevice = "sim"\n{IDS}', ("upper_arm_left = 1", "worn on chest")),
    "imu-missing": (
        '[imus]\ndevice = "sim"',
        '[imus]\ndevice = "sim"\nmapping = { chest = 1 }',
        ("[imus.mapping].upper_arm_left is missing",),
    ),
    "no-length": ("{ to = [0.5, 0.2, 0.3] }", "{ to = [0.5, 0.2, 0.4] }", ("segments[1].to", "has no length")),
    "unreachable": (
        STAND,
        f'script = [{{ kind = "stand", duration = 1.0 }}, {OUT_OF_REACH}]',
        ("[twin.coworker].script[1] = ", "from the shoulder"),
    ),
    "walk-nowhere": (
        STAND,
        'script = [{ kind = "walk", waypoints = [[1.2, 0.0]] }]',
        ("[twin.coworker].script[0]", "zero length"),
    ),
    "table": ("[twin.coworker]", "[twin.layout]\ntable_height = -1.0\n\n[twin.coworker]", ("table_height = -1.0",)),
    "box": ("[twin.coworker]", f"[twin.layout]\n{THIN_BOX}\n\n[twin.coworker]", ("obstacles[0].half", "> 0 m")),
    "fixture": (
        "[twin.coworker]",
        f"[twin]\n{NEGATIVE_CAPSULE}\n\n[twin.coworker]",
        ("[twin].fixtures[0].radius = -0.1", "> 0 m"),
    ),
}


@pytest.mark.parametrize("case", list(OUT_OF_RANGE))
def test_an_out_of_range_value_is_named(tmp_path, case):
    old, new, needles = OUT_OF_RANGE[case]
    assert old in MINIMAL
    _error(tmp_path, MINIMAL.replace(old, new, 1), *needles)


@pytest.mark.parametrize(
    "old, new, needles",
    [
        ('name = "mini"\n', "", ("[cell].name is missing",)),
        ('[cell]\nname = "mini"\nduration = 5.0\n', "", ("[cell] is missing",)),
        ('[robot]\ndevice = "twin"\n', "", ("[robot] is missing", '"twin" or "kst://HOST:PORT"')),
        ('[scanner]\ndevice = "sim"\n', "", ("[scanner] is missing",)),
        ('[imus]\ndevice = "sim"\n', "", ("[imus] is missing", "udp://BIND:PORT")),
        ('[imus]\ndevice = "sim"\n', "[imus]\n", ("[imus].device is missing",)),
        ("start = [0.5, -0.2, 0.4]\n", "", ("[task.path].start is missing",)),
        ("[task.path]", "[task]\nhold = [0.5, 0.0, 0.5]\n[task.path]", ("exactly one of path", "path and hold")),
        (
            '[twin.coworker]\nstart = [1.2, 0.0, 3.141592653589793]\nscript = [{ kind = "stand", duration = 10.0 }]\n',
            "",
            ("[twin.coworker] is missing",),
        ),
    ],
    ids=["name", "cell", "robot", "scanner", "imus", "device", "path-start", "two-tasks", "coworker"],
)
def test_a_missing_table_key_or_device_is_named(tmp_path, old, new, needles):
    assert old in MINIMAL
    _error(tmp_path, MINIMAL.replace(old, new, 1), *needles)


def _with_task(task: str) -> str:
    """:data:`MINIMAL` with ``task`` (TOML text) in place of its path."""
    return MINIMAL.split("[task.path]")[0] + task + "[twin.coworker]" + MINIMAL.split("[twin.coworker]")[1]


def test_no_task_is_refused(tmp_path):
    _error(tmp_path, _with_task(""), "[task] is missing")


@pytest.mark.parametrize(
    "device, needles",
    [
        ('"kst://"', ("has no host",)),
        ('"kst://10.0.0.1:0"', ("has port '0', not an integer in 1..65535",)),
        ('"kst://10.0.0.1:http"', ("has port 'http'",)),
        ('"kst://[::1"', ("malformed [IPv6] host",)),
        ('"kst://bad host:30001"', ("malformed host 'bad host'",)),
        ('"tim://10.0.0.1:2112"', ("not a tim:// address",)),
        ('"iiwa"', ('"twin" or an address kst://HOST:PORT',)),
    ],
)
def test_a_bad_robot_address_is_named(tmp_path, device, needles):
    text = MINIMAL.replace('device = "twin"', f"device = {device}")
    _error(tmp_path, text, f"[robot].device = {device}", *needles)


def test_bad_scanner_and_imu_addresses(tmp_path):
    _error(tmp_path, MINIMAL.replace('[imus]\ndevice = "sim"', '[imus]\ndevice = "udp://example.org:5005"'),
           '[imus].device = "udp://example.org:5005"', "IP address of this machine")  # fmt: skip
    _error(tmp_path, MINIMAL.replace('[scanner]\ndevice = "sim"', '[scanner]\ndevice = "twin"'),
           '[scanner].device = "twin"', '"sim" or an address tim://HOST:PORT')  # fmt: skip


REAL = {"robot": "kst://127.0.0.1:30001", "scanner": "tim://127.0.0.1:2112", "imus": "udp://127.0.0.1:5005"}


def test_devices_all_on_the_twin_or_all_real(tmp_path):
    text = MINIMAL.replace('device = "twin"', f'device = "{REAL["robot"]}"')
    _error(tmp_path, text, "all on the twin or all on real devices", "real robot")
    real = text.replace('[scanner]\ndevice = "sim"', f'[scanner]\ndevice = "{REAL["scanner"]}"')
    real = real.replace('[imus]\ndevice = "sim"', f'[imus]\ndevice = "{REAL["imus"]}"')
    _error(tmp_path, real, "[scanner].mounting is missing", "robot base frame")
    mounted = real.replace(
        f'device = "{REAL["scanner"]}"',
        f'device = "{REAL["scanner"]}"\nmounting = {{ x = 0.6, y = 0.6, z = -0.7, yaw = 0.8 }}',
    )
    spec = _load(tmp_path, mounted)
    assert (spec.robot.kind, spec.robot.host, spec.robot.port) == ("kst", "127.0.0.1", 30001)
    assert (spec.scanner.kind, spec.scanner.mounting) == ("tim", (0.6, 0.6, -0.7, 0.8))
    assert (spec.imus.kind, spec.imus.bind, spec.imus.port) == ("udp", "127.0.0.1", 5005)
    assert not spec.simulated
    assert files.load_cell_file(_write(tmp_path, files.dump_cell(spec))) == spec


def _write(tmp_path, text, name="again.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_scenario_on_real_devices_keeps_the_twins_scanner_pose():
    """``run assembly --robot ... --scanner ... --imus ...``: the scanner is where 'serve cell' has it."""
    from safecobot.cell.twin import scanner_config, scanner_in_base

    spec = files.packaged("assembly")
    real = files.with_devices(spec, **REAL)
    x, y, yaw = scanner_in_base(spec, scanner_config(spec))
    assert real.scanner.mounting[0] == pytest.approx(x, abs=1e-12) and real.scanner.mounting[1] == pytest.approx(y)
    assert real.scanner.mounting[3] == pytest.approx(yaw) and real.scanner.mounting[2] == pytest.approx(0.3 - 1.0)
    assert real.task == spec.task and real.twin == spec.twin and real.robot.model == spec.robot.model
    with pytest.raises(ConfigurationError, match="all on the twin or all on real devices"):
        files.with_devices(spec, robot=REAL["robot"])
    with pytest.raises(ConfigurationError, match=re.escape('imus device "kst://1.2.3.4": must be "sim" or an address')):
        files.with_devices(spec, imus="kst://1.2.3.4")
    assert files.with_devices(real, robot="twin", scanner="sim", imus="sim").simulated


# ----------------------------------------------------------------------------------- files
def test_a_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        files.load_cell_file(tmp_path / "nothing.toml")


@pytest.mark.parametrize(
    "raw, where",
    [
        (b'[cell]\nname = "x\n', "line 2, column 10"),
        (b"[cell\n", "line 1"),
        (b"[cell]\nname = 'a'\nname = 'b'\n", "line 3"),
        (b"\xff\xfe[cell]", "byte 0"),
    ],
    ids=["string", "header", "twice", "not-utf8"],
)
def test_a_corrupt_file_is_a_file_format_error(tmp_path, raw, where):
    path = tmp_path / "bad.toml"
    path.write_bytes(raw)
    with pytest.raises(FileFormatError) as info:
        files.load_cell_file(path)
    assert info.value.path == str(path) and where in info.value.where, (info.value.where, str(info.value))
    assert str(info.value).startswith(f"{path}: not ") and "\n" not in str(info.value)


def test_an_unknown_packaged_cell():
    with pytest.raises(ConfigurationError, match="no packaged cell 'idle'; the package ships assembly, "):
        files.packaged("idle")


# ----------------------------------------------------------------------------------- task forms
def test_hold_home_is_the_tcp_at_the_home_pose(tmp_path):
    from safecobot import kinematics, robots

    text = _with_task('[task]\nhold = "home"\n\n')
    spec = _load(tmp_path, text)
    home = kinematics.tcp_pose(robots.iiwa14("media_flange_electric"), robots.HOME)[:3, 3]
    assert spec.task.path is None and spec.task.hold_point == tuple(home.tolist())
    seven = _load(tmp_path, text.replace('device = "twin"', 'device = "twin"\nmodel = "iiwa7"\nflange = "none"'))
    assert seven.task.hold_point == tuple(kinematics.tcp_pose(robots.iiwa7("none"), robots.HOME)[:3, 3].tolist())


def test_a_taught_program_becomes_the_path(tmp_path):
    """The HMI's program file (control.program): its move steps in order, gripper steps skipped."""
    from safecobot.control.program import GripperStep, MoveStep, Program, save_program

    q = (0.0, 0.35, 0.0, -1.22, 0.0, 0.96, 0.0)
    quat = (0.0, 0.0, 1.0, 0.0)
    steps = [
        MoveStep((0.5, -0.2, 0.4), quat, q, "P1"),
        GripperStep(False),
        MoveStep((0.5, 0.2, 0.4), quat, q, "P2"),
        MoveStep((0.5, 0.2, 0.4), (0.0, 1.0, 0.0, 0.0), q, "P2 turned"),  # same place, turned: one point
        MoveStep((0.4, 0.2, 0.3), quat, q),
    ]
    save_program(Program(tuple(steps), "iiwa14", 7), tmp_path / "teach" / "pick.json")
    task = '[task]\nprogram = "teach/pick.json"\nprogram_speed = 0.08\nprogram_avoidance = false\n\n'
    text = _with_task(task)
    spec = _load(tmp_path, text)
    path = spec.task.path
    pts = [s.start.tolist() for s in path.segments] + [path.end.tolist()]
    assert pts == [[0.5, -0.2, 0.4], [0.5, 0.2, 0.4], [0.4, 0.2, 0.3]]
    assert path.speed == 0.08 and all(s.speed is None and not s.avoidance for s in path.segments)
    assert spec.task.program == str((tmp_path / "teach" / "pick.json").resolve())
    assert files.load_cell_file(_write(tmp_path, files.dump_cell(spec))) == spec
    assert "from the taught program" in files.describe_cell(spec)
    _error(
        tmp_path, text.replace("teach/pick.json", "teach/none.json"), '[task].program = "teach/none.json"', "no such"
    )
    _error(tmp_path, text.replace('device = "twin"', 'device = "twin"\nmodel = "iiwa7"'), "taught on 'iiwa14'")
    (tmp_path / "teach" / "broken.json").write_text("{ not json")
    with pytest.raises(ProgramFileError, match="not valid JSON"):
        _load(tmp_path, text.replace("pick.json", "broken.json"))
    _error(tmp_path, text.replace("program_speed = 0.08\n", "program_speed = 0.08\nspeed = 1\n"), "[task].speed")
    _error(tmp_path, MINIMAL.replace("[task.path]", "[task]\nprogram_speed = 0.1\n[task.path]"),
           "[task].program_speed", "program = FILE.json only")  # fmt: skip


# ----------------------------------------------------------------------------------- round trip
def test_every_key_round_trips(tmp_path):
    """A cell with every table and most keys set away from their defaults dumps and loads back equal."""
    text = """\
[cell]
name = "every.key"
title = "Every key"
summary = "All \\"tables\\", unicode µ and a tab\\t."
duration = 12.5

[robot]
device = "kst://[fe80::2]:30002"
model = "iiwa7"
flange = "media_flange_touch_pneumatic"

[scanner]
device = "tim://10.0.0.3"
model = "TiM551"
stale_after = 0.3
mounting = { x = 0.7, y = -0.6, z = -0.72, yaw = -2.0 }

[imus]
device = "udp://0.0.0.0:6000"
stale_after = 0.08
mapping = { chest = 11, upper_arm_left = 12, forearm_left = 13, upper_arm_right = 14, forearm_right = 15 }

[task]
start = [0.4, 0.0, 0.5]
goal_pauses = false
reach_tolerance = 0.01
calibration = 2.0
calibration_heading = -1.5

[task.path]
start = [0.5, -0.2, 0.4]
speed = 0.05
segments = [{ to = [0.5, 0.2, 0.4], name = "across" }, { to = [0.5, 0.2, 0.3], speed = 0.02, avoidance = false }]

[controller]
kind = "newton"
k_att = 2.0
rho1 = 0.25

[twin]
fixtures = [{ start = [0.7, -0.15, 0.0], end = [0.7, -0.15, 0.45], radius = 0.04 }]

[twin.layout]
table_height = 0.9
base_pos = [0.1, 0.0, 0.9]
servo_ki = 100.0
servo_velocity_feedforward = true
obstacles = [
  { pos = [0.55, -0.05, 0.91], half = [0.18, 0.38, 0.01], name = "card" },
  { pos = [1, 1, 0.5], half = [0.1, 0.1, 0.5] },
]

[twin.coworker]
start = [1.6, 0.3, 3.0]
percentile = 95
sex = "female"
script = [
  { kind = "stand", duration = 1.0, yaw = 2.5, turn_time = 0.2 },
  { kind = "walk", waypoints = [[1.2, 0.5], [1.1, 0.2]], speed = 0.9, step_length = 0.5, turn_time = 0.4 },
  { kind = "hold_forearm_out", side = "right", duration = 2.0, azimuth = 0.3, move_time = 0.4 },
  { kind = "lower_arm", side = "right", duration = 1.0 },
  { kind = "reach", side = "left", target = [1.1, -0.3, 1.2], duration = 1.5, move_time = 0.7 },
]

[logging]
out = "runs/every"
snapshots = false
"""
    spec = _load(tmp_path, text)
    assert spec.robot.host == "fe80::2" and spec.scanner.port == 2112 and dict(spec.imus.mapping)["chest"] == 11
    assert spec.task.path.segments[0].name == "across" and spec.controller.params == (("k_att", 2.0), ("rho1", 0.25))
    assert spec.logging.out == (tmp_path / "runs" / "every").resolve()
    dumped = files.dump_cell(spec)
    again = files.load_cell_file(_write(tmp_path, dumped, "elsewhere.toml"))
    assert again == spec and files.dump_cell(again) == dumped
    assert again != files.packaged("assembly")


def test_the_shield_table_reads_checks_and_round_trips(tmp_path):
    from safecobot.cell import ShieldSpec

    assert _load(tmp_path, MINIMAL).shield == ShieldSpec()  # no [shield]: off
    spec = _load(tmp_path, MINIMAL + '\n[shield]\nmode = "ssm"\narm_speed = 2.5\n')
    assert spec.shield == ShieldSpec("ssm", (("arm_speed", 2.5),))
    assert files.parse_cell(tomllib.loads(files.dump_cell(spec)), "again") == spec
    _error(tmp_path, MINIMAL + '\n[shield]\nmode = "pfl2"\n', '[shield].mode = "pfl2"', "off", "ssm")
    _error(tmp_path, MINIMAL + "\n[shield]\narm_speed = -1.0\n", "[shield].arm_speed = -1.0")
    _error(tmp_path, MINIMAL + "\n[shield]\nhorizon = 1.0\n", "horizon")
