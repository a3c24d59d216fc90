"""Appendix C: mounting calibration and gravity compensation with the twin's TCP accelerometer."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputShapeError, NonFiniteError, SingularityError
from safecobot.kinematics.rotations import matrix_from_quaternion_wxyz
from safecobot.perception.accelerometer import calibrate_mounting, compensate_gravity
from safecobot.sim import TwinRobot

MODEL = sc.robots.iiwa14("media_flange_electric")
#: A sensor strapped on crooked: its axes in the TCP (site) frame.
R_SITE_SENSOR = matrix_from_quaternion_wxyz([0.96, 0.12, -0.2, 0.15])


def _pose(x_axis, y_axis, p=(0.4, 0.0, 0.7)):
    T = np.eye(4)
    T[:3, 0], T[:3, 1] = x_axis, y_axis
    T[:3, 2] = np.cross(x_axis, y_axis)
    T[:3, 3] = p
    return T


def _reading_at_rest(T):
    """Mean accelerometer reading (sensor frame) with the TCP held still at pose T."""
    q = sc.kinematics.inverse(MODEL, T, sc.robots.HOME).q
    twin = TwinRobot(MODEL, q0=q)
    twin.command_joint_positions(q)
    twin.step(1500)  # settle
    log = np.empty((200, twin.mj.nsensordata))
    twin.step(200, sensor_log=log)
    adr = twin.mj.sensor("tcp_acc").adr[0]
    return R_SITE_SENSOR.T @ log[:, adr : adr + 3].mean(axis=0), twin


def test_calibration_recovers_a_crooked_mounting():
    f_x, _ = _reading_at_rest(_pose((0, 0, 1), (0, 1, 0)))
    f_y, _ = _reading_at_rest(_pose((1, 0, 0), (0, 0, 1)))
    R = calibrate_mounting(f_x, f_y)
    np.testing.assert_allclose(R, R_SITE_SENSOR.T, atol=2e-3)  # EEF axes in the sensor frame
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_compensated_readings_are_the_tcp_acceleration():
    f_x, _ = _reading_at_rest(_pose((0, 0, 1), (0, 1, 0)))
    f_y, twin = _reading_at_rest(_pose((1, 0, 0), (0, 0, 1)))
    R_s_ef = calibrate_mounting(f_x, f_y)
    adr = twin.mj.sensor("tcp_acc").adr[0]
    t = np.arange(400) * twin.period
    qs, fs = [], []
    q_start = twin.joint_positions()
    for _k, tk in enumerate(t):  # a smooth, fast wave of joints 1, 2 and 4
        target = q_start + 0.15 * np.sin(2 * np.pi * 1.5 * tk) * np.array([1, 0.5, 0, -0.7, 0, 0, 0])
        twin.command_joint_positions(target)
        twin.step()
        qs.append(twin.joint_positions())
        fs.append(R_SITE_SENSOR.T @ twin.data.sensordata[adr : adr + 3])
    qs, fs = np.array(qs), np.array(fs)
    poses = np.array([sc.kinematics.tcp_pose(MODEL, q) for q in qs])
    # the reading after step k is of the state before it (q[k - 1]): gamma[m] belongs to q[m]
    gamma = compensate_gravity(fs[1:], R_s_ef, poses[:-1, :3, :3])
    # reference: the TCP's acceleration by finite differences of its position (a_b[i] at q[i + 1]), sensor frame
    p = poses[:, :3, 3]
    a_b = (p[2:] - 2 * p[1:-1] + p[:-2]) / twin.period**2
    a_s = np.einsum("ij,kmj,km->ki", R_s_ef, poses[1:-1, :3, :3], a_b)
    err = gamma[1:] - a_s
    assert np.abs(a_s).max() > 2.0  # it really moved
    # a few % of difference remain: MuJoCo integrates the servo damping implicitly, so the position
    # differences do not follow exactly the accelerations its accelerometer reports; skip the start-up jerk
    assert np.sqrt(np.mean(err[50:] ** 2)) < 0.05 * np.abs(a_s).max()
    for ax in range(3):
        assert np.corrcoef(gamma[51:, ax], a_s[50:, ax])[0, 1] > 0.98
    at_rest = compensate_gravity(f_y, R_s_ef, sc.kinematics.tcp_pose(MODEL, q_start)[:3, :3])
    np.testing.assert_allclose(at_rest, 0.0, atol=0.05)  # gravity removed


def test_bad_calibration_readings_and_inputs_are_refused():
    with pytest.raises(SingularityError, match="magnitude"):
        calibrate_mounting([0.0, 0.0, 0.1], [0.0, 9.8, 0.0])
    with pytest.raises(SingularityError, match="apart"):
        calibrate_mounting([0.0, 0.0, 9.8], [0.0, 0.1, 9.8])
    with pytest.raises(NonFiniteError):
        calibrate_mounting([np.nan, 0.0, 9.8], [0.0, 9.8, 0.0])
    with pytest.raises(InputShapeError):
        compensate_gravity(np.zeros((4, 2)), np.eye(3), np.eye(3))
    with pytest.raises(InputShapeError):
        compensate_gravity(np.zeros((4, 3)), np.eye(3), np.tile(np.eye(3), (3, 1, 1)))
    with pytest.raises(NonFiniteError):
        compensate_gravity([np.inf, 0, 0], np.eye(3), np.eye(3))
