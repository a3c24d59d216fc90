"""The web HMI in headless Chromium (Playwright, the system's /usr/bin/chromium; `make test` installs it).

Opens the teach page on the twin, teaches three points with the jog buttons, closes the gripper,
plays the program, and checks what the page shows and what the twin did; then a replay page.
Screenshots go to a temporary folder, and to docs/img/hmi-*.png (the pictures of docs/hmi.md) only
when SAFECOBOT_UPDATE_SCREENSHOTS=1 (``make docs-images``), so a test run leaves the working tree as it
was. Every wait is for a state on the page, never for a time.
"""

from __future__ import annotations

import json
import os
import re
import socket
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.sockets  # viser servers, the robot threads and a browser

CHROMIUM = Path("/usr/bin/chromium")
DOCS_IMG = Path(__file__).parents[2] / "docs" / "img"
IMG = DOCS_IMG
WAIT_MS = 60_000  # upper bound of one wait for the page (the twin runs as fast as it can)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module", autouse=True)
def _screenshot_folder(tmp_path_factory):
    """docs/img with SAFECOBOT_UPDATE_SCREENSHOTS=1, else a temporary folder."""
    global IMG
    if os.environ.get("SAFECOBOT_UPDATE_SCREENSHOTS") != "1":
        IMG = tmp_path_factory.mktemp("hmi-screenshots")
    yield
    IMG = DOCS_IMG


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        why = (
            f"{CHROMIUM} is missing: install Debian's chromium package (`make test` tries: apt-get install -y "
            "chromium; see out/chromium-install.log)"
        )
        if os.environ.get("SAFECOBOT_REQUIRE_BROWSER") == "1":  # CI: the browser test must run
            pytest.fail(why)
        pytest.skip(why)
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is missing: pip install -e '.[dev]'")
    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=str(CHROMIUM),
            headless=True,
            args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
        )
        yield b
        b.close()


def _wait_text(page, *needles: str) -> str:
    """Wait until the page's text contains every needle; returns the text."""
    from playwright.sync_api import expect

    for n in needles:
        expect(page.locator("body")).to_contain_text(n, timeout=WAIT_MS)
    return page.inner_text("body")


