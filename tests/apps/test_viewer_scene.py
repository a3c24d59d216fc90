"""The scene builder (plain arrays -> CellFrame) and its drawing into a viser scene (no browser)."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from safecobot import geometry, kinematics, robots
from safecobot.apps.viewer.scene import SafetyZone, capsule_pose, cell_frame, metrics_markdown, min_distance_segment
from safecobot.errors import InputShapeError, InputValueError, NonFiniteError
from safecobot.kinematics.rotations import matrix_from_quaternion_wxyz

MODEL = robots.iiwa14("media_flange_electric")
HUMAN = np.array([[0.9, 0.3, -0.2, 0.9, 0.3, 0.6, 0.12], [0.9, 0.3, 0.6, 0.6, 0.2, 0.6, 0.05]])


def test_frame_holds_robot_capsules_and_tcp():
    f = cell_frame(MODEL, robots.HOME, t=1.25)
    np.testing.assert_array_equal(f.robot, kinematics.capsule_table(MODEL, robots.HOME))
    np.testing.assert_array_equal(f.tcp, kinematics.tcp_pose(MODEL, robots.HOME))
    assert f.human.shape == (0, 7) and f.distance_segment is None and f.t == 1.25
    assert "min_distance_m" not in f.metrics


def test_min_distance_segment_is_the_true_one():
    f = cell_frame(MODEL, robots.HOME, human=HUMAN)
    d = min(
        geometry.capsule_distance(a[:3], a[3:6], a[6], b[:3], b[3:6], b[6]).distance for a in f.robot for b in f.human
    )
    assert f.metrics["min_distance_m"] == pytest.approx(d)
    seg = f.distance_segment
    assert np.linalg.norm(seg[1] - seg[0]) == pytest.approx(d)  # surface point to surface point
    assert min_distance_segment(f.robot, np.zeros((0, 7))) is None


def test_given_segment_and_flat_human_table():
    seg = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]])
    f = cell_frame(
        MODEL,
        robots.HOME,
        human=HUMAN.ravel(),
        distance_segment=seg,
        zone=SafetyZone((0.1, 0.2, 0.3), 0.4),
        nominal_path=[[0, 0, 0], [1, 0, 0]],
    )
    np.testing.assert_array_equal(f.distance_segment, seg)
    assert f.human.shape == (2, 7) and f.zone.radius == 0.4 and f.nominal_path.shape == (2, 3)


@pytest.mark.parametrize(
    "kwargs, err",
    [
        (dict(q=np.zeros(6)), InputShapeError),
        (dict(q=np.full(7, np.nan)), NonFiniteError),
        (dict(human=np.zeros((2, 6))), InputShapeError),
        (dict(human=np.full((1, 7), np.inf)), NonFiniteError),
        (dict(human=np.array([[0, 0, 0, 1, 0, 0, -0.1]])), InputValueError),
        (dict(nominal_path=np.zeros((3, 2))), InputShapeError),
        (dict(taught_path=np.array([[0.0, np.nan, 0.0]])), NonFiniteError),
        (dict(distance_segment=np.zeros(3)), InputShapeError),
        (dict(distance_segment=np.full((2, 3), np.nan)), NonFiniteError),
        (dict(metrics={"x": float("nan")}), NonFiniteError),
        (dict(t=float("inf")), NonFiniteError),
    ],
)
def test_bad_input_is_refused(kwargs, err):
    q = kwargs.pop("q", robots.HOME)
    with pytest.raises(err):
        cell_frame(MODEL, q, **kwargs)


@pytest.mark.parametrize(
    "center, radius, err",
    [((0, 0), 1.0, InputShapeError), ((0, 0, np.nan), 1.0, NonFiniteError), ((0, 0, 0), 0.0, InputValueError)],
)
def test_bad_zone(center, radius, err):
    with pytest.raises(err):
        SafetyZone(center, radius)


@pytest.mark.parametrize("end", [(1.0, 0, 0), (0, 0, -2.0), (0.3, -0.4, 0.5), (1.0, 0.05, 0.0), (0, 0, 1.0)])
def test_capsule_pose_turns_z_onto_the_axis(end):
    start = np.array([0.1, 0.2, 0.3])
    end = start + np.array(end)
    c, wxyz, length = capsule_pose(start, end)
    R = matrix_from_quaternion_wxyz(wxyz)
    np.testing.assert_allclose(c, 0.5 * (start + end))
    assert length == pytest.approx(np.linalg.norm(end - start))
    np.testing.assert_allclose(c + R[:, 2] * length / 2, end, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    c, wxyz, length = capsule_pose(start, start)
    assert length == 0.0 and np.isfinite(wxyz).all()


def test_metrics_markdown():
    f = cell_frame(MODEL, robots.HOME, human=HUMAN, metrics={"speed": 0.25})
    text = metrics_markdown(f, {"mode": "teach"})
    assert "| speed | 0.25 |" in text and "| mode | teach |" in text and "min_distance_m" in text


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cell_view_draws_and_updates_nodes():
    import viser

    from safecobot.apps.viewer.view import CellView

    server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        view = CellView(server)
        f = cell_frame(
            MODEL,
            robots.HOME,
            human=HUMAN,
            nominal_path=[[0.5, 0, 0.5], [0.5, 0.4, 0.5]],
            taught_path=[[0.5, 0, 0.5], [0.5, 0.1, 0.5], [0.4, 0.1, 0.5]],
            zone=SafetyZone((0.5, 0.0, 0.5), 0.3),
        )
        view.show(f)
        assert len(view._robot) == len(MODEL.capsules) and len(view._human) == 2
        cyl = view._robot[1].cyl
        c, wxyz, length = capsule_pose(f.robot[1, :3], f.robot[1, 3:6])
        np.testing.assert_allclose(cyl.position, c)
        np.testing.assert_allclose(cyl.wxyz, wxyz)
        assert cyl.height == pytest.approx(length)
        assert view._zone.visible and view._zone.radius == pytest.approx(0.3)
        assert view._distance[0].visible and "mm" in view._distance[1].text
        assert "/paths/nominal" in view._paths and "/paths/taught" in view._paths
        assert sum(h[0].visible for h in view._points) == 3
        assert "min_distance_m" in view.metrics.content
        # fewer coworker capsules and no zone later: the extras are hidden, not left behind
        view.show(cell_frame(MODEL, robots.HOME + 0.1, human=HUMAN[:1]))
        assert not view._human[1].cyl.visible and not view._zone.visible
        assert sum(h[0].visible for h in view._points) == 0
        view.show(cell_frame(MODEL, robots.HOME))
        assert not view._distance[0].visible
        # a capsule hidden and shown again comes back where the new frame puts it
        moved = HUMAN + np.array([0.1, 0, 0, 0.1, 0, 0, 0])
        view.show(cell_frame(MODEL, robots.HOME, human=moved))
        c, _, length = capsule_pose(moved[1, :3], moved[1, 3:6])
        assert all(h.visible for h in (view._human[1].cyl, view._human[1].a, view._human[1].b))
        np.testing.assert_allclose(view._human[1].cyl.position, c)
        np.testing.assert_allclose(view._human[1].b.position, moved[1, 3:6])
        # an unchanged frame leaves every node as it is; a moved robot moves its capsules
        before = [tuple(cap.cyl.position) for cap in view._robot]
        view.show(cell_frame(MODEL, robots.HOME, human=moved))
        assert [tuple(cap.cyl.position) for cap in view._robot] == before
        f = cell_frame(MODEL, robots.HOME + 0.2, human=moved)
        view.show(f)
        for cap, row in zip(view._robot, f.robot):
            np.testing.assert_allclose(cap.cyl.position, capsule_pose(row[:3], row[3:6])[0])
            np.testing.assert_allclose(cap.cyl.wxyz, capsule_pose(row[:3], row[3:6])[1])
    finally:
        server.stop()
