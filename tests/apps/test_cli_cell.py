"""``safecobot cell check|run`` and the device options of ``safecobot run``: a valid cell is described in one
paragraph; every bad cell file, address or option is one line on stderr with exit code 2, and nothing starts."""

from __future__ import annotations

import subprocess
import sys

import pytest

from cli_errors import one_line_error
from safecobot.apps import _cli_values as v
from safecobot.cell import files

GOOD = """\
[cell]
name = "line"
duration = 3.0

[robot]
device = "twin"

[scanner]
device = "sim"

[imus]
device = "sim"

[task.path]
start = [0.55, -0.3, 0.4]
speed = 0.1
segments = [{ to = [0.55, 0.3, 0.4] }]

[twin.coworker]
start = [2.0, 0.0, 3.141592653589793]
script = [{ kind = "stand", duration = 10.0 }]
"""


def test_check_describes_a_packaged_cell(cli):
    r = cli("cell", "check", "assembly")
    assert r.code == 0 and r.err == "", r
    text = " ".join(r.out.split())
    assert text.startswith("assembly: a valid cell file.")
    for needle in ("iiwa14 with media_flange_electric, in the twin", "TiM571 simulated", "5 IMUs simulated",
                   "a path of 3 segments, 1.328 m", "avoidance on 2 of 3", "Controller: avoidance", "Runs 32.0 s",
                   "1 obstacle box", "7 script steps"):  # fmt: skip
        assert needle in text, text


def test_check_describes_a_file_and_its_devices(cli, tmp_path):
    path = tmp_path / "line.toml"
    path.write_text(GOOD)
    r = cli("cell", "check", path)
    assert (
        r.code == 0 and f"{path}: a valid cell file." in r.out and "a path of 1 segment, 0.600 m at 0.1 m/s" in r.output
    )
    r = cli("cell", "check", path, "--robot", "kst://10.0.0.2:30001", "--scanner", "tim://10.0.0.3",
            "--imus", "udp://0.0.0.0:5005")  # fmt: skip
    assert r.code == 0, r
    assert "KST server at 10.0.0.2:30001" in r.output and "at 10.0.0.3:2112" in r.output
    assert "streaming to 0.0.0.0:5005 (sensor ids chest 1," in r.output


CASES = {
    "unknown key": ('device = "twin"', 'device = "twin"\nspeed = 1', ("[robot].speed = 1", "unknown key")),
    "wrong type": ("duration = 3.0", 'duration = "3 s"', ('[cell].duration = "3 s"', "must be a number > 0 s")),
    "out of range": ("speed = 0.1", "speed = -0.1", ("[task.path].speed = -0.1", "must be a number > 0 m/s")),
    "missing device section": ('[imus]\ndevice = "sim"\n', "", ("[imus] is missing", "udp://BIND:PORT")),
    "missing key": ('[robot]\ndevice = "twin"', "[robot]", ("[robot].device is missing",)),
    "bad address": ('device = "twin"', 'device = "kst://10.0.0.2:99999"',
                    ('[robot].device = "kst://10.0.0.2:99999"', "has port '99999', not an integer in 1..65535")),
    "corrupt TOML": ("[task.path]", "[task.path", ("not valid TOML", "line 14, column 11")),
}  # fmt: skip


@pytest.mark.parametrize("action", ["check", "run"])
@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_cell_file_is_one_line_and_exit_code_2(cli, tmp_path, action, case):
    old, new, needles = CASES[case]
    assert old in GOOD
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(old, new, 1))
    out = tmp_path / "never"
    extra = ["--out", out] if action == "run" else []
    line = one_line_error(cli("cell", action, path, *extra), f"safecobot cell {action}: {path}: ", *needles)
    assert line.count(str(path)) == 1
    assert not out.exists()  # nothing started, nothing written


