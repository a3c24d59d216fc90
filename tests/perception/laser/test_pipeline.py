"""The whole detector on the twin: torso accuracy against the coworker's ground truth, detection
rate, furniture, nobody, two people, a hidden leg, dropouts, missed scans, frames, typed errors.

Scenes are real twin cells (``laser_scenes``): the iiwa on its table, the TiM-like scanner at the
(+x, +y) table corner 0.30 m above the floor (811 beams, 20 mm noise), scripted coworkers. The
truth is the torso axis of ``Coworker.capsules`` (row 0) in the robot base frame; the torso sways
by up to 1 cm relative to the legs, which the laser cannot see.
"""

import math

import laser_scenes as S
import numpy as np
import pytest

from safecobot.errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError
from safecobot.perception.laser import (
    BackgroundModel,
    LaserConfig,
    LaserDetections,
    LaserPipeline,
    PersonDetection,
    ScanValueError,
)
from safecobot.sim import ScannerConfig

TORSO_RMS_M = 0.05  # requirement: 1 sigma (RMS) torso error under 5 cm


def _pipe(scene, cfg=LaserConfig()):
    return LaserPipeline(scene.scanner.angles, cfg, scanner_in_base=scene.pose)


@pytest.fixture(scope="module", params=[1.0, 2.0, 3.0], ids=lambda d: f"{d:g}m")
def distance(request):
    return request.param


@pytest.mark.parametrize("motion", ["standing", "walking"])
def test_torso_accuracy_and_detection_rate(distance, motion):
    scene, frames = getattr(S, motion)(distance)
    score, dets = S.score(_pipe(scene), frames)
    assert score.n_scans >= 30
    assert score.rms < TORSO_RMS_M
    assert score.rms < 0.015  # what it does (docs/laser-perception.md)
    assert score.rate >= 0.9  # all scans, the start-up ones included
    assert score.rate_after_start >= 0.96  # from the third scan on
    assert len(score.ids) == 1 and score.false_people == 0
    assert all(len(d.people) <= 1 for d in dets)


def test_nobody_present_gives_no_people():
    scene = S.build((), ())
    pipe = _pipe(scene)
    for f in scene.frames(1.0):
        det = pipe.process(f.scan.ranges, f.t)
        assert det.people == () and det.legs_xy.shape == (0, 2) and det.n_foreground_beams == 0


@pytest.fixture(scope="module")
def furniture():
    empty = S.empty_scans(30, obstacles=S.FURNITURE)
    scene = S.build((), (), obstacles=S.FURNITURE, scan_seed=3)
    return empty, scene, scene.frames(4.0)


def test_furniture_is_no_one_after_learning_the_background(furniture):
    empty, scene, frames = furniture
    pipe = _pipe(scene)
    model = pipe.learn_background(empty)
    assert isinstance(model, BackgroundModel) and pipe.background is model
    dets = [pipe.process(f.scan.ranges, f.t) for f in frames]
    assert sum(len(d.people) for d in dets) == 0
    assert sum(d.n_foreground_beams for d in dets) == 0


def test_without_background_the_table_legs_do_look_like_people(furniture):
    _, scene, frames = furniture
    pipe = _pipe(scene)
    dets = [pipe.process(f.scan.ranges, f.t) for f in frames]
    assert sum(len(d.people) > 0 for d in dets) > 0.9 * len(dets)  # the test above can fail
    table = np.array([b.pos[:2] for b in S.FURNITURE if b.name.startswith("table")]) - scene.layout.robot_base()[:2]
    for p in dets[-1].people:
        assert np.linalg.norm(table - p.torso_xy, axis=1).min() < 0.4  # between two table legs


def test_a_coworker_walking_among_the_furniture_is_tracked_alone(furniture):
    empty = furniture[0]
    a, b = S.at_range(2.2, -45), S.at_range(2.2, 45)
    scene = S.build(
        [(S.Walk((tuple(b),), speed=1.0),)], [(a[0], a[1], math.atan2(b[1] - a[1], b[0] - a[0]))], obstacles=S.FURNITURE
    )
    pipe = _pipe(scene)
    pipe.background = BackgroundModel.learn(empty, dilate_beams=1)  # the setter takes a model
    score, _ = S.score(pipe, scene.frames(3.0))
    assert score.rms < 0.02 and score.rate_after_start >= 0.95
    assert score.false_people == 0 and len(score.ids) == 1


def test_two_coworkers_have_distinct_stable_ids():
    scene, frames = S.two_people()
    pipe = _pipe(scene)
    s0, dets = S.score(pipe, frames, who=0)
    pipe = _pipe(scene)
    s1, _ = S.score(pipe, frames, who=1)
    assert len(s0.ids) == len(s1.ids) == 1 and s0.ids != s1.ids
    assert s0.rms < 0.02 and s1.rms < 0.03
    assert s0.rate_after_start >= 0.95 and s1.rate_after_start >= 0.95
    assert s0.false_people == 0
    assert max(len(d.people) for d in dets) == 2
    for d in dets:  # nearest to the robot base first
        dist = [np.hypot(*p.torso_xy) for p in d.people]
        assert dist == sorted(dist)


def test_a_leg_hidden_behind_the_other_does_not_lose_the_person():
    scene, frames = S.radial_with_occlusion()
    hidden = np.array([f.legs_hit[0].min() < 3 for f in frames])
    assert hidden.sum() >= 20  # the scene does hide a leg, for > 1 s
    score, dets = S.score(_pipe(scene), frames)
    assert len(score.ids) == 1 and score.rate_after_start == 1.0
    errs = np.array([np.linalg.norm(d.people[0].torso_xy - f.torso_base[0]) for d, f in zip(dets, frames) if d.people])
    found_hidden = np.array([bool(d.people) for d, h in zip(dets, hidden) if h])
    assert found_hidden.all()
    assert score.rms < 0.02 and errs.max() < 0.05
    seen = [d.people[0].legs_seen for d, h in zip(dets, hidden) if h and d.people]
    assert seen.count(1) >= 0.8 * len(seen)
    assert all(d.people[0].legs_xy.shape == (d.people[0].legs_seen, 2) for d in dets if d.people)


