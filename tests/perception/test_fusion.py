"""Fusion of the real laser pipeline and calibrated IMUs on the twin: accuracy, velocity, staleness, people."""

import math

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ConfigurationError, InputTypeError, InputValueError, NonFiniteError
from safecobot.perception import body_dimensions
from safecobot.perception.fusion import FusionConfig, HumanPoseEstimator, relative_velocity
from safecobot.perception.imu_calibration import IMU_NAMES, calibrate_imus, calibration_pose_orientations
from safecobot.perception.laser import LaserConfig, LaserDetections, LaserPipeline, PersonDetection
from safecobot.sim import (
    CellLayout,
    Coworker,
    ImuSet,
    LaserScanner,
    ScannerConfig,
    Stand,
    TwinRobot,
    Walk,
    scanner_mjcf_part,
)

DIMS = body_dimensions(50, "male")
LAYOUT = CellLayout()
BASE = LAYOUT.robot_base()
START = (1.6, 1.1, math.pi)


def _run(script, duration, drop_laser=(), drop_imu=None):
    """Run the cell; returns [(t, pose, truth start (7,3), truth end (7,3))] at 100 Hz after calibration."""
    cfg = ScannerConfig.at_table_corner(LAYOUT)
    cw = Coworker(DIMS, script, seed=2, start=START)
    twin = TwinRobot(sc.robots.iiwa14(), LAYOUT, parts=(scanner_mjcf_part(cfg),), coworker=cw, q0=sc.robots.HOME)
    twin.command_joint_positions(sc.robots.HOME)
    scanner, imus = LaserScanner(twin.mj, cfg, seed=2), ImuSet(twin.mj, seed=2)
    pipe = LaserPipeline(
        scanner.angles, LaserConfig(), scanner_in_base=(cfg.position[0] - BASE[0], cfg.position[1] - BASE[1], cfg.yaw)
    )
    calib, est, out = [], None, []
    for _k in range(int(duration * 100)):
        twin.step(10)
        t = twin.time()
        if scanner.is_due(t) or scanner.next_time < t:
            scan = scanner.scan(twin.data)
            det = pipe.process(scan.ranges, t)
            if est is not None and not any(a <= t < b for a, b in drop_laser):
                est.update_laser(det)
        r = imus.read(twin.data)
        if t < 0.5:
            calib.append(r.quat_wxyz)
            continue
        if est is None:
            cal = calibrate_imus(np.mean(calib, axis=0), calibration_pose_orientations(DIMS, START[2]))
            est = HumanPoseEstimator(DIMS, cal, FusionConfig(floor_z=-LAYOUT.table_height))
            continue
        if drop_imu is not None and drop_imu[1] <= t < drop_imu[2]:
            keep = [n for n in IMU_NAMES if n != drop_imu[0]]
            est.update_imus(t, r.quat_wxyz[[IMU_NAMES.index(n) for n in keep]], which=keep)
        else:
            est.update_imus(t, r.quat_wxyz)
        s, e, _ = cw.capsules(t - twin.period)
        out.append((t, est.estimate(t), s - BASE, e - BASE))
    return out


def test_fresh_estimates_follow_the_coworker():
    rows = _run((Stand(1.5), Walk(((2.4, 1.6), (2.0, 2.4)), speed=0.8), Stand(1.0)), 4.5)
    fresh = [(p, s, e) for t, p, s, e in rows if p.fresh]
    assert len(fresh) > 0.9 * len(rows)
    torso = np.array([np.linalg.norm(p.capsules.start[0, :2] - s[0, :2]) for p, s, e in fresh])
    limbs = np.array([np.linalg.norm(p.capsules.end[1:5] - e[1:5], axis=1) for p, s, e in fresh])
    assert np.sqrt(np.mean(torso**2)) < 0.05 and np.sqrt(np.mean(limbs**2)) < 0.05
    p = fresh[-1][0]
    assert p.capsules.names == ("torso", "upper_arm_left", "forearm_left", "upper_arm_right", "forearm_right")
    assert 0.0 <= p.latency_s < 0.2 and p.track_id is not None and p.others == ()


