"""The culling fan kernel: MuJoCo's mj_multiRay readings (distances within 1e-12, same geom ids),
on the idle cell and on random scenes, its culling, the mj_multiRay fallback and its errors."""

import copy
import math

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot._kernel_call import GEOM_TYPE, OK, SHAPE
from safecobot.errors import InputShapeError, InputValueError, NonFiniteError
from safecobot.sim import Coworker, LaserScanner, ScannerConfig, scanner_mjcf_part
from safecobot.sim._ray_fan import (
    RayFan,
    _fan_interval,
    _half_extents,
    _inflate,
    cast_fan,
    fan_castable,
    fan_layout,
    unsupported_geoms,
    visible_geoms,
)
from safecobot.sim.coworker import table_laps
from safecobot.sim.mjcf import CellLayout, load_cell

CUTOFF = 8.0
TIM = math.radians(270.0)


# ---------------------------------------------------------------------------------------------- oracles
def _multiray(mj, d, pnt, vec, geomgroup=None, cutoff=CUTOFF, miss=-1.0):
    """mj_multiRay with hits beyond cutoff made misses (it only promises to skip far geoms)."""
    n = vec.shape[0]
    dist, gid = np.empty(n), np.empty(n, dtype=np.int32)
    group = None if geomgroup is None else np.asarray(geomgroup, dtype=np.uint8)
    mujoco.mj_multiRay(
        mj, d, np.asarray(pnt, float), np.ascontiguousarray(vec).ravel(), group, 1, -1, gid, dist, None, n, cutoff
    )
    none = (gid < 0) | (dist > cutoff)
    return np.where(none, miss, dist), np.where(none, -1, gid).astype(np.int32)


def _single_rays(mj, d, pnt, vec, geomgroup=None, cutoff=CUTOFF):
    """The same with one mj_ray per ray (no culling at all in MuJoCo)."""
    group = None if geomgroup is None else np.asarray(geomgroup, dtype=np.uint8)
    one = np.empty(1, dtype=np.int32)
    out = [(mujoco.mj_ray(mj, d, np.asarray(pnt, float), v.copy(), group, 1, -1, one), int(one[0])) for v in vec]
    dist = np.array([x for x, _ in out])
    gid = np.array([g for _, g in out], dtype=np.int32)
    none = (gid < 0) | (dist > cutoff)
    return np.where(none, -1.0, dist), np.where(none, -1, gid).astype(np.int32)


def _assert_same(got, want):
    np.testing.assert_array_equal(got[1], want[1])
    np.testing.assert_allclose(got[0], want[0], rtol=0.0, atol=1e-12)


def _planar(angles):
    return np.column_stack((np.cos(angles), np.sin(angles), np.zeros(len(angles))))


def _interval(mj, d, g, pnt, cutoff=CUTOFF):
    """The kernel's culling verdict for geom g: (code, lo, hi) of ``_fan_interval``."""
    e = [_inflate(x) for x in _half_extents(mj.geom_type[g], *mj.geom_size[g])]
    return _fan_interval(*(d.geom_xpos[g] - pnt), *d.geom_xmat[g], *e, cutoff)


# ---------------------------------------------------------------------------------------------- (a) idle cell
@pytest.fixture(scope="module")
def cell():
    """The idle cell as `safecobot bench twin` builds it: iiwa 14 at HOME, coworker, scanner site."""
    cw = Coworker(script=table_laps(30.0), seed=0)
    mj, d = load_cell(
        sc.robots.iiwa14("media_flange_electric"),
        CellLayout(),
        parts=(cw.mjcf_part(), scanner_mjcf_part(ScannerConfig())),
    )
    d.qpos[:] = sc.robots.HOME
    # the oracle's copy: robot geoms in group 5, which its geomgroup leaves out
    mo = copy.deepcopy(mj)
    robot = LaserScanner(mj).invisible_geoms()
    mo.geom_group[robot] = 5
    return mj, d, mo, mujoco.MjData(mo), cw, robot


