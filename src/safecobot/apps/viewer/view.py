"""Draw a :class:`~safecobot.apps.viewer.scene.CellFrame` into a viser scene and keep it updated.

Capsules are a cylinder plus two spheres; paths and the minimum-distance segment are line
segments; the safety zone is a translucent sphere; the TCP a coordinate frame. Node names (for the
scene tree of the page): ``/robot/c<i>``, ``/human/c<j>``, ``/paths/nominal``, ``/paths/taught``,
``/paths/points/<k>``, ``/paths/labels/<k>``, ``/distance/segment``, ``/distance/label``, ``/zone``,
``/tcp``. Positions in the robot base frame [m] (viser's world frame, z up).
"""

from __future__ import annotations

import json

import numpy as np

from .scene import CellFrame, capsule_pose

ROBOT_COLOR = (255, 140, 0)
HUMAN_COLOR = (70, 130, 220)
NOMINAL_COLOR = (120, 120, 120)
TAUGHT_COLOR = (0, 170, 70)
DISTANCE_COLOR = (220, 20, 20)
ZONE_COLOR = (250, 200, 0)


class _Capsule:
    """A cylinder and two spheres. Writes only what changed: every property write costs a
    comparison in viser, and the page redraws on the robot's thread."""

    def __init__(self, scene, name: str, radius: float, color) -> None:
        self.cyl = scene.add_cylinder(f"{name}/body", radius=max(radius, 1e-4), height=1e-3, color=color)
        self.a = scene.add_icosphere(f"{name}/a", radius=max(radius, 1e-4), color=color, subdivisions=2)
        self.b = scene.add_icosphere(f"{name}/b", radius=max(radius, 1e-4), color=color, subdivisions=2)
        self.radius = radius
        self.row: np.ndarray | None = None  # the (7,) row last drawn
        self.visible = True

    def update(self, row: np.ndarray) -> None:
        self._set_visible(True)
        if self.row is not None and np.array_equal(row, self.row):
            return
        center, wxyz, length = capsule_pose(row[0:3], row[3:6])
        r = float(max(row[6], 1e-4))
        if r != self.radius:
            self.cyl.radius = self.a.radius = self.b.radius = r
            self.radius = r
        self.cyl.height = max(length, 1e-4)
        self.cyl.position, self.cyl.wxyz = center, wxyz
        self.a.position, self.b.position = row[0:3], row[3:6]
        self.row = np.array(row, dtype=float)

    def hide(self) -> None:
        self._set_visible(False)

    def _set_visible(self, visible: bool) -> None:
        if visible != self.visible:
            for h in (self.cyl, self.a, self.b):
                h.visible = visible
            self.visible = visible


def set_page_title(server, title: str) -> None:
    """Name the browser tab of every client of ``server`` (viser's own page is called "Viser").

    viser (1.1) has no public call for the tab's title; this sends its ``RunJavascriptMessage`` (the
    message viser itself uses to load plotly.js), which every client runs, including those that
    connect later: the message stays in the server's buffer for them.
    """
    from viser import _messages

    source = f"document.title = {json.dumps(title)};"
    server.gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=source))


def _segments(points: np.ndarray) -> np.ndarray:
    return np.stack([points[:-1], points[1:]], axis=1)


class CellView:
    """The cell in ``server.scene`` and the metrics in a markdown panel (``server.gui``)."""

    def __init__(self, server, *, metrics_folder: str = "Metrics") -> None:
        self.server = server
        self.scene = server.scene
        self._robot: list[_Capsule] = []
        self._human: list[_Capsule] = []
        self._paths: dict[str, tuple] = {}
        self._points: list = []
        self.scene.add_grid("/grid", width=3.0, height=3.0, cell_size=0.25)
        self._tcp = self.scene.add_frame("/tcp", axes_length=0.1, axes_radius=0.004)
        self._zone = self.scene.add_icosphere("/zone", radius=1.0, color=ZONE_COLOR, opacity=0.15, visible=False)
        self._distance: tuple | None = None  # (segment, label) handles, made on the first frame with a segment
        with server.gui.add_folder(metrics_folder):
            self.metrics = server.gui.add_markdown("waiting for the first frame ...")
        self.last: CellFrame | None = None

    def _capsules(self, store: list, rows: np.ndarray, prefix: str, color) -> None:
        for i, row in enumerate(rows):
            if i >= len(store):
                store.append(_Capsule(self.scene, f"{prefix}/c{i}", float(row[6]), color))
            store[i].update(row)
        for c in store[len(rows) :]:
            c.hide()

    def _path(self, name: str, points: np.ndarray, color, thickness: float) -> None:
        key = f"/paths/{name}"
        old = self._paths.get(key)
        if old is not None and old[1].shape == points.shape and np.array_equal(old[1], points):
            return
        if old is not None:
            old[0].remove()
            self._paths.pop(key)
        if len(points) >= 2:
            handle = self.scene.add_line_segments(key, _segments(points), color, thickness=thickness)
            self._paths[key] = (handle, points.copy())

    def _taught_points(self, points: np.ndarray) -> None:
        for i, p in enumerate(points):
            if i >= len(self._points):
                self._points.append(
                    (
                        self.scene.add_icosphere(f"/paths/points/{i}", radius=0.015, color=TAUGHT_COLOR),
                        self.scene.add_label(f"/paths/labels/{i}", f"P{i + 1}", position=p),
                    )
                )
            for h in self._points[i]:
                h.position = p
                h.visible = True
        for pair in self._points[len(points) :]:
            for h in pair:
                h.visible = False

    def show(self, frame: CellFrame, extra_metrics: dict | None = None) -> None:
        """Update every node to ``frame``; ``extra_metrics`` are appended to the panel."""
        from .scene import metrics_markdown

        self._capsules(self._robot, frame.robot, "/robot", ROBOT_COLOR)
        self._capsules(self._human, frame.human, "/human", HUMAN_COLOR)
        self._path("nominal", frame.nominal_path, NOMINAL_COLOR, 0.006)
        self._path("taught", frame.taught_path, TAUGHT_COLOR, 0.008)
        self._taught_points(frame.taught_path)
        T = frame.tcp
        from ...kinematics.rotations import quaternion_wxyz_from_matrix

        self._tcp.position, self._tcp.wxyz = T[:3, 3], quaternion_wxyz_from_matrix(T[:3, :3])
        if frame.distance_segment is not None:
            seg = frame.distance_segment.reshape(1, 2, 3)
            mid = seg[0].mean(axis=0)
            text = f"{1000 * float(np.linalg.norm(seg[0, 1] - seg[0, 0])):.0f} mm"
            if self._distance is None:
                self._distance = (
                    self.scene.add_line_segments("/distance/segment", seg, DISTANCE_COLOR, thickness=0.012),
                    self.scene.add_label("/distance/label", text, position=mid),
                )
            else:
                self._distance[0].points = seg
                self._distance[1].text, self._distance[1].position = text, mid
            for h in self._distance:
                h.visible = True
        elif self._distance is not None:
            for h in self._distance:
                h.visible = False
        if frame.zone is not None:
            self._zone.position = frame.zone.center
            self._zone.radius = frame.zone.radius
            self._zone.visible = True
        else:
            self._zone.visible = False
        self.metrics.content = metrics_markdown(frame, extra_metrics)
        self.last = frame


__all__ = ["CellView", "set_page_title"]
