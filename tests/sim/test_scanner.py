"""The simulated TiM5xx: geometry of the readings, no-echo zeros, robot invisibility, timing, noise."""

import math

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ConfigurationError, InputTypeError, InputValueError, NonFiniteError
from safecobot.sim.mjcf import Box, CellLayout, MjcfPart, load_cell
from safecobot.sim.scanner import LaserScanner, ScannerConfig, scanner_mjcf_part

LEG_R, LEG_HALF = 0.06, 0.40
ROBOT = sc.robots.iiwa14()
FAR = (20.0, 20.0, 0.45)  # parking spot outside the range


def _human_part() -> MjcfPart:
    """Stand-in coworker: two vertical leg capsules and a torso above the scan plane (mocap)."""
    legs = "".join(
        f'<body name="human_leg_{s}" mocap="true" pos="{FAR[0]} {FAR[1] + i} {LEG_HALF + 0.05}">'
        f'<geom name="human_leg_{s}" type="capsule" size="{LEG_R} {LEG_HALF}" contype="0" conaffinity="0"/></body>'
        for i, s in enumerate(("left", "right"))
    )
    torso = (
        '<body name="human_torso" mocap="true" pos="20 22 1.3">'
        '<geom name="human_torso" type="capsule" size="0.15 0.3" contype="0" conaffinity="0"/></body>'
    )
    return MjcfPart(worldbody=legs + torso)


def _cell(layout=CellLayout(), parts=()):
    mj, d = load_cell(ROBOT, layout, actuators=False, parts=(_human_part(), *parts))
    mujoco.mj_forward(mj, d)
    return mj, d


def _place(mj, d, body, pos):
    d.mocap_pos[mj.body_mocapid[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, body)]] = pos
    mujoco.mj_kinematics(mj, d)


@pytest.fixture(scope="module")
def cell():
    return _cell()


def _exact(n_beams=811, **kw):
    return ScannerConfig(n_beams=n_beams, range_noise_std=0.0, **kw)


@pytest.mark.parametrize("n_beams", [271, 811])
def test_leg_capsule_gives_the_analytic_ranges_and_angles(cell, n_beams):
    mj, d = cell
    cfg = _exact(n_beams)
    sc_ = LaserScanner(mj, cfg)
    k0 = n_beams // 2 + n_beams // 9  # a beam some 30 deg left of the middle
    theta0, dist = sc_.angles[k0], 2.0
    centre = np.array(cfg.position) + dist * np.array([math.cos(cfg.yaw + theta0), math.sin(cfg.yaw + theta0), 0])
    _place(mj, d, "human_leg_left", (centre[0], centre[1], LEG_HALF + 0.05))
    _place(mj, d, "human_leg_right", FAR)
    scan = sc_.scan(d)
    # the beam aimed at the axis: range = distance - radius, exactly
    assert scan.ranges[k0] == pytest.approx(dist - LEG_R, abs=1e-9)
    assert scan.hit_names[k0] == "human_leg_left"
    # every beam: ray-circle intersection r = D cos(a) - sqrt(R^2 - D^2 sin^2(a)), a = theta - theta0
    a = scan.angles - theta0
    disc = LEG_R**2 - (dist * np.sin(a)) ** 2
    hits = (disc > 0) & (np.cos(a) > 0)
    expected = np.where(hits, dist * np.cos(a) - np.sqrt(np.clip(disc, 0, None)), 0.0)
    np.testing.assert_allclose(scan.ranges, expected, atol=1e-9)
    assert np.array_equal(scan.ranges, scan.true_ranges)
    assert abs(hits.sum() - 2 * math.asin(LEG_R / dist) / (math.radians(270) / (n_beams - 1))) <= 1
    names = scan.hit_names
    assert {names[i] for i in np.flatnonzero(hits)} == {"human_leg_left"}
    assert set(scan.hit_geom[~hits].tolist()) == {-1}
    # the world-frame points of the echoes lie on the leg's surface
    pts = scan.points("world")
    np.testing.assert_allclose(np.linalg.norm(pts - centre[:2], axis=1), LEG_R, atol=1e-9)
    with pytest.raises(InputValueError, match="frame must be 'scanner' or 'world'"):
        scan.points("base")


def test_two_legs_noisy_within_noise_and_nothing_else_seen(cell):
    mj, d = cell
    cfg = ScannerConfig(n_beams=811)
    s = LaserScanner(mj, cfg, seed=3)
    p = np.array(cfg.position)
    for side, (r, th) in {"left": (1.5, 0.2), "right": (1.7, -0.1)}.items():
        _place(mj, d, f"human_leg_{side}", (p[0] + r * math.cos(cfg.yaw + th), p[1] + r * math.sin(cfg.yaw + th), 0.45))
    scan = s.scan(d)
    seen = set(scan.hit_names) - {""}
    assert seen == {"human_leg_left", "human_leg_right"}
    v = scan.valid
    assert np.array_equal(v, scan.true_ranges > 0)
    assert np.abs(scan.ranges[v] - scan.true_ranges[v]).max() < 5 * 0.02
    # the nearest echo of each leg is near distance - radius
    for side, r in (("left", 1.5), ("right", 1.7)):
        mask = np.array([n == f"human_leg_{side}" for n in scan.hit_names])
        assert scan.true_ranges[mask].min() == pytest.approx(r - LEG_R, abs=2e-4)