CELL_SCANNERS = {
    "tim571 at calf height": ScannerConfig(range_noise_std=0.0),
    "tim551 at calf height": ScannerConfig(n_beams=271, range_noise_std=0.0),
    "over the table at the robot": ScannerConfig(position=(0.63, 0.0, 1.2), yaw=math.pi, range_noise_std=0.0),
}
TIMES = (0.0, 1.7, 4.0, 6.5, 9.2, 12.0, 15.5, 19.0, 23.3, 28.0)


@pytest.mark.parametrize("name", list(CELL_SCANNERS))
def test_idle_cell_scans_equal_mj_multiray_with_the_robot_in_an_excluded_group(cell, name):
    mj, d, mo, do, cw, robot = cell
    cfg = CELL_SCANNERS[name]
    s = LaserScanner(mj, cfg)
    assert s._fan is not None  # the kernel path, not the fallback
    vec = s._vec.reshape(-1, 3)
    seen, robot_in_the_way = set(), 0
    for t in TIMES:
        cw.apply(d, t)
        mujoco.mj_forward(mj, d)
        do.qpos[:], do.mocap_pos[:], do.mocap_quat[:] = d.qpos, d.mocap_pos, d.mocap_quat
        mujoco.mj_forward(mo, do)
        want = _multiray(mo, do, s.position, vec, (1, 1, 1, 1, 1, 0), cfg.range_max, miss=0.0)
        got = s.cast(d)
        _assert_same(got, want)
        # the previous implementation (mj_multiRay, then mj_ray past the robot) agrees
        old = s._cast_multiray(d)
        np.testing.assert_array_equal(old[1], got[1])
        np.testing.assert_allclose(old[0], got[0], rtol=0.0, atol=1e-8)
        seen |= {s.geom_names[g] for g in got[1][got[1] >= 0]}
        robot_in_the_way += np.isin(_multiray(mj, d, s.position, vec)[1], robot).sum()
    assert not seen & {mj.geom(g).name for g in robot}
    if cfg.position[2] < 0.5:
        assert {"human_leg_left", "human_leg_right"} <= seen
        assert robot_in_the_way == 0
    else:  # at 1.2 m: the robot blocks beams unless made invisible, the coworker's upper body is seen
        assert robot_in_the_way > 50
        assert {"human_torso", "human_upper_arm_left"} & seen


def test_idle_cell_culling_tests_only_the_beams_that_can_hit(cell):
    mj, d, _, _, cw, _ = cell
    cw.apply(d, 3.0)
    mujoco.mj_forward(mj, d)
    s = LaserScanner(mj, ScannerConfig())
    fan = s._fan.fan
    p = s.position

    def interval(name):
        return _interval(mj, d, mj.geom(name).id, p)

    # the scanner lies inside the table's bounding sphere, yet its box puts it in the blind sector
    assert np.linalg.norm(d.geom_xpos[mj.geom("table").id] - p) < mj.geom_rbound[mj.geom("table").id]
    code, lo, hi = interval("table")
    blind_lo = s.yaw + 0.5 * TIM - 2 * math.pi  # the 90 deg blind sector, world frame
    assert code == 1 and blind_lo <= lo < hi <= blind_lo + math.pi / 2
    assert interval("human_torso")[0] == 0  # above the scan plane
    for leg in ("human_leg_left", "human_leg_right"):
        code, lo, hi = interval(leg)
        assert code == 1 and 0.0 < hi - lo < math.radians(10.0)
        hits = np.flatnonzero(s.cast(d)[1] == mj.geom(leg).id)
        a = np.angle(np.exp(1j * (s.angles[hits] + s.yaw - lo)))  # hit beams lie in the interval
        assert hits.size > 3 and np.all((a >= 0) & (a <= hi - lo))
    assert fan[0] == 1.0 and fan[3] == 1.0  # even and planar: beams indexed from angles


# ---------------------------------------------------------------------------------------------- (b) random scene
PNT = np.array([0.1, -0.2, 0.3])
YAW = 0.9 * math.pi  # the main fan looks across the ±180 deg direction
GEOMGROUP = (1, 1, 0, 1, 1, 0)
KINDS = ("box", "capsule", "sphere", "cylinder", "ellipsoid")


