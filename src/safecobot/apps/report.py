"""Scenario output: ``metrics.json`` plus a self-contained ``report.html`` with embedded figures."""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure


def _json_safe(value):
    """Floats that are not finite would make invalid JSON: report them as strings, loudly."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item") and getattr(value, "shape", None) == ():
        return _json_safe(value.item())
    return value


def write_report(out: Path, title: str, metrics: dict, figures: list[tuple[str, Figure]], summary: str = "") -> Path:
    """Write ``out/metrics.json``, one PNG per figure and ``out/report.html`` embedding them.

    Parameters
    ----------
    out : Path
        Output folder (created).
    title : str
        Report heading.
    metrics : dict
        JSON-able figures of merit; shown as a table too.
    figures : list of (caption, matplotlib Figure)
    summary : str
        A short paragraph of what was run (plain text).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(_json_safe(metrics), indent=2))
    parts = [f"<h1>{html.escape(title)}</h1>"]
    if summary:
        parts.append(f"<p>{html.escape(summary)}</p>")
    for i, (caption, fig) in enumerate(figures):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        (out / f"figure{i + 1}.png").write_bytes(buf.getvalue())
        data = base64.b64encode(buf.getvalue()).decode()
        parts.append(
            f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    rows = "".join(
        f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_fmt(v))}</td></tr>" for k, v in _flatten(metrics)
    )
    parts.append(f"<h2>Metrics</h2><table>{rows}</table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
        "img{max-width:100%}table{border-collapse:collapse}td{border:1px solid #ccc;padding:4px 8px}"
        "figcaption{color:#555;font-size:90%}"
    )
    page = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{style}</style></head><body>{''.join(parts)}</body></html>"
    )
    path = out / "report.html"
    path.write_text(page)
    return path


def _flatten(d: dict, prefix: str = ""):
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, key + ".")
        else:
            yield key, v


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)
