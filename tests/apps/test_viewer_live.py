"""Live view of a running avoidance scenario: the observer hook feeds the page and a replayable recording."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from safecobot.apps.report import unexplained
from safecobot.errors import ConfigurationError

pytestmark = pytest.mark.sockets  # a viser server and the scenario's thread


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_live_avoid_arm_runs_and_records(tmp_path):
    import viser

    from safecobot import robots
    from safecobot.apps.viewer.live import LiveScenario
    from safecobot.apps.viewer.replay import Replay
    from safecobot.sim import load_recording

    server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        live = LiveScenario(server, "avoid-arm", out=tmp_path, duration=2.0, speed=0.0)
        metrics = live.run()
        assert live.frames > 0 and live.view.last is not None
        assert "finished" in live.status.content
        assert (tmp_path / "report.html").exists() and np.isfinite(metrics["min_true_distance_m"])
        assert unexplained(metrics) == []  # every metric of the report is explained
        rec = load_recording(tmp_path / "recording.npz")
        assert rec["human/capsules"].values.shape[1:] == (7, 7)
        last = live.view.last
        assert last.zone is not None and last.nominal_path.shape[1] == 3
        assert last.metrics["min_distance_m"] == pytest.approx(
            np.linalg.norm(np.diff(last.distance_segment, axis=0)), abs=1e-9
        )
        rp = Replay(robots.iiwa14("media_flange_electric"), rec)
        f = rp.frame_at(rp.end)
        assert f.zone is not None and f.distance_segment is not None
        # the page's distance is the scenario's own ground truth
        assert rec["min_distance_m"].values.min() == pytest.approx(metrics["min_true_distance_m"], abs=1e-3)
    finally:
        server.stop()


def test_unknown_live_scenario():
    import viser

    from safecobot.apps.viewer.live import LiveScenario

    server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        with pytest.raises(ConfigurationError, match="avoid-arm"):
            LiveScenario(server, "handguide-line")
        with pytest.raises(ConfigurationError, match="speed"):
            LiveScenario(server, "avoid-arm", speed=-1.0)
    finally:
        server.stop()
