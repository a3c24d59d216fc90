"""A :class:`~safecobot.cell.CellSpec` as cell-file text (TOML) that reads back to an equal spec.

Floats are written with ``repr`` (the shortest text that reads back to the same double), so a
written spec loads bit for bit. Defaults of the twin's layout and of the coworker's script steps
are left out (the file stays readable); every other key is written.
"""

from __future__ import annotations

import json
from dataclasses import MISSING, fields
from typing import Any

from ..sim import CellLayout, HoldForearmOut, LowerArm, Reach, Stand, Walk
from .spec import CellSpec

_KIND_OF = {Walk: "walk", Stand: "stand", Reach: "reach", HoldForearmOut: "hold_forearm_out", LowerArm: "lower_arm"}


def value(v: Any) -> str:
    """One TOML value: booleans, numbers (floats by ``repr``), strings (JSON escapes are TOML's), arrays, tables."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }" if v else "{}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if hasattr(v, "tolist"):  # numpy scalars and arrays
        return value(v.tolist())
    raise TypeError(f"no TOML form for {type(v).__name__}")


def _floats(x) -> list[float]:
    return [float(v) for v in x]


def _table(name: str, entries: dict[str, Any], arrays: dict[str, list[dict]] | None = None) -> list[str]:
    """``[name]`` with its keys (None values left out) and arrays of inline tables, one item per line."""
    lines = [f"[{name}]"]
    lines += [f"{k} = {value(v)}" for k, v in entries.items() if v is not None]
    for key, items in (arrays or {}).items():
        if items:
            lines.append(f"{key} = [")
            lines += [f"  {value(item)}," for item in items]
            lines.append("]")
    return lines + [""]


def _device(kind: str, host: str, port: int, scheme: str, local: str) -> str:
    if kind == local:
        return local
    shown = f"[{host}]" if ":" in host else host
    return f"{scheme}://{shown}:{port}"


def _step(seg) -> dict[str, Any]:
    out: dict[str, Any] = {"kind": _KIND_OF[type(seg)]}
    for f in fields(seg):
        v = getattr(seg, f.name)
        if f.default is MISSING or v != f.default:
            if f.name == "waypoints":
                v = [_floats(w) for w in v]
            elif f.name == "target":
                v = _floats(v)
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                v = float(v)
            out[f.name] = v
    return out


def cell_text(spec: CellSpec) -> str:
    """The cell file of ``spec`` (see :func:`safecobot.cell.files.dump_cell`)."""
    r, s, m, t, c, tw, lg = spec.robot, spec.scanner, spec.imus, spec.task, spec.controller, spec.twin, spec.logging
    lines = [f"# cell {spec.name}, written by safecobot.cell.files.dump_cell", ""]
    lines += _table(
        "cell", {"name": spec.name, "title": spec.title, "summary": spec.summary, "duration": float(spec.duration)}
    )
    lines += _table("robot", {"device": _device(r.kind, r.host, r.port, "kst", "twin"), "model": r.model,
                              "flange": r.flange})  # fmt: skip
    mounting = None if s.mounting is None else dict(zip(("x", "y", "z", "yaw"), _floats(s.mounting)))
    lines += _table(
        "scanner",
        {
            "device": _device(s.kind, s.host, s.port, "tim", "sim"),
            "model": s.model,
            "stale_after": float(s.stale_after),
            "mounting": mounting,
        },
    )
    lines += _table(
        "imus",
        {
            "device": _device(m.kind, m.bind, m.port, "udp", "sim"),
            "stale_after": float(m.stale_after),
            "mapping": {k: int(v) for k, v in m.mapping} or None,
        },
    )
    task: dict[str, Any] = {
        "goal_pauses": t.goal_pauses,
        "reach_tolerance": float(t.reach_tolerance),
        "calibration": float(t.calibration),
        "calibration_heading": None if t.calibration_heading is None else float(t.calibration_heading),
        "start": None if t.start is None else _floats(t.start),
    }
    if t.program:
        assert t.path is not None
        task |= {"program": t.program, "program_speed": float(t.path.speed),
                 "program_avoidance": bool(t.path.segments[0].avoidance)}  # fmt: skip
    elif t.hold_point is not None:
        task["hold"] = _floats(t.hold_point)
    lines += _table("task", task)
    if t.path is not None and not t.program:
        p = t.path
        segments = []
        for sg in p.segments:
            item: dict[str, Any] = {"to": _floats(sg.end)}
            if sg.speed is not None:
                item["speed"] = float(sg.speed)
            item["avoidance"] = sg.avoidance
            if sg.name:
                item["name"] = sg.name
            segments.append(item)
        lines += _table("task.path", {"start": _floats(p.start), "speed": float(p.speed)}, {"segments": segments})
    lines += _table("controller", {"kind": c.kind, **{k: float(v) for k, v in c.params}})
    if spec.shield.mode != "off" or spec.shield.params:
        lines += _table("shield", {"mode": spec.shield.mode, **{k: float(v) for k, v in spec.shield.params}})
    if tw.fixtures is not None and len(tw.fixtures):
        rows = [{"start": _floats(f[:3]), "end": _floats(f[3:6]), "radius": float(f[6])} for f in tw.fixtures]
        lines += _table("twin", {}, {"fixtures": rows})
    layout = {}
    for f in fields(CellLayout):
        v = getattr(tw.layout, f.name)
        if f.name == "obstacles" or v == f.default:
            continue
        layout[f.name] = _floats(v) if isinstance(v, tuple) else (v if isinstance(v, bool) else float(v))
    boxes = [{"pos": _floats(b.pos), "half": _floats(b.half), "name": b.name} for b in tw.layout.obstacles]
    if layout or boxes:
        lines += _table("twin.layout", layout, {"obstacles": boxes})
    cw = tw.coworker
    if cw.script:
        lines += _table(
            "twin.coworker",
            {"start": _floats(cw.start), "percentile": int(cw.percentile), "sex": cw.sex},
            {"script": [_step(seg) for seg in cw.script]},
        )
    lines += _table("logging", {"out": None if lg.out is None else str(lg.out), "snapshots": lg.snapshots})
    return "\n".join(lines).rstrip("\n") + "\n"


__all__ = ["cell_text", "value"]