def _screenshot(page, name: str) -> None:
    """Close viser's notifications (software-WebGL warning) and save IMG/<name> (a real, non-empty PNG)."""
    for button in page.locator(".mantine-Notification-root button").all():
        button.click()
    page.screenshot(path=str(IMG / name))
    assert (IMG / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _wait_title(page, title: str) -> None:
    """Wait until the browser tab is called ``title`` (viser's own page is called "Viser")."""
    from playwright.sync_api import expect

    expect(page).to_have_title(title, timeout=WAIT_MS)


def _click(page, label: str) -> None:
    page.get_by_role("button", name=label, exact=True).click(timeout=WAIT_MS)


def _set_program_file(page, path) -> None:
    """Type ``path`` into the page's "Program file" field (the text input holding a .json name)."""
    box = page.locator("input.mantine-TextInput-input[value$='.json']")
    box.fill(str(path), timeout=WAIT_MS)
    box.press("Enter")


def test_teach_three_points_and_play(browser, tmp_path):
    from safecobot import kinematics
    from safecobot.apps.viewer.server import open_viewer
    from safecobot.control.program import load_program

    handle = open_viewer("teach", port=_free_port(), realtime=False, out=str(tmp_path))
    try:
        page = browser.new_page(viewport={"width": 1280, "height": 860})
        page.goto(handle.url)
        _wait_title(page, "safecobot — teach")
        session = handle.page.session
        start = session.tcp_pose()[:3, 3].copy()
        _wait_text(page, "mode: teach (at rest)", "commands done: 0")
        done = 0
        for k, axis in enumerate(("+x", "+y", "-z"), 1):
            _click(page, f"Jog {axis}")
            done += 1
            _wait_text(page, f"commands done: {done}", "(at rest)")
            _click(page, "Save pose")
            done += 1
            _wait_text(page, f"commands done: {done}", f"program: {k} poses")
        _click(page, "Gripper close")
        done += 1
        text = _wait_text(page, f"commands done: {done}", "gripper: closed", "gripper close")
        _screenshot(page, "hmi-teach.png")

        # what the twin did while teaching: three saved poses, each one jog along its axis
        moves = session.program.moves
        assert [m.name for m in moves] == ["P1", "P2", "P3"]
        p = np.array([start] + [m.position for m in moves])
        steps = np.diff(p, axis=0)
        for step, (axis, sign) in zip(steps, ((0, 1), (1, 1), (2, -1))):
            assert sign * step[axis] > 0.02  # moved along the pushed axis ...
            off = np.delete(step, axis)
            assert np.abs(off).max() < 5e-5  # ... and (precision hand-guiding) only along it
        for m in moves:  # the page lists the exact poses in mm
            x, y, z = (1000 * np.array(m.position)).round(1)
            assert f"move {m.name} ({x:.1f}, {y:.1f}, {z:.1f}) mm" in text
        assert session.robot.digital_outputs[0]  # output on = gripper closed

        # save the program from the page; it is a readable file that loads back
        prog_file = tmp_path / "taught.json"
        _set_program_file(page, prog_file)
        _click(page, "Save program")
        done += 1
        _wait_text(page, f"commands done: {done}", "saved the program")
        assert json.loads(prog_file.read_text())["format"] == "safecobot-program"
        assert load_program(prog_file) == session.program

        # move away, then play the program: the twin returns to each taught pose
        _click(page, "Jog +z")
        done += 1
        _wait_text(page, f"commands done: {done}", "(at rest)")
        _click(page, "Gripper open")  # opens the gripper now and appends "gripper open" to the program ...
        done += 1
        _wait_text(page, f"commands done: {done}", "gripper: open", "program: 3 poses, 5 steps")
        assert not session.robot.digital_outputs[0]
        _click(page, "Load program")  # ... so load the saved program back (3 moves, then close)
        done += 1
        _wait_text(page, f"commands done: {done}", "loaded", "program: 3 poses, 4 steps")
        _click(page, "Play program")
        done += 1
        text = _wait_text(page, f"commands done: {done}", "played 3/3 poses", "mode: teach (at rest)")
        _screenshot(page, "hmi-play.png")
        err_mm = float(re.search(r"largest TCP error ([0-9.]+) mm", text).group(1))
        assert err_mm < 0.05
        reached = handle.page.session.player.reached
        for T, m in zip(reached, moves):
            assert np.linalg.norm(T[:3, 3] - np.array(m.position)) < 5e-5
        final = kinematics.tcp_pose(session.model, session.robot.joint_positions())[:3, 3]
        assert np.linalg.norm(final - np.array(moves[-1].position)) < 5e-5
        # the program ends with its gripper close: the output is on again
        assert session.robot.digital_outputs[0]

        # a bad program file gives a clear error on the page and leaves the program as it was
        bad = tmp_path / "bad.json"
        bad.write_text(
            '{"format": "safecobot-program", "version": 1, "robot": {"name": "iiwa14", "n": 7}, '
            '"steps": [{"kind": "move", "position": [0.5, 0.0]}]}'
        )
        _set_program_file(page, bad)
        _click(page, "Load program")
        done += 1
        _wait_text(page, f"commands done: {done}", "error:", "steps[0]")
        assert len(session.program.moves) == 3
        page.close()
    finally:
        handle.close()


def test_replay_page_with_slider(browser, tmp_path):
    from safecobot import kinematics, robots
    from safecobot.apps.viewer.server import open_viewer
    from safecobot.sim import Recorder

    model = robots.iiwa14("media_flange_electric")
    rec = Recorder()
    human = np.array([[0.9, 0.3, -0.2, 0.9, 0.3, 0.6, 0.12], [0.9, 0.3, 0.6, 0.6, 0.2, 0.6, 0.05]])
    for t in np.linspace(0.0, 2.0, 41):
        q = robots.HOME + np.array([0.5 * t, 0, 0, 0, 0, 0, 0])
        rec.record("joints", t, q)
        rec.record("human/capsules", t, human + np.array([0, -0.1 * t, 0, 0, -0.1 * t, 0, 0]))
        rec.record("tcp_speed_mps", t, 0.1 * t)
    rec.record("path/nominal", 0.0, [kinematics.tcp_pose(model, robots.HOME)[:3, 3], [0.5, 0.4, 0.5]])
    path = rec.save(tmp_path / "run.npz")
    handle = open_viewer(str(path), port=_free_port())
    try:
        page = browser.new_page(viewport={"width": 1280, "height": 860})
        page.goto(handle.url)
        _wait_title(page, "safecobot — replay")
        _wait_text(page, "replay of run.npz", "Time [s]", "min_distance_m")
        handle.page.slider.value = 1.5  # what the slider does when dragged
        from playwright.sync_api import expect

        expect(page.get_by_role("row", name=re.compile(r"^t \[s\]"))).to_contain_text("1.500", timeout=WAIT_MS)
        frame = handle.page.view.last
        assert frame.t == pytest.approx(1.5)
        assert frame.distance_segment is not None and "min_distance_m" in frame.metrics
        expect(page.get_by_role("row", name=re.compile("min_distance_m"))).to_contain_text(
            f"{frame.metrics['min_distance_m']:.4g}", timeout=WAIT_MS
        )
        # the distance shown is the true smallest capsule distance of the frame
        from safecobot import geometry

        d = min(
            geometry.capsule_distance(a[:3], a[3:6], a[6], b[:3], b[3:6], b[6]).distance
            for a in frame.robot
            for b in frame.human
        )
        assert frame.metrics["min_distance_m"] == pytest.approx(d)
        _screenshot(page, "hmi-replay.png")
        page.close()
    finally:
        handle.close()


@pytest.mark.slow  # the avoid-arm scenario runs on the page
def test_live_scenario_page(browser, tmp_path):
    from playwright.sync_api import expect

    from safecobot.apps.viewer.server import open_viewer

    handle = open_viewer("avoid-arm", port=_free_port(), out=str(tmp_path), duration=2.5, speed=0.0)
    try:
        page = browser.new_page(viewport={"width": 1280, "height": 860})
        page.goto(handle.url)
        _wait_title(page, "safecobot — live")
        _wait_text(page, "scenario avoid-arm: finished", "min distance")
        frame = handle.page.view.last
        assert frame.human.shape == (7, 7) and frame.zone is not None and frame.distance_segment is not None
        expect(page.get_by_role("row", name=re.compile("min_distance_m"))).to_contain_text(
            f"{frame.metrics['min_distance_m']:.4g}", timeout=WAIT_MS
        )
        assert (tmp_path / "recording.npz").exists()
        _screenshot(page, "hmi-live.png")
        page.close()
    finally:
        handle.close()
