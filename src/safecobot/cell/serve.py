"""One twin cell served over the real protocols at once: ``safecobot serve cell``.

:class:`CellServer` builds the twin world of a :class:`~.spec.CellSpec` (:func:`~.twin.build_twin_world`:
the robot at the task's start, the scripted coworker, the scanner at its mounting, the IMUs, the
fixtures) and serves it the way the real cell's devices are reached:

* the robot as a simulated KUKA Sunrise Toolbox server (:class:`~safecobot.interfaces.kst.KstServer`,
  TCP, default port 30001): its controller thread steps the world once per millisecond of wall time;
* the scanner as a simulated SICK TiM5xx (:class:`~safecobot.interfaces.sick.TimServer`, CoLa A and
  B, default port 2112), each scan pushed the moment the world casts it;
* the IMUs as the UDP IMU stream (:class:`~safecobot.interfaces.imu.ImuSender`) to ``imu_to``.

It is **one world**: the scanner and the IMUs sample the same MuJoCo state that the KST client's
commands move, on the world's clock (the scans at 15 Hz, the IMUs at 100 Hz of simulated time, as
in the in-process twin); the world is paced in real time by the KST controller thread, which is the
only thread that touches it. The devices stamp their samples as real ones do, on their own clocks
running in wall time since ``serve cell`` started (the TiM's µs since power-on, the IMU stream's
seconds), not in simulated time: a world that falls behind real time on a loaded machine then
delivers samples of an older world state, never samples that look older than they are.

**Before the run.** Until the first motion command (a servo mode or a PTP), the world does not
advance and the coworker is not in the cell: the TiM streams scans of the empty cell (the world
without its coworker, seeded as :func:`~.twin.empty_cell_scans` is), which is what a runtime
learns its laser background from, and the IMUs are silent. The first command starts the world at
simulated time 0 - the moment the coworker stands at its start spot for the IMU calibration - so a
runtime that connects seconds after ``serve cell`` started still meets the scenario from its
beginning, as the in-process twin does.

**Ground truth.** Every 10 ms of world time the true robot-coworker distance (signed capsule
distance), the robot's joint speed and the robot-fixture distance are logged; :meth:`CellServer.metrics`
gives ``min_true_distance_m``, ``contact``, ``contact_while_moving`` (as :func:`~.metrics.contact_metrics`
defines them) and the serving figures, :meth:`CellServer.write_metrics` writes them as metrics.json.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from pathlib import Path

import numpy as np

from .. import kinematics
from ..errors import ConfigurationError
from ..interfaces.imu import ImuSender
from ..interfaces.kst import KstServer, Mode
from ..interfaces.sick import SourceScan, TimIdentity, TimServer
from ..robots import HOME
from ..sim import ImuSet, LaserScanner, TwinRobot, scanner_mjcf_part
from .imu_source import checked_mapping
from .metrics import contact_metrics
from .spec import CellSpec
from .twin import EMPTY_CELL_SEED, TwinWorld, WorldTruth, build_twin_world

log = logging.getLogger(__name__)

#: World time between two ground-truth rows [s] (100 Hz, as the in-process twin's ground truth).
TRUTH_PERIOD = 0.01


class ServedWorld:
    """The twin world as the :class:`~safecobot.robots.Robot` behind the simulated KST server.

    Everything but :meth:`step` is the twin's; :meth:`step` also publishes what the scanner and the
    IMUs measure and logs the ground truth, all on the calling thread (the KST controller's), so
    nothing else touches the MuJoCo state. Before :attr:`started` it holds the world still and
    streams the empty cell (see the module docstring); ``start_when()`` is asked every cycle.
    """

    def __init__(self, world: TwinWorld, tim: TimServer, imus: ImuSender | None, seed: int) -> None:
        self.world, self.tim, self.imu_sender = world, tim, imus
        twin = world.twin
        self.model, self.period = twin.model, twin.period
        self.start_when = lambda: False
        self.started = threading.Event()
        self.truth = WorldTruth(world)
        self._truth_every = max(1, round(TRUTH_PERIOD / twin.period))
        self._cycles = 0
        self._scan_index = 0
        self.scans_published = 0
        self.imu_readings = 0
        # the empty cell: the world without its coworker, the robot at the KST home pose (the scanner
        # does not see the robot), its scanner seeded as the in-process twin's background is
        self._empty = TwinRobot(
            world.model, world.spec.twin.layout, parts=(scanner_mjcf_part(world.scan_config),), q0=HOME
        )
        self._empty_scanner = LaserScanner(self._empty.mj, world.scan_config, seed=seed + EMPTY_CELL_SEED)
        self._warm_up(seed)
        self._empty_next = time.monotonic()
        self._clock0 = self._empty_next  # the devices' power-on: their clocks run in wall time from here

    def _warm_up(self, seed: int) -> None:
        """Run every compiled kernel of a cycle once before serving (a cold Numba cache compiles for
        seconds: not in the middle of a run), on throwaway sensors so that the world's own noise
        streams stay those of the in-process twin."""
        w = self.world
        ImuSet(w.twin.mj, w.imus.config, seed=seed).read(w.twin.data)
        self._empty_scanner.scan(self._empty.data)
        self._empty_scanner.reset(seed + EMPTY_CELL_SEED)  # the empty cell's scans start over
        kinematics.capsule_table(w.model, w.twin.joint_positions(), out=self.truth.pair.a)
        w.coworker.capsule_table(0.0, out=self.truth.pair.b)
        self.truth.pair.run()
        kinematics.jacobian(w.model, w.twin.joint_positions())
        if self.truth.fixtures is not None:
            self.truth.fixtures.run()

    # the Robot protocol: the twin's
    def time(self) -> float:
        return self.world.twin.time()

    def joint_positions(self) -> np.ndarray:
        return self.world.twin.joint_positions()

    def joint_velocities(self) -> np.ndarray:
        return self.world.twin.joint_velocities()

    def measured_torques(self) -> np.ndarray:
        return self.world.twin.measured_torques()

    def external_torques(self) -> np.ndarray:
        return self.world.twin.external_torques()

    def flange_wrench(self) -> np.ndarray:
        return self.world.twin.flange_wrench()

    def command_joint_positions(self, q) -> None:
        self.world.twin.command_joint_positions(q)

    def command_joint_velocities(self, qd) -> None:
        self.world.twin.command_joint_velocities(qd)

    def set_digital_output(self, index: int, value: bool) -> None:
        self.world.twin.set_digital_output(index, value)

    def step(self) -> None:
        """Publish the samples due now, then advance the world one cycle (once it has started)."""
        if not self.started.is_set():
            if not self.start_when():
                self._empty_cell_scan()
                return
            self.started.set()
            log.info("the world starts: first motion command; the coworker enters at its start")
        w = self.world
        twin = w.twin
        t = twin.time()
        if w.scanner.is_due(t):
            self._push(w.scanner.scan(twin.data).ranges)
        if w.imus.is_due(t):
            r = w.imus.read(twin.data)
            if self.imu_sender is not None:  # stamped on the IMU network's clock, as a real one stamps
                self.imu_sender.send(r.names, r.quat_wxyz, time.monotonic() - self._clock0)
            self.imu_readings += 1
        twin.step()
        self._cycles += 1
        if self._cycles % self._truth_every == 0:  # after the step, as the in-process twin's ground truth
            self.truth.observe()

    def _empty_cell_scan(self) -> None:
        now = time.monotonic()
        if now < self._empty_next:
            return
        period = 1.0 / self._empty_scanner.config.rate
        self._empty_next += period
        if self._empty_next <= now:  # fell behind: go on from now, no burst
            self._empty_next = now + period
        self._push(self._empty_scanner.scan(self._empty.data).ranges)

    def _push(self, ranges: np.ndarray) -> None:
        self._scan_index += 1
        if self.tim.push(SourceScan(ranges, None, self._scan_index)):
            self.scans_published += 1


class CellServer:
    """The twin cell of ``spec`` served over KST, CoLa and the IMU stream (see the module docstring).

    Parameters
    ----------
    spec : CellSpec
        The cell (its twin part: layout, coworker, fixtures; the task's start places the robot).
    seed : int
        Seed of the coworker's sway and every sensor's noise (as ``safecobot run``).
    host : str
        Address the KST and TiM servers listen on (loopback by default).
    kst_port, tim_port : int
        TCP ports (0: any free one; read :attr:`addresses` after :meth:`start`).
    imu_to : (str, int) or None
        Where the IMU datagrams go; None sends none.

    Raises
    ------
    ConfigurationError
        A bad setting; at :meth:`start`, a port that is in use.
    """

    def __init__(
        self,
        spec: CellSpec,
        *,
        seed: int = 0,
        host: str = "127.0.0.1",
        kst_port: int = 30001,
        tim_port: int = 2112,
        imu_to: tuple[str, int] | None = ("127.0.0.1", 5005),
    ) -> None:
        if not isinstance(spec, CellSpec):
            raise ConfigurationError(f"spec must be a CellSpec, got {type(spec).__name__}")
        self.spec, self.seed = spec, int(seed)
        self.world = build_twin_world(spec, self.seed)
        cfg = self.world.scan_config
        self.tim = TimServer(
            None,
            host,
            tim_port,
            n_beams=int(cfg.n_beams),
            scan_rate_hz=float(cfg.rate),
            identity=TimIdentity(device_type=spec.scanner.model),
        )
        self.imu_sender: ImuSender | None = None
        if imu_to is not None:
            ids = dict(checked_mapping(spec.imus.mapping))
            self.imu_sender = ImuSender(
                imu_to[0], int(imu_to[1]), sensor_ids={n: ids[n] for n in self.world.imus.names}
            )
        try:
            self.served = ServedWorld(self.world, self.tim, self.imu_sender, self.seed)
            self.kst = KstServer(self.served, host, kst_port)
        except BaseException:
            self._close_sender()
            raise
        controller = self.kst.controller
        self.served.start_when = lambda: controller.mode is not Mode.IDLE
        self._t_start: float | None = None
        self._t_stop: float | None = None

    @property
    def addresses(self) -> dict[str, tuple[str, int]]:
        """``{"kst": (host, port), "tim": (host, port)}`` and ``"imu"`` (where the stream goes)."""
        out = {"kst": self.kst.address, "tim": self.tim.address}
        if self.imu_sender is not None:
            out["imu"] = (str(self.imu_sender.address[0]), int(self.imu_sender.address[1]))
        return out

    @property
    def running(self) -> bool:
        return self.kst.running and self.tim.running

    @property
    def started(self) -> bool:
        """True once the first motion command started the world."""
        return self.served.started.is_set()

    def start(self) -> CellServer:
        """Listen on both ports and start the world's clock (the KST controller thread); returns self.

        Raises
        ------
        ConfigurationError
            A port in use or a host that is not this machine's (nothing is left running).
        """
        self.tim.start()
        try:
            self.kst.start()
        except BaseException:
            self.tim.stop()
            raise
        self._t_start = time.monotonic()
        log.info("cell %s served: KST on %s:%d, TiM on %s:%d", self.spec.name, *self.kst.address, *self.tim.address)
        return self

    def stop(self) -> None:
        """Stop both servers and close the IMU socket (idempotent)."""
        if self._t_start is not None and self._t_stop is None:
            self._t_stop = time.monotonic()
        self.kst.stop()
        self.tim.stop()
        self._close_sender()

    def _close_sender(self) -> None:
        if self.imu_sender is not None:
            self.imu_sender.close()

    def __enter__(self) -> CellServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def metrics(self) -> dict:
        """Ground truth and serving figures of the world so far (the keys of metrics.json)."""
        truth = self.served.truth.cols
        out = contact_metrics(truth["d_true"], truth["moving"])
        if truth["d_fixture"]:
            out["min_fixture_distance_m"] = float(min(truth["d_fixture"]))
            out["fixture_contact"] = bool(min(truth["d_fixture"]) <= 0.0)
        end = self._t_stop if self._t_stop is not None else time.monotonic()
        out.update(
            {
                "started": self.started,
                "simulated_s": float(self.world.twin.time()),
                "wall_time_s": 0.0 if self._t_start is None else end - self._t_start,
                "tcp_speed_max_mps": float(max(truth["speed"])) if truth["speed"] else 0.0,
                "kst_sessions": int(self.kst.sessions),
                "kst_naks": int(self.kst.naks),
                "control_cycles_late": int(self.kst.controller.missed_deadlines),
                "scans_published": int(self.served.scans_published),
                "scan_telegrams_dropped": int(self.tim.dropped_telegrams),
                "imu_readings": int(self.served.imu_readings),
                "imu_send_errors": 0 if self.imu_sender is None else int(self.imu_sender.send_errors),
            }
        )
        if math.isinf(out["min_true_distance_m"]):
            out["min_true_distance_m"] = None  # no world time passed: no distance was measured
        return out

    def write_metrics(self, out: Path | str) -> Path:
        """Write :meth:`metrics` to ``out``/metrics.json (the folder is created); returns the path."""
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "metrics.json"
        path.write_text(json.dumps(self.metrics(), indent=2))
        return path


__all__ = ["TRUTH_PERIOD", "CellServer", "ServedWorld"]
