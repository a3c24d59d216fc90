"""The teach page's robot thread and its texts, without a browser (the browser test drives the buttons)."""

from __future__ import annotations

import socket
import threading

import numpy as np

from safecobot.apps.viewer.server import open_viewer
from safecobot.apps.viewer.teach_page import program_markdown
from safecobot.sim import load_recording


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _run(page, fn) -> None:
    """Submit ``fn`` to the robot thread and wait until it has been carried out."""
    done = threading.Event()

    def wrapped():
        try:
            fn()
        finally:
            done.set()

    page.submit(wrapped)
    assert done.wait(60.0), "the robot thread did not run the command"


def test_commands_texts_and_recording(tmp_path):
    h = open_viewer("teach", port=_free_port(), realtime=False, out=str(tmp_path))
    page = h.page
    try:
        assert program_markdown(page.session).startswith("*empty program")
        _run(page, page.session.play)  # nothing to play: an error on the page, no crash
        _run(page, lambda: None)
        assert page.error == ""  # each command clears the last error
        _run(page, page.session.play)
        assert "no poses" in page.status_markdown()
        _run(page, lambda: page.session.jog("+y"))
        rest = threading.Event()
        _run(page, lambda: None)
        while not rest.is_set():  # wait for rest through the robot thread itself
            _run(page, lambda: page.session.at_rest and rest.set())
        _run(page, page._save_pose)
        _run(page, lambda: page.session.gripper(False))
        text = program_markdown(page.session)
        x, y, z = (1000 * np.array(page.session.program.moves[0].position)).round(1)
        assert text.splitlines() == [f"1. move P1 ({x:.1f}, {y:.1f}, {z:.1f}) mm", "2. gripper close"]
        assert "mode: teach (at rest)" in page.status_markdown() and "gripper: closed" in page.status_markdown()
        _run(page, page._save_recording)
        rec = load_recording(tmp_path / "recording.npz")
        assert rec["joints"].values.shape[1] == 7 and rec["path/taught"].values.shape == (1, 3)
        assert page.commands_done >= 8
    finally:
        h.close()
