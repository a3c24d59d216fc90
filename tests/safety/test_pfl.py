"""Transient-contact speed limits (ISO/TS 15066 A.5) and the robot's effective mass from its dynamics."""

import numpy as np
import pytest
from tests.models import MODELS

import safecobot as sc
from safecobot.dynamics import forward_dynamics, gravity_torques, mass_matrix
from safecobot.errors import ConfigurationError, InputShapeError, InputTypeError, InputValueError, NonFiniteError
from safecobot.geometry import capsule_distance
from safecobot.kinematics import capsule_table, jacobian, link_frames
from safecobot.perception import body_dimensions, human_capsules
from safecobot.safety import body_regions as br
from safecobot.safety import (
    capsule_pair_limits,
    effective_mass,
    pfl_speed_limit,
    pfl_speed_limits,
    rough_robot_mass,
    transient_speed_limit,
    zone_speed_limit,
)

# Worked examples of the spec (transient = 2 x Table A.2, m_L = 1 kg, m_R = M/2 + m_L), m/s.
#          F [N], k [N/mm], m_H [kg], iiwa 7 (M = 23.9 kg), iiwa 14 (M = 29.9 kg)
WORKED = [
    (280, 75, 0.6, 1.35, 1.35),  # hand, transient
    (140, 75, 0.6, 0.67, 0.67),  # hand, quasi-static (clamping)
    (320, 40, 2.0, 1.22, 1.20),  # lower arm
    (300, 30, 3.0, 1.11, 1.09),  # upper arm
    (280, 25, 40.0, 0.57, 0.52),  # chest
    (220, 10, 40.0, 0.70, 0.65),  # abdomen
    (260, 60, 75.0, 0.32, 0.29),  # lower leg
]


@pytest.mark.parametrize("row", WORKED)
def test_reproduces_the_worked_examples(row):
    """Agreement to the table's two decimals; the hand rows sit on a rounding edge (1.3445 and
    0.6751 m/s computed), so 0.006 m/s."""
    force, k, m_h, v7, v14 = row
    for moving, expected in ((23.9, v7), (29.9, v14)):
        v = transient_speed_limit(force, k * 1e3, m_h, rough_robot_mass(moving, 1.0))
        assert v == pytest.approx(expected, abs=0.006)


def test_regions_reproduce_the_worked_examples_where_the_force_governs():
    m_r = rough_robot_mass(29.9, 1.0)
    big = 1e-2  # 100 cm^2: the pressure limit never binds
    for name, v in (
        ("hands_fingers", 1.35),
        ("lower_arms_wrists", 1.20),
        ("upper_arms_elbows", 1.09),
        ("chest", 0.52),
        ("abdomen", 0.65),
        ("lower_legs", 0.29),
    ):
        assert zone_speed_limit(name, m_r, contact_area=big) == (pytest.approx(v, abs=0.006), name)


def test_at_one_square_centimetre_the_pressure_governs_the_chest():
    m_r = rough_robot_mass(29.9, 1.0)
    chest = br.region("chest")
    v, name = zone_speed_limit("chest", m_r)
    mu = 1.0 / (1.0 / chest.mass + 1.0 / m_r)
    assert name == "chest" and v == pytest.approx(240.0 / np.sqrt(mu * chest.stiffness))  # 240 N/cm^2 x 1 cm^2
    assert zone_speed_limit("trunk", m_r)[1] == "chest"


def test_head_and_face_are_never_allowed():
    for zone in ("head", "skull_forehead", "face"):
        assert zone_speed_limit(zone, 5.0) == (0.0, zone if zone != "head" else "skull_forehead")
    m = MODELS["iiwa14"]
    q = np.full(7, 0.3)
    assert pfl_speed_limit(m, q, 7, [0.0, 0.0, 0.05], [1.0, 0.0, 0.0], "head") == 0.0
    res = pfl_speed_limits(m, q, np.array([7, 4]), np.zeros((2, 3)) + 0.5, np.eye(3)[:2], np.array([br.HEAD, br.HEAD]))
    assert res.speed.tolist() == [0.0, 0.0]


def test_the_limit_falls_as_the_robot_mass_grows():
    masses = np.geomspace(0.1, 1e4, 60)
    for region in br.REGIONS:
        if not region.permissible:
            continue
        v = transient_speed_limit(region.transient_force, region.stiffness, region.mass, masses)
        assert np.all(np.diff(v) < 0.0)
        rigid = region.transient_force / np.sqrt(region.mass * region.stiffness)
        assert np.all(v > rigid) and transient_speed_limit(
            region.transient_force, region.stiffness, region.mass, np.inf
        ) == pytest.approx(rigid)


