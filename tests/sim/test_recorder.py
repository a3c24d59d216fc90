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
