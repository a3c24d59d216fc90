"""report.html / metrics.json / metrics_help.json, and the glossary that explains every metric."""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from safecobot.apps.report import GLOSSARY, Metric, explain, flatten, metric_help, unexplained, write_report

APPS = Path(__file__).parents[2] / "src" / "safecobot" / "apps"


def test_report_embeds_figures_and_keeps_json_valid(tmp_path):
    fig = Figure()
    fig.subplots().plot([0, 1], [1, 0])
    metrics = {"a": 1.5, "nested": {"b": float("nan")}, "c": [1, 2]}
    write_report(tmp_path, "T <1>", metrics, [("cap", fig)], "sum")
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert data == {"a": 1.5, "nested": {"b": "nan"}, "c": [1, 2]}  # the structure of metrics.json is unchanged
    html = (tmp_path / "report.html").read_text()
    assert "T &lt;1&gt;" in html and "nested.b" in html and "<figcaption>cap</figcaption>" in html
    assert (tmp_path / "figure1.png").read_bytes()[:4] == b"\x89PNG"
    assert set(json.loads((tmp_path / "metrics_help.json").read_text())) == {"a", "nested.b", "c"}


def _rows(html: str) -> dict[str, list[str]]:
    """The metrics table: name -> [value, unit, meaning, better]."""
    body = html.split("<tbody>")[1].split("</tbody>")[0]
    rows = {}
    for tr in re.findall(r"<tr>(.*?)</tr>", body):
        cells = re.findall(r"<td>(.*?)</td>", tr)
        rows[cells[0]] = cells[1:]
    return rows


def test_every_metric_shown_is_explained_with_unit_and_direction(tmp_path):
    metrics = {
        "ssm_violation_s": 1.65,
        "contact": False,
        "min_true_distance_m": 0.185,
        "ssm_parameters": {"reaction_time_s": 0.15},
        "torso_rms_m": {"1-2 m": 0.02},
        "baseline_vibration_max_mps2": 3.0,
        "leg_summary": [{"leg": "carry BOX-01", "payload_kg": 5.0}],
    }
    write_report(tmp_path, "t", metrics, [])
    rows = _rows((tmp_path / "report.html").read_text())
    value, unit, meaning, better = rows["ssm_violation_s"]
    assert value == "1.65" and unit == "s" and better == "lower"
    assert "protective separation distance" in meaning and "not contact" in meaning  # why 1.65 s beside no contact
    assert rows["contact"][0] == "false" and rows["contact"][3] == "false"
    assert rows["min_true_distance_m"][1:2] == ["m"] and rows["min_true_distance_m"][3] == "higher"
    assert rows["ssm_parameters.reaction_time_s"][1] == "s" and "T_r" in rows["ssm_parameters.reaction_time_s"][2]
    assert "(1-2 m)" in rows["torso_rms_m.1-2 m"][2]
    assert rows["baseline_vibration_max_mps2"][2].startswith("joint-level baseline")
    assert rows["leg_summary[0].payload_kg"][1] == "kg"
    assert "(no description)" not in (tmp_path / "report.html").read_text()
    help_ = json.loads((tmp_path / "metrics_help.json").read_text())
    assert help_["ssm_violation_s"] == {"what": GLOSSARY["ssm_violation_s"].what, "unit": "s", "better": "lower"}


def test_explain_and_flatten():
    assert explain("strokes_precise[2].travel_mm").unit == "mm"
    assert explain("without_nullspace_contact_force_max_n").what.startswith("precise hand-guiding without")
    assert explain("no_such_metric") is None and explain("baseline_no_such_metric") is None
    flat = dict(flatten({"a": {"b": 1}, "l": [{"x": 1}, {"x": 2}], "v": [1, 2]}))
    assert flat == {"a.b": 1, "l[0].x": 1, "l[1].x": 2, "v": [1, 2]}
    assert unexplained({"seed": 1, "mystery": 2}) == ["mystery"]
    assert metric_help({"mystery": 1})["mystery"]["what"] == "(no description)"


def test_the_glossary_is_well_formed():
    for name, m in GLOSSARY.items():
        assert isinstance(m, Metric) and m.what.strip() == m.what and len(m.what) > 10, name
        assert m.better in ("lower", "higher", "true", "false", "—"), name
        assert "\n" not in m.what, name


# ------------------------------------------------------------------------ every scenario's metric names
#: Lists of row dicts in the sources and the names their rows have in metrics.json.
ROWS = {"per": ("strokes_precise[]", "strokes_baseline[]"), "legs": ("leg_summary[]",)}
#: Functions whose dict literals are metrics.
WRITERS = {
    "run",
    "_metrics",
    "stroke_metrics",
    "run_demo",
    "truth_metrics",
    "contact_metrics",
    "loop_metrics",
    "shield_metrics",
}