def _v(x):
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def _random_size(rng, kind):
    a = rng.uniform(0.05, 0.4, 3)
    return {"box": a, "capsule": a[:2], "sphere": a[:1], "cylinder": a[:2], "ellipsoid": a}[kind]


def _quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _at(r, az, z):
    return PNT + np.array([r * math.cos(az), r * math.sin(az), z - PNT[2]])


def _random_scene(seed=2024):
    """MJCF of a scene around PNT; returns (xml, {category: [geom names]}).

    Angles below are relative to YAW (the main fan spans ±135 deg). The designed geoms sit in
    separate slots of |angle| < 2 rad so that none hides another; the random ones stay out of
    that window unless they are far (beyond the planes).
    """
    rng = np.random.default_rng(seed)
    bodies, cats = [], {}

    def geom(cat, kind, size, pos, quat=(1, 0, 0, 0), extra=""):
        name = f"{cat}_{len(bodies)}"
        cats.setdefault(cat, []).append(name)
        bodies.append(
            f'<body name="b_{name}" pos="{_v(pos)}" quat="{_v(quat)}">'
            f'<geom name="{name}" type="{kind}" size="{_v(size)}" {extra}/></body>'
        )

    while len(cats.get("random", ())) < 45:  # random, many straddling the plane
        r, az = rng.uniform(0.4, 7.9), rng.uniform(-np.pi, np.pi)
        if abs(math.remainder(az - YAW, 2 * math.pi)) < 2.0 and r < 6.5:
            continue
        kind = KINDS[rng.integers(5)]
        geom(
            "random",
            kind,
            _random_size(rng, kind),
            _at(r, az, PNT[2] + rng.uniform(-0.6, 0.6)),
            _quat(rng),
            f'group="{rng.integers(6)}"',
        )
    for az in (math.pi - 0.1, math.pi - 0.02, math.pi, -math.pi + 0.03, -math.pi + 0.12):  # across ±180 deg
        kind = KINDS[rng.integers(5)]
        geom(
            "across",
            kind,
            _random_size(rng, kind),
            _at(rng.uniform(1.0, 4.0), az, PNT[2] + rng.uniform(-0.1, 0.1)),
            _quat(rng),
        )
    for da in (-0.5, 0.0, 0.4):  # in the main fan's blind sector
        geom("behind", "box", (0.3, 0.3, 0.5), _at(2.0, YAW + math.pi + da, PNT[2]), _quat(rng))
    # just off the plane (never hit by a planar fan) ...
    box = (0.1, 0.2, 0.15)
    for k, (kind, size, dz) in enumerate(
        [
            ("sphere", (0.2,), 0.2 + 1e-7),
            ("sphere", (0.2,), -0.2 - 1e-7),
            ("box", box, 0.15 + 1e-9),
            ("box", box, -0.15 - 1e-9),
            ("cylinder", (0.15, 0.1), 0.1 + 1e-9),
            ("capsule", (0.1, 0.2), -0.3 - 1e-9),
        ]
    ):
        geom("off", kind, size, _at(1.2 + 0.4 * k, YAW - 0.6 + 0.25 * k, PNT[2] + dz))
    # ... and just into it, by 1e-9 m
    for k, (kind, size, dz) in enumerate(
        [("box", box, 0.15 - 1e-9), ("box", box, -0.15 + 1e-9), ("cylinder", (0.15, 0.1), 0.1 - 1e-9)]
    ):
        geom("into", kind, size, _at(1.5 + 0.3 * k, YAW + 0.8 + 0.25 * k, PNT[2] + dz))
    # the scanner inside its bounding sphere, outside the box and not in front of it: a wall
    # beside it (scanner at (-1.2, -0.25) in the wall's frame), filling the fan's two ends
    th = YAW + math.radians(108.0)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    geom(
        "around",
        "box",
        (1.5, 0.04, 0.4),
        PNT + np.append(rot @ (1.2, 0.25), 0.0),
        (math.cos(th / 2), 0, 0, math.sin(th / 2)),
    )
    # two identical boxes: equal distances, the lower geom id wins (MuJoCo's loop order)
    for _ in range(2):
        geom("twin", "box", (0.1, 0.15, 0.3), _at(2.2, YAW + 0.6, PNT[2]), (math.cos(0.3), 0, 0, math.sin(0.3)))
    # visibility: alpha 0 in front of a visible box; a material's alpha wins over the geom's
    geom("alpha0", "box", (0.1, 0.3, 0.3), _at(0.8, YAW - 0.2, PNT[2]), extra='rgba="1 0 0 0"')
    geom("shadowed", "box", (0.1, 0.3, 0.3), _at(1.6, YAW - 0.2, PNT[2]))
    geom("mat0", "capsule", (0.1, 0.3), _at(1.3, YAW - 0.5, PNT[2]), extra='rgba="1 0 0 1" material="clear"')
    geom("mat1", "sphere", (0.15,), _at(1.1, YAW - 0.7, PNT[2]), extra='rgba="1 0 0 0" material="solid"')
    # groups: 2 and 5 are not seen; group 9 clamps to 5 (not seen), -3 to 0 (seen); set after compiling
    for k, grp in enumerate((2, 5, 9, -3)):
        geom(f"group{grp}".replace("-", "m"), "cylinder", (0.1, 0.4), _at(1.2, YAW + 1.5 + 0.12 * k, PNT[2]))
    # a rotated body with several offset geoms (MuJoCo's per-body bounding volumes)
    multi = (
        f'<body name="multi" pos="{_v(_at(3.0, YAW - 1.6, PNT[2]))}" quat="{_v(_quat(rng))}">'
        + "".join(
            f'<geom name="multi_{k}" type="{KINDS[k]}" pos="{_v(rng.uniform(-0.6, 0.6, 3))}" '
            f'size="{_v(_random_size(rng, KINDS[k]))}"/>'
            for k in range(5)
        )
        + "</body>"
    )
    cats["multi"] = [f"multi_{k}" for k in range(5)]
    slope = (-0.4 * math.cos(YAW - 0.5), -0.4 * math.sin(YAW - 0.5), 0.9)
    planes = (
        '<geom name="floor" type="plane" size="0 0 1"/>'
        # a finite vertical wall facing the scanner, and a tilted unbounded plane
        f'<geom name="wall" type="plane" pos="{_v(_at(7.0, YAW - 1.2, 1.0))}" size="1.5 1 0.1" '
        f'zaxis="{_v((-math.cos(YAW - 1.2), -math.sin(YAW - 1.2), 0.0))}"/>'
        f'<geom name="slope" type="plane" pos="{_v(_at(6.0, YAW - 0.5, 0.0))}" size="0 0 1" '
        f'zaxis="{_v(slope)}"/>'
    )
    cats["plane"] = ["floor", "wall", "slope"]
    xml = (
        '<mujoco><asset><material name="clear" rgba="1 1 1 0"/><material name="solid" rgba="0 1 0 1"/></asset>'
        f"<worldbody>{planes}{''.join(bodies)}{multi}</worldbody></mujoco>"
    )
    return xml, cats


