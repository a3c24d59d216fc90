"""The replay page: a recorded run with a time slider, play/pause and the metrics at the slider's time."""

from __future__ import annotations

import threading
import time

from ._page_loop import PageLoop
from .replay import Replay
from .view import CellView


class ReplayPage(PageLoop):
    """Builds the replay GUI on ``server`` for ``replay``; :meth:`start` runs the playback clock."""

    def __init__(self, server, replay: Replay, *, title: str = "recording", fps: float = 25.0) -> None:
        self.server, self.replay, self.fps = server, replay, float(fps)
        gui = server.gui
        gui.configure_theme(control_width="medium", show_share_button=False)
        span = max(replay.end - replay.start, 1e-3)
        step = max(round(span / 2000.0, 4), 1e-4)
        with gui.add_folder("Replay"):
            gui.add_markdown(f"replay of {title}: {replay.start:.3f} s to {replay.end:.3f} s, {len(replay.t)} samples")
            self.slider = gui.add_slider(
                "Time [s]", min=replay.start, max=replay.start + span, step=step, initial_value=replay.start
            )
            self.playing = gui.add_checkbox("Play", initial_value=False)
            self.speed = gui.add_slider("Speed", min=0.1, max=4.0, step=0.1, initial_value=1.0)
        self.view = CellView(server)
        self.slider.on_update(lambda _e: self.show(self.slider.value))
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.show(replay.start)

    def show(self, t: float) -> None:
        """Draw the frame at ``t`` [s]."""
        self.view.show(self.replay.frame_at(t))

    def _run(self) -> None:
        last = time.perf_counter()
        while not self._stop.is_set():
            time.sleep(1.0 / self.fps)
            now = time.perf_counter()
            if self.playing.value:
                t = self.slider.value + (now - last) * self.speed.value
                if t >= self.replay.end:
                    t, self.playing.value = self.replay.end, False
                self.slider.value = t  # on_update redraws
            last = now

    def start(self) -> ReplayPage:
        self._start_loop(self._run, "safecobot-replay")
        return self


__all__ = ["ReplayPage"]
