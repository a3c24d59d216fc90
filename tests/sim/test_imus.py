"""Simulated coworker IMUs (thesis sec. 3.2.2 mountings, reference frame, noise, drift) and the EEF accelerometer."""

import math

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot._kernel_call import NONFINITE, OK
from safecobot.errors import ConfigurationError, InputShapeError, InputTypeError, InputValueError, NonFiniteError
from safecobot.kinematics.rotations import matrix_from_quaternion_wxyz, quaternion_wxyz_from_matrix
from safecobot.sim._sensor_math import imu_orientations
from safecobot.sim.imus import CHEST_MOUNTING_WXYZ, THESIS_IMUS, EefAccelerometer, ImuConfig, ImuSet, ImuSpec
from safecobot.sim.mjcf import MjcfPart, load_cell

ROBOT = sc.robots.iiwa14()
SEGMENTS = ("torso", "upper_arm_left", "forearm_left", "upper_arm_right", "forearm_right")
EXACT = dict(noise_std=0.0, yaw_random_walk=0.0)


def _human_part() -> MjcfPart:
    """Stand-in coworker: mocap capsules with IMU sites (one site offset and turned, as a strap may be)."""
    out = []
    for i, seg in enumerate(SEGMENTS):
        site = "imu_chest" if seg == "torso" else f"imu_{seg}"
        extra = ' pos="0.02 0 0.1" quat="0.9659258 0 0 0.2588190"' if seg == "forearm_left" else ' pos="0.1 0 0"'
        out.append(
            f'<body name="human_{seg}" mocap="true" pos="1.5 {i * 0.3} 1.2">'
            f'<geom name="human_{seg}" type="capsule" size="0.05 0.15" contype="0" conaffinity="0"/>'
            f'<site name="{site}"{extra} size="0.01"/></body>'
        )
    return MjcfPart(worldbody="".join(out))


@pytest.fixture(scope="module")
def cell():
    mj, d = load_cell(ROBOT, actuators=False, parts=(_human_part(),))
    mujoco.mj_forward(mj, d)
    return mj, d


