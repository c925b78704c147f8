"""The flight report's page: :func:`report` assembles one self-contained HTML file.

The page holds plotly's JavaScript bundle and the report's data (the figures, each entry's
profiles and track), both gzip-compressed and base64-encoded by default
(:attr:`ReportOptions.compress`): plotly's bundle alone is 4.8 MB, so the page unpacks them
with the browser's own ``DecompressionStream`` (Chromium 80, Firefox 113, Safari 16.4 and
later) and then draws the figures.  The only hand-written JavaScript is that loader and the
click handler that shows a trajectory on the map and in the profiles panel.  The exports are
plain ``data:`` links, which download without any script.
"""

from __future__ import annotations

import base64
import datetime as _dt
import functools
import gzip
import hashlib
import html
import json
import math
import re
import shlex
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from .. import io as rio
from .._io import atomic_write
from .._version import __version__
from ..errors import RiskoptError, ValidationError
from ..io._common import _risk_units
from ..problem import Problem, load_problem
from .content import (
    Entry,
    entries_of,
    front_figure,
    map_figure,
    profile_layout,
    profile_traces,
    track_data,
)

__all__ = ["report", "ReportOptions"]


@dataclass(frozen=True, kw_only=True)
class ReportOptions:
    """How :func:`report` builds its page.

    Attributes
    ----------
    resolution : int
        Cells of the density raster along the map's longer side (default 160).
    export_budget : int
        Most bytes of exported files embedded as download links (default 1,500,000), the
        smallest first; files past it are listed with their size and not embedded.
    compress : bool
        Embed plotly's bundle and the data gzip-compressed (default True: a demo report of
        about 3 MB instead of 6 MB); False embeds them as they are, for browsers without
        ``DecompressionStream``.
    max_pieces : int or None
        Most polynomial pieces of the embedded Crazyflie export's fit (None: the exporter's
        default, what the firmware holds).
    fit_tolerance : float or None
        Largest fit error of the embedded Crazyflie export, m (None: the exporter's default).
    """

    resolution: int = 160
    export_budget: int = 1_500_000
    compress: bool = True
    max_pieces: int | None = None
    fit_tolerance: float | None = None

    def fit_options(self) -> dict[str, Any]:
        """The Crazyflie export's keywords set here (``max_pieces``, ``tolerance``)."""
        out: dict[str, Any] = {}
        if self.max_pieces is not None:
            out["max_pieces"] = int(self.max_pieces)
        if self.fit_tolerance is not None:
            out["tolerance"] = float(self.fit_tolerance)
        return out


