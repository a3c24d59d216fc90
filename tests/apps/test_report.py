"""report.html / metrics.json writer."""

import json

from matplotlib.figure import Figure

from safecobot.apps.report import write_report


def test_report_embeds_figures_and_keeps_json_valid(tmp_path):
    fig = Figure()
    fig.subplots().plot([0, 1], [1, 0])
    write_report(tmp_path, "T <1>", {"a": 1.5, "nested": {"b": float("nan")}, "c": [1, 2]}, [("cap", fig)], "sum")
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert data == {"a": 1.5, "nested": {"b": "nan"}, "c": [1, 2]}
    html = (tmp_path / "report.html").read_text()
    assert "T &lt;1&gt;" in html and "nested.b" in html and "<figcaption>cap</figcaption>" in html
    assert (tmp_path / "figure1.png").read_bytes()[:4] == b"\x89PNG"