@pytest.fixture(scope="module")
def scene():
    xml, cats = _random_scene()
    mj = mujoco.MjModel.from_xml_string(xml)
    for grp in (2, 5, 9, -3):
        mj.geom_group[mj.geom(cats[f"group{grp}".replace("-", "m")][0]).id] = grp
    d = mujoco.MjData(mj)
    mujoco.mj_forward(mj, d)
    ids = {cat: {mj.geom(n).id for n in names} for cat, names in cats.items()}
    return mj, d, ids


def _fans():
    rng = np.random.default_rng(5)
    tim811 = YAW + np.linspace(-0.5 * TIM, 0.5 * TIM, 811)
    down = -0.05  # meets the floor 6 m out
    tilted = np.column_stack(
        (math.cos(down) * np.cos(tim811), math.cos(down) * np.sin(tim811), np.full(811, math.sin(down)))
    )
    return {
        "tim571": _planar(tim811),
        "tim551 other yaw": _planar(-2.5 + np.linspace(-0.5 * TIM, 0.5 * TIM, 271)),
        "full circle": _planar(0.123 + np.linspace(-np.pi, np.pi, 1000, endpoint=False)),
        "reversed": _planar(tim811[::-1]),
        "shuffled": _planar(rng.permutation(tim811)),
        "uneven": _planar(rng.uniform(-np.pi, np.pi, 700)),
        "tilted (no culling)": tilted,
    }


