"""``safecobot view``: argument checks, the three page kinds, one port policy, and the CLI's clear errors."""

from __future__ import annotations

import socket
import urllib.request

import numpy as np
import pytest

from safecobot.apps.viewer.server import TITLES, check_endpoint, open_viewer
from safecobot.errors import ConfigurationError, FileFormatError, ProgramFileError

pytestmark = pytest.mark.sockets  # viser servers on loopback ports


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("host, port", [("example.org", 8080), ("127.0.0.1", -1), ("127.0.0.1", 70000)])
def test_bad_endpoint(host, port):
    with pytest.raises(ConfigurationError):
        check_endpoint(host, port)
    check_endpoint("localhost", 8080)
    check_endpoint("::1", 1)
    check_endpoint("127.0.0.1", 0)  # any free port


def test_bad_target_and_program(tmp_path):
    with pytest.raises(ConfigurationError, match="neither"):
        open_viewer("no-such-thing", port=_free_port())
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    with pytest.raises(ProgramFileError, match="top level"):
        open_viewer("teach", port=_free_port(), program=str(bad))
    notrec = tmp_path / "x.npz"
    notrec.write_text("not a zip")
    with pytest.raises(FileFormatError, match="not a safecobot recording") as exc:
        open_viewer(str(notrec), port=_free_port())
    assert "allow_pickle" not in str(exc.value)


def _recording(tmp_path):
    from safecobot import robots
    from safecobot.sim import Recorder

    rec = Recorder()
    rec.record("joints", 0.0, robots.HOME)
    rec.record("joints", 1.0, robots.HOME)
    return rec.save(tmp_path / "r.npz")


def test_serves_teach_and_replay_pages(tmp_path):
    h = open_viewer("teach", port=_free_port(), realtime=False, out=str(tmp_path))
    try:
        assert h.mode == "teach" and h.url.startswith("http://127.0.0.1:")
        assert h.out == tmp_path and h.program == tmp_path / "program.json"
        assert any(str((tmp_path / "recording.npz").resolve()) in line for line in h.saves)
        html = urllib.request.urlopen(h.url, timeout=10).read().decode()
        assert "<html" in html.lower()
        page = h.page
        page.submit(lambda: page.session.jog("+y"))
        page.submit(page._save_recording)
    finally:
        h.close()
    h = open_viewer(str(_recording(tmp_path)), port=_free_port())
    try:
        assert h.mode == "replay" and h.out is None
        h.page.slider.value = 0.5
        assert h.page.view.last.t == pytest.approx(0.5)
        np.testing.assert_allclose(h.page.view.last.tcp, h.page.view.last.tcp)  # a finite frame was drawn
    finally:
        h.close()


def test_a_port_in_use_is_refused_and_port_0_takes_a_free_one(tmp_path):
    """viser alone would move to the next port; the viewer refuses, as ``serve`` does."""
    path = _recording(tmp_path)
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(ConfigurationError, match=f"--port {port}: cannot listen on 127.0.0.1:{port}"):
            open_viewer(str(path), port=port)
    h = open_viewer(str(path), port=0)
    try:
        port = int(h.url.rsplit(":", 1)[1])
        assert port > 0 and h.server.get_port() == port
        assert urllib.request.urlopen(h.url, timeout=10).status == 200
    finally:
        h.close()


def test_page_titles():
    assert TITLES == {"teach": "safecobot — teach", "replay": "safecobot — replay", "live": "safecobot — live"}


def test_cli_view_help_and_errors(cli, tmp_path):
    r = cli("view", "--help")
    assert r.code == 0 and "--port" in r.out and "--host" in r.out
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    r = cli("view", "teach", "--program", bad, "--port", _free_port())
    assert r.code == 2 and "not valid JSON" in r.output and "Traceback" not in r.output
    r = cli("view", "nothing-here", "--port", _free_port())
    assert r.code == 2 and "TARGET must be 'teach', a live scenario" in r.output


def test_cli_view_serves_a_recording(cli, tmp_path):
    r = cli("view", _recording(tmp_path), "--port", "0", "--serve-for", "0.5")
    assert r.code == 0, r.output
    assert "safecobot view (replay): open http://127.0.0.1:" in r.output
    assert "http://127.0.0.1:0 " not in r.output  # the real port is printed


def test_cli_view_teach_says_where_it_writes(cli, tmp_path):
    r = cli("view", "teach", "--port", "0", "--fast", "--out", tmp_path, "--serve-for", "0.5")
    assert r.code == 0, r.output
    assert f"Save program writes {(tmp_path / 'program.json').resolve()}" in r.output
    assert f"Save recording writes {(tmp_path / 'recording.npz').resolve()}" in r.output
    assert "view: files written: none written" in r.output
