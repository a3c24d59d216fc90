"""Recorder: series of different rates and shapes and events survive a save/load round trip."""

import numpy as np
import pytest

from safecobot.errors import InputShapeError, NonFiniteError
from safecobot.sim.recorder import Recorder, load_recording


def test_round_trip(tmp_path):
    rec = Recorder()
    buf = np.zeros(7)
    for k in range(100):
        buf[:] = k  # the recorder copies: reusing the buffer must not alias samples
        rec.record("joints", k * 1e-3, buf)
        if k % 10 == 0:
            rec.record("scan", k * 1e-3, np.full((3, 2), k))
    rec.event(0.05, "mode", to="avoid", distance=0.31)
    path = rec.save(tmp_path / "run.npz")
    loaded = load_recording(path)
    assert loaded["joints"].values.shape == (100, 7)
    np.testing.assert_array_equal(loaded["joints"].values[:, 0], np.arange(100))
    np.testing.assert_allclose(loaded["scan"].t, np.arange(0, 100, 10) * 1e-3)
    assert loaded["scan"].values.shape == (10, 3, 2)
    assert loaded.events == [{"t": 0.05, "kind": "mode", "to": "avoid", "distance": 0.31}]


def test_inconsistent_samples_are_refused():
    rec = Recorder()
    rec.record("x", 0.0, [1.0, 2.0])
    with pytest.raises(InputShapeError):
        rec.record("x", 0.1, [1.0])
    with pytest.raises(NonFiniteError):
        rec.record("x", float("nan"), [1.0, 2.0])


def test_blocks_and_single_samples_make_one_series(tmp_path):
    rec = Recorder()
    rec.record("acc", 0.0, [1.0, 2.0, 3.0])
    block = np.arange(12.0).reshape(4, 3)
    rec.record_block("acc", [0.001, 0.002, 0.003, 0.004], block)
    block[:] = -1.0  # the recorder keeps its own copy
    s = load_recording(rec.save(tmp_path / "r.npz"))["acc"]
    np.testing.assert_array_equal(s.t, [0.0, 0.001, 0.002, 0.003, 0.004])
    np.testing.assert_array_equal(s.values[1:], np.arange(12.0).reshape(4, 3))
    with pytest.raises(InputShapeError):
        rec.record_block("acc", [0.005], np.zeros((1, 2)))
    with pytest.raises(InputShapeError):
        rec.record_block("acc", [0.005, 0.006], np.zeros((1, 3)))
    with pytest.raises(NonFiniteError):
        rec.record_block("acc", [np.inf], np.zeros((1, 3)))