def _contacts(model, rng, count):
    q = rng.uniform(model.q_min, model.q_max)
    links = rng.integers(1, model.n + 1, size=count)
    local = rng.uniform(-0.1, 0.1, size=(count, 3))
    normals = rng.normal(size=(count, 3))
    return q, links, local, normals / np.linalg.norm(normals, axis=1, keepdims=True)


@pytest.mark.parametrize("name", ["iiwa14", "iiwa7-media-flange-tool", "random13"])
def test_effective_mass_matches_the_definition_and_forward_dynamics(name):
    """m_R = (n^T J M^-1 J^T n)^-1 and equals force / acceleration of the point pushed from rest."""
    m = MODELS[name]
    rng = np.random.default_rng(7)
    q, links, local, normals = _contacts(m, rng, 6)
    M = mass_matrix(m, q, method="crba")
    for k, p, n in zip(links, local, normals):
        Jv = jacobian(m, q, link=int(k), point=p)[:3]
        expected = 1.0 / float(n @ Jv @ np.linalg.inv(M) @ Jv.T @ n)
        got = effective_mass(m, q, int(k), p, n)
        assert got == pytest.approx(expected, rel=1e-9)
        # a 10 N push along n at the point, from rest: the point accelerates by F / m_R along n
        tau_g = gravity_torques(m, q)
        qdd = forward_dynamics(m, q, np.zeros(m.n), tau_g + Jv.T @ (10.0 * n))
        assert 10.0 / float(n @ Jv @ qdd) == pytest.approx(got, rel=1e-7)


def test_effective_mass_at_the_tcp_matches_pinocchio():
    pin = pytest.importorskip("pinocchio")
    from tests.oracles import pin_mass_matrix, pinocchio_model

    m = MODELS["iiwa7-media-flange-tool"]
    pm, pd = pinocchio_model(m)
    fid = pm.getFrameId("tcp")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, _, _, normals = _contacts(m, rng, 1)
        n = normals[0]
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        J = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        expected = 1.0 / float(n @ J @ np.linalg.solve(pin_mass_matrix(pm, pd, q), J.T @ n))
        assert effective_mass(m, q, m.n, m.tcp_point, n) == pytest.approx(expected, rel=1e-8)


@pytest.mark.parametrize("name", ["iiwa14", "iiwa7-media-flange-tool", "random13"])
def test_the_vectorised_limits_equal_the_one_contact_function(name):
    """The compiled path (GDAHJ, its own Cholesky) against kinematics.jacobian + mass_matrix + numpy."""
    m = MODELS[name]
    rng = np.random.default_rng(11)
    q, links, local, normals = _contacts(m, rng, 12)
    T = link_frames(m, q)
    base = np.einsum("pij,pj->pi", T[links - 1, :3, :3], local) + T[links - 1, :3, 3]
    zones = rng.integers(1, len(br.ZONE_NAMES), size=12)
    res = pfl_speed_limits(m, q, links, base, normals, zones, payload=2.0)
    for i in range(12):
        mr = effective_mass(m, q, int(links[i]), local[i], normals[i], payload=2.0)
        zone = br.ZONE_NAMES[zones[i]]
        v, region = zone_speed_limit(zone, mr)
        assert res.robot_mass[i] == pytest.approx(mr, rel=1e-9)
        assert res.speed[i] == pytest.approx(v, rel=1e-9)
        assert br.REGION_NAMES[res.region[i]] == region
        assert pfl_speed_limit(m, q, int(links[i]), local[i], normals[i], zone, payload=2.0) == pytest.approx(
            v, rel=1e-12
        )


def test_a_payload_is_a_point_mass_at_the_tcp():
    m = MODELS["iiwa7-media-flange-tool"]
    r = 1e-4  # a tiny sphere: with_payload needs a positive-definite inertia
    heavy = m.with_payload(3.0, np.zeros(3), np.eye(3) * 0.4 * 3.0 * r * r)
    rng = np.random.default_rng(5)
    q, links, local, normals = _contacts(m, rng, 5)
    for k, p, n in zip(links, local, normals):
        with_payload = effective_mass(m, q, int(k), p, n, payload=3.0)
        assert with_payload == pytest.approx(effective_mass(heavy, q, int(k), p, n), rel=1e-6)
        assert with_payload >= effective_mass(m, q, int(k), p, n) * (1.0 - 1e-12)
    # a contact at the TCP itself carries at least the payload more
    n = normals[0]
    assert effective_mass(m, q, m.n, m.tcp_point, n, payload=3.0) >= effective_mass(m, q, m.n, m.tcp_point, n) + 3.0