def test_beams_missing_everything_or_beyond_range_read_zero(cell):
    mj, d = cell
    cfg = ScannerConfig(n_beams=271, range_max=8.0)
    s = LaserScanner(mj, cfg, seed=1)
    p = np.array(cfg.position)
    _place(mj, d, "human_leg_left", (p[0] + 8.5 * math.cos(cfg.yaw), p[1] + 8.5 * math.sin(cfg.yaw), 0.45))
    _place(mj, d, "human_leg_right", FAR)
    scan = s.scan(d)
    assert np.all(scan.ranges == 0.0) and np.all(scan.true_ranges == 0.0)
    assert np.all(scan.hit_geom == -1) and set(scan.hit_names) == {""}
    # the same leg at 7.5 m is seen
    _place(mj, d, "human_leg_left", (p[0] + 7.5 * math.cos(cfg.yaw), p[1] + 7.5 * math.sin(cfg.yaw), 0.45))
    scan = s.scan(d)
    assert scan.true_ranges[135] == pytest.approx(7.5 - LEG_R, abs=1e-9)
    assert 0.0 < scan.ranges[135] <= 8.0
    _place(mj, d, "human_leg_left", FAR)


def test_objects_closer_than_range_min_read_zero_but_are_in_the_truth(cell):
    mj, d = cell
    cfg = _exact(271)
    p = np.array(cfg.position)
    _place(mj, d, "human_leg_left", (p[0] + 0.09 * math.cos(cfg.yaw), p[1] + 0.09 * math.sin(cfg.yaw), 0.45))
    scan = LaserScanner(mj, cfg).scan(d)
    assert scan.true_ranges[135] == pytest.approx(0.03, abs=1e-9)
    assert scan.ranges[135] == 0.0 and scan.hit_names[135] == "human_leg_left"
    _place(mj, d, "human_leg_left", FAR)


def test_robot_geoms_are_never_seen_the_wall_behind_them_is():
    layout = CellLayout(obstacles=(Box((-1.6, 0.0, 1.3), (0.1, 1.0, 0.5), "wall"),))
    mj, d = _cell(layout)
    # scan plane at 1.3 m, outside the +x table face, looking at the robot (base axis at x = y = 0)
    cfg = _exact(811, position=(0.63, 0.0, 1.3), yaw=math.pi)
    s = LaserScanner(mj, cfg)
    robot = {i for i in range(mj.ngeom) if mj.geom(i).name.startswith("robot_")}
    assert set(s.invisible_geoms().tolist()) == robot
    gid = np.zeros(1, np.int32)
    assert mj.geom(0).name == "floor"
    hit = mujoco.mj_ray(mj, d, np.array(cfg.position), np.array([-1.0, 0, 0]), None, 1, -1, gid)
    assert mj.geom(int(gid[0])).name.startswith("robot_") and hit < 1.0  # the robot is in the way ...
    scan = s.scan(d)
    assert scan.ranges[405] == pytest.approx(0.63 + 1.5, abs=1e-9)  # ... but the scanner sees the wall
    assert scan.hit_names[405] == "obstacle_wall"
    assert not robot & set(scan.hit_geom.tolist())


