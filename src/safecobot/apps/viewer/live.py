"""Live view of a running avoidance scenario (``avoid-arm``, ``avoid-approach``, ``assembly``, ``newton-iiwa``).

The scenario's cell runs (:mod:`safecobot.cell`'s loop, ``_avoidance_cell.run_cell``) in a background thread and calls
:meth:`LiveScenario.observe` at every logging tick (100 Hz). The observer paces the run to wall
time (``speed`` x real time; 0 = as fast as possible), redraws the page at most ``fps`` times a
second and records every observation, so the run is saved as ``recording.npz`` (with
``metrics.json`` and ``report.html``) in ``out`` and can be replayed with ``safecobot view``.
"""

from __future__ import annotations

import dataclasses
import importlib
import logging
import math
import threading
import time
from pathlib import Path

from ...errors import ConfigurationError
from ...sim.recorder import Recorder
from ..scenarios import LIVE, SCENARIOS
from .scene import SafetyZone, cell_frame
from .view import CellView

log = logging.getLogger(__name__)

#: Scenarios with a live view (they run the avoidance cell): name -> module.
LIVE_SCENARIOS = {name: SCENARIOS[name] for name in LIVE}


def observation_frame(model, obs: dict):
    """A CellFrame of one scenario observation (see ``run_cell``'s ``observer``).

    The minimum-distance segment (surface point to surface point) and ``min_distance_m`` are
    computed from the robot's and the true coworker capsules; the safety zone is the influence
    zone: a sphere of radius ``d0`` (eq. 3.26) about the robot's closest point, shown once the
    perception is ready.
    """
    frame = cell_frame(
        model,
        obs["q"],
        t=float(obs["t"]),
        human=obs["human"],
        nominal_path=obs["nominal"],
        metrics={"tcp_speed_mps": float(obs["speed"])},
    )
    d0 = float(obs.get("d0", math.nan))
    if frame.distance_segment is not None and math.isfinite(d0) and d0 > 0:
        frame.metrics["influence_zone_d0_m"] = d0
        frame = dataclasses.replace(frame, zone=SafetyZone(tuple(frame.distance_segment[0]), d0))
    return frame


class LiveScenario:
    """Runs scenario ``name`` in a thread and shows it on ``server``."""

    def __init__(
        self,
        server,
        name: str,
        *,
        out="out/view-live",
        seed: int = 0,
        duration: float | None = None,
        speed: float = 1.0,
        fps: float = 25.0,
    ) -> None:
        if name not in LIVE_SCENARIOS:
            raise ConfigurationError(f"no live view for scenario {name!r}; choose one of {', '.join(LIVE_SCENARIOS)}")
        if not (math.isfinite(speed) and speed >= 0):
            raise ConfigurationError(
                f"--speed must be a finite multiple of real time >= 0 (0 = as fast as possible), got {speed}"
            )
        self.server, self.name, self.out, self.seed = server, name, Path(out), int(seed)
        self.module = importlib.import_module(LIVE_SCENARIOS[name])
        from ...cell.spec import robot_model

        self.spec = self.module.task(duration, None, self.seed)  # the scenario's cell (CellSpec)
        self.model = robot_model(self.spec.robot)
        self.speed, self.fps = float(speed), float(fps)
        self.recorder = Recorder()
        server.gui.configure_theme(control_width="medium", show_share_button=False)
        with server.gui.add_folder("Scenario"):
            self.status = server.gui.add_markdown(f"scenario {name}: starting ...")
        self.view = CellView(server)
        self.metrics: dict | None = None
        self.error = ""
        self._wall0: float | None = None
        self._last_draw = -1.0
        self._thread: threading.Thread | None = None
        self.frames = 0
        self._newest = None  # the newest observation's frame (drawn at the end of the run)

    def observe(self, obs: dict) -> None:
        """``run_cell`` observer: record, pace to wall time, redraw."""
        t = float(obs["t"])
        frame = observation_frame(self.model, obs)
        self._newest = frame
        rec = self.recorder
        rec.record("joints", t, obs["q"])
        rec.record("human/capsules", t, frame.human)
        if "path/nominal" not in rec.names:
            rec.record("path/nominal", t, frame.nominal_path)
        if frame.distance_segment is not None:
            rec.record("distance/segment", t, frame.distance_segment)
        if frame.zone is not None:
            rec.record("zone", t, [*frame.zone.center, frame.zone.radius])
        for k, v in frame.metrics.items():
            rec.record(k, t, v)
        now = time.perf_counter()
        if self._wall0 is None:
            self._wall0 = now - t / self.speed if self.speed > 0 else now
        if self.speed > 0:
            ahead = t / self.speed - (now - self._wall0)
            if ahead > 0:
                time.sleep(ahead)
        if now - self._last_draw >= 1.0 / self.fps:
            self.view.show(frame)
            self.status.content = f"scenario {self.name}: running, t = {t:.2f} s of {self.spec.duration:.1f} s"
            self._last_draw = now
            self.frames += 1

    def run(self) -> dict:
        """Run the scenario to its end (blocking); saves the recording next to the report."""
        from rich.console import Console

        from ..scenarios._avoidance_cell import run_cell

        try:
            self.metrics = run_cell(self.spec, self.out, self.seed, Console(quiet=True), observer=self.observe)
        except Exception as exc:  # shown on the page, then re-raised
            self.error = str(exc)
            self.status.content = f"scenario {self.name}: failed: {exc}"
            raise
        if self._newest is not None:  # the end of the run, whatever the redraw rate skipped
            self.view.show(self._newest)
            self.frames += 1
        path = self.recorder.save(self.out / "recording.npz")
        self.status.content = (
            f"scenario {self.name}: finished; min distance "
            f"{self.metrics.get('min_true_distance_m', float('nan')):.3f} m; recording {path}"
        )
        return self.metrics

    def start(self) -> LiveScenario:
        def _target() -> None:
            try:
                self.run()
            except Exception:  # shown on the page already; logged for whoever runs the server
                log.warning("live scenario %s failed", self.name, exc_info=True)

        self._thread = threading.Thread(target=_target, name="safecobot-live", daemon=True)
        self._thread.start()
        return self

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)


__all__ = ["LiveScenario", "LIVE_SCENARIOS", "observation_frame"]