FANS = _fans()


@pytest.mark.parametrize("fan_name", list(FANS))
@pytest.mark.parametrize("geomgroup", [None, GEOMGROUP], ids=["all groups", "groups 2 and 5 hidden"])
def test_random_scene_equals_mj_multiray_and_mj_ray(scene, fan_name, geomgroup):
    mj, d, ids = scene
    vec = FANS[fan_name]
    got = RayFan(mj, vec, geomgroup).cast(d, PNT, CUTOFF)
    _assert_same(got, _multiray(mj, d, PNT, vec, geomgroup))
    _assert_same(got, _single_rays(mj, d, PNT, vec, geomgroup))
    gid = got[1]
    hit = set(gid[gid >= 0].tolist())
    assert (gid >= 0).mean() > 0.5 and len(hit) >= 10
    assert not hit & (ids["alpha0"] | ids["mat0"])  # invisible ...
    if fan_name.startswith("tilted"):
        assert "floor" in {mj.geom(g).name for g in hit}
    if fan_name == "tim571":
        assert ids["shadowed"] | ids["mat1"] | ids["into"] | ids["around"] <= hit  # ... so these are seen
        assert ids["across"] & hit and ids["multi"] & hit and {"wall", "slope"} <= {mj.geom(g).name for g in hit}
        assert not hit & (ids["behind"] | ids["off"])
        assert min(ids["twin"]) in hit and max(ids["twin"]) not in hit
        hidden = ids["group2"] | ids["group5"] | ids["group9"]
        if geomgroup is None:
            assert hidden <= hit and ids["groupm3"] <= hit
        else:
            assert not hit & hidden and ids["groupm3"] <= hit


def test_random_scene_exercises_every_culling_case(scene):
    mj, d, ids = scene
    codes = {g: _interval(mj, d, g, PNT) for g in range(mj.ngeom) if mj.geom_type[g] != 0}
    assert {c for c, _, _ in codes.values()} == {0, 1, 2}
    assert [codes[g][0] for g in ids["around"]] == [2]  # inside its sphere, beside its box
    assert all(codes[g][0] == 0 for g in ids["off"] if mj.geom_type[g] == 2)  # spheres 1e-7 m off the plane
    # intervals reaching across ±180 deg, and a geom beyond the cutoff
    assert any(c == 1 and (lo < -math.pi or hi > math.pi) for c, lo, hi in codes.values())
    far = [g for g in ids["random"] if np.linalg.norm(d.geom_xpos[g] - PNT) > 3.0]
    assert any(_interval(mj, d, g, PNT, cutoff=1.0)[0] == 0 and codes[g][0] == 1 for g in far)
    # culling leaves a small share of the (geom, beam) pairs to mju_rayGeom
    width = sum(hi - lo if c == 1 else (2 * math.pi if c == 2 else 0.0) for c, lo, hi in codes.values())
    assert width / (2 * math.pi * len(codes)) < 0.15


def test_bounds_from_sizes_are_mujocos_bounding_sphere_and_box(scene):
    mj, _, _ = scene
    prim = [g for g in range(mj.ngeom) if mj.geom_type[g] != 0]
    assert {int(mj.geom_type[g]) for g in prim} == {2, 3, 4, 5, 6}
    for g in prim:
        e0, e1, e2, rad = _half_extents(mj.geom_type[g], *mj.geom_size[g])
        assert rad == pytest.approx(mj.geom_rbound[g], rel=1e-12)
        np.testing.assert_allclose((e0, e1, e2), mj.geom_aabb[g, 3:], rtol=1e-12)
        np.testing.assert_array_equal(mj.geom_aabb[g, :3], 0.0)


