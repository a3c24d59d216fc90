"""The lunge and crossing scenarios: seeded, reproducible coworker motion at the assumed ISO 13855 speeds,
packaged cells that round-trip, and (slow) whole runs whose metrics are all explained."""

import json
import math

import numpy as np
import pytest

from safecobot.apps.report import unexplained
from safecobot.apps.scenarios import crossing, lunge
from safecobot.cell import files
from safecobot.cell.twin import coworker_dimensions
from safecobot.errors import InputValueError
from safecobot.sim import Coworker, Reach, ScannerConfig, Walk

TORSO, FOREARMS = 0, {"left": 2, "right": 4}


def _coworker(spec, seed=0):
    cw = spec.twin.coworker
    return Coworker(coworker_dimensions(spec), cw.script, seed=seed, start=cw.start)


def _track(cw, t0, t1, dt=0.002):
    """Times and capsule end points (n, 7, 3) sampled from t0 to t1 [s]."""
    ts = np.arange(t0, t1, dt)
    return ts, np.array([cw.capsules(t)[0] for t in ts]), np.array([cw.capsules(t)[1] for t in ts])


def _speed(ts, points):
    return np.linalg.norm(np.diff(points, axis=0), axis=-1) / np.diff(ts)[:, None]


# ----------------------------------------------------------------------------------- the cell files
@pytest.mark.parametrize("name", ["lunge", "crossing"])
def test_the_packaged_cell_round_trips(name, tmp_path):
    spec = files.packaged(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(files.dump_cell(spec))
    again = files.load_cell_file(path)
    assert again == spec
    assert files.dump_cell(again) == files.dump_cell(spec)
    assert name in files.packaged_names()


def test_the_packaged_lunge_is_the_lunge_of_seed_0():
    spec = files.packaged("lunge")
    start, script = lunge.lunge_script(spec, 0)
    assert spec.twin.coworker.start == start and spec.twin.coworker.script == script
    assert lunge.task(seed=0) == spec
    side, moment = lunge.draw(0)
    assert f"Seed 0: from the {side} side at t = {moment:.2f} s" in spec.summary


# ----------------------------------------------------------------------------------- the seed
def test_seeds_draw_different_moments_and_sides_and_the_same_seed_the_same_cell():
    draws = [lunge.draw(s) for s in range(30)]
    moments = [m for _, m in draws]
    assert len(set(moments)) == 30 and all(lunge.MOMENT_RANGE[0] <= m <= lunge.MOMENT_RANGE[1] for m in moments)
    assert {s for s, _ in draws} == set(lunge.SIDES)
    assert lunge.draw(7) == draws[7]
    assert lunge.task(seed=7) == lunge.task(seed=7)
    scripts = {lunge.task(seed=s).twin.coworker.script for s in range(6)}
    assert len(scripts) == 6
    assert lunge.task(duration=5.0, seed=2).duration == 5.0


def test_a_bad_seed_or_speed_is_refused():
    with pytest.raises(InputValueError, match="seed must be an int >= 0"):
        lunge.draw(-1)
    with pytest.raises(InputValueError, match="human_speed must be a finite speed > 0"):
        lunge.lunge_script(files.packaged("lunge"), 1, speed=0.0)


# ----------------------------------------------------------------------------------- the lunge's motion
@pytest.mark.parametrize("seed", [0, 2, 3])
def test_the_lunge_moves_at_the_iso_13855_speeds_and_reaches_the_tool(seed):
    """The walk at 1.6 m/s, the wrist peaking at 2.0 m/s (postural sway adds at most a few cm/s), the hand
    at the TCP's nominal place (or as far towards it as the arm goes), starting at the drawn moment."""
    spec = lunge.task(seed=seed)
    side, moment = lunge.draw(seed)
    cw = _coworker(spec, seed)
    script = spec.twin.coworker.script
    walk = next(s for s in script if isinstance(s, Walk))
    thrust = [s for s in script if isinstance(s, Reach)][1]
    ts, start, end = _track(cw, 0.0, moment + 3.0)
    torso = 0.5 * (start[:, TORSO] + end[:, TORSO])
    v_torso = _speed(ts, torso[:, None, :2])[:, 0]
    assert walk.speed == lunge.WALK_SPEED and 1.55 < v_torso.max() < lunge.WALK_SPEED + 0.03
    before = ts[1:] < moment + 0.3  # until the working arm has dropped
    assert v_torso[before].max() < 0.05  # at the bench until the lunge
    wrist = end[:, FOREARMS[thrust.side]]
    arrive = moment + 0.3 + math.dist(spec.twin.coworker.start[:2], walk.waypoints[0]) / walk.speed
    during = (ts[1:] > arrive) & (ts[1:] < arrive + thrust.move_time)
    v_wrist = _speed(ts, wrist[:, None])[:, 0]
    assert 1.9 < v_wrist[during].max() < lunge.ARM_SPEED + 0.03
    at = np.argmin(np.abs(ts - (arrive + thrust.move_time + 0.1)))
    assert np.linalg.norm(wrist[at] - np.array(thrust.target)) < 0.02  # sway only
    n = np.array(lunge.SIDES[side])
    assert np.dot(torso[0, :2], n) == pytest.approx(lunge.BENCH_DISTANCE, abs=0.02)  # at the side's bench


def test_the_lunge_speed_option_scales_walk_and_hand():
    """``--human-speed V``: the walk at V, the wrist's peak at 1.25 V; the default speed is the packaged cell."""
    assert lunge.task(human_speed=lunge.WALK_SPEED) == files.packaged("lunge")
    spec = lunge.task(human_speed=1.0, seed=1)
    walk = next(s for s in spec.twin.coworker.script if isinstance(s, Walk))
    thrust = [s for s in spec.twin.coworker.script if isinstance(s, Reach)][1]
    assert walk.speed == 1.0 and "walking at 1 m/s" in spec.summary
    _, moment = lunge.draw(1)
    arrive = moment + 0.3 + math.dist(spec.twin.coworker.start[:2], walk.waypoints[0]) / walk.speed
    cw = Coworker(coworker_dimensions(spec), spec.twin.coworker.script, start=spec.twin.coworker.start, sway=0.0)
    ts, _, end = _track(cw, arrive, arrive + thrust.move_time, dt=0.001)
    v = _speed(ts, end[:, None, FOREARMS[thrust.side]])[:, 0]
    assert v.max() == pytest.approx(1.25, rel=0.01)


def test_the_coworker_works_outside_the_robots_reach():
    """Before the lunge every capsule is more than 1.3 m from the robot base axis (the iiwa 14 with its flange
    reaches about 1.0 m from it)."""
    for seed in range(4):
        spec = lunge.task(seed=seed)
        _, moment = lunge.draw(seed)
        cw = _coworker(spec, seed)
        _, start, end = _track(cw, 0.0, moment, dt=0.05)
        r = cw.radius
        near = np.minimum(np.linalg.norm(start[..., :2], axis=-1), np.linalg.norm(end[..., :2], axis=-1)) - r
        assert near.min() > 1.3, seed


# ----------------------------------------------------------------------------------- crossing
def test_the_crossing_walks_at_1_6_m_s_along_the_table_edge_across_the_tcp_line():
    spec = crossing.task()
    cw = _coworker(spec)
    ts, start, end = _track(cw, 0.0, 10.0, dt=0.01)
    torso = 0.5 * (start[:, TORSO] + end[:, TORSO])
    v = _speed(ts, torso[:, None, :2])[:, 0]
    assert 1.55 < v.max() < 1.63
    assert np.allclose(torso[:, 0], 1.0, atol=0.02)  # 0.40 m outside the table edge (x = 0.6 m)
    line_y = spec.task.path.start[1] + spec.twin.layout.robot_base()[1]
    crossings = np.flatnonzero(np.diff(np.sign(torso[:, 1] - line_y)) != 0)
    assert len(crossings) == 2  # there and back
    out = max(s.end[0] for s in spec.task.path.segments)
    assert out > spec.twin.layout.table_half[0]  # the TCP reaches out over the edge


def test_the_crossing_speed_option():
    slow = crossing.task(human_speed=0.5)
    assert all(s.speed == 0.5 for s in slow.twin.coworker.script if isinstance(s, Walk))
    assert "at 0.5 m/s through" in slow.summary
    assert slow.duration == pytest.approx(1.2 + 2 * 5.0 / 0.5 + 0.8 + crossing.AFTER_WALK)
    assert crossing.task(human_speed=1.6) == crossing.task() == files.packaged("crossing")
    assert crossing.task(duration=3.0, human_speed=0.5).duration == 3.0


# ----------------------------------------------------------------------------------- runs
def test_the_same_seed_gives_the_same_run(tmp_path):
    """Two runs of one seed through its lunge (seed 1: at 2.6 s) record the same cycles (joints, commands,
    perceived distance); another seed's lunge makes the robot move differently."""
    runs = {name: tmp_path / name for name in ("a", "b", "other")}
    for name, out in runs.items():
        lunge.run(out, seed=2 if name == "other" else 1, duration=6.0)
    ra, rb, rc = (np.load(out / "cycles.npz") for out in runs.values())
    for key in ("q", "qd_cmd", "d_perceived", "goal"):
        assert np.array_equal(ra[key], rb[key], equal_nan=True), key
    assert np.isfinite(ra["d_perceived"]).any()  # the coworker was seen
    assert not np.array_equal(ra["q"], rc["q"])


@pytest.mark.slow  # whole scenarios on the twin
@pytest.mark.parametrize("module,seed", [(lunge, 1), (crossing, 0)], ids=["lunge", "crossing"])
def test_a_whole_run_reports_ground_truth_metrics(module, seed, tmp_path):
    m = module.run(tmp_path, seed=seed)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    for key in ("min_true_distance_m", "contact", "contact_while_moving", "ssm_violation_s", "task_completed"):
        assert key in saved
    assert math.isfinite(m["min_true_distance_m"]) and m["min_true_distance_m"] < 0.5  # the coworker came close
    assert (tmp_path / "report.html").read_text().count("<img") >= 3


def _hidden_by_the_table(layout, scanner_xy, point_xy) -> bool:
    """Does the line of sight from the scanner to a point cross the table's footprint (sampled at 1 cm)?"""
    centre, half = layout.robot_base()[:2], np.array(layout.table_half[:2])
    a, b = np.array(scanner_xy), np.array(point_xy)
    pts = a + np.linspace(0.0, 1.0, int(np.linalg.norm(b - a) / 0.01) + 2)[:, None] * (b - a)
    return bool(np.any(np.all(np.abs(pts - centre) < half, axis=1)))


@pytest.mark.parametrize("seed", [0, 2])  # one seed per side
def test_the_lunge_stays_in_the_scanners_sight(seed):
    """The table hides nothing of the coworker's legs from the cell's scanner, on either side the lunge uses
    (the check would fail for a coworker at the far face: a lunge there is one no perception could see)."""
    spec = lunge.task(seed=seed)
    layout = spec.twin.layout
    scanner = ScannerConfig.at_table_corner(layout).position[:2]
    cw = _coworker(spec, seed)
    _, start, end = _track(cw, 0.0, cw.duration - 59.0, dt=0.05)
    torso = 0.5 * (start[:, TORSO] + end[:, TORSO])
    assert not any(_hidden_by_the_table(layout, scanner, p[:2]) for p in torso)
    assert _hidden_by_the_table(layout, scanner, (0.55, -0.82))  # a stop at the -y face would be hidden