@pytest.mark.parametrize("dropout", [0.1, 0.2])
def test_no_echo_beams_are_tolerated(dropout):
    scene, frames = S.walking(2.5, cfg=ScannerConfig(dropout=dropout))
    assert np.mean([np.mean(f.scan.ranges == 0) for f in frames]) > 0.5 * dropout
    score, _ = S.score(_pipe(scene), frames)
    assert score.rms < 0.03 and score.rate_after_start >= 0.9 and len(score.ids) == 1


def test_missed_scans_do_not_lose_the_person():
    scene, frames = S.walking(2.0)
    keep = np.ones(len(frames), bool)
    keep[10:16] = False  # 0.4 s without any scan
    keep[25::3] = False  # then every third scan missing
    score, dets = S.score(_pipe(scene), frames, keep=keep)
    assert len(score.ids) == 1 and score.rms < 0.03
    index = np.flatnonzero(keep)
    assert all(d.people for i, d in zip(index, dets) if i >= 3)  # (scan 0 sees one leg: confirmed at 3)


def test_frames_units_and_types():
    scene, frames = S.standing(2.0, duration=0.5)
    pipe = _pipe(scene)
    for f in frames:
        det = pipe.process(f.scan.ranges, f.t)
    assert isinstance(det, LaserDetections) and det.time == frames[-1].t
    p = det.people[0]
    assert isinstance(p, PersonDetection) and p.track_id == 1 and 0.0 < p.confidence <= 1.0 and p.legs_seen == 2
    x, y, yaw = scene.pose
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    np.testing.assert_allclose(p.torso_xy, R @ p.torso_xy_scanner + (x, y), atol=1e-12)  # eq. 3.20
    np.testing.assert_allclose(p.torso_xy, p.legs_xy.mean(axis=0), atol=0.01)  # eq. 3.14
    assert abs(np.linalg.norm(p.torso_xy_scanner) - 2.0) < 0.05
    assert np.linalg.norm(p.velocity_xy) < 0.1
    assert det.n_valid_beams == np.count_nonzero(frames[-1].scan.ranges)
    assert 10 < det.n_foreground_beams < 40
    with pytest.raises(ValueError):
        p.torso_xy[0] = 0.0  # outputs are read-only
    # a scanner at the base origin, parallel to it: the scanner frame is the base frame (eq. 3.20, c = 0)
    q = LaserPipeline(scene.scanner.angles).process(frames[0].scan.ranges, 0.0)
    assert q.people == ()


def test_reset_forgets_tracks_and_filter_but_keeps_background(furniture):
    empty, scene, frames = furniture
    pipe = _pipe(scene)
    pipe.learn_background(empty)
    for f in frames[:3]:
        pipe.process(f.scan.ranges, f.t)
    pipe.reset()
    assert (pipe.filtered_ranges >= 0).all() and pipe.tracker.n == 0
    assert np.isfinite(pipe.background.ranges_m).any()
    pipe.process(frames[0].scan.ranges, frames[0].t)  # time may restart after reset
    pipe.background = None
    assert np.isinf(pipe.background.ranges_m).all()


def test_bad_inputs_raise_typed_errors():
    angles = ScannerConfig().beam_angles()
    pipe = LaserPipeline(angles, scanner_in_base=(0.6, 0.6, 0.8))
    r = np.full(angles.size, 3.0)
    with pytest.raises(InputShapeError):
        pipe.process(r[:-1], 0.0)
    with pytest.raises(InputShapeError):
        pipe.process(r.reshape(1, -1), 0.0)
    with pytest.raises(InputTypeError):
        pipe.process("ranges", 0.0)
    bad = r.copy()
    bad[17] = np.nan
    with pytest.raises(NonFiniteError, match="beam 17"):
        pipe.process(bad, 0.0)
    bad[17] = -0.5
    with pytest.raises(ScanValueError, match="negative"):
        pipe.process(bad, 0.0)
    with pytest.raises(NonFiniteError):
        pipe.process(r, math.inf)
    with pytest.raises(InputTypeError):
        pipe.process(r, "now")
    pipe.process(r, 1.0)
    with pytest.raises(ScanValueError, match="later"):
        pipe.process(r, 1.0)
    with pytest.raises(ScanValueError, match="increase"):
        LaserPipeline(angles[::-1])
    with pytest.raises(ScanValueError, match="increase"):
        LaserPipeline(np.r_[angles[:5], angles[4:]])
    with pytest.raises(InputShapeError):
        LaserPipeline(angles[:2])
    with pytest.raises(NonFiniteError):
        LaserPipeline(np.r_[angles[:-1], np.nan])
    with pytest.raises(InputShapeError):
        LaserPipeline(angles, scanner_in_base=(0.0, 0.0))
    with pytest.raises(NonFiniteError):
        LaserPipeline(angles, scanner_in_base=(0.0, np.nan, 0.0))
    with pytest.raises(InputTypeError):
        LaserPipeline(angles, config={"alpha": 0.5})
    with pytest.raises(InputShapeError):
        pipe.learn_background(np.ones((3, 10)))
    with pytest.raises(InputShapeError):
        pipe.background = np.ones(10)
    with pytest.raises(InputValueError, match="background ranges_m must be > 0 m"):
        pipe.background = np.zeros(angles.size)
