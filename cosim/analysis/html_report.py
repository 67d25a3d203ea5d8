"""``report.html``: one self-contained page per run directory (and per sweep), opened by any
browser or CI artifact viewer with no server and no network.

A sweep's page (:func:`write_sweep_report`): one row per case (axes, status, the sweep's
chosen metrics, each case's own report as a relative link when it has one) and
``summary.png`` embedded.

A run's page: scenario name, status and message; the expectations (pass / fail); the
metrics; the fired events; every plot of ``plots/`` embedded as a PNG data URI; the sensor
frames as an animated GIF when the run stored them (at most :data:`MAX_FRAMES`, evenly
picked); the scenario as given and resolved; versions and the command. Nothing is linked:
the file can be mailed or archived on its own.
"""

from __future__ import annotations

import base64
import html
import json
import math
import tempfile
from pathlib import Path
from typing import Any

from cosim.run.record import write_atomic

MAX_FRAMES = 200
"""Frames in the report's animation (a long run stores thousands; the GIF keeps it small)."""

_STYLE = """body{font-family:sans-serif;max-width:75em;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}
td.num{text-align:right;font-family:monospace}.pass{color:#070}.fail{color:#b00;font-weight:bold}
pre{background:#f6f6f6;padding:.5em;overflow:auto;max-height:30em}img{max-width:100%}"""


def _esc(x: Any) -> str:
    return html.escape(str(x))


def _num(v: Any) -> str:
    if isinstance(v, float):
        return "NaN" if math.isnan(v) else f"{v:.6g}"
    return _esc(v)


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode()}"


def _read_json(path: Path, default: Any) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return default


def _animation(run_dir: Path) -> str:
    """An <img> of the stored sensor frames as a GIF, or "" when the run stored none."""
    h5 = run_dir / "timeseries.h5"
    if not h5.exists():
        return ""
    import h5py
    import numpy as np

    with h5py.File(h5, "r") as f:
        if "frames" not in f:
            return ""
        frames, times = f["frames/frames"], f["frames/frames_time_s"][()]
        pick = np.unique(np.linspace(0, frames.shape[0] - 1, min(MAX_FRAMES, frames.shape[0])).round().astype(int))
        shown = frames[pick.tolist()]
    from cosim.sensing.render import animate

    span = float(times[-1] - times[0]) if times.size > 1 else 1.0
    fps = max(1.0, min(50.0, (len(pick) - 1) / span if span > 0 else 10.0))
    with tempfile.TemporaryDirectory() as tmp:
        gif = animate(shown, fps, Path(tmp) / "frames.gif")
        uri = _data_uri(gif, "image/gif")
    return (f"<h2>Sensor frames</h2><p>{len(pick)} of {frames.shape[0]} frames, "
            f"t = {times[0]:.2f}-{times[-1]:.2f} s</p><img alt='sensor frames' src='{uri}'>")


