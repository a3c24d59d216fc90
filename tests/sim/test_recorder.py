"""Recorder: series of different rates and shapes and events survive a save/load round trip."""

import numpy as np
import pytest

from safecobot.errors import FileFormatError, InputShapeError, NonFiniteError
from safecobot.sim.recorder import RECORDING_VERSION, Recorder, load_recording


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
    with np.load(path, allow_pickle=False) as f:
        assert int(f["__version__"]) == RECORDING_VERSION and "__version__" not in loaded.series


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


def _saved(tmp_path):
    rec = Recorder()
    for k in range(50):
        rec.record("q", k * 1e-3, np.full(3, float(k)))
    rec.event(0.01, "start")
    return rec.save(tmp_path / "good.npz")


def _refused(path, what, where=""):
    with pytest.raises(FileFormatError, match=what) as err:
        load_recording(path)
    assert err.value.path == str(path) and err.value.where == where
    assert "allow_pickle" not in str(err.value) and "unsafe" not in str(err.value)


def test_a_truncated_file_is_a_file_format_error(tmp_path):
    good = _saved(tmp_path).read_bytes()
    for cut in (len(good) // 2, len(good) - 10, 30):
        bad = tmp_path / f"cut{cut}.npz"
        bad.write_bytes(good[:cut])
        _refused(bad, "truncated or corrupt")


def test_a_text_file_named_npz_is_a_file_format_error(tmp_path):
    bad = tmp_path / "notes.npz"
    bad.write_text("t, q1, q2\n0.0, 1.0, 2.0\n")
    _refused(bad, r"not an \.npz archive \(it starts with b't, q', not a zip header\)")
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    _refused(empty, "not an .npz archive")


def test_a_missing_array_is_named(tmp_path):
    bad = tmp_path / "half.npz"
    np.savez(bad, **{"q/t": np.zeros(3)})
    _refused(bad, r"series 'q' has no 'values' array \(found \['q/t'\]\)", "q/values")
    bad2 = tmp_path / "stray.npz"
    np.savez(bad2, stray=np.zeros(3))
    _refused(bad2, "series 'stray' has no 't' array", "stray/t")


def test_an_object_array_is_refused_without_unpickling(tmp_path):
    bad = tmp_path / "pickled.npz"
    np.savez(bad, **{"q/t": np.zeros(1), "q/values": np.array([{"evil": 1}], dtype=object)})
    _refused(bad, "entry 'q/values' holds Python objects; a recording holds numbers only", "q/values")


def test_wrong_shapes_versions_and_events_are_named(tmp_path):
    bad = tmp_path / "shapes.npz"
    np.savez(bad, **{"q/t": np.zeros(3), "q/values": np.zeros((2, 7))})
    _refused(bad, r"values must be numbers of shape \(3, \.\.\.\) like its 3 times, got float64 \(2, 7\)", "q/values")
    np.savez(bad, **{"q/t": np.zeros((3, 1)), "q/values": np.zeros((3, 7))})
    _refused(bad, "times must be a 1-D float array", "q/t")
    np.savez(bad, __version__=np.array(RECORDING_VERSION + 1))
    _refused(bad, f"format version {RECORDING_VERSION + 1}", "__version__")
    np.savez(bad, __events__=np.array("{not json"))
    _refused(bad, "events are not valid JSON", "__events__")
    np.savez(bad, __events__=np.array('{"t": 1}'))
    _refused(bad, "events must be a JSON list of objects", "__events__")


def test_a_file_without_version_reads_as_version_1_and_a_missing_file_is_file_not_found(tmp_path):
    old = tmp_path / "old.npz"
    np.savez(old, **{"q/t": np.arange(3.0), "q/values": np.ones((3, 2)), "__events__": np.array("[]")})
    rec = load_recording(old)
    np.testing.assert_array_equal(rec["q"].t, [0.0, 1.0, 2.0])
    assert rec["q"].values.shape == (3, 2) and rec.events == []
    with pytest.raises(FileNotFoundError):
        load_recording(tmp_path / "absent.npz")
