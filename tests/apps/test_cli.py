"""The ``safecobot`` command line: every option of every command refuses bad values in one line with exit
code 2; the help lists scenarios, suites and targets with units; start-up imports nothing heavy; the
static tables match the modules; library errors become one line at the boundary, bugs do not."""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from cli_errors import one_line_error
from safecobot.apps import cli as C
from safecobot.apps.bench import SUITES
from safecobot.apps.bench import SUMMARIES as SUITE_SUMMARIES
from safecobot.apps.scenarios import LIVE, OPTIONS, SCENARIOS, SCENES, SUMMARIES
from safecobot.errors import ConfigurationError, FileFormatError, InputValueError, ModelError

# ----------------------------------------------------------------------------------- bad values
SEEDS = ["-1", "abc", "1.5", str(2**32)]
DURATIONS = ["0", "-1", "abc", "nan", "inf"]
PORTS = ["-1", "65536", "abc", "80.5"]
HOSTS = ["", "not a host", "example.org", "1.2.3.256"]


def _cases():
    """(argv, the option the message must name)."""
    cases = []
    for s in SEEDS:
        cases += [(["run", "idle-cell", "--seed", s], "--seed"), (["serve", "tim", "--seed", s], "--seed")]
        cases += [(["view", "avoid-arm", "--seed", s], "--seed")]
    for d in DURATIONS:
        cases += [
            (["run", "idle-cell", "--duration", d], "--duration"),
            (["serve", "tim", "--duration", d], "--duration"),
            (["serve", "kst", "--duration", d], "--duration"),
            (["view", "avoid-arm", "--duration", d], "--duration"),
            (["view", "teach", "--serve-for", d], "--serve-for"),
        ]
    for v in ["0", "0.01", "2.5", "-1", "abc", "nan"]:
        cases.append((["run", "avoid-arm", "--human-speed", v], "--human-speed"))
    for v in ["-0.5", "101", "abc", "inf"]:
        cases.append((["view", "avoid-arm", "--speed", v], "--speed"))
    for v in ["0", "-1", "601", "abc"]:
        cases.append((["view", "teach", "--kst", "127.0.0.1", "--kst-timeout", v], "--kst-timeout"))
    for p in PORTS:
        for cmd in (["serve", "tim"], ["serve", "kst"], ["view", "teach"]):
            cases.append(([*cmd, "--port", p], "--port"))
    for h in HOSTS:
        for cmd in (["serve", "tim"], ["serve", "kst"], ["view", "teach"]):
            cases.append(([*cmd, "--host", h], "--host"))
    cases += [
        (["run", "no-such-scenario"], "SCENARIO"),
        (["run", "newton-planar", "--scene", "crowded"], "--scene"),
        (["bench", "no-such-suite"], "SUITE"),
        (["serve", "tim", "--beams", "100"], "--beams"),
        (["serve", "tim", "--beams", "abc"], "--beams"),
        (["serve", "kst", "--robot", "iiwa99"], "--robot"),
        (["serve", "kst", "--flange", "gold"], "--flange"),
        (["serve", "kst", "--impedance-stop", "sometimes"], "--impedance-stop"),
        (["view", "teach", "--robot", "ur5"], "--robot"),
        (["view", "teach", "--kst", ""], "--kst"),
        (["view", "teach", "--kst", "127.0.0.1:port"], "--kst"),
        (["view", "teach", "--kst", "127.0.0.1:70000"], "--kst"),
        (["view", "teach", "--kst", "[::1"], "--kst"),
        (["view", "no-such-file.npz"], "TARGET"),
        (["serve", "radar"], "DEVICE"),
        (["launch"], "COMMAND"),
        (["run", "idle-cell", "--frobnicate"], "--frobnicate"),
    ]
    return cases


@pytest.mark.parametrize("argv, option", _cases(), ids=lambda x: " ".join(x) if isinstance(x, list) else x)
def test_bad_values_are_one_line_and_exit_code_2(cli, argv, option):
    r = cli(*argv)
    assert r.code == 2, r
    assert r.out == ""
    line = r.err.strip()
    assert "\n" not in line and option in line and "Traceback" not in line, line
    assert line.startswith("safecobot")