def test_points_that_cannot_move_along_the_normal_are_rigid_not_nan():
    m = MODELS["iiwa14"]
    q = np.zeros(7)
    # on link 1 a point on the joint-1 axis cannot move at all; the base never moves
    res = pfl_speed_limits(
        m,
        q,
        np.array([1, 0]),
        np.array([[0.0, 0.0, 0.2], [0.3, 0.0, 0.1]]),
        np.eye(3)[:2],
        np.array([br.TRUNK, br.FOREARM]),
    )
    assert np.isinf(res.robot_mass).all()
    chest = br.region("chest")
    assert res.speed[0] == pytest.approx(240.0 / np.sqrt(chest.mass * chest.stiffness))
    assert np.isfinite(res.speed).all()
    assert effective_mass(m, q, 1, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]) == np.inf


def test_bad_input_is_refused_with_the_parameter_named():
    m = MODELS["iiwa14"]
    q = np.zeros(7)
    with pytest.raises(InputValueError, match="normal"):
        effective_mass(m, q, 3, [0, 0, 0], [0, 0, 0])
    with pytest.raises(ConfigurationError, match="payload"):
        effective_mass(m, q, 3, [0, 0, 0], [1, 0, 0], payload=-1.0)
    with pytest.raises(InputValueError, match="link"):
        effective_mass(m, q, 8, [0, 0, 0], [1, 0, 0])
    with pytest.raises(NonFiniteError, match="q"):
        effective_mass(m, np.full(7, np.nan), 3, [0, 0, 0], [1, 0, 0])
    with pytest.raises(InputValueError, match="region"):
        pfl_speed_limit(m, q, 3, [0, 0, 0], [1, 0, 0], "elbow")
    with pytest.raises(ConfigurationError, match="contact_area"):
        zone_speed_limit("chest", 10.0, contact_area=0.0)
    with pytest.raises(InputValueError, match="robot_mass"):
        transient_speed_limit(280.0, 75e3, 0.6, 0.0)
    with pytest.raises(InputTypeError, match="robot_mass"):
        zone_speed_limit("chest", "heavy")
    with pytest.raises(InputShapeError, match="broadcast"):
        transient_speed_limit([280.0, 140.0], 75e3, 0.6, [1.0, 2.0, 3.0])
    with pytest.raises(InputValueError, match="stiffness"):
        transient_speed_limit(280.0, 0.0, 0.6, 10.0)
    with pytest.raises(NonFiniteError, match="force"):
        transient_speed_limit(np.nan, 75e3, 0.6, 10.0)
    with pytest.raises(InputValueError, match="links"):
        pfl_speed_limits(m, q, np.array([9]), np.zeros((1, 3)), np.eye(3)[:1], np.array([0]))
    with pytest.raises(InputTypeError, match="links"):
        pfl_speed_limits(m, q, np.array([1.5]), np.zeros((1, 3)), np.eye(3)[:1], np.array([0]))
    with pytest.raises(InputValueError, match="zones"):
        pfl_speed_limits(m, q, np.array([1]), np.zeros((1, 3)), np.eye(3)[:1], np.array([6]))
    assert sc.safety.pfl_speed_limits(
        m, q, np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int)
    ).speed.shape == (0,)


def test_the_vectorised_path_names_bad_arrays_and_takes_any_integer_arrays():
    m = MODELS["iiwa14"]
    q = np.full(7, 0.2)
    links, pts, normals = np.array([3, 7]), np.full((2, 3), 0.4), np.eye(3)[:2].copy()
    zones = np.array([br.TRUNK, br.FOREARM])
    ref = pfl_speed_limits(m, q, links, pts, normals, zones)
    frozen = [a.copy() for a in (q, links, pts, normals, zones)]
    for a in frozen:
        a.setflags(write=False)
    assert np.array_equal(pfl_speed_limits(m, *frozen).speed, ref.speed)
    as_lists = pfl_speed_limits(
        m, q.tolist(), links.astype(np.int32), pts.tolist(), normals.tolist(), zones.astype(np.int8)
    )
    assert np.array_equal(as_lists.speed, ref.speed) and np.array_equal(as_lists.region, ref.region)
    bad = pts.copy()
    bad[1, 2] = np.nan
    with pytest.raises(NonFiniteError, match="points"):
        pfl_speed_limits(m, q, links, bad, normals, zones)
    with pytest.raises(InputValueError, match="normals"):
        pfl_speed_limits(m, q, links, pts, np.zeros((2, 3)), zones)
    with pytest.raises(InputShapeError, match="zones"):
        pfl_speed_limits(m, q, links, pts, normals, zones[:1])
    with pytest.raises(InputShapeError, match="q"):
        pfl_speed_limits(m, q[:6], links, pts, normals, zones)


