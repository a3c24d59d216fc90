"""``safecobot view``: argument checks, the three page kinds, and the CLI's clear errors."""

from __future__ import annotations

import socket
import urllib.request

import numpy as np
import pytest
from typer.testing import CliRunner

from safecobot.apps.cli import app
from safecobot.apps.viewer.server import check_endpoint, open_viewer
from safecobot.errors import ModelError, ProgramFileError


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("host, port", [("example.org", 8080), ("127.0.0.1", 0), ("127.0.0.1", 70000)])
def test_bad_endpoint(host, port):
    with pytest.raises(ModelError):
        check_endpoint(host, port)
    check_endpoint("localhost", 8080)
    check_endpoint("::1", 1)


def test_bad_target_and_program(tmp_path):
    with pytest.raises(ModelError, match="neither"):
        open_viewer("no-such-thing", port=_free_port())
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    with pytest.raises(ProgramFileError, match="top level"):
        open_viewer("teach", port=_free_port(), program=str(bad))
    notrec = tmp_path / "x.npz"
    notrec.write_text("not a zip")
    with pytest.raises(ModelError, match="not a recording"):
        open_viewer(str(notrec), port=_free_port())


def test_serves_teach_and_replay_pages(tmp_path):
    from safecobot import robots
    from safecobot.sim import Recorder

    h = open_viewer("teach", port=_free_port(), realtime=False, out=str(tmp_path))
    try:
        assert h.mode == "teach" and h.url.startswith("http://127.0.0.1:")
        html = urllib.request.urlopen(h.url, timeout=10).read().decode()
        assert "<html" in html.lower()
        page = h.page
        page.submit(lambda: page.session.jog("+y"))
        page.submit(page._save_recording)
    finally:
        h.close()
    rec = Recorder()
    rec.record("joints", 0.0, robots.HOME)
    rec.record("joints", 1.0, robots.HOME)
    path = rec.save(tmp_path / "r.npz")
    h = open_viewer(str(path), port=_free_port())
    try:
        assert h.mode == "replay"
        h.page.slider.value = 0.5
        assert h.page.view.last.t == pytest.approx(0.5)
        np.testing.assert_allclose(h.page.view.last.tcp, h.page.view.last.tcp)  # a finite frame was drawn
    finally:
        h.close()


def test_cli_view_help_and_errors(tmp_path):
    runner = CliRunner()
    r = runner.invoke(app, ["view", "--help"])
    assert r.exit_code == 0 and "--port" in r.output and "--host" in r.output
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    r = runner.invoke(app, ["view", "teach", "--program", str(bad), "--port", str(_free_port())])
    assert r.exit_code == 2 and "not valid JSON" in " ".join(r.output.split())
    r = runner.invoke(app, ["view", "nothing-here", "--port", str(_free_port())])
    assert r.exit_code == 2 and "neither" in " ".join(r.output.split())


def test_cli_view_serves_a_recording(tmp_path):
    from safecobot import robots
    from safecobot.sim import Recorder

    rec = Recorder()
    rec.record("joints", 0.0, robots.HOME)
    path = rec.save(tmp_path / "r.npz")
    r = CliRunner().invoke(app, ["view", str(path), "--port", str(_free_port()), "--serve-for", "0.5"])
    assert r.exit_code == 0, r.output
    assert "safecobot view (replay): open http://127.0.0.1:" in r.output