@pytest.mark.parametrize("n_beams,step_deg", [(271, 1.0), (811, 1.0 / 3.0)])
def test_beam_count_and_angles(cell, n_beams, step_deg):
    mj, _ = cell
    s = LaserScanner(mj, ScannerConfig(n_beams=n_beams))
    a = np.degrees(s.angles)
    assert a.shape == (n_beams,)
    assert a[0] == pytest.approx(-135.0) and a[-1] == pytest.approx(135.0) and a[n_beams // 2] == pytest.approx(0.0)
    np.testing.assert_allclose(np.diff(a), step_deg, atol=1e-9)


def test_scans_are_due_at_15_hz(cell):
    mj, d = cell
    s = LaserScanner(mj, ScannerConfig(n_beams=271), seed=0)
    times = []
    for k in range(2000):  # 2 s at 1 kHz
        d.time = k * 1e-3
        if s.is_due(d.time):
            scan = s.scan(d)
            times.append((scan.index, scan.time))
    assert len(times) == 30
    idx, t = np.array(times).T
    np.testing.assert_array_equal(idx, np.arange(30))
    nominal = idx / 15.0
    assert np.all(t >= nominal - 1e-12) and np.all(t - nominal < 1e-3 + 1e-12)  # first step at/after k/15
    assert s.next_time == pytest.approx(30 / 15.0)
    d.time = 0.0


def test_range_noise_statistics_and_seeding():
    layout = CellLayout(obstacles=(Box((3.0, 3.0, 0.5), (1.0, 1.0, 0.5), "block"),))
    mj, d = _cell(layout)
    cfg = ScannerConfig(n_beams=271)
    s = LaserScanner(mj, cfg, seed=42)
    res = []
    for _ in range(60):
        scan = s.scan(d)
        v = scan.true_ranges > 0
        assert v.sum() > 30
        res.append(scan.ranges[v] - scan.true_ranges[v])
    res = np.concatenate(res)
    assert res.size > 2000
    assert abs(res.mean()) < 3 * 0.02 / math.sqrt(res.size)
    assert res.std() == pytest.approx(0.02, rel=0.05)
    a, b = LaserScanner(mj, cfg, seed=7).scan(d), LaserScanner(mj, cfg, seed=7).scan(d)
    assert np.array_equal(a.ranges, b.ranges)
    assert not np.array_equal(a.ranges, LaserScanner(mj, cfg, seed=8).scan(d).ranges)


def test_dropout_bias_and_limits():
    layout = CellLayout(obstacles=(Box((3.0, 3.0, 0.5), (1.0, 1.0, 0.5), "block"),))
    mj, d = _cell(layout)
    cfg = ScannerConfig(n_beams=811, range_noise_std=0.0, range_bias=0.05, dropout=0.25)
    scans = [LaserScanner(mj, cfg, seed=s).scan(d) for s in range(20)]
    hit = np.concatenate([sc_.true_ranges > 0 for sc_ in scans])
    echo = np.concatenate([sc_.valid for sc_ in scans])
    assert not (echo & ~hit).any()
    assert 1 - echo[hit].mean() == pytest.approx(0.25, abs=0.02)
    r, t = np.concatenate([s.ranges for s in scans]), np.concatenate([s.true_ranges for s in scans])
    np.testing.assert_allclose(r[echo], t[echo] + 0.05, atol=1e-12)
    for scan in scans:
        assert np.isfinite(scan.ranges).all() and np.isfinite(scan.true_ranges).all()
        assert np.all((scan.ranges == 0) | ((scan.ranges >= cfg.range_min) & (scan.ranges <= cfg.range_max)))


def test_default_pose_is_at_the_table_corner_and_the_visual_site_changes_nothing(cell):
    cfg = ScannerConfig.at_table_corner(CellLayout(), corner=(1, 1), height=0.3, clearance=0.03)
    assert cfg.position == pytest.approx(ScannerConfig().position) and cfg.yaw == pytest.approx(math.pi / 4)
    c2 = ScannerConfig.at_table_corner(CellLayout(), corner=(-1, 1))
    assert c2.position[:2] == pytest.approx((-0.63, 0.63)) and c2.yaw == pytest.approx(3 * math.pi / 4)
    mj, d = cell
    _place(mj, d, "human_leg_left", FAR)
    _place(mj, d, "human_leg_right", FAR)
    empty = LaserScanner(mj, _exact()).scan(d)
    assert not empty.valid.any()  # the table sits in the 90 deg blind sector
    mj2, d2 = _cell(parts=(scanner_mjcf_part(cfg),))
    site = mj2.site("scanner")
    np.testing.assert_allclose(d2.site_xpos[site.id], cfg.position, atol=1e-12)
    np.testing.assert_allclose(
        d2.site_xmat[site.id].reshape(3, 3)[:, 0], [math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-12
    )
    assert LaserScanner(mj2, cfg).mjcf_part().worldbody == scanner_mjcf_part(cfg).worldbody
    assert not LaserScanner(mj2, _exact()).scan(d2).valid.any()


BAD_CONFIGS = [
    ("n_beams must be one of", dict(n_beams=300)),
    ("n_beams must be one of", dict(n_beams=271.0)),
    (r"position must have shape \(3,\)", dict(position=(0.0, 0.0))),
    ("must be finite", dict(yaw=float("nan"))),
    ("must be numbers", dict(range_max="far")),
    ("range_min < range_max", dict(range_min=9.0, range_max=8.0)),
    ("range_noise_std must be >= 0 m", dict(range_noise_std=-0.01)),
    (r"dropout must be a probability in \[0, 1\)", dict(dropout=1.0)),
    ("scan rate must be > 0 Hz", dict(rate=0.0)),
    ("geomgroup must hold 6 flags", dict(geomgroup=(1, 1))),
]


@pytest.mark.parametrize("what,kwargs", BAD_CONFIGS)
def test_bad_configs_raise_configuration_errors(what, kwargs):
    with pytest.raises(ConfigurationError, match=what):
        ScannerConfig(**kwargs)


def test_bad_inputs_raise_typed_errors(cell):
    mj, _d = cell
    with pytest.raises(ConfigurationError, match="corner must be a pair of signs"):
        ScannerConfig.at_table_corner(corner=(2, 1))
    with pytest.raises(ConfigurationError, match="clearance must be > 0 m"):
        ScannerConfig.at_table_corner(clearance=0.0)
    with pytest.raises(InputTypeError):
        LaserScanner("not a model")
    with pytest.raises(InputTypeError):
        LaserScanner(mj, config={"n_beams": 271})
    s = LaserScanner(mj)
    with pytest.raises(NonFiniteError):
        s.is_due(float("nan"))
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    with pytest.raises(InputValueError, match="pass the MjData of the model the scanner was built for"):
        s.scan(mujoco.MjData(other))
