"""The planar Newton test (thesis Tests 1-2) writes its metrics and figures; targets checked honestly."""

import json

import pytest

from safecobot.apps.report import unexplained
from safecobot.apps.scenarios import SCENARIOS, newton_iiwa, newton_planar
from safecobot.errors import ConfigurationError

pytestmark = pytest.mark.slow  # whole scenarios

KEYS = (
    "iterations_newton",
    "iterations_gd",
    "iterations_momentum",
    "min_clearance_newton_m",
    "min_clearance_gd_m",
    "newton_iteration_us",
    "penetration",
)


@pytest.mark.parametrize("seed", [6, 8])
def test_newton_planar_metrics_and_report(seed, tmp_path):
    """The default scene (cluttered start, the thesis' regime): recorded GD / Newton 1168x (seed 6), 914x (seed 8)."""
    m = newton_planar.run(tmp_path, seed=seed)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert all(k in saved for k in KEYS)
    assert m["scene"] == newton_planar.DEFAULT_SCENE == "cluttered-start" and m["penetration"] is False
    assert m["status_newton"] == "reached" and m["status_gd"] == "reached" and m["iterations_newton"] < 100
    assert m["min_clearance_newton_m"] > 0 and m["min_clearance_gd_m"] > 0
    # each method with its own largest safe step: the gradient's is held small by the circles beside the start
    assert m["iterations_gd"] > 100 * m["iterations_newton"] and m["targets"]["met_ratio"] is True
    assert m["iterations_newton"] < m["iterations_momentum"]
    assert m["alpha_gd"] < 0.01 < m["alpha_newton"]
    assert m["newton_iteration_us"] > 0  # its target is shown by `safecobot bench newton`, not by a timed test
    t1 = m["test1"]  # one common normalised step with which both arrive: Newton's path does not zig-zag
    assert t1["status_newton"] == t1["status_gd"] == "reached"
    assert t1["newton_joint1_reversals"] < t1["gd_joint1_reversals"]
    assert t1["newton_min_last_link_distance_m"] > t1["gd_min_last_link_distance_m"] > 0
    assert (tmp_path / "report.html").read_text().count("<img") == 6
    assert SCENARIOS["newton-planar"] == "safecobot.apps.scenarios.newton_planar"


def test_newton_planar_open_scene(tmp_path):
    """The arm starts 10 cm clear of every circle: the gradient's fixed step is not held small by a
    repulsion, so it converges far sooner (seed 7: 182 against Newton's 4 iterations when recorded)."""
    m = newton_planar.run(tmp_path, seed=7, scene="open")
    assert m["scene"] == "open" and m["penetration"] is False
    assert m["status_newton"] == "reached" and m["status_gd"] == "reached" and m["status_momentum"] == "reached"
    assert m["iterations_newton"] < m["iterations_gd"] < 100 * m["iterations_newton"]
    assert m["targets"]["met_ratio"] is False
    assert m["alpha_gd"] > 0.05
    with pytest.raises(ConfigurationError, match="unknown scene"):
        newton_planar.run(tmp_path, seed=8, scene="crowded")


def test_scene_option_of_the_cli(cli, tmp_path):
    r = cli("run", "newton-planar", "--scene", "crowded", "--out", tmp_path)
    assert r.code == 2 and "--scene must be one of cluttered-start, open" in r.output
    r = cli("run", "avoid-arm", "--scene", "open", "--out", tmp_path)
    assert r.code == 2 and "does not apply" in r.output


def test_newton_iiwa_short_run_avoids_the_post_and_the_coworker(tmp_path):
    """A short run: the TCP sets off along the line, bends around the post; no contact with the post
    or the coworker (ground truth), every command within the twin's limits (the twin raises otherwise)."""
    m = newton_iiwa.run(tmp_path, seed=0, duration=6.0)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    for k in ("min_true_distance_m", "min_fixture_distance_m", "contact", "fixture_contact", "control_step_us_p50"):
        assert k in saved
    assert m["contact"] is False and m["fixture_contact"] is False
    assert m["min_fixture_distance_m"] > 0.05 and m["min_true_distance_m"] > 0.05
    assert m["tcp_speed_max_mps"] < 0.35
    assert m["path_deviation_max_m"] > 0.02  # it did bend off the line around the post
    assert SCENARIOS["newton-iiwa"] == "safecobot.apps.scenarios.newton_iiwa"
