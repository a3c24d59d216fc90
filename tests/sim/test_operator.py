"""The seeded simulated operator at the handle."""

import numpy as np
import pytest

from safecobot.errors import ConfigurationError
from safecobot.sim.operator import SimulatedOperator, Stroke


def _drive(op, speed=0.1, T=4.0, dt=1e-3):
    p = np.zeros(3)
    out = []
    for k in range(int(T / dt)):
        f, _m = op.force_at(k * dt, p)
        out.append(f)
        if op.phase in ("push", "ramp_up", "ramp_down"):
            p = p + speed * dt * np.asarray(op.strokes[min(op.stroke_index, len(op.strokes) - 1)].direction, float)
    return np.array(out)


def test_same_seed_same_forces_other_seed_other_forces():
    s = (Stroke((0, 1, 0)),)
    a, b, c = (_drive(SimulatedOperator(s, seed=k)) for k in (3, 3, 4))
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.1


def test_push_has_the_set_force_off_axis_parts_and_tremor():
    f = _drive(SimulatedOperator((Stroke((1, 0, 0), length=0.2, force=20.0),), seed=1))
    plateau = f[1000:2500]
    assert 17.0 < np.mean(plateau[:, 0]) < 23.0
    assert np.abs(plateau[:, 1:]).max() > 0.3  # realistic off-axis components
    spec = np.abs(np.fft.rfft(plateau[:, 1] - plateau[:, 1].mean()))
    freqs = np.fft.rfftfreq(len(plateau), 1e-3)
    band = (freqs > 7) & (freqs < 13)
    assert spec[band].max() > 3 * np.median(spec[(freqs > 20) & (freqs < 100)])  # a tremor peak at 8-12 Hz
    assert np.abs(f[:400]).max() == 0.0  # rest before the stroke


def test_stroke_ends_after_its_length_and_bad_strokes_are_refused():
    op = SimulatedOperator((Stroke((0, 0, 1), length=0.1),), seed=0)
    _drive(op, T=5.0)
    assert op.done
    with pytest.raises(ConfigurationError, match="non-zero finite 3-vector"):
        Stroke((0, 0, 0))
    with pytest.raises(ConfigurationError, match="must be finite and > 0"):
        Stroke((0, 0, 1), length=-0.1)
    with pytest.raises(ConfigurationError, match="must be finite and > 0"):
        Stroke((0, 0, 1), ramp=float("nan"))
    with pytest.raises(ConfigurationError, match="must be 3 numbers"):
        Stroke((0, 0, 1), force="hard")
    with pytest.raises(ConfigurationError, match="non-empty tuple of Stroke"):
        SimulatedOperator(())
    with pytest.raises(ConfigurationError, match="reaction_delay must be a finite number >= 0"):
        SimulatedOperator((Stroke((0, 0, 1)),), reaction_delay=-0.1)
    with pytest.raises(ConfigurationError, match="wander_tau must be > 0 s"):
        SimulatedOperator((Stroke((0, 0, 1)),), wander_tau=0.0)
