"""Explicit contact pairs give the contacts MuJoCo's broad-phase filter gives."""

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.sim import Box, CellLayout, Coworker, HoldForearmOut, load_cell
from safecobot.sim.contact_pairs import filtered_geom_pairs, with_explicit_pairs
from safecobot.sim.mjcf import MjcfPart, cell_mjcf

LAYOUT = CellLayout(obstacles=(Box((0.55, 0.0, 1.1), (0.05, 0.3, 0.1), "bar"),))


def _cells():
    cw = Coworker(script=(HoldForearmOut("left", 5.0),), start=(0.7, -0.3, np.pi))
    m = sc.robots.iiwa14()
    filt = load_cell(m, LAYOUT, parts=(cw.mjcf_part(),), explicit_pairs=False)
    expl = load_cell(m, LAYOUT, parts=(cw.mjcf_part(),))
    return cw, filt, expl


def _broadphase_pairs():
    """Geom pairs MuJoCo's own collision pass reports as contacts when every geom has a 100 m margin."""
    cw = Coworker(script=(HoldForearmOut("left", 5.0),), start=(0.7, -0.3, np.pi))
    xml = cell_mjcf(sc.robots.iiwa14(), LAYOUT, parts=(cw.mjcf_part(),)).replace(
        "<default>", '<default><geom margin="100"/>', 1
    )
    mj = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(mj)
    mujoco.mj_forward(mj, d)
    return {tuple(sorted(int(g) for g in c.geom)) for c in d.contact[: d.ncon]}


def test_the_pairs_are_the_ones_the_filter_admits():
    _, (mf, _df), (me, _) = _cells()
    want = _broadphase_pairs()
    got = {tuple(sorted(p)) for p in filtered_geom_pairs(mf)}
    assert got == want
    assert me.npair == len(want) and not me.geom_contype.any() and not me.geom_conaffinity.any()
    names = {mujoco.mj_id2name(mf, mujoco.mjtObj.mjOBJ_GEOM, g) for p in want for g in p}
    assert {"table", "obstacle_bar", "human_forearm_left", "robot_wrist_tool"} <= names
    # the robot stands on the table: its base and first link never touch the world's geoms
    base_geoms = {g for g in range(mf.ngeom) if mf.body(mf.geom_bodyid[g]).name in ("base", "link1")}
    static = {g for g in range(mf.ngeom) if mf.geom_bodyid[g] == 0}
    assert not any(set(p) & base_geoms and set(p) & static for p in want)


def test_contacts_and_motion_equal_with_and_without_the_filter():
    """Drive the arm into the bar and the held forearm: same contacts, same motion."""
    cw, (mf, df), (me, de) = _cells()
    for _mj, d in ((mf, df), (me, de)):
        cw.apply(d, 0.0)
        d.ctrl[:] = [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # from upright, fold onto the bar, the table and the coworker
    seen = set()
    for _ in range(600):
        mujoco.mj_step(mf, df)
        mujoco.mj_step(me, de)
        a = sorted((tuple(sorted(c.geom)), round(c.dist, 9)) for c in df.contact[: df.ncon])
        b = sorted((tuple(sorted(c.geom)), round(c.dist, 9)) for c in de.contact[: de.ncon])
        assert a == b
        seen |= {mf.geom(g).name for c in df.contact[: df.ncon] for g in c.geom}
    assert "obstacle_bar" in seen and "human_upper_arm_right" in seen, seen  # hit the cell and the coworker
    np.testing.assert_allclose(de.qpos, df.qpos, atol=1e-9)
    np.testing.assert_allclose(de.sensordata, df.sensordata, atol=1e-6)


def test_models_it_cannot_convert_exactly_are_kept():
    m = sc.robots.iiwa7()
    unnamed = MjcfPart(worldbody='<geom class="static" type="sphere" size="0.1" pos="0.6 0 1.2"/>')
    xml = cell_mjcf(m, parts=(unnamed,))
    mj = mujoco.MjModel.from_xml_string(xml)
    assert with_explicit_pairs(xml, mj) is mj
    slippery = MjcfPart(
        worldbody='<geom name="ice" class="static" type="sphere" size="0.1" pos="0.6 0 1.2" friction="0.1"/>'
    )
    xml = cell_mjcf(m, parts=(slippery,))
    mj = mujoco.MjModel.from_xml_string(xml)
    assert with_explicit_pairs(xml, mj) is mj
    mj_off, _ = load_cell(m, explicit_pairs=False)
    assert mj_off.npair == 0 and mj_off.geom_contype.any()


@pytest.mark.parametrize("flag", ["mjDSBL_CONTACT"])
def test_disabled_contacts_are_left_alone(flag):
    m = sc.robots.iiwa7()
    xml = cell_mjcf(m)
    mj = mujoco.MjModel.from_xml_string(xml)
    mj.opt.disableflags |= int(getattr(mujoco.mjtDisableBit, flag))
    assert with_explicit_pairs(xml, mj) is mj
