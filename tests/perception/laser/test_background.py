"""The static background: learning (median) and dilation against numpy, foreground test, storage, errors."""

import laser_reference as R
import numpy as np
import pytest

from safecobot.errors import ConfigurationError, FileFormatError, InputShapeError, InputValueError, NonFiniteError
from safecobot.perception.laser import BackgroundModel, ScanValueError
from safecobot.perception.laser import _kernels as K


def test_learned_background_is_the_median_of_echoes_and_inf_without_enough(rng):
    k, n = 30, 300
    truth = rng.uniform(0.5, 7.0, n)
    scans = truth + rng.normal(0, 0.02, (k, n))
    scans[rng.random((k, n)) < 0.3] = 0.0  # dropouts
    scans[:, :10] = 0.0  # open space: never an echo
    scans[:28, 10:20] = 0.0  # 2 echoes of 30: below 10 %
    model = BackgroundModel.learn(scans, min_echo_fraction=0.1, dilate_beams=0)
    np.testing.assert_allclose(model.ranges_m, R.learn_background(scans, 0.1), rtol=0, atol=1e-15)
    assert np.isinf(model.ranges_m[:20]).all()
    assert np.abs(model.ranges_m[20:] - truth[20:]).max() < 0.03


@pytest.mark.parametrize("w", [0, 1, 3])
def test_dilation_is_the_minimum_over_neighbours(rng, w):
    b = rng.uniform(0.5, 7.0, 200)
    b[rng.random(200) < 0.2] = np.inf
    out = np.empty_like(b)
    K.dilate_min(b, w, out)
    np.testing.assert_array_equal(out, R.dilate_min(b, w))
    np.testing.assert_array_equal(BackgroundModel(b, w).dilated, R.dilate_min(b, w))


def test_foreground_kernel_equals_numpy_and_respects_margin_and_clip(rng):
    r_s = rng.uniform(0.0, 8.0, 500)
    r_s[rng.random(500) < 0.2] = 0.0
    bg = rng.uniform(0.5, 8.0, 500)
    bg[rng.random(500) < 0.2] = np.inf
    out = np.empty(500)
    n = K.foreground(r_s, bg, 5.0, 0.1, out)
    want = R.foreground(r_s, bg, 5.0, 0.1)
    np.testing.assert_array_equal(out, want)
    assert n == int((want > 0).sum())
    one = np.empty(3)
    K.foreground(np.array([1.0, 1.95, 4.95]), np.array([2.0, 2.0, np.inf]), 5.0, 0.1, one)
    np.testing.assert_array_equal(one, [1.0, -1.0, -1.0])  # in front; within the margin; at the clip


def test_save_load_roundtrip(tmp_path):
    b = BackgroundModel(np.array([1.0, np.inf, 2.5, 3.0]), 1)
    path = b.save(tmp_path / "bg")
    c = BackgroundModel.load(path)
    np.testing.assert_array_equal(c.ranges_m, b.ranges_m)
    np.testing.assert_array_equal(c.dilated, b.dilated)
    assert c.dilate_beams == 1


def test_unreadable_files_raise_file_format_errors_that_never_suggest_unpickling(tmp_path):
    with pytest.raises(FileNotFoundError):
        BackgroundModel.load(tmp_path / "none.npz")
    cases = {
        "text.npz": lambda p: p.write_text("not an archive"),
        "cut.npz": lambda p: p.write_bytes(BackgroundModel(np.ones(4)).save(tmp_path / "whole").read_bytes()[:40]),
        "objects.npz": lambda p: np.savez(p, ranges_m=np.array([1.0, None], dtype=object), dilate_beams=1),
        "other.npz": lambda p: np.savez(p, ranges=np.ones(3)),
        "bad_values.npz": lambda p: np.savez(p, ranges_m=np.array([1.0, -2.0]), dilate_beams=1),
        "one_array.npy": lambda p: np.save(p, np.ones(3)),
    }
    for name, write in cases.items():
        path = tmp_path / name
        write(path)
        with pytest.raises(FileFormatError) as err:
            BackgroundModel.load(path)
        assert err.value.path == str(path) and name in str(err.value), name
        assert "allow_pickle" not in str(err.value), name
    with pytest.raises(FileFormatError, match="lacks ranges_m, dilate_beams") as err:
        BackgroundModel.load(tmp_path / "other.npz")
    assert err.value.where == "ranges_m"


def test_bad_backgrounds_raise_typed_errors():
    with pytest.raises(InputShapeError):
        BackgroundModel.learn(np.zeros((0, 5)))
    with pytest.raises(InputShapeError):
        BackgroundModel.learn(np.ones((3, 5)), n_beams=6)
    with pytest.raises(NonFiniteError, match="scan 1, beam 2"):
        BackgroundModel.learn(np.array([[1.0, 1, 1], [1, 1, np.nan]]))
    with pytest.raises(ScanValueError, match="negative"):
        BackgroundModel.learn(np.array([[1.0, -1.0, 1.0]]))
    with pytest.raises(InputValueError, match=r"must be > 0 m .* got 0\.0 at beam 1"):
        BackgroundModel(np.array([1.0, 0.0]))
    with pytest.raises(NonFiniteError, match=r"holds NaN at beams \[0\]"):
        BackgroundModel(np.array([np.nan, 1.0]))
    with pytest.raises(ConfigurationError, match="dilate_beams must be an integer >= 0, got -1"):
        BackgroundModel(np.array([1.0, 2.0]), dilate_beams=-1)
    with pytest.raises(InputShapeError):
        BackgroundModel(np.ones((2, 2)))