def test_capsule_pairs_give_each_contact_its_point_zone_and_limit():
    m = MODELS["iiwa14"]
    q = np.array([0.3, 0.6, -0.2, -1.2, 0.1, 0.8, 0.0])
    dims = body_dimensions(50, "male")
    caps = human_capsules(dims, (0.75, 0.1), np.pi, np.tile([0.0, 0.0, -1.0], (2, 2, 1)))
    floor = -0.9  # the robot on a table: the coworker's floor below its base
    human = np.hstack([caps.start[:5], caps.end[:5], caps.radius[:5, None]]) + np.r_[0, 0, floor, 0, 0, floor, 0]
    person = np.r_[human[0, :6], 0.6]  # an untracked person on the same spot
    human = np.vstack([human, person])
    zones = br.table_zones(6, 5)
    head = br.head_start(dims.stature, dims.acromial_height, dims.trochanterion_height, dims.torso_radius)
    res = capsule_pair_limits(m, q, human, zones, head, payload=1.0)
    assert res.speed.shape == (len(m.capsules), 6) and res.point.shape == (len(m.capsules), 6, 3)
    T = link_frames(m, q)
    robot = capsule_table(m, q)
    for i, cap in enumerate(m.capsules):
        for j in range(6):
            d = capsule_distance(robot[i, :3], robot[i, 3:6], robot[i, 6], human[j, :3], human[j, 3:6], human[j, 6])
            assert res.distance[i, j] == pytest.approx(d.distance, abs=1e-12)
            x = res.point[i, j]
            assert np.allclose(x, d.point_1 + robot[i, 6] * d.normal)
            local = T[cap.link - 1, :3, :3].T @ (x - T[cap.link - 1, :3, 3])
            zone = br.ZONE_NAMES[res.zone[i, j]]
            v = pfl_speed_limit(m, q, cap.link, local, res.normal[i, j], zone, payload=1.0)
            assert res.speed[i, j] == pytest.approx(v, rel=1e-9)
    assert set(res.zone[:, 1:5].ravel()) <= {br.UPPER_ARM, br.FOREARM}


def test_a_contact_high_on_an_upright_capsule_meets_the_head():
    m = MODELS["iiwa14"]
    q = np.zeros(7)  # upright: every robot capsule above z = 0
    torso = [0.5, 0.0, -1.0, 0.5, 0.0, -0.4, 0.15]  # axis top 0.6 m above its bottom, below the robot
    human = np.array([torso, torso, torso])
    zones = np.array([br.TRUNK, br.UPPER_ARM, br.PERSON])
    res = capsule_pair_limits(m, q, human, zones, head_from=0.7)
    assert res.zone[0].tolist() == [br.TRUNK, br.UPPER_ARM, br.PERSON] and np.all(res.speed > 0.0)
    res = capsule_pair_limits(m, q, human, zones, head_from=0.7, margin=[0.15, 0.15, 0.15])
    assert np.all(res.zone[:, [0, 2]] == br.HEAD) and np.all(res.speed[:, [0, 2]] == 0.0)
    assert np.all(res.zone[:, 1] == br.UPPER_ARM) and np.all(res.speed[:, 1] > 0.5)
    with pytest.raises(InputShapeError, match="zones"):
        capsule_pair_limits(m, q, human, zones[:2], head_from=0.7)
    with pytest.raises(InputValueError, match="radii"):
        capsule_pair_limits(m, q, np.r_[torso[:6], -0.1][None, :], zones[:1], head_from=0.7)


def test_no_nan_leaves_for_any_finite_contact():
    """Random configurations, points anywhere (on the axes, far away), any link, any zone."""
    rng = np.random.default_rng(21)
    for name in ("iiwa14", "planar6", "random8"):
        m = MODELS[name]
        for _ in range(20):
            q = rng.uniform(m.q_min, m.q_max)
            c = 30
            links = rng.integers(0, m.n + 1, size=c)
            pts = rng.normal(size=(c, 3)) * rng.choice([1e-6, 1.0, 1e3], size=(c, 1))
            normals = rng.normal(size=(c, 3))
            res = pfl_speed_limits(m, q, links, pts, normals, rng.integers(0, 6, size=c), payload=rng.uniform(0, 5))
            assert np.all(np.isfinite(res.speed)) and np.all(res.speed >= 0.0)
            assert np.all(res.robot_mass > 0.0) and not np.any(np.isnan(res.robot_mass))
            assert np.all((res.region >= 0) & (res.region < len(br.REGIONS)))
