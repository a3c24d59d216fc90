"""The cell loop on the twin: it stands still until the perception is ready, controls, holds on
stale sensors and resumes, and halts the robot when a device fails."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from safecobot.cell.build import cell_metrics, open_cell
from safecobot.cell.loop import CellLoop, loop_metrics, reaction_time, robot_reaction
from safecobot.cell.record import CALIBRATING, CONTROLLING, HELD_STALE_SOURCE
from safecobot.errors import ConfigurationError, DeviceTimeoutError, InputValueError, StaleScanError

from .conftest import line_cell


class Interrupted:
    """A real twin source whose stream stops between ``t0`` and ``t1`` (a cable pulled and put back),
    or raises ``error`` from ``t0`` on (a device that failed)."""

    def __init__(self, source, t0: float, t1: float = np.inf, error: Exception | None = None) -> None:
        self.source, self.t0, self.t1, self.error = source, t0, t1, error
        self.angles = getattr(source, "angles", None)
        self.names = getattr(source, "names", None)
        self.rate_hz, self.stale_after = source.rate_hz, source.stale_after
        self._latest = None

    def poll(self, now):
        if self.t0 <= now and self.error is not None:
            raise self.error
        sample = self.source.poll(now)
        if sample is not None and not (self.t0 <= now < self.t1):
            self._latest = sample
            return sample
        return None

    def latest(self):
        return self._latest

    def close(self):
        self.source.close()


def test_calibrates_still_then_controls_within_limits(cell_spec):
    with open_cell(cell_spec, seed=1, snapshots=0) as cell:
        rec = cell.loop.run(cell_spec.duration)
        t, mode, qd = rec.column("t"), rec.column("mode"), rec.column("qd_cmd")
        assert len(rec) == round(cell_spec.duration / cell.loop.period)
        assert np.all(mode[t < cell_spec.task.calibration] == CALIBRATING)  # IMU calibration: no motion
        assert np.all(qd[mode != CONTROLLING] == 0.0)
        assert np.mean(mode[t > 1.2] == CONTROLLING) > 0.99
        model = cell.world.model
        assert np.all(np.abs(qd) <= model.qd_max + 1e-12)
        assert np.all((rec.column("q") >= model.q_min) & (rec.column("q") <= model.q_max))
        m = cell_metrics(cell)
    assert m["cycle_period_ms_p50"] == pytest.approx(1.0, abs=1e-9)
    assert m["deadline_miss_fraction"] == 0.0 and m["stale_sensor_events"] == 0
    assert m["scan_latency_ms_p50"] <= 1.0 and m["imu_latency_ms_p50"] <= 1.0  # used in the cycle they arrive
    assert not m["contact"] and m["min_true_distance_m"] > 0.03
    assert m["real_time_factor"] > 0.0 and np.isfinite(m["control_step_us_p50"])
    # the task's completion time: finite exactly when it completed, within the run
    assert m["task_completed"] == (0.0 < m["task_time_s"] <= cell_spec.duration), m["task_time_s"]


def test_stale_scanner_holds_the_robot_and_motion_resumes(caplog):
    spec = line_cell(3.0)
    with open_cell(spec, seed=2, snapshots=0) as cell:
        loop = cell.loop
        loop.scans = Interrupted(loop.scans, 1.6, 2.2)
        with caplog.at_level(logging.WARNING, logger="safecobot.cell"):
            rec = loop.run(spec.duration)
        t, mode, qd = rec.column("t"), rec.column("mode"), rec.column("qd_cmd")
        stale_from = 1.6 + spec.scanner.stale_after
        held = (t > stale_from + 0.07) & (t < 2.2)
        assert np.all(mode[held] == HELD_STALE_SOURCE) and np.all(qd[held] == 0.0)
        assert np.all(mode[(t > 1.3) & (t < 1.6 + spec.scanner.stale_after - 0.01)] == CONTROLLING)
        assert np.mean(mode[t > 2.4] == CONTROLLING) > 0.99  # resumed
        metrics = loop_metrics(loop)
    assert metrics["stale_sensor_events"] == 1 and metrics["cycles_held_for_stale_sensor"] > 300
    text = caplog.text
    assert "laser scanner stale" in text and "the robot stands still" in text and "fresh again" in text


def test_a_failing_device_halts_the_robot_and_raises_its_error():
    spec = line_cell(3.0)
    with open_cell(spec, seed=3, snapshots=0) as cell:
        loop = cell.loop
        loop.imus = Interrupted(loop.imus, 1.5, error=DeviceTimeoutError("IMU receiver: no datagram for 2 s"))
        with pytest.raises(DeviceTimeoutError, match="no datagram"):
            loop.run(spec.duration)
        twin = cell.world.twin
        target = twin.target
        twin.step(50)  # the halt left a zero-velocity command: the target no longer moves
        assert np.array_equal(twin.target, target)
        assert "DeviceTimeoutError" in loop.stats.stopped_by


def test_hold_point_or_path_is_required(cell_spec):
    with open_cell(cell_spec, seed=0, snapshots=0) as cell:
        loop = cell.loop
        with pytest.raises(ConfigurationError, match="task path or a hold point"):
            CellLoop(loop.robot, loop.scans, loop.imus, loop.perception, loop.controller, None)
        with pytest.raises(ConfigurationError, match="duration"):
            loop.run(-1.0)


def test_a_sensor_stale_for_too_long_ends_the_run_with_the_robot_stopped():
    spec = line_cell(4.0)
    with open_cell(spec, seed=5, snapshots=0) as cell:
        loop = cell.loop
        loop.give_up_after = 1.0
        loop.scans = Interrupted(loop.scans, 1.5)
        with pytest.raises(StaleScanError, match=r"laser scanner stale for 1\.0 s .*gives up after 1 s"):
            loop.run(spec.duration)
        t = loop.record.column("t")
        stale_from = loop.scans.latest().time + spec.scanner.stale_after  # the last scan came before 1.5 s
        assert t[-1] == pytest.approx(stale_from + 1.0, abs=2e-3)
        assert np.all(loop.record.column("qd_cmd")[t > stale_from + 1e-3] == 0.0)


def test_with_the_shield_every_command_passes_through_it():
    import dataclasses

    from safecobot.cell import ShieldSpec
    from safecobot.cell.build import cell_metrics
    from safecobot.cell.record import NO_SHIELD
    from safecobot.safety.shield import MODES

    spec = dataclasses.replace(line_cell(3.0), shield=ShieldSpec("ssm"))
    with open_cell(spec, seed=6, snapshots=0) as cell:
        loop = cell.loop
        assert loop.shield is not None and loop.refusal.startswith("the safety shield")  # the Python loop
        rec = loop.run(spec.duration)
        mode, sm, alpha = rec.column("mode"), rec.column("shield_mode"), rec.column("alpha")
        assert np.all(sm[mode != CONTROLLING] == NO_SHIELD) and np.all(sm[mode == CONTROLLING] >= 0)
        assert np.all((alpha >= 0.0) & (alpha <= 1.0))
        assert np.any(sm == MODES.index("scaled")) or np.any(sm == MODES.index("braking"))  # the forearm is close
        m = cell_metrics(cell)
        # the evidence: T_r from its measured parts, every S_p input where the shield checked a pair
        d = rec.as_dict()
        t_r = d["t_r"]
        on = sm >= 0
        assert np.all(np.isfinite(t_r[on])) and np.all(np.isnan(t_r[~on]))
        parts = np.maximum(d["t_r_perception"], d["t_r_imu"]) + d["t_r_cycle"] + d["t_r_robot"]
        assert np.allclose(t_r[on], parts[on], rtol=1e-6)
        assert np.all(d["t_r_cycle"][on] >= loop.period * (1 - 1e-6)) and np.all(d["t_r_robot"][on] > 0.0)
        assert np.all(d["t_r_perception"][on] > 0.0)  # a scan is tens of ms old with the filter's delay
        checked = d["limiting_human"] >= 0
        assert checked.sum() > 1000 and np.all(d["limiting_robot"][checked] >= 0)
        assert np.all(np.isfinite(d["s_p"][checked])) and np.all(np.isnan(d["s_p"][~checked]))
        assert np.allclose(d["v_h"][checked], 2.0)  # the arm's assumed reaching speed (ISO 13855)
        assert np.all(d["v_r"][checked] >= 0.0) and np.all(d["b"][checked] >= 0.0)
        assert np.all(d["t_s"][checked] >= 0.0) and np.any(d["t_s"][checked] > 0.05)  # the fail-safe's stop
        s_p = d["v_h"] * (d["t_r"] + d["t_s"]) + d["v_r"] * d["t_r"] + d["b"] + d["c"] + d["z_d"] + d["z_r"]
        assert np.allclose(d["s_p"][checked], s_p[checked], rtol=1e-5)
        assert np.all(d["s_p"][checked] > d["c"][checked] + d["z_d"][checked])
        assert not np.any(d["retreating"][~on])
        truth = cell.truth.cols
        assert np.array_equal(np.array(truth["shield_mode"]) >= 0, np.isfinite(np.array(truth["declared"])[:, 0]))
        declared = np.array(truth["declared"])
        assert declared.shape == (len(truth["t"]), 7) and np.isfinite(declared).any()
    assert m["shield"] == "ssm" and 0.0 <= m["alpha_mean"] <= 1.0 and m["shield_step_us_p50"] > 0.0
    assert not m["contact_while_moving"]
    assert m["stops"] >= 1 and 10.0 < m["reaction_time_ms_p50"] <= m["reaction_time_ms_max"] < 200.0
    assert 0.0 <= m["ssm_violation_s"] <= 3.0 and "ssm_yardstick_violation_s" in m
    unshielded = cell_metrics_of(line_cell(3.0))
    assert unshielded["shield"] == "off" and "ssm_yardstick_violation_s" not in unshielded


def cell_metrics_of(spec):
    from safecobot.cell.build import cell_metrics

    with open_cell(spec, seed=6, snapshots=0) as cell:
        cell.loop.run(spec.duration)
        return cell_metrics(cell)


def test_reaction_time_adds_the_older_input_the_cycle_and_the_robot():
    assert reaction_time(0.06, 0.009, 0.001, 0.004) == pytest.approx(0.065)
    assert reaction_time(0.01, 0.03, 0.002, 0.001) == pytest.approx(0.033)  # the IMU reading is older
    for bad in (-1e-3, float("nan"), float("inf")):
        with pytest.raises(InputValueError, match="'imu'"):
            reaction_time(0.01, bad, 0.001, 0.001)


def test_the_robot_reaction_is_its_measured_round_trip_where_it_has_one(cell_spec):
    with open_cell(cell_spec, seed=0, snapshots=0) as cell:
        robot = cell.loop.robot
        assert robot_reaction(robot) == robot.period  # the twin: the command acts in its next step
        robot.round_trip = 0.0042  # what a KST client measures
        assert robot_reaction(robot) == 0.0042
        robot.round_trip = float("nan")  # not measured yet
        assert robot_reaction(robot) == robot.period