def test_scanner_inside_a_geom_sees_its_inner_surface_on_every_beam():
    vec = FANS["tim571"]
    for kind, size in [
        ("sphere", "0.5"),
        ("box", "0.4 0.3 0.2"),
        ("capsule", "0.3 0.2"),
        ("cylinder", "0.6 0.1"),
        ("ellipsoid", "0.9 0.4 0.2"),
    ]:
        mj = mujoco.MjModel.from_xml_string(
            f'<mujoco><worldbody><geom type="plane" size="0 0 1"/><body pos="{_v(PNT + 0.05)}" quat="0.9 0.1 0.2 0.3">'
            f'<geom name="shell" type="{kind}" size="{size}"/></body>'
            f'<geom type="box" pos="{_v(PNT + (2, 0, 0))}" size="0.2 0.2 0.2"/></worldbody></mujoco>'
        )
        d = mujoco.MjData(mj)
        mujoco.mj_forward(mj, d)
        got = RayFan(mj, vec).cast(d, PNT, CUTOFF)
        _assert_same(got, _multiray(mj, d, PNT, vec))
        assert np.all(got[1] == mj.geom("shell").id) and np.all((got[0] > 0.0) & (got[0] < 1.0))


def test_cutoff_hits_beyond_are_misses_and_hits_at_it_are_kept(scene):
    mj, d, _ = scene
    vec = FANS["full circle"]
    full = RayFan(mj, vec).cast(d, PNT, 100.0)
    for cutoff in (0.5, 2.0, float(np.median(full[0][full[1] >= 0]))):
        got = RayFan(mj, vec).cast(d, PNT, cutoff, miss_distance=0.0)
        _assert_same(got, _multiray(mj, d, PNT, vec, cutoff=cutoff, miss=0.0))
        keep = (full[1] >= 0) & (full[0] <= cutoff)
        np.testing.assert_array_equal(got[1], np.where(keep, full[1], -1))
        assert keep.any() and (~keep & (full[1] >= 0)).any()


def test_moving_geoms_and_edited_visibility_are_seen_at_the_next_cast(scene):
    mj, _d, ids = scene
    mj2, d2 = copy.deepcopy(mj), None
    d2 = mujoco.MjData(mj2)
    vec = FANS["tim571"]
    fan = RayFan(mj2, vec)
    g = next(iter(ids["alpha0"]))
    d2.qpos[:] = 0
    mujoco.mj_forward(mj2, d2)
    before = fan.cast(d2, PNT, CUTOFF)
    mj2.geom_rgba[g, 3] = 1.0  # becomes visible
    mj2.body_pos[mj2.geom_bodyid[next(iter(ids["shadowed"]))]] += (0.0, 0.0, 2.0)  # lifted out of the plane
    mujoco.mj_forward(mj2, d2)
    after = fan.cast(d2, PNT, CUTOFF)
    _assert_same(after, _multiray(mj2, d2, PNT, vec))
    assert g not in before[1] and g in after[1]


# ---------------------------------------------------------------------------------------------- layout
def test_fan_layout_recognises_even_planar_fans():
    by_angle, fan = fan_layout(FANS["tim571"])
    assert fan[0] == 1.0 and fan[3] == 1.0
    assert fan[2] == pytest.approx(TIM / 810) and math.cos(fan[1] - (YAW - 0.5 * TIM)) == pytest.approx(1.0)
    assert np.all(np.diff(by_angle[0]) >= 0) and sorted(by_angle[1].astype(int).tolist()) == list(range(811))
    assert fan_layout(FANS["reversed"])[1][2] == pytest.approx(-TIM / 810)
    for name in ("shuffled", "uneven"):
        assert fan_layout(FANS[name])[1][0] == 0.0
    assert fan_layout(FANS["tilted (no culling)"])[1][3] == 0.0


