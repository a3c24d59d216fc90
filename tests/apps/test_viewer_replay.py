"""A recording as a timeline of frames (the replay page's slider)."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot import robots
from safecobot.apps.viewer.replay import Replay
from safecobot.errors import FileFormatError, InputShapeError, NonFiniteError
from safecobot.sim import Recorder, load_recording

MODEL = robots.iiwa14("media_flange_electric")


def _recording(tmp_path):
    rec = Recorder()
    for i, t in enumerate(np.arange(0.0, 1.0001, 0.1)):
        rec.record("joints", t, robots.HOME + 0.1 * i)
        rec.record("human/capsules", t, [[1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.1]])
        rec.record("speed_mps", t, 0.01 * i)
    rec.record("path/nominal", 0.0, [[0.5, 0.0, 0.5], [0.5, 0.3, 0.5]])
    rec.record("path/taught", 0.25, [0.5, 0.0, 0.5])
    rec.record("path/taught", 0.75, [0.5, 0.1, 0.5])
    rec.record("zone", 0.5, [0.4, 0.0, 0.6, 0.2])
    rec.record("scan/ranges", 0.0, np.ones(10))  # not a scalar: ignored by the metrics panel
    return load_recording(rec.save(tmp_path / "r.npz"))


def test_frames_follow_the_recording(tmp_path):
    rp = Replay(MODEL, _recording(tmp_path))
    assert rp.start == 0.0 and rp.end == pytest.approx(1.0)
    assert rp.scalars == ["speed_mps"]
    f = rp.frame_at(0.55)  # last sample at or before t
    from safecobot import kinematics

    np.testing.assert_allclose(f.robot, kinematics.capsule_table(MODEL, robots.HOME + 0.5))
    assert f.metrics["speed_mps"] == pytest.approx(0.05)
    assert f.taught_path.shape == (1, 3) and f.zone.radius == pytest.approx(0.2)
    assert f.distance_segment is not None and "min_distance_m" in f.metrics
    assert f.nominal_path.shape == (2, 3)
    assert rp.frame_at(0.1).zone is None and rp.frame_at(0.1).taught_path.shape == (0, 3)
    assert rp.frame_at(0.9).taught_path.shape == (2, 3)
    assert rp.frame_at(-5.0).t == 0.0 and rp.frame_at(50.0).t == pytest.approx(1.0)  # clamped


def test_bad_recordings(tmp_path):
    rec = Recorder()
    rec.record("distance", 0.0, 1.0)
    with pytest.raises(FileFormatError, match="no 'joints'"):
        Replay(MODEL, load_recording(rec.save(tmp_path / "a.npz")))
    rec = Recorder()
    rec.record("joints", 0.0, np.zeros(6))
    with pytest.raises(InputShapeError, match="7 joints"):
        Replay(MODEL, load_recording(rec.save(tmp_path / "b.npz")))
    rp = Replay(MODEL, _recording(tmp_path))
    with pytest.raises(NonFiniteError, match="finite"):
        rp.frame_at(float("nan"))


def test_idle_cell_style_recording(tmp_path):
    """The idle-cell scenario's recording (joints + a scalar distance) replays as it is."""
    rec = Recorder()
    rec.record_block("joints", [0.0, 0.5], [robots.HOME, robots.HOME])
    rec.record_block("distance", [0.0, 0.5], [0.7, 0.6])
    rec.record_block("human/torso_xy", [0.0, 0.5], [[1.0, 0.0], [1.0, 0.1]])
    rp = Replay(MODEL, load_recording(rec.save(tmp_path / "idle.npz")))
    assert rp.frame_at(0.6).metrics == {"distance": 0.6}