def test_a_missing_or_unreadable_cell(cli, tmp_path):
    one_line_error(cli("cell", "check", tmp_path / "none.toml"), "CELL", "no such file")
    one_line_error(cli("cell", "check", tmp_path), "CELL", "is a folder")
    one_line_error(cli("cell", "run", "no-such-cell"), "CELL", "packaged cell (assembly, avoid-approach, avoid-arm")
    one_line_error(cli("cell", "check", ""), "CELL", "empty name")
    one_line_error(cli("cell"), "ACTION")
    one_line_error(cli("cell", "run", "assembly", "--seed", "-1"), "--seed must be an integer")
    one_line_error(cli("cell", "run", "assembly", "--duration", "0"), "--duration must be a duration")


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["--robot", "kst://10.0.0.2:99999"], ("--robot kst://10.0.0.2:99999", "1..65535")),
        (["--robot", "twin:30001"], ("--robot twin:30001", '"twin" or an address kst://HOST:PORT')),
        (["--scanner", "kst://10.0.0.2"], ("--scanner kst://10.0.0.2", "not a kst:// address")),
        (["--imus", "udp://example.org:5005"], ("--imus udp://example.org:5005", "IP address of this machine")),
        (["--imus", "udp://[::1:5005"], ("--imus udp://[::1:5005", "malformed [IPv6] host")),
        (["--robot", "kst://10.0.0.2"], ("all on the twin or all on real devices", "real robot")),
    ],
    ids=["port", "not-an-address", "scheme", "bind-name", "ipv6", "mixed"],
)
@pytest.mark.parametrize("command", [["run", "assembly"], ["cell", "check", "assembly"], ["cell", "run", "avoid-arm"]])
def test_a_bad_device_option_is_one_line_and_exit_code_2(cli, tmp_path, command, argv, needles):
    out = tmp_path / "never"
    extra = ["--out", out] if "run" in command else []
    one_line_error(cli(*command, *argv, *extra), *needles)
    assert not out.exists()


def test_device_options_apply_to_the_cell_scenarios_only(cli):
    for name in ("idle-cell", "palletize", "newton-planar"):
        one_line_error(cli("run", name, "--robot", "kst://10.0.0.2"), "--robot does not apply to", "assembly")


def test_help_lists_the_cell_actions_and_packaged_cells(cli):
    r = cli("cell", "--help")
    assert r.code == 0 and "check" in r.out and "run" in r.out
    for name in files.packaged_names():
        assert name in r.out
    r = cli("cell", "run", "--help")
    for needle in ("--out DIR", "--seed N", "--duration S", "--robot ADDR", "kst://HOST:PORT", "tim://HOST:PORT",
                   "udp://BIND:PORT"):  # fmt: skip
        assert needle in r.output
    assert "--scanner ADDR" in cli("run", "--help").output


def test_the_packaged_cells_are_found_without_importing_the_runtime():
    assert v.packaged_cells() == files.packaged_names()
    code = (
        "import sys\n"
        "from safecobot.apps.cli import main\n"
        "codes = [main(['cell', '--help']), main(['cell', 'check', '--help']), main(['cell', 'run', 'nothing'])]\n"
        "heavy = ('numpy', 'numba', 'rich', 'mujoco', 'matplotlib')\n"
        "print(codes, sorted({m.split('.')[0] for m in sys.modules} & set(heavy)), 'safecobot.cell' in sys.modules)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[0, 0, 2] [] False"


@pytest.mark.slow
def test_cell_run_writes_the_report(cli, tmp_path):
    """``safecobot cell run FILE --duration 1.5``: the twin runs the file's cell; metrics and report are written."""
    import json

    path = tmp_path / "line.toml"
    path.write_text(
        GOOD.replace("[twin.coworker]", '[logging]\nout = "from-the-file"\nsnapshots = false\n\n[twin.coworker]')
    )
    r = cli("cell", "run", path, "--duration", "1.5", "--seed", "3")
    assert r.code == 0, r
    out = tmp_path / "from-the-file"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["simulated_s"] == pytest.approx(1.5, abs=2e-3) and not metrics["contact"]
    assert (out / "report.html").is_file() and (out / "cycles.npz").is_file()
    assert str((out / "metrics.json").resolve()) in r.out


def test_the_shield_option_is_checked_and_applies_to_the_cell_scenarios_only(cli):
    one_line_error(cli("run", "assembly", "--shield", "pfl2"), "--shield", "off", "ssm")
    one_line_error(cli("run", "idle-cell", "--shield", "ssm"), "--shield does not apply to 'idle-cell'")
    r = cli("cell", "check", "assembly", "--shield", "ssm")
    assert r.code == 0, r
