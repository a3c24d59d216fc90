"""The per-cycle record grows past its capacity and keeps every row."""

import numpy as np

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
