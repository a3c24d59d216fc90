"""The per-cycle record grows past its capacity and keeps every row."""

import numpy as np
import pytest

from safecobot.cell.record import CONTROLLING, CycleRecord


def test_rows_survive_growth():
    rec = CycleRecord(3, capacity=16)
    for i in range(50):
        rec.append(i * 1e-3, 1e-3, np.full(3, i), np.full(3, -i), (i, 0, 0), 0.5, i % 2 == 0, True, CONTROLLING, 4.0)
    assert len(rec) == 50
    assert np.array_equal(rec.column("q")[:, 0], np.arange(50))
    assert np.array_equal(rec.column("goal")[:, 0], np.arange(50))
    assert rec.column("in_zone").sum() == 25
    d = rec.as_dict()
    assert d["qd_cmd"].shape == (50, 3) and d["mode"].dtype == np.int8


def _row(rec, i, evidence=None, limiting=(-1, -1), retreating=False):
    rec.append(i * 1e-3, 1e-3, np.zeros(3), np.zeros(3), (0, 0, 0), 0.5, False, True, CONTROLLING, 4.0, 0.5, 1, 9.0,
               evidence, limiting, retreating)  # fmt: skip


def test_the_shield_evidence_gives_s_p_and_its_terms():
    """S_p = v_h (T_r + T_s) + v_r T_r + B + C + Z_d + Z_r from the recorded inputs, NaN where none."""
    from safecobot.cell.record import EVIDENCE

    rec = CycleRecord(3)
    #          t_r   perc  imu    cycle  robot v_h  v_r  t_s  b     c    z_d   z_r   d_shield
    tracked = (0.05, 0.04, 0.008, 0.001, 0.009, 2.0, 0.5, 0.2, 0.1, 0.1, 0.12, 0.01, 0.3)
    other = (0.05, 0.04, 0.008, 0.001, 0.009, 1.6, 0.0, 0.0, 0.0, 0.8, 0.12, 0.01, 0.9)
    _row(rec, 0, tracked, (3, 1))
    _row(rec, 1)
    _row(rec, 2, other, (6, 5), retreating=True)
    assert len(EVIDENCE) == len(tracked)
    sep = rec.separation()
    assert sep["s_p"][0] == pytest.approx(2.0 * 0.25 + 0.5 * 0.05 + 0.1 + 0.1 + 0.12 + 0.01, rel=1e-6)
    assert sep["s_h"][0] == pytest.approx(0.5, rel=1e-6) and sep["s_r"][0] == pytest.approx(0.025, rel=1e-6)
    assert np.isnan(sep["s_p"][1])
    assert sep["s_p"][2] == pytest.approx(1.6 * 0.05 + 0.8 + 0.12 + 0.01, rel=1e-6)
    d = rec.as_dict()
    assert d["t_r"].dtype == np.float32 and d["s_p"].dtype == np.float32
    assert d["limiting_robot"].tolist() == [3, -1, 6] and d["limiting_human"].tolist() == [1, -1, 5]
    assert d["s_p"][0] == pytest.approx(sep["s_p"][0], rel=1e-6)
    assert d["retreating"].tolist() == [False, False, True]


def test_rows_the_compiled_loop_writes_get_no_evidence():
    rec = CycleRecord(3, capacity=16)
    cols = rec.reserve(20)
    cols["t"][:20] = np.arange(20) * 1e-3  # the compiled loop writes its own columns only
    cols["mode"][:20] = 1
    rec.commit(20)  # the shield's columns hold their no-shield values from the allocation (and the growth)
    assert not rec.column("retreating").any()
    assert np.all(np.isnan(rec.column("t_r"))) and np.all(rec.column("limiting_robot") == -1)
    assert np.all(np.isnan(rec.separation()["s_p"]))