def write_run_report(run_dir: Path) -> Path:
    """Write ``run_dir/report.html`` from what the run directory holds; returns its path."""
    run_dir = Path(run_dir)
    info = _read_json(run_dir / "run.json", {})
    metrics = _read_json(run_dir / "metrics.json", {})
    events = _read_json(run_dir / "events.json", [])
    status = info.get("status", "unknown")
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{_esc(info.get('scenario', run_dir.name))} - slosh-cosim</title>"
             f"<style>{_STYLE}</style></head><body>",
             f"<h1>{_esc(info.get('scenario', run_dir.name))}</h1>",
             f"<p>status <b class='{'pass' if status == 'complete' else 'fail'}'>{_esc(status)}</b>; simulated "
             f"{_num(info.get('simulated_time_s', 0.0))} of {_num(info.get('stop_time_s', 0.0))} s in "
             f"{_num(info.get('wall_time_s', 0.0))} s wall; started {_esc(info.get('started_utc', ''))}</p>"]
    if info.get("message"):
        parts.append(f"<p>{_esc(info['message'])}</p>")
    if info.get("expectations"):
        rows = "".join(f"<tr><td class='{'pass' if e['passed'] else 'fail'}'>{'ok' if e['passed'] else 'FAIL'}</td>"
                       f"<td>{_esc(e['message'])}</td></tr>" for e in info["expectations"])
        parts.append(f"<h2>Expectations</h2><table>{rows}</table>")
    if metrics:
        rows = "".join(f"<tr><td>{_esc(k)}</td><td class='num'>{_num(v)}</td></tr>" for k, v in metrics.items())
        parts.append(f"<h2>Metrics</h2><table><tr><th>metric</th><th>value</th></tr>{rows}</table>")
    if events:
        rows = "".join(f"<tr><td class='num'>{_num(e.get('time_s'))}</td><td>{_esc(e.get('name'))}</td>"
                       f"<td>{_esc(e.get('action'))}</td><td>{_esc(e.get('detail', ''))}</td></tr>" for e in events)
        parts.append(f"<h2>Events</h2><table><tr><th>t [s]</th><th>name</th><th>action</th><th>detail</th></tr>"
                     f"{rows}</table>")
    plots = sorted((run_dir / "plots").glob("*.png")) if (run_dir / "plots").is_dir() else []
    if plots:
        parts.append("<h2>Plots</h2>")
        parts += [f"<h3>{_esc(p.stem)}</h3><img alt='{_esc(p.stem)}' src='{_data_uri(p, 'image/png')}'>" for p in plots]
    parts.append(_animation(run_dir))
    for name, title in (("scenario.yaml", "Scenario (as given)"), ("scenario.resolved.yaml", "Scenario (resolved)")):
        if (run_dir / name).exists():
            parts.append(f"<h2>{title}</h2><pre>{_esc((run_dir / name).read_text())}</pre>")
    if info.get("versions"):
        rows = "".join(f"<tr><td>{_esc(k)}</td><td>{_esc(v)}</td></tr>" for k, v in info["versions"].items())
        parts.append(f"<h2>Versions</h2><table>{rows}</table><p>command: <code>{_esc(info.get('command', ''))}</code>"
                     f"</p><p>FMU {_esc(info.get('fmu_guid', ''))}</p>")
    parts.append("</body></html>\n")
    out = run_dir / "report.html"
    write_atomic(out, "".join(parts))
    return out


def write_sweep_report(out: Path, title: str, rows: list[dict[str, Any]], axes: list[str],
                       metrics: list[str] | None = None) -> Path:
    """Write ``out/report.html`` for a sweep: the summary table and plot; returns its path."""
    out = Path(out)
    shown = list(metrics or [])
    cols = ["case", *axes, "status", *shown]
    head = "".join(f"<th>{_esc(c)}</th>" for c in cols)
    body = []
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, "")
            if c == "case" and (out / str(r.get("hash", "")) / "report.html").exists():
                cells.append(f"<td><a href='{_esc(r['hash'])}/report.html'>{_esc(v)}</a></td>")
            elif c == "status":
                cells.append(f"<td class='{'pass' if v == 'complete' else 'fail'}'>{_esc(v)}"
                             f"{': ' + _esc(r['error']) if r.get('error') else ''}</td>")
            else:
                cells.append(f"<td class='num'>{_num(v)}</td>" if isinstance(v, (int, float))
                             else f"<td>{_esc(v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    failed = sum(r.get("status") != "complete" for r in rows)
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{_esc(title)} - slosh-cosim sweep"
             f"</title><style>{_STYLE}</style></head><body><h1>{_esc(title)}</h1>",
             f"<p>{len(rows)} cases, <span class='{'fail' if failed else 'pass'}'>{failed} not complete</span>; "
             f"every metric of every case: summary.csv / summary.json</p>",
             f"<table><tr>{head}</tr>{''.join(body)}</table>"]
    if (out / "summary.png").exists():
        parts.append(f"<h2>Summary</h2><img alt='summary' src='{_data_uri(out / 'summary.png', 'image/png')}'>")
    parts.append("</body></html>\n")
    path = out / "report.html"
    write_atomic(path, "".join(parts))
    return path