def _random_quats(rng, k):
    q = rng.normal(size=(k, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _pose(mj, d, quats):
    for seg, q in zip(SEGMENTS, quats):
        d.mocap_quat[mj.body_mocapid[mj.body(f"human_{seg}").id]] = q
    mujoco.mj_kinematics(mj, d)


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _qmul(a, b):
    aw, av, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate(([aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)))


def _conj(q):
    return q * np.array([1.0, -1, -1, -1])


def _rotvec(q):
    q = q if q[0] >= 0 else -q
    n = np.linalg.norm(q[1:])
    return np.zeros(3) if n < 1e-15 else 2 * math.atan2(n, q[0]) * q[1:] / n


def test_noise_free_quaternions_are_the_site_orientation_composed_with_reference_and_mounting(cell, rng):
    mj, d = cell
    imus = ImuSet(mj, ImuConfig(reference_yaw=0.6, **EXACT))
    for _ in range(5):
        _pose(mj, d, _random_quats(rng, 5))
        r = imus.read(d)
        assert r.names == ("chest", "upper_arm_left", "forearm_left", "upper_arm_right", "forearm_right")
        for arr in (r.quat_wxyz, r.true_quat_wxyz, r.segment_quat_wxyz):
            assert arr.shape == (5, 4) and np.isfinite(arr).all()
            np.testing.assert_allclose(np.linalg.norm(arr, axis=1), 1.0, atol=1e-14)
            assert np.all(arr[:, 0] >= 0.0)
        np.testing.assert_allclose(r.quat_wxyz, r.true_quat_wxyz, atol=1e-14)
        for k, spec in enumerate(THESIS_IMUS):
            R_ws = d.site_xmat[mj.site(spec.site).id].reshape(3, 3)
            R_mount = matrix_from_quaternion_wxyz(spec.mounting_wxyz)
            np.testing.assert_allclose(
                matrix_from_quaternion_wxyz(r.quat_wxyz[k]), _rz(-0.6) @ R_ws @ R_mount, atol=1e-12
            )
            np.testing.assert_allclose(matrix_from_quaternion_wxyz(r.segment_quat_wxyz[k]), R_ws, atol=1e-12)
        np.testing.assert_allclose(r["chest"], r.quat_wxyz[0])


def test_thesis_mounting_conventions(cell):
    """Upright torso facing +x, left arm hanging (site z down), left forearm held forward (site z = +x)."""
    mj, d = cell
    s = math.sqrt(0.5)
    _pose(mj, d, [(1, 0, 0, 0), (0, 1, 0, 0), (s, 0, s, 0), (0, 1, 0, 0), (s, 0, s, 0)])
    psi = math.radians(35.0)
    r = ImuSet(mj, ImuConfig(reference_yaw=psi, **EXACT)).read(d)
    R = [_rz(psi) @ matrix_from_quaternion_wxyz(q) for q in r.quat_wxyz]  # IMU axes in the world frame
    np.testing.assert_allclose(R[0][:, 0], [0, 0, -1], atol=1e-12)  # chest x points down
    np.testing.assert_allclose(R[0][:, 2], [1, 0, 0], atol=1e-12)  # chest z out of the chest
    np.testing.assert_allclose(R[0][:, 1], [0, 1, 0], atol=1e-12)  # chest y horizontal, coronal plane
    d1, d2 = 0.3, 0.2  # shoulder vector v1 = [-d1, d2, 0]
    np.testing.assert_allclose(R[0] @ [-d1, d2, 0], [0, d2, d1], atol=1e-12)
    np.testing.assert_allclose(R[1][:, 0], [0, 0, -1], atol=1e-12)  # upper arm x along the hanging arm
    np.testing.assert_allclose(R[3][:, 0], [0, 0, -1], atol=1e-12)
    R_site_fl = d.site_xmat[mj.site("imu_forearm_left").id].reshape(3, 3)
    np.testing.assert_allclose(R[2][:, 0], R_site_fl[:, 2], atol=1e-12)  # forearm x along the site z ...
    np.testing.assert_allclose(R[4][:, 0], [1, 0, 0], atol=1e-12)  # ... = forward when held out


def test_calibration_eq_3_15_3_16_recovers_base_orientation_and_is_needed(cell, rng):
    mj, d = cell
    imus = ImuSet(mj, ImuConfig(**EXACT))
    mount = imus.mounting_wxyz
    q_init = _random_quats(rng, 5)
    _pose(mj, d, q_init)
    r0 = imus.read(d)
    q_b_imu_init = [_qmul(g, m) for g, m in zip(r0.segment_quat_wxyz, mount)]  # known calibration pose
    q_ref_b = [_qmul(q, _conj(b)) for q, b in zip(r0.quat_wxyz, q_b_imu_init)]  # eq. 3.15: w_b^ref
    _pose(mj, d, _random_quats(rng, 5))
    d.time = 1.0
    r1 = imus.read(d)
    for k in range(5):
        q_b_imu = _qmul(_conj(q_ref_b[k]), r1.quat_wxyz[k])  # eq. 3.16
        truth = _qmul(r1.segment_quat_wxyz[k], mount[k])
        np.testing.assert_allclose(matrix_from_quaternion_wxyz(q_b_imu), matrix_from_quaternion_wxyz(truth), atol=1e-12)
        # without calibration the error is the reference heading (35 deg about z)
        err = _rotvec(_qmul(truth, _conj(r1.quat_wxyz[k])))
        np.testing.assert_allclose(err, [0, 0, math.radians(35.0)], atol=1e-12)
    d.time = 0.0


def test_heading_drift_rate_and_random_walk_grow_as_configured(cell):
    mj, d = cell
    imus = ImuSet(mj, ImuConfig(yaw_drift_rate=0.01, **EXACT))
    for t in (0.0, 4.0, 10.0):
        d.time = t
        r = imus.read(d)
    np.testing.assert_allclose(r.drift_yaw, 0.1, atol=1e-15)
    for k in range(5):
        err = _rotvec(_qmul(r.quat_wxyz[k], _conj(r.true_quat_wxyz[k])))  # in the reference frame
        np.testing.assert_allclose(err, [0, 0, 0.1], atol=1e-12)
    # random walk: std of the heading after T seconds = sigma sqrt(T), over 400 sensors
    sigma, T, dt = 0.01, 20.0, 0.01
    specs = tuple(ImuSpec(f"s{i}", "imu_chest") for i in range(400))
    imus = ImuSet(mj, ImuConfig(sensors=specs, noise_std=0.0, yaw_random_walk=sigma), seed=5)
    half = None
    for i in range(int(T / dt) + 1):
        d.time = i * dt
        r = imus.read(d)
        if i == int(T / dt) // 4:
            half = r.drift_yaw.std()
    assert r.drift_yaw.std() == pytest.approx(sigma * math.sqrt(T), rel=0.12)
    assert half == pytest.approx(sigma * math.sqrt(T / 4), rel=0.12)
    assert abs(r.drift_yaw.mean()) < 4 * sigma * math.sqrt(T) / 20
    d.time = 0.0
    imus.reset()
    assert not imus.drift_yaw.any()


def test_white_noise_statistics_and_seeding(cell, rng):
    mj, d = cell
    _pose(mj, d, _random_quats(rng, 5))
    sd = math.radians(0.5)
    cfg = ImuConfig(noise_std=sd, yaw_random_walk=0.0)
    imus = ImuSet(mj, cfg, seed=11)
    res = []
    for _ in range(600):
        r = imus.read(d)
        res += [_rotvec(_qmul(_conj(t), m)) for t, m in zip(r.true_quat_wxyz, r.quat_wxyz)]  # sensor frame
    res = np.array(res)
    np.testing.assert_allclose(res.std(axis=0), sd, rtol=0.06)
    np.testing.assert_allclose(res.mean(axis=0), 0.0, atol=4 * sd / math.sqrt(len(res)))
    a, b = ImuSet(mj, cfg, seed=3).read(d), ImuSet(mj, cfg, seed=3).read(d)
    assert np.array_equal(a.quat_wxyz, b.quat_wxyz)
    assert not np.array_equal(a.quat_wxyz, ImuSet(mj, cfg, seed=4).read(d).quat_wxyz)


def test_mount_misalignment_is_fixed_per_sensor_and_recorded(cell, rng):
    mj, d = cell
    _pose(mj, d, _random_quats(rng, 5))
    imus = ImuSet(mj, ImuConfig(mount_misalignment_std=math.radians(3.0), **EXACT), seed=2)
    dev = [
        np.linalg.norm(_rotvec(_qmul(_conj(np.array(s.mounting_wxyz)), m)))
        for s, m in zip(THESIS_IMUS, imus.mounting_wxyz)
    ]
    assert 0.0 < max(dev) < math.radians(15.0)
    r = imus.read(d)
    for k in range(5):
        truth = _qmul(
            _qmul(
                np.array([math.cos(-imus.reference_yaw[k] / 2), 0, 0, math.sin(-imus.reference_yaw[k] / 2)]),
                r.segment_quat_wxyz[k],
            ),
            imus.mounting_wxyz[k],
        )
        np.testing.assert_allclose(
            matrix_from_quaternion_wxyz(r.quat_wxyz[k]), matrix_from_quaternion_wxyz(truth), atol=1e-12
        )
    r2 = imus.read(d)
    np.testing.assert_array_equal(r.quat_wxyz, r2.quat_wxyz)  # no noise, no drift: the mounting stays put


def _reference_kernel(xmat, q_wb, mount, ref_yaw, drift, noise):
    """Plain-numpy oracle of ``imu_orientations`` (rotation matrices, then quaternions)."""
    R_wb = matrix_from_quaternion_wxyz(q_wb)
    meas, true, seg = [], [], []
    for k in range(len(xmat)):
        R_ws = xmat[k].reshape(3, 3)
        R_true = _rz(-ref_yaw[k]) @ R_ws @ matrix_from_quaternion_wxyz(mount[k])
        a = np.linalg.norm(noise[k])
        K = np.array([[0, -noise[k][2], noise[k][1]], [noise[k][2], 0, -noise[k][0]], [-noise[k][1], noise[k][0], 0]])
        R_n = np.eye(3) + (math.sin(a) / a) * K + ((1 - math.cos(a)) / a**2) * K @ K if a > 0 else np.eye(3)
        meas.append(quaternion_wxyz_from_matrix(_rz(drift[k]) @ R_true @ R_n))
        true.append(quaternion_wxyz_from_matrix(R_true))
        seg.append(quaternion_wxyz_from_matrix(R_wb.T @ R_ws))
    return np.array(meas), np.array(true), np.array(seg)


def test_kernel_matches_numpy_reference(rng):
    k = 7
    xmat = np.array([matrix_from_quaternion_wxyz(q).ravel() for q in _random_quats(rng, k)])
    q_wb, mount = _random_quats(rng, 1)[0], _random_quats(rng, k)
    ref_yaw, drift, noise = rng.uniform(-3, 3, k), rng.normal(0, 0.2, k), rng.normal(0, 0.3, (k, 3))
    noise[0] = 0.0
    out = [np.empty((k, 4)) for _ in range(3)]
    sites = rng.permutation(k)  # the IMUs' rows of site_xmat, in any order
    walk = rng.standard_normal(k)
    d0 = drift.copy()
    assert imu_orientations(xmat, sites, q_wb, mount, ref_yaw, drift, 0.01, 0.05, walk, 0.3, noise / 0.3, *out) == OK
    np.testing.assert_allclose(drift, d0 + 0.01 + 0.05 * walk, atol=1e-15)  # the drift advanced first
    for got, want in zip(out, _reference_kernel(xmat[sites], q_wb, mount, ref_yaw, drift, noise)):
        np.testing.assert_allclose(got, want, atol=1e-12)
    xmat[sites[2], 4] = np.nan
    status = imu_orientations(xmat, sites, q_wb, mount, ref_yaw, drift, 0.0, 0.0, walk, 0.3, noise / 0.3, *out)
    assert status == NONFINITE


def test_imu_schedule_and_bad_inputs(cell):
    mj, d = cell
    imus = ImuSet(mj, ImuConfig(rate=100.0))
    n = 0
    for i in range(1000):
        d.time = i * 1e-3
        if imus.is_due(d.time):
            assert imus.read(d).index == n
            n += 1
    assert n == 100
    with pytest.raises(InputValueError, match="time went backwards"):
        d.time = 0.5
        imus.read(d)
    d.time = 0.0
    with pytest.raises(ConfigurationError, match="needs site 'imu_nowhere'"):
        ImuSet(mj, ImuConfig(sensors=(ImuSpec("x", "imu_nowhere"),)))
    with pytest.raises(ConfigurationError, match="norm in"):
        ImuConfig(sensors=(ImuSpec("x", "imu_chest", mounting_wxyz=(3.0, 0, 0, 0)),))
    with pytest.raises(ConfigurationError, match="mounting_wxyz of IMU 'x'"):
        ImuConfig(sensors=(ImuSpec("x", "imu_chest", mounting_wxyz=(1.0, 0, 0)),))
    with pytest.raises(ConfigurationError, match="IMU names must be unique"):
        ImuConfig(sensors=(ImuSpec("x", "imu_chest"), ImuSpec("x", "imu_chest")))
    with pytest.raises(ConfigurationError, match="non-empty tuple of ImuSpec"):
        ImuConfig(sensors=())
    with pytest.raises(ConfigurationError, match="must be finite"):
        ImuConfig(reference_yaw=float("inf"))
    with pytest.raises(ConfigurationError, match="noise_std must be >= 0"):
        ImuConfig(noise_std=-1.0)
    with pytest.raises(ConfigurationError, match="IMU rate must be > 0 Hz"):
        ImuConfig(rate=-5.0)
    with pytest.raises(ConfigurationError, match="must be numbers"):
        ImuConfig(rate="fast")
    with pytest.raises(InputTypeError):
        ImuSet(mj, config="default")
    with pytest.raises(InputValueError, match="pass the MjData of the model the IMUs were built for"):
        imus.read(mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco/>")))
    imus.reset()
    reading = imus.read(d)
    assert reading["chest"].shape == (4,)
    with pytest.raises(InputValueError, match="no IMU named 'elbow'"):
        reading["elbow"]
    assert THESIS_IMUS[0].mounting_wxyz == CHEST_MOUNTING_WXYZ


def test_eef_accelerometer_reads_mujoco_with_noise():
    mj, d = load_cell(ROBOT, actuators=False)
    mj.opt.gravity[:] = 0.0
    d.qpos[:] = sc.robots.HOME
    mujoco.mj_forward(mj, d)
    acc = EefAccelerometer(mj, noise_std=0.0)
    np.testing.assert_allclose(acc.read(d).true_acc, 0.0, atol=1e-12)  # at rest without gravity
    mj.opt.gravity[:] = (0, 0, -9.81)
    d.qvel[:] = 0.5
    mujoco.mj_forward(mj, d)
    adr = mj.sensor_adr[mj.sensor("tcp_acc").id]
    acc = EefAccelerometer(mj, noise_std=0.05, bias=(0.1, 0.0, -0.1), seed=9)
    rs = [acc.read(d) for _ in range(3000)]
    true = d.sensordata[adr : adr + 3]
    assert np.linalg.norm(true) > 1.0
    for r in rs[:3]:
        np.testing.assert_array_equal(r.true_acc, true)
    err = np.array([r.acc - r.true_acc for r in rs])
    np.testing.assert_allclose(err.mean(axis=0), (0.1, 0.0, -0.1), atol=4 * 0.05 / math.sqrt(3000))
    np.testing.assert_allclose(err.std(axis=0), 0.05, rtol=0.06)
    assert not acc.is_due(0.0) and acc.is_due(1e-3)  # 1 kHz schedule after samples at t = 0
    with pytest.raises(ConfigurationError, match="no accelerometer sensor named 'flange_force'"):
        EefAccelerometer(mj, sensor="flange_force")
    with pytest.raises(ConfigurationError, match=r"bias must have shape \(3,\)"):
        EefAccelerometer(mj, bias=(0.0, 0.0))
    with pytest.raises(ConfigurationError, match="noise_std must be >= 0"):
        EefAccelerometer(mj, noise_std=-0.1)
    with pytest.raises(ConfigurationError, match="must be finite"):
        EefAccelerometer(mj, noise_std=float("nan"))


def test_eef_accelerometer_reads_a_twin_sensor_log_like_single_reads():
    from safecobot.sim import TwinRobot

    twin = TwinRobot(ROBOT, q0=sc.robots.HOME)
    twin.command_joint_velocities(np.full(7, 0.2))
    log = np.empty((40, twin.mj.nsensordata))
    twin.step(40, sensor_log=log)
    times = 1e-3 * np.arange(1, 41)
    block = EefAccelerometer(twin.mj, noise_std=0.0, bias=(0.0, 0.0, 0.2), rate=250.0)
    t, acc, true = block.read_log(times, log)
    adr = twin.mj.sensor_adr[twin.mj.sensor("tcp_acc").id]
    rows = [0, *range(3, 40, 4)]  # 250 Hz: nominal times 0, 4, 8 ... ms, each at the first cycle at or after it
    np.testing.assert_allclose(t, times[rows])
    np.testing.assert_array_equal(true, log[rows, adr : adr + 3])
    np.testing.assert_allclose(acc - true, np.tile([0.0, 0.0, 0.2], (len(rows), 1)), atol=1e-15)
    assert np.linalg.norm(true, axis=1).min() > 5.0  # gravity and motion, not zeros
    noisy = EefAccelerometer(twin.mj, noise_std=0.05, seed=4)
    _, acc, true = noisy.read_log(times, log)
    assert 0.02 < np.std(acc - true) < 0.08
    with pytest.raises(InputShapeError):
        noisy.read_log(times[:5], log)
    bad = log.copy()
    bad[8, adr] = np.nan
    with pytest.raises(NonFiniteError):
        EefAccelerometer(twin.mj).read_log(times, bad)