# ---------------------------------------------------------------------------------------------- fallback
MESH_XML = """<mujoco><asset><mesh name="tet" vertex="0 0 0  0.4 0 0  0 0.4 0  0 0 0.6"/></asset><worldbody>
<geom name="floor" type="plane" size="0 0 1"/>
<geom name="mesh" type="mesh" mesh="tet" pos="1.5 -0.1 0.1" group="{group}" rgba="1 1 1 {alpha}"/>
<geom name="box" type="box" pos="3 0 0.3" size="0.2 0.5 0.5"/></worldbody></mujoco>"""


def _mesh_cell(group=0, alpha=1):
    mj = mujoco.MjModel.from_xml_string(MESH_XML.format(group=group, alpha=alpha))
    d = mujoco.MjData(mj)
    mujoco.mj_forward(mj, d)
    return mj, d


def test_a_visible_mesh_makes_the_scanner_use_mj_multiray():
    mj, d = _mesh_cell()
    cfg = ScannerConfig(position=(0.0, 0.0, 0.3), yaw=0.0, range_noise_std=0.0)
    assert not fan_castable(mj) and unsupported_geoms(mj).tolist() == [mj.geom("mesh").id]
    s = LaserScanner(mj, cfg)
    assert s._fan is None
    got = s.cast(d)
    _assert_same(got, _multiray(mj, d, cfg.position, s._vec.reshape(-1, 3), miss=0.0))
    assert mj.geom("mesh").id in got[1] and mj.geom("box").id in got[1]
    with pytest.raises(InputValueError, match=rf"primitive geoms only: visible geoms \[{mj.geom('mesh').id}\]"):
        RayFan(mj, s._vec.reshape(-1, 3))


@pytest.mark.parametrize("group,alpha,geomgroup", [(3, 1, (1, 1, 1, 0, 1, 1)), (0, 0, None)])
def test_a_mesh_the_scanner_cannot_see_keeps_the_kernel(group, alpha, geomgroup):
    mj, d = _mesh_cell(group, alpha)
    cfg = ScannerConfig(position=(0.0, 0.0, 0.3), yaw=0.0, range_noise_std=0.0, geomgroup=geomgroup)
    s = LaserScanner(mj, cfg)
    assert s._fan is not None and fan_castable(mj, geomgroup)
    got = s.cast(d)
    _assert_same(got, _multiray(mj, d, cfg.position, s._vec.reshape(-1, 3), geomgroup, miss=0.0))
    assert mj.geom("box").id in got[1] and mj.geom("mesh").id not in got[1]


def test_a_mesh_made_visible_later_switches_the_scanner_to_mj_multiray():
    mj, d = _mesh_cell(alpha=0)
    cfg = ScannerConfig(position=(0.0, 0.0, 0.3), yaw=0.0, range_noise_std=0.0)
    s = LaserScanner(mj, cfg)
    fan = s._fan
    mj.geom_rgba[mj.geom("mesh").id, 3] = 1.0
    got = s.cast(d)
    assert s._fan is None
    _assert_same(got, _multiray(mj, d, cfg.position, s._vec.reshape(-1, 3), miss=0.0))
    assert mj.geom("mesh").id in got[1]
    status, g, *_ = fan.cast_status(d, s.position, 8.0)
    assert (status, g) == (GEOM_TYPE, mj.geom("mesh").id)
    with pytest.raises(InputValueError, match=f"geom {g} of type {int(mujoco.mjtGeom.mjGEOM_MESH)} is visible"):
        fan.cast(d, s.position, 8.0)


# ---------------------------------------------------------------------------------------------- errors
def test_visible_geoms_follows_the_material_alpha_rule(scene):
    mj, _, ids = scene
    vis = visible_geoms(mj)
    assert not vis[list(ids["alpha0"] | ids["mat0"])].any() and vis[list(ids["mat1"] | ids["shadowed"])].all()
    vis = visible_geoms(mj, GEOMGROUP)
    assert not vis[list(ids["group2"] | ids["group5"] | ids["group9"])].any() and vis[list(ids["groupm3"])].all()