def test_options_that_do_not_apply_are_refused(cli):
    one_line_error(cli("run", "idle-cell", "--human-speed", "1"), "--human-speed", "does not apply to 'idle-cell'")
    one_line_error(cli("run", "avoid-arm", "--scene", "open"), "--scene", "does not apply")
    one_line_error(cli("run", "newton-planar", "--duration", "3"), "--duration", "does not apply")
    one_line_error(cli("view", "teach", "--seed", "3"), "--seed", "live scenarios only")
    one_line_error(cli("view", "teach", "--speed", "2"), "--speed", "live scenarios only")
    one_line_error(cli("view", "teach", "--duration", "2"), "--duration", "live scenarios only")
    one_line_error(cli("view", "avoid-arm", "--program", "p.json"), "--program", "teach mode only")
    one_line_error(cli("view", "avoid-arm", "--fast"), "--fast")
    one_line_error(cli("view", "avoid-arm", "--kst", "127.0.0.1"), "--kst applies to teach mode only")
    one_line_error(cli("view", "teach", "--kst", "127.0.0.1", "--fast"), "--fast", "real robot")
    one_line_error(cli("view", "teach", "--kst-timeout", "5"), "--kst-timeout", "--kst only")


def test_files_and_folders(cli, tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for cmd in (["run", "idle-cell"], ["bench", "control"], ["demo"], ["view", "teach"]):
        one_line_error(cli(*cmd, "--out", a_file), "--out", "is a file")
        one_line_error(cli(*cmd, "--out", a_file / "sub"), "--out", "is a file")
    one_line_error(cli("view", "teach", "--program", tmp_path), "--program", "is a folder")
    one_line_error(cli("view", "teach", "--program", a_file / "p.json"), "--program", "is a file")
    one_line_error(cli("view", tmp_path), "TARGET", "is a folder")
    one_line_error(cli("view", tmp_path / "missing.npz"), "TARGET", "no such file")


def test_record_is_refused_with_quick_and_outside_the_repository(cli, tmp_path, monkeypatch):
    one_line_error(cli("bench", "control", "--quick", "--record"), "--record", "smoke figures never go into the record")
    monkeypatch.chdir(tmp_path)  # no docs/benchmarks.md here
    one_line_error(cli("bench", "control", "--record"), "--record", "repository")


def _busy_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    return s


@pytest.mark.sockets
@pytest.mark.parametrize("cmd", [["serve", "tim"], ["serve", "kst"], ["view", "teach"]])
def test_a_port_in_use_is_refused_before_anything_starts(cli, cmd):
    with _busy_port() as s:
        port = s.getsockname()[1]
        one_line_error(cli(*cmd, "--port", port), f"--port {port}", "in use", "--port 0")


@pytest.mark.sockets
def test_corrupt_and_unreadable_files_of_view(cli, tmp_path):
    rec = tmp_path / "corrupt.npz"
    rec.write_bytes(b"PK\x03\x04 this is not a zip archive" + bytes(range(256)))
    line = one_line_error(cli("view", rec, "--port", "0"), str(rec))
    assert "allow_pickle" not in line and "unsafe" not in line
    text = tmp_path / "text.npz"
    text.write_text("not a recording at all")
    line = one_line_error(cli("view", text, "--port", "0"), str(text))
    assert "allow_pickle" not in line
    program = tmp_path / "program.json"
    program.write_text("{ not json")
    one_line_error(cli("view", "teach", "--program", program, "--port", "0"), "not valid JSON")
    locked = tmp_path / "locked.npz"
    locked.write_bytes(b"")
    locked.chmod(0)
    try:
        if os.access(locked, os.R_OK):  # root reads anything: then it is the (empty) content that is refused
            one_line_error(cli("view", locked, "--port", "0"), str(locked))
        else:
            one_line_error(cli("view", locked, "--port", "0"), "TARGET", "permission denied")
    finally:
        locked.chmod(0o600)


# ----------------------------------------------------------------------------------- the boundary
def _raises(exc):
    def handler(args):
        raise exc

    return handler


@pytest.mark.parametrize(
    "exc",
    [
        ConfigurationError("--gain must be > 0"),
        FileFormatError("x.npz: bad\nsecond line", path="x.npz"),
        InputValueError("radius must be >= 0"),
        ModelError("mass must be > 0"),
        FileNotFoundError(2, "No such file or directory", "missing.json"),
        OSError(98, "Address already in use"),
    ],
    ids=lambda e: type(e).__name__,
)
def test_library_errors_become_one_line_and_exit_code_2(capsys, exc):
    assert C.run_command("safecobot x", _raises(exc), None) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("safecobot x: ")
    if isinstance(exc, FileNotFoundError):
        assert err.strip() == "safecobot x: missing.json: No such file or directory"
    if isinstance(exc, FileFormatError):
        assert err.strip() == "safecobot x: x.npz: bad second line"


def test_bugs_keep_their_traceback():
    with pytest.raises(ZeroDivisionError):
        C.run_command("safecobot x", _raises(ZeroDivisionError("a bug")), None)
    with pytest.raises(KeyError):
        C.run_command("safecobot x", _raises(KeyError("a bug")), None)


def test_ctrl_c_is_exit_code_130(capsys):
    assert C.run_command("safecobot x", _raises(KeyboardInterrupt()), None) == 130
    assert "interrupted" in capsys.readouterr().err


def test_the_console_script_itself(tmp_path):
    """The real entry point: a bad seed answers at once, in one line, exit code 2, no traceback."""
    r = subprocess.run(
        [sys.executable, "-m", "safecobot.apps.cli", "run", "idle-cell", "--seed", "-1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == (
        "safecobot run: --seed must be an integer in 0..4294967295, got '-1' (see 'safecobot run --help')"
    )


def test_help_and_argument_errors_import_nothing_heavy():
    """--help and argument errors answer before numpy, Numba, rich, MuJoCo or viser are imported."""
    code = (
        "import sys\n"
        "from safecobot.apps.cli import main\n"
        "codes = [main(['--help']), main(['run', '--help']), main(['view', '--help']), "
        "main(['serve', 'kst', '--help']), main(['run', 'idle-cell', '--seed', '-1'])]\n"
        "heavy = ('numpy', 'numba', 'rich', 'mujoco', 'viser', 'matplotlib', 'typer', 'pydantic', 'scipy')\n"
        "print(codes, sorted({m.split('.')[0] for m in sys.modules} & set(heavy)))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[0, 0, 0, 0, 2] []"


# ----------------------------------------------------------------------------------- help
def test_help_lists_scenarios_suites_and_targets_with_units(cli):
    r = cli("run", "--help")
    assert r.code == 0
    for name, summary in SUMMARIES.items():
        assert f"{name}  " in r.out and summary in r.out
    for needle in ("--duration S", "[s]", "--human-speed M/S", "[m/s]", "--seed N", "0..4294967295"):
        assert needle in r.out
    r = cli("bench", "--help")
    for name, summary in SUITE_SUMMARIES.items():
        assert name in r.out and summary in r.out
    assert "--record" in r.out and "docs/benchmarks.md" in r.out and "out/bench" in r.out
    r = cli("view", "--help")
    for name in ("teach", "FILE.npz", *LIVE):
        assert name in r.out
    for needle in ("--kst-timeout S", "--serve-for S", "--speed X", "0 = any free port", "--port PORT"):
        assert needle in r.output
    r = cli("serve", "tim", "--help")
    assert "811" in r.out and "271" in r.out and "[default: 2112" in r.output
    r = cli("serve", "kst", "--help")
    assert "media_flange_electric" in r.out and "[default: 30001" in r.output
    top = cli("--help").out
    for command in ("run", "bench", "demo", "serve", "view"):
        assert f"    {command}" in top
    assert cli().code == 0 and "usage: safecobot" in cli().out  # no command: the help, not an error


# ----------------------------------------------------------------------------------- static tables
def _source(module: str) -> ast.Module:
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin is not None
    return ast.parse(Path(spec.origin).read_text())


def _functions(tree: ast.Module) -> dict[str, ast.FunctionDef]:
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}


def _constant(tree: ast.Module, name: str):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.target.id == name:
            return ast.literal_eval(node.value)
    return None


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_the_scenario_table_matches_the_module(name):
    """Checked on the source (ast), so that the check costs no import of Numba or MuJoCo."""
    tree = _source(SCENARIOS[name])
    assert _constant(tree, "SUMMARY") == SUMMARIES[name]
    run = _functions(tree)["run"]
    params = [a.arg for a in run.args.args + run.args.kwonlyargs]
    assert params[:2] == ["out", "seed"] and "console" in params
    for option in ("human_speed", "scene"):
        assert (option in params) == (option in OPTIONS[name]), option
    if name in SCENES:
        scenes = _constant(tree, "SCENES")
        assert tuple(scenes) == SCENES[name] and _constant(tree, "DEFAULT_SCENE") == SCENES[name][0]
    assert ("task" in _functions(tree)) == (name in LIVE)  # the live view runs the scenario's task()
    assert set(SUMMARIES) == set(SCENARIOS) == set(OPTIONS)


def test_duration_is_used_where_the_table_says():
    for name, module in SCENARIOS.items():
        run = _functions(_source(module))["run"]
        uses = any(isinstance(n, ast.Name) and n.id == "duration" for stmt in run.body for n in ast.walk(stmt))
        assert uses == ("duration" in OPTIONS[name]), name


@pytest.mark.parametrize("suite", list(SUITES))
def test_the_suite_table_matches_the_module(suite):
    tree = _source(SUITES[suite])
    first = ast.get_docstring(tree).splitlines()[0]
    assert first == f"``safecobot bench {suite}``: {SUITE_SUMMARIES[suite]}."
    run = _functions(tree)["run"]
    assert [a.arg for a in run.args.args] == ["quick", "markdown", "out"]


def test_robot_and_device_tables_match_the_library():
    from safecobot.apps.viewer.live import LIVE_SCENARIOS
    from safecobot.interfaces.kst.codec import DEFAULT_PORT
    from safecobot.robots import iiwa

    assert set(C.FLANGES) == set(iiwa.FLANGE_HEIGHTS) | set(iiwa._FLANGE_ALIASES)
    assert C.FLANGES[0] == "none"
    from safecobot.apps import _cli_values

    assert DEFAULT_PORT == _cli_values.KST_DEFAULT_PORT
    assert list(LIVE_SCENARIOS) == list(LIVE)


# ----------------------------------------------------------------------------------- values
def test_value_parsers_accept_what_they_promise():
    from safecobot.apps import _cli_values as v

    assert v.seed("0") == 0 and v.seed(str(2**32 - 1)) == 2**32 - 1
    assert v.port("0") == 0 and v.port("65535") == 65535
    assert v.host("::1") == "::1" and v.host("localhost") == "localhost" and v.host(" 0.0.0.0 ") == "0.0.0.0"
    assert v.duration("1e-3") == 1e-3
    assert v.parse_kst_address("172.31.1.147") == ("172.31.1.147", 30001)
    assert v.parse_kst_address("[::1]:4000") == ("::1", 4000)
    assert v.parse_kst_address("fe80::1") == ("fe80::1", 30001)
    speed = v.in_range(0.05, 2.0, "m/s", what="a speed")
    assert speed("0.05") == 0.05 and speed("2") == 2.0


def test_bench_default_output_is_out_bench_and_the_record_is_explicit():
    args = C.build_parser().parse_args(["bench", "control"])
    assert args.out == Path("out/bench") and args.record is False and args.quick is False


def test_a_refused_option_writes_nothing(cli, tmp_path):
    """A refused option leaves nothing behind: the check comes before any output."""
    out = tmp_path / "never"
    assert cli("run", "idle-cell", "--seed", "-1", "--out", out).code == 2
    assert not out.exists()


@pytest.mark.slow
def test_a_quick_bench_writes_under_out_and_never_into_the_record(tmp_path):
    """``bench control --quick``: benchmarks.md and control.json in --out; docs/ is left as it was."""
    docs = Path(__file__).parents[2] / "docs"
    before = {p: p.stat().st_mtime_ns for p in [docs / "benchmarks.md", *(docs / "img").glob("bench-*")]}
    r = subprocess.run(
        [sys.executable, "-m", "safecobot.apps.cli", "bench", "control", "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    assert "<!-- bench:control:start -->" in (tmp_path / "benchmarks.md").read_text()
    assert json.loads((tmp_path / "control.json").read_text())["quick"] is True
    assert {p: p.stat().st_mtime_ns for p in before} == before
    listed = r.stdout.split("bench control: outputs:")[1].split()
    assert (
        str((tmp_path / "benchmarks.md").resolve()) in listed and str((tmp_path / "control.json").resolve()) in listed
    )