def test_walking_velocity_and_relative_velocity():
    rows = _run((Stand(1.0), Walk(((2.6, 2.6),), speed=0.8), Stand(0.5)), 3.2)
    direction = np.array([2.6 - START[0], 2.6 - START[1]])
    direction /= np.linalg.norm(direction)
    walking = [p for t, p, s, e in rows if 2.0 < t < 2.6 and p.fresh]
    assert walking
    v = np.array([p.velocity_start[0, :2] for p in walking])
    np.testing.assert_allclose(v.mean(axis=0), 0.8 * direction, atol=0.12)
    p = walking[-1]
    np.testing.assert_allclose(relative_velocity(p, 0, 0.5, np.zeros(3)), -p.velocity_at(0, 0.5))
    np.testing.assert_allclose(p.velocity_at(2, 1.0), p.velocity_end[2])
    with pytest.raises(InputValueError, match=r"capsule must be 0\.\.4, got 5"):
        p.velocity_at(5, 0.5)
    with pytest.raises(InputValueError, match=r"s must lie in \[0, 1\], got 1.5"):
        p.velocity_at(0, 1.5)


def test_stale_laser_and_imu_are_flagged_never_silently_reused():
    rows = _run((Stand(3.0),), 3.0, drop_laser=[(1.5, 2.2)], drop_imu=("forearm_right", 2.4, 2.7))
    by_t = {round(t, 2): p for t, p, s, e in rows}
    assert by_t[1.4].fresh and not by_t[1.4].stale
    late = by_t[2.0]  # 0.5 s without a scan
    assert not late.fresh and late.stale == ("laser",) and late.age_s["laser"] > 0.2
    assert late.capsules is not None  # still the last pose, flagged
    assert by_t[2.35].fresh  # scans back
    imu = by_t[2.6]
    assert not imu.fresh and imu.stale == ("forearm_right",) and imu.age_s["forearm_right"] > 0.05
    assert by_t[2.9].fresh


def test_missing_sources_and_the_choice_of_the_coworker():
    cal = calibrate_imus(calibration_pose_orientations(DIMS, 0.0), calibration_pose_orientations(DIMS, 0.0))
    est = HumanPoseEstimator(DIMS, cal)
    p = est.estimate(0.0)
    assert p.capsules is None and not p.fresh and set(p.missing) == {"laser", *IMU_NAMES}

    def person(track, xy):
        return PersonDetection(track, np.array(xy, float), np.array(xy, float), np.zeros((2, 2)), 2, 1.0, np.zeros(2))

    def det(t, *people):
        return LaserDetections(t, tuple(people), 811, 20, np.zeros((0, 2)))

    est.update_laser(det(0.1, person(7, (2.0, 0.0)), person(3, (1.0, 0.5))))  # first sight: nearest the robot
    est.update_imus(0.1, calibration_pose_orientations(DIMS, 0.0))
    p = est.estimate(0.1)
    assert p.fresh and p.track_id == 3 and len(p.others) == 1
    np.testing.assert_allclose(p.capsules.start[0, :2], (1.0, 0.5))
    assert p.others[0].radius[0] == pytest.approx(DIMS.torso_radius + DIMS.d3 + DIMS.d4)
    est.update_laser(det(0.2, person(7, (2.0, 0.0)), person(3, (0.4, 0.5))))  # followed by track, not distance
    assert est.estimate(0.2).track_id == 3
    est.update_laser(det(0.3, person(9, (0.5, 0.6))))  # track ended: re-acquired nearby
    assert est.estimate(0.3).track_id == 9
    est.update_laser(det(0.4, person(11, (3.0, 3.0))))  # far away: the coworker is lost
    p = est.estimate(0.4)
    assert not p.present and not p.fresh and len(p.others) == 1
    with pytest.raises(InputValueError, match="older than the previous one"):
        est.update_laser(det(0.35))  # time went backwards
    with pytest.raises(InputValueError, match="unknown IMU 'elbow'"):
        est.update_imus(0.5, np.zeros((1, 4)) + 1.0, which=["elbow"])
    with pytest.raises(NonFiniteError):
        est.estimate(math.nan)
    with pytest.raises(InputTypeError):
        HumanPoseEstimator(DIMS, "calibration")
    with pytest.raises(ConfigurationError, match="FusionConfig: laser_max_age_s"):
        FusionConfig(laser_max_age_s=0.0)
    with pytest.raises(ConfigurationError, match="finite numbers"):
        FusionConfig(floor_z=np.nan)


def test_laser_filter_delay_is_the_mean_lag_of_eq_3_11():
    from safecobot.perception.fusion import laser_filter_delay

    # impulse response of r = a m + (1 - a) r_prev: weights a (1 - a)^k, mean lag (1 - a)/a samples
    a, rate = 0.7, 15.0
    k = np.arange(200)
    w = a * (1 - a) ** k
    assert laser_filter_delay(a, rate) == pytest.approx(np.sum(k * w) / np.sum(w) / rate)
    assert laser_filter_delay(1.0, rate) == 0.0
    with pytest.raises(InputValueError, match=r"alpha must lie in \(0, 1\]"):
        laser_filter_delay(0.0, rate)