_JS = r"""
"use strict";
async function unpack(id) {
  const el = document.getElementById(id);
  if (el.dataset.encoding !== "gzip+base64") return el.textContent;
  const bytes = Uint8Array.from(atob(el.textContent.trim()), c => c.charCodeAt(0));
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  return await new Response(stream).text();
}
async function main() {
  if (typeof Plotly === "undefined") {
    const s = document.createElement("script");
    s.text = await unpack("plotly-bundle");
    document.head.appendChild(s);
  }
  const R = JSON.parse(await unpack("report-data"));
  const cfg = {responsive: true, displaylogo: false};
  await Plotly.newPlot("map", R.map.data, R.map.layout, cfg);
  await Plotly.newPlot("front", R.front.data, R.front.layout, cfg);
  const sel = R.map.data.findIndex(t => t.meta === "selected");
  async function show(key) {
    const tr = R.tracks[key], label = R.labels[key];
    if (sel >= 0) await Plotly.restyle("map", {x: [tr.x], y: [tr.y], customdata: [tr.customdata],
      hovertemplate: [tr.hovertemplate], name: ["selected: " + label]}, [sel]);
    const layout = structuredClone(R.profiles_layout);
    await Plotly.react("profiles", structuredClone(R.profiles[key]), layout, cfg);
    document.getElementById("selected-label").textContent = label;
    document.querySelectorAll("tr[data-key]").forEach(
      r => r.classList.toggle("selected", r.dataset.key === key));
    document.body.dataset.selected = key;
  }
  document.getElementById("front").on("plotly_click", ev => {
    const key = ev.points.length ? ev.points[0].customdata : null;
    if (key in R.tracks) show(key);
  });
  document.querySelectorAll("tr[data-key]").forEach(
    r => r.addEventListener("click", () => show(r.dataset.key)));
  await show(R.selected);
  document.getElementById("status").textContent = "";
  document.body.dataset.ready = "1";
}
main().catch(err => {
  console.error(err);
  document.getElementById("status").textContent = "The report could not be drawn: " + err;
});
"""

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#222;
background:#f6f7f9}
header{background:#1d2b3a;color:#fff;padding:14px 24px}
header h1{margin:0;font-size:22px}header p{margin:4px 0 0;color:#c9d3de;font-size:14px}
main{max-width:1500px;margin:0 auto;padding:12px 18px}
.row{display:grid;grid-template-columns:1.15fr 1fr;gap:12px}
.card{background:#fff;border:1px solid #dde1e6;border-radius:6px;padding:8px;margin:0 0 12px}
h2{font-size:17px;margin:6px 4px 8px}
table{border-collapse:collapse;font-size:13px;width:100%}
th,td{padding:4px 8px;border-bottom:1px solid #e5e7ea;text-align:right;white-space:nowrap}
th:first-child,td:first-child{text-align:left}th{background:#f0f2f5}
tr[data-key]{cursor:pointer}tr[data-key]:hover{background:#f3f7ff}
tr.selected{background:#fff3c4 !important}
td.bad{color:#b00020;font-weight:600}
dl{display:grid;grid-template-columns:max-content 1fr;gap:3px 14px;font-size:13px;margin:4px}
dt{color:#666}dd{margin:0;font-family:ui-monospace,monospace;word-break:break-all}
.exports a{display:inline-block;margin:3px 10px 3px 0;padding:3px 9px;border:1px solid #9ab;
border-radius:4px;text-decoration:none;color:#124;font-size:13px;background:#f3f7fb}
.note{color:#666;font-size:12px;margin:4px}#status{color:#b00020;margin:6px 4px}
@media (max-width:1000px){.row{grid-template-columns:1fr}}
"""


@functools.lru_cache(maxsize=2)
def _bundle(compress: bool) -> str:
    """plotly's JavaScript bundle, gzip + base64 (or as it is)."""
    from plotly.offline import get_plotlyjs

    js = get_plotlyjs()
    return _pack(js) if compress else js


def _pack(text: str) -> str:
    return base64.b64encode(gzip.compress(text.encode("utf-8"), 9, mtime=0)).decode("ascii")


def _fmt(v: Any) -> str:
    """A table cell: 4 significant digits, yes/NO, '-' for nothing."""
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else "-"
    return "-" if v is None else html.escape(str(v))


def _bad(row: dict[str, Any]) -> bool:
    s = str(row.get("status", "")).lower()
    return (row.get("verified") is False or row.get("reaches_goal") is False or "fallback" in s
            or "failed" in s)


def _table(entries: list[Entry], cum_unit: str) -> str:
    cols = [("risk", f"risk ({cum_unit})"), ("time", "time, s"), ("energy", "energy, J"),
            ("battery_used", "battery used, %"), ("verified", "verified"),
            ("reaches_goal", "reaches goal"), ("status", "status"), ("model", "model")]
    head = "<tr><th>trajectory</th>" + "".join(f"<th>{h}</th>" for _, h in cols) + "</tr>"
    body = []
    for e in entries:
        key = f' data-key="{e.key}"' if e.trajectory is not None else ""
        label = html.escape(e.label) + (f" <small>{html.escape(e.row['how'])}</small>"
                                        if e.row.get("how") else "")
        cells = []
        for k, _ in cols:
            bad = ((k in ("verified", "reaches_goal") and e.row.get(k) is False)
                   or (k == "status" and _bad(e.row)))
            cls = ' class="bad"' if bad else ""
            cells.append(f"<td{cls}>{_fmt(e.row.get(k))}</td>")
        body.append(f"<tr{key}><td>{label}</td>{''.join(cells)}</tr>")
    return f"<table id=\"comparison\">{head}{''.join(body)}</table>"


def _provenance(problem: Problem, problem_file: Any, command: str | None) -> dict[str, str]:
    if problem_file is not None:
        data = FsPath(problem_file).read_bytes()
        where, what = str(problem_file), "sha256 of the file"
    else:
        data = json.dumps(problem.to_dict(), sort_keys=True).encode("utf-8")
        where, what = "(built in Python, no file)", "sha256 of the problem's canonical JSON"
    import plotly

    return {"problem": problem.name, "problem file": where,
            what: hashlib.sha256(data).hexdigest(), "riskopt version": __version__,
            "command line": command if command is not None else shlex.join(sys.argv),
            "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "python": sys.version.split()[0], "plotly": plotly.__version__}


def _exports(entry: Entry | None, problem: Problem, origin: Any, budget: int,
             fit: dict[str, Any] | None = None) -> tuple[list[tuple[str, str, int]], list[str]]:
    """(file name, data URI, size) of each export of ``entry`` and notes on those left out."""
    if entry is None or entry.trajectory is None:
        return [], ["no trajectory to export"]
    links: list[tuple[str, str, int]] = []
    written: list[tuple[str, bytes]] = []
    notes: list[str] = []
    used = 0
    slug = re.sub(r"[^a-z0-9]+", "-", entry.label.lower().split("(")[0]).strip("-")
    stem = f"{problem.name}-{slug or entry.key}"
    smoothing = getattr(entry.source, "smoothing", None)
    with tempfile.TemporaryDirectory(prefix="riskopt-report-") as tmp:
        for w in rio.writers():
            name = f"{stem}{w.suffix}"
            if w.geographic and origin is None:
                notes.append(f"{w.name}: needs a geographic origin (the problem has none)")
                continue
            obj = smoothing if (w.name == "crazyflie" and smoothing is not None) \
                else entry.trajectory
            kw = dict(fit or {}) if w.name == "crazyflie" else {}
            try:
                rep = rio.export(obj, FsPath(tmp) / name, format=w.name, problem=problem,
                                 origin=origin, lift=True, **kw)   # a point mass: lifted
            except RiskoptError as err:
                notes.append(f"{w.name}: {err}")
                continue
            written.append((name, rep.path.read_bytes()))
    # the smallest files first, so that one large file does not crowd out the others
    fits = set()
    for name, data in sorted(written, key=lambda nd: len(nd[1])):
        if used + len(data) <= budget:
            used += len(data)
            fits.add(name)
        else:
            notes.append(f"{name} ({len(data) / 1e6:.1f} MB) is not embedded (over the "
                         "report's export budget): write it with riskopt solve --export")
    for name, data in written:
        if name in fits:
            uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
            links.append((name, uri, len(data)))
    return links, notes


def _primary(entries: list[Entry]) -> Entry | None:
    """The entry the page opens with: the front's knee, else the NLP, else the first; among
    the flights that reach the goal (``row["reaches_goal"]``) when there is one, so that a
    flight that misses the goal is never the one the page puts forward."""
    flown = [e for e in entries if e.trajectory is not None]
    reach = [e for e in flown if e.row.get("reaches_goal") is not False]
    for pool in (reach, flown):
        for pick in (lambda e: e.row.get("knee"), lambda e: e.label == "nlp", lambda e: True):
            for e in pool:
                if pick(e):
                    return e
    return None


def _script(id_: str, text: str, compress: bool, kind: str) -> str:
    enc = ' data-encoding="gzip+base64"' if compress else ""
    if not compress:
        text = text.replace("</script", "<\\/script")
    return f'<script type="{kind}" id="{id_}"{enc}>{text}</script>'


def report(problem: Any, results: Any = None, *, front: Any = None, out: Any = None,
           problem_file: Any = None, command: str | None = None, origin: Any = None,
           exports: bool = True, title: str | None = None, options: ReportOptions | None = None,
           overwrite: bool = True) -> str:
    """A flight report: one self-contained, interactive HTML page (works offline).

    The page shows the terrain and the zones shaded by risk density with every strategy's
    path (toggled from the legend); the Pareto front (or, without one, each strategy's risk
    against time), where clicking a point shows its trajectory on the map and its risk rate,
    cumulative risk, speed, altitude, thrust and battery over time; the comparison table; the
    problem's provenance; with a geographic origin, latitude and longitude in the hover text;
    and download links for the exports of the trajectory the page opens with (the front's
    knee, else the NLP's, else the first).

    Parameters
    ----------
    problem : Problem or path-like
        A problem, or a problem file (which then also gives the provenance).
    results : mapping label -> result, sequence of results, or one result, optional
        Strategy results (:func:`riskopt.strategies.run_strategy`), plan results
        (:func:`riskopt.plan`), :class:`~riskopt.Trajectory` or :class:`~riskopt.Path`.
        A sequence is labelled by each result's strategy.
    front : ParetoFront, optional
        What :func:`riskopt.sweep` returns; its points must hold trajectories.
    out : path-like, optional
        Also write the page there (atomically).
    problem_file : path-like, optional
        The problem's file, for the provenance (its name and sha256); default ``problem``
        when that is a path.
    command : str, optional
        The command line shown in the provenance (default: this process's).
    origin : Origin or (lat, lon, alt), optional
        Geo-reference of the local frame (default: the problem's).
    exports : bool
        Embed the exports of the opening trajectory as download links (geographic formats
        need an origin).
    title : str, optional
    options : ReportOptions, optional
    overwrite : bool
        With False an existing ``out`` raises :class:`~riskopt.errors.ValidationError`.

    Returns
    -------
    str
        The HTML page.

    Examples
    --------
    >>> from riskopt import Problem, CircleZone, Straight
    >>> p = Problem("hop", [CircleZone([5, 0], 2.0)], start=[0, 0], goal=[10, 0])
    >>> page = report(p, {"line": Straight([0, 0], [10, 0])}, exports=False, command="doc")
    >>> page.startswith("<!DOCTYPE html>"), "hop" in page
    (True, True)
    """
    opts = options or ReportOptions()
    if not isinstance(problem, Problem):
        problem_file = problem if problem_file is None else problem_file
        problem = load_problem(problem)
    if out is not None and not overwrite and FsPath(out).exists():
        raise ValidationError("out", "already exists (pass overwrite/--force to replace it)",
                              str(out))
    if origin is None:
        origin = problem.origin
    elif not hasattr(origin, "lat"):
        origin = tuple(float(v) for v in origin)
    per = problem.objective.per.value
    entries = entries_of(problem, results, front)
    if not entries:
        raise ValidationError("results", "must hold at least one result or a front with "
                              "points", None)
    primary = _primary(entries)
    has_front = any(e.group == "front" for e in entries)
    _, cum_unit = _risk_units(problem.zones, per)
    flown = [e for e in entries if e.trajectory is not None]
    data = {
        "map": map_figure(problem, entries, primary, origin=origin,
                          resolution=opts.resolution),
        "front": json.loads(front_figure(entries, has_front, cum_unit).to_json()),
        "profiles_layout": profile_layout(problem.zones, per),
        "profiles": {e.key: profile_traces(e, problem.zones, per) for e in flown},
        "tracks": {e.key: track_data(e, origin) for e in flown},
        "labels": {e.key: e.label for e in flown},
        "selected": primary.key if primary is not None else None,
    }
    for tr in data["map"]["data"]:
        if tr.get("name") == "selected" and primary is not None:
            tr.update(meta="selected", name=f"selected: {primary.label}")
    payload = json.dumps(data, separators=(",", ":"), ensure_ascii=False, default=_json_default)
    links, notes = (_exports(primary, problem, origin, opts.export_budget, opts.fit_options())
                    if exports
                    else ([], []))
    prov = _provenance(problem, problem_file, command)
    page = _page(problem, title, entries, primary, cum_unit, prov, links, notes, origin,
                 payload, opts.compress)
    if out is not None:
        atomic_write(out, page, overwrite=overwrite)
    return page


def _json_default(v: Any) -> Any:
    if hasattr(v, "tolist"):
        return v.tolist()
    raise TypeError(f"not JSON serialisable: {type(v).__name__}")


def _page(problem: Problem, title: str | None, entries: list[Entry], primary: Entry | None,
          cum_unit: str, prov: dict[str, str], links: list, notes: list[str], origin: Any,
          payload: str, compress: bool) -> str:
    name = html.escape(title or f"riskopt flight report: {problem.name}")
    desc = html.escape(problem.description or "")
    n_s = sum(e.group == "strategy" for e in entries)
    n_f = sum(e.group == "front" for e in entries)
    sub = (f"{len(problem.zones)} zones · {n_s} strateg{'y' if n_s == 1 else 'ies'}"
           + (f" · {n_f} points on the Pareto front" if n_f else "")
           + f" · risk per {problem.objective.per.value}"
           + (f" · origin {origin[0] if isinstance(origin, tuple) else origin.lat:.6f}°, "
              f"{origin[1] if isinstance(origin, tuple) else origin.lon:.6f}°"
              if origin is not None else ""))
    prov_html = "".join(f"<dt>{html.escape(k)}</dt><dd>{html.escape(v)}</dd>"
                        for k, v in prov.items())
    export_html = "".join(
        f'<a download="{html.escape(n)}" href="{u}">{html.escape(n)} '
        f'<small>({s / 1e3:.0f} kB)</small></a>' for n, u, s in links)
    note_html = "".join(f'<p class="note">{html.escape(t)}</p>' for t in notes)
    opening = html.escape(primary.label) if primary is not None else "-"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="riskopt {html.escape(__version__)}">
<title>{name}</title><style>{_CSS}</style></head>
<body>
<header><h1>{name}</h1><p>{desc}</p><p>{html.escape(sub)}</p></header>
<main>
<div id="status">Drawing the report…</div>
<div class="row">
<div class="card"><div id="map"></div></div>
<div class="card"><div id="front"></div></div>
</div>
<div class="card"><h2>Selected trajectory: <span id="selected-label">{opening}</span></h2>
<div id="profiles"></div></div>
<div class="card"><h2>Comparison</h2>{_table(entries, cum_unit)}
<p class="note">Exact risk (each zone's own profile) of the flown trajectory; click a row to
show it.  Battery: state of charge used by the flight.</p></div>
<div class="card exports"><h2>Exports of {opening}</h2>
<p class="note">The trajectory the report opens with, in every format riskopt writes.</p>{export_html or ''}{note_html}</div>
<div class="card"><h2>Provenance</h2><dl>{prov_html}</dl></div>
</main>
{_script("plotly-bundle", _bundle(compress), compress, "text/plain" if compress else "text/javascript")}
{_script("report-data", _pack(payload) if compress else payload, compress, "application/json")}
<script>{_JS}</script>
</body></html>
"""
