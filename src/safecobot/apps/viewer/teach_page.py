"""The teach page: jog buttons, save pose, gripper, program list, play, save/load, over a live 3-D view.

Every button puts a command in a queue; one background thread owns the robot and runs, each
control cycle, either the precision hand-guiding controller (teach mode) or the program player
(play mode), and redraws the cell at most ``fps`` times a second. The robot is therefore only
ever touched from one thread, whatever the page does; that thread also hands the robot back
(:meth:`TeachSession.close`: on a KST connection, leave DirectServo and disconnect) when the page
closes.

On a real robot (a session without a virtual hand) the jog buttons are shown disabled with a note:
the operator pushes the handle. Not an enabling device, not an emergency stop: see docs/hmi.md.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from pathlib import Path

import numpy as np

from ...control.program import MoveStep, load_program, save_program
from ...errors import SafecobotError
from ...sim.recorder import Recorder
from ._page_loop import PageLoop
from .scene import cell_frame
from .teach import AXES, PLAY, TeachSession
from .view import CellView

log = logging.getLogger(__name__)

#: Shown instead of working jog buttons when the session has no virtual hand (a real robot).
NO_JOG_NOTE = "*jog buttons: twin only. On the real robot push the handle to move it, then Save pose.*"

#: Joint samples kept for the recording: one every this many control cycles.
RECORD_EVERY = 10


def program_markdown(session: TeachSession) -> str:
    """The program list as the page shows it (positions in mm, base frame)."""
    steps = session.program.steps
    if not steps:
        how = "jog the robot" if session.can_jog else "push the handle"
        return f"*empty program: {how} and press Save pose*"
    lines = []
    for i, s in enumerate(steps, 1):
        if isinstance(s, MoveStep):
            x, y, z = (1000.0 * np.array(s.position)).round(1)
            lines.append(f"{i}. move {s.name} ({x:.1f}, {y:.1f}, {z:.1f}) mm")
        else:
            lines.append(f"{i}. gripper {'open' if s.open else 'close'}")
    return "\n".join(lines)


class TeachPage(PageLoop):
    """Builds the teach GUI on ``server`` and runs ``session`` in a background thread.

    Parameters
    ----------
    server : viser.ViserServer
    session : TeachSession
    program_path : path
        Default file of the Save/Load program buttons.
    recording_path : path
        File the Save recording button writes (joints, taught path; replay with ``safecobot view``).
    realtime : bool
        Run the twin at wall-clock speed (True) or as fast as the CPU allows while something moves.
    robot_paced : bool
        The robot's ``step()`` itself waits for the next control period (a real robot through
        :class:`~safecobot.interfaces.kst.KstClient`, whose clock is the wall clock): tick it
        back to back (``realtime`` is then ignored).
    robot_label : str
        Which robot the page drives, shown first in the status (e.g. ``"KST 172.31.1.147:30001"``).
    fps : float
        Largest redraw rate of the 3-D view and the texts [1/s].
    """

    def __init__(
        self,
        server,
        session: TeachSession,
        *,
        program_path="program.json",
        recording_path="out/teach/recording.npz",
        realtime: bool = True,
        robot_paced: bool = False,
        robot_label: str = "",
        fps: float = 25.0,
    ) -> None:
        self.server, self.session = server, session
        self.realtime, self.fps = bool(realtime), float(fps)
        self.robot_paced, self.robot_label = bool(robot_paced), str(robot_label)
        self.recording_path = Path(recording_path)
        self._queue: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.recorder = Recorder()
        self._cycle = 0
        self.played = ""
        self.error = ""
        #: Commands the robot thread has carried out (shown on the page, so a client can wait for one).
        self.commands_done = 0
        gui = server.gui
        gui.configure_theme(control_width="medium", show_share_button=False)
        with gui.add_folder("Teach"):
            self.status = gui.add_markdown("mode: teach")
            if not session.can_jog:
                self.jog_note = gui.add_markdown(NO_JOG_NOTE)
            #: The jog buttons by axis (disabled without a virtual hand; a click would be refused anyway).
            self.jog_buttons = {}
            for axis in AXES:
                b = gui.add_button(f"Jog {axis}", disabled=not session.can_jog)
                b.on_click(lambda _e, a=axis: self.submit(lambda: self.session.jog(a)))
                self.jog_buttons[axis] = b
            gui.add_button("Save pose").on_click(lambda _e: self.submit(self._save_pose))
            gui.add_button("Gripper open").on_click(lambda _e: self.submit(lambda: self.session.gripper(True)))
            gui.add_button("Gripper close").on_click(lambda _e: self.submit(lambda: self.session.gripper(False)))
        with gui.add_folder("Program"):
            self.program_md = gui.add_markdown(program_markdown(session))
            gui.add_button("Play program").on_click(lambda _e: self.submit(self._play))
            gui.add_button("Stop").on_click(lambda _e: self.submit(self.session.stop))
            gui.add_button("Clear program").on_click(lambda _e: self.submit(self.session.clear))
            self.path_text = gui.add_text("Program file", str(program_path))
            gui.add_button("Save program").on_click(lambda _e: self.submit(self._save_program))
            gui.add_button("Load program").on_click(lambda _e: self.submit(self._load_program))
            gui.add_button("Save recording").on_click(lambda _e: self.submit(self._save_recording))
        self.view = CellView(server)

    # ------------------------------------------------------------------ commands (robot thread)
    def submit(self, fn) -> None:
        """Run ``fn()`` on the robot thread before its next cycle."""
        self._queue.put(fn)

    def _save_pose(self) -> None:
        step = self.session.save_pose()
        self.recorder.record("path/taught", self.session.robot.time(), step.position)
        self.message = f"saved {step.name}"

    def _play(self) -> None:
        self.played = ""
        self.session.play()

    def _save_program(self) -> None:
        p = save_program(self.session.program, self.path_text.value)
        self.message = f"saved the program to {p}"

    def _load_program(self) -> None:
        self.session.load(load_program(self.path_text.value))
        self.message = f"loaded {self.path_text.value}"

    def _save_recording(self) -> None:
        p = self.recorder.save(self.recording_path)
        self.message = f"saved the recording to {p}"

    # ------------------------------------------------------------------ loop
    message = ""

    def _busy(self) -> bool:
        s = self.session
        return s.mode == PLAY or not s.at_rest

    def _commands(self) -> None:
        while True:
            try:
                fn = self._queue.get_nowait()
            except queue.Empty:
                return
            try:
                self.error = ""
                fn()
            except (SafecobotError, OSError) as exc:
                self.error = str(exc)
            self.commands_done += 1

    def _tick(self) -> None:
        s = self.session
        was_playing = s.mode == PLAY
        s.tick()
        if was_playing and s.mode != PLAY and s.player is not None:
            reached, moves = s.player.reached, s.program.moves
            err = max(float(np.linalg.norm(T[:3, 3] - np.array(m.position))) for T, m in zip(reached, moves))
            self.played = f"played {len(reached)}/{len(moves)} poses, largest TCP error {1000 * err:.2f} mm"
        self._cycle += 1
        if self._cycle % RECORD_EVERY == 0:
            self.recorder.record("joints", s.robot.time(), s.robot.joint_positions())

    def status_markdown(self) -> str:
        s = self.session
        if s.mode == PLAY and s.player is not None:
            state = "playing " + s.player.step_name
        else:
            state = "at rest" if s.at_rest else "moving"
        lines = [f"robot: {self.robot_label}"] if self.robot_label else []
        lines += [
            f"mode: {s.mode} ({state})",
            f"gripper: {'open' if s.gripper_open else 'closed'}",
            f"program: {len(s.program.moves)} poses, {len(s.program.steps)} steps",
            f"commands done: {self.commands_done}",
        ]
        if self.played:
            lines.append(self.played)
        if self.message:
            lines.append(self.message)
        if self.error:
            lines.append(f"**error: {self.error}**")
        return "\n\n".join(lines)

    def redraw(self) -> None:
        s = self.session
        taught = np.array([m.position for m in s.program.moves]).reshape(-1, 3)
        info = s.info
        extra: dict[str, object] = {"mode": s.mode}
        if info is not None:
            extra["hand force [N]"] = float(np.linalg.norm(info.f_b))
            extra["EEF speed [m/s]"] = float(np.linalg.norm(info.xdot[:3]) * info.alpha)
            extra["joint-limit factor alpha"] = float(info.alpha)
        frame = cell_frame(s.model, s.robot.joint_positions(), t=s.robot.time(), taught_path=taught)
        with self.server.atomic():
            self.view.show(frame, extra)
            self._show_texts()

    def run(self) -> None:
        """The robot thread's loop (returns when :meth:`close` is called), then :meth:`TeachSession.close`."""
        try:
            self._loop()
        finally:
            self._release()

    def _loop(self) -> None:
        last_draw = -1.0
        self._clock = (time.perf_counter(), self.session.robot.time())  # wall and robot time at the start
        while not self._stop.is_set():
            self._commands()
            try:
                self._advance()
                now = time.perf_counter()
                if now - last_draw >= 1.0 / self.fps:
                    self.redraw()
                    last_draw = now
            except SafecobotError as exc:  # e.g. the robot refused a command: hold, say why, go on teaching
                self.error = f"the robot refused a command: {exc}"
                try:
                    self.session.stop()
                except SafecobotError as again:  # the robot does not answer at all (connection lost)
                    self.error = f"the robot loop stopped: {exc}; then {again}"
                    self._redraw_texts()
                    return
            except Exception as exc:  # shown on the page; the loop ends, the robot holds
                self.error = f"the robot loop stopped: {type(exc).__name__}: {exc}"
                self._redraw_texts()
                raise

    def _show_texts(self) -> None:
        self.status.content = self.status_markdown()
        self.program_md.content = program_markdown(self.session)

    def _redraw_texts(self) -> None:
        """The status and program texts only, without the 3-D view (after the robot loop stopped)."""
        try:
            self._show_texts()
        except SafecobotError:  # at_rest asks the robot; without an answer, say so at least
            self.status.content = f"**error: {self.error}**"

    def _release(self) -> None:
        """Hand the robot back once (on the robot thread, or after it ended); errors are shown, not raised."""
        try:
            self.session.close()
        except (SafecobotError, OSError) as exc:
            self.error = f"handing the robot back failed: {exc}"
            log.warning("%s", self.error)

    def close(self) -> None:
        """Stop the robot thread (which hands the robot back) and wait for it (at most 5 s)."""
        super().close()
        if self._thread is None or not self._thread.is_alive():
            self._release()  # never started, or already done: a second call is a no-op
        else:
            log.warning("the teach page's robot thread did not stop within 5 s; the robot is not handed back")

    def _advance(self) -> None:
        """Run the control cycles due now: real time, or a burst while something moves (``realtime=False``)."""
        period = self.session.robot.period
        if self.robot_paced:  # the robot's step() waits for its period
            self._tick()
        elif self.realtime:
            wall0, sim0 = self._clock
            n = int((sim0 + (time.perf_counter() - wall0) - self.session.robot.time()) / period)
            if n > 200:  # lagging: do not try to catch up
                self._clock = (time.perf_counter(), self.session.robot.time())
                n = 200
            for _ in range(max(n, 0)):
                self._tick()
            if n <= 0:
                time.sleep(period)
        elif self._busy():
            for _ in range(50):
                self._tick()
        else:
            time.sleep(0.01)

    def start(self) -> TeachPage:
        self.redraw()
        self._start_loop(self.run, "safecobot-teach")
        return self


__all__ = ["TeachPage", "program_markdown", "RECORD_EVERY", "NO_JOG_NOTE"]