def test_non_finite_poses_and_origins_raise(scene):
    mj, d, ids = scene
    d2 = copy.copy(d)
    fan = RayFan(mj, FANS["tim571"])
    g = next(iter(ids["random"]))
    d2.geom_xpos[g, 1] = np.nan
    with pytest.raises(NonFiniteError, match=f"geom {g} has a non-finite pose or size .* run mj_kinematics"):
        fan.cast(d2, PNT, CUTOFF)
    d2.geom_xpos[g, 1] = d.geom_xpos[g, 1]
    d2.geom_xmat[g, 4] = np.inf
    with pytest.raises(NonFiniteError, match=f"geom {g} "):
        fan.cast(d2, PNT, CUTOFF)
    d2.geom_xmat[g, 4] = d.geom_xmat[g, 4]
    fan.cast(d2, PNT, CUTOFF)
    with pytest.raises(NonFiniteError, match=r"pnt holds NaN or infinity at flat indices \[1\]"):
        fan.cast(d2, np.array([0.0, np.nan, 0.3]), CUTOFF)
    # an invisible geom's pose is not looked at
    a = next(iter(ids["alpha0"]))
    d2.geom_xpos[a] = np.nan
    _assert_same(fan.cast(d2, PNT, CUTOFF), fan.cast(d, PNT, CUTOFF))


def test_scanner_raises_for_non_finite_geom_poses(cell):
    mj, d, *_ = cell
    d2 = copy.copy(d)
    d2.geom_xpos[mj.geom("human_leg_left").id] = np.nan
    with pytest.raises(NonFiniteError, match=f"geom {mj.geom('human_leg_left').id} has a non-finite pose"):
        LaserScanner(mj).cast(d2)


def test_bad_fans_and_data_raise_typed_errors(scene):
    mj, _d, _ = scene
    vec = FANS["tim571"]
    with pytest.raises(InputShapeError, match=r"vec must have shape \(n, 3\)"):
        RayFan(mj, vec[:, :2])
    with pytest.raises(InputValueError, match="unit vectors"):
        RayFan(mj, 2.0 * vec)
    with pytest.raises(NonFiniteError):
        RayFan(mj, np.where(vec == vec[0, 0], np.nan, vec))
    with pytest.raises(InputShapeError, match="geomgroup must hold 6 flags"):
        RayFan(mj, vec, geomgroup=(1, 1))
    with pytest.raises(InputShapeError, match="allowed must have shape"):
        RayFan(mj, vec, allowed=np.ones(3, bool))
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    with pytest.raises(InputValueError, match="pass the MjData of the model"):
        RayFan(mj, vec).cast(mujoco.MjData(other), PNT, CUTOFF)


def test_origins_are_converted_and_checked(scene):
    mj, d, _ = scene
    fan = RayFan(mj, FANS["tim551 other yaw"])
    want = fan.cast(d, PNT, CUTOFF)
    _assert_same(fan.cast(d, PNT.tolist(), CUTOFF), want)
    _assert_same(fan.cast(d, np.array([PNT[0], 9.0, PNT[1], 9.0, PNT[2]])[::2], CUTOFF), want)  # strided
    with pytest.raises(InputShapeError):
        fan.cast(d, PNT[:2], CUTOFF)


def test_kernel_rejects_inconsistent_shapes_and_layouts(scene):
    mj, d, _ = scene
    fan = RayFan(mj, FANS["tim551 other yaw"])
    fan.cast(d, PNT, CUTOFF)
    args = list(fan._args)
    n = fan.n

    def run(args, dist=None):
        dist = np.empty(n) if dist is None else dist
        return cast_fan(PNT, *args, CUTOFF, -1.0, dist, np.empty(n, np.int32))[0]

    assert run(args) == OK
    assert run(args, dist=np.empty(n - 1)) == SHAPE
    bad = list(args)
    bad[3] = np.asfortranarray(args[3])  # geom_xpos not C-contiguous: read through a pointer
    assert run(bad) == SHAPE
    bad = list(args)
    bad[4] = args[4][:-1]  # one geom short
    assert run(bad) == SHAPE
    assert "inconsistent shapes" in fan.status_detail(SHAPE, -1)