def _metric_names(path: Path) -> set[str]:
    """Every metric name the module's metric writers spell out: string keys of their dict literals
    (nested dicts as ``a.b``, rows appended to a list as ``list[].key``), and ``SCENARIO_KEYS``."""
    tree = ast.parse(path.read_text())
    names: set[str] = set()

    def walk_dict(node: ast.Dict, prefixes: tuple[str, ...]) -> None:
        for key, value in zip(node.keys, node.values):
            if key is None:  # **{...} spliced in
                for inner in ast.walk(value):
                    if isinstance(inner, ast.Dict):
                        walk_dict(inner, prefixes)
                continue
            if not (isinstance(key, ast.Constant) and isinstance(key.value, str)):
                continue
            full = tuple(f"{p}{key.value}" for p in prefixes)
            if isinstance(value, ast.Dict):
                walk_dict(value, tuple(f + "." for f in full))
            else:
                names.update(full)

    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef) and fn.name in WRITERS:
            for node in ast.walk(fn):
                if isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict):  # metrics = {...}
                    if any(isinstance(t, ast.Name) and t.id == "metrics" for t in node.targets):
                        walk_dict(node.value, ("",))
                elif isinstance(node, ast.Return) and isinstance(node.value, ast.Dict):  # return {...}
                    walk_dict(node.value, ("",))
                elif (
                    isinstance(node, ast.Call)
                    and isinstance(node.func, ast.Attribute)
                    and isinstance(node.func.value, ast.Name)
                    and node.args
                    and isinstance(node.args[0], ast.Dict)
                ):
                    owner, method = node.func.value.id, node.func.attr
                    if owner == "metrics" and method == "update":  # metrics.update({...})
                        walk_dict(node.args[0], ("",))
                    elif method == "append" and owner in ROWS:  # rows of a list of dicts
                        walk_dict(node.args[0], tuple(p + "." for p in ROWS[owner]))
        if isinstance(fn, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "SCENARIO_KEYS" for t in fn.targets):
            names.update(ast.literal_eval(fn.value))
    return names


CELL = APPS.parent / "cell"
SOURCES = sorted((APPS / "scenarios").glob("*.py")) + [APPS / "demo.py", CELL / "metrics.py", CELL / "loop.py"]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_every_metric_a_scenario_writes_is_explained(path):
    """From the sources (no scenario runs here; the slow end-to-end tests check the written files too)."""

    def explained(name: str) -> bool:
        if explain(name.replace("[]", "[0]")) is not None:
            return True
        # a value built elsewhere (ssm.as_dict(), a list of stroke rows): its fields are explained
        return any(k.startswith((name + ".", name + "[]")) for k in GLOSSARY)

    renamed = {"strokes"}  # stroke_metrics' rows, written as strokes_precise / strokes_baseline
    missing = sorted(n for n in _metric_names(path) - renamed if not explained(n))
    assert missing == [], f"{path.name}: no explanation for {missing}"


def test_the_metric_name_extraction_finds_the_known_metrics():
    """The source scan above really sees the metrics (it would pass vacuously otherwise)."""
    assert {"ssm_violation_s", "ssm_parameters", "contact", "fixture_contact"} <= _metric_names(CELL / "metrics.py")
    assert {"cycle_period_ms_p99", "scan_latency_ms_p50"} <= _metric_names(CELL / "loop.py")
    assert {"leg_summary[].payload_kg", "max_torque_ratio"} <= _metric_names(APPS / "scenarios" / "palletize.py")
    assert {"strokes_precise[].travel_mm", "limit_warning_s"} <= _metric_names(
        APPS / "scenarios" / "_handguide_cell.py"
    )
    assert {"test1.alpha", "targets.met_ratio", "thesis.iterations_gd"} <= _metric_names(
        APPS / "scenarios" / "newton_planar.py"
    )


def test_a_shielded_run_gets_the_shield_figure_in_its_report(tmp_path):
    """The shield's figure from a record with evidence (alpha, mode, perceived and true separation, S_p);
    an unshielded record gets none."""
    import numpy as np

    from safecobot.apps.scenarios._avoidance_cell import _shield_figures
    from safecobot.cell.record import CONTROLLING, CycleRecord

    def record(shielded: bool) -> dict:
        rec = CycleRecord(7)
        for i in range(200):
            ev = (0.06, 0.05, 0.005, 0.001, 0.001, 2.0, 0.1, 0.15, 0.015, 0.1, 0.12, 0.0, 0.4 - i * 1e-3)
            args = (i * 1e-3, 1e-3, np.zeros(7), np.zeros(7), (0, 0, 0), 0.5 - i * 1e-3, False, True, CONTROLLING, 4.0)
            if shielded:
                rec.append(*args, 1.0 - i / 400, 1 if i > 100 else 0, 20.0, ev, (3, 1))
            else:
                rec.append(*args)
        return rec.as_dict()

    log = {"t": list(np.arange(0.0, 0.2, 0.01)), "d_true": list(np.linspace(0.5, 0.3, 20))}
    assert _shield_figures(record(False), log) == []
    figures = _shield_figures(record(True), log)
    assert len(figures) == 1
    write_report(tmp_path, "shielded", {"shield": "ssm"}, figures, "")
    html = (tmp_path / "report.html").read_text()
    assert "Safety shield: alpha and mode over time" in html and html.count("<img") == 1
