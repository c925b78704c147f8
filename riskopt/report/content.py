"""What a flight report shows: its entries (strategies and front points) and its three figures.

An :class:`Entry` is one trajectory of the report with the metrics of its table row.  The
figures are plotly figures (plotly is imported on use): :func:`map_figure` (terrain, zones
shaded by density, every strategy's path and the selected trajectory), :func:`front_figure`
(the Pareto front, or the strategies' risk against time, every point clickable) and
:func:`profile_traces` (risk rate, cumulative risk, speed, altitude, thrust and battery over
time, one set of traces per entry, shown on :func:`profile_layout`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dynamics import Trajectory
from ..dynamics.model import ModelKind
from ..geo import enu_to_geodetic
from ..geometry import Path, Straight
from ..io._common import _risk_units
from ..plot import _risk_series
from ..results import status_name
from ..strategies import _end_point, _metrics, goal_reached
from ..zones import CircleZone

__all__ = ["Entry", "entries_of", "map_figure", "front_figure", "profile_traces",
           "profile_layout", "PALETTE"]

#: trace colours, one per strategy in order (plotly's default qualitative palette)
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
           "#bcbd22", "#7f7f7f", "#d62728")

#: samples along each trajectory, for the map and the profiles
SAMPLES = 400


@dataclass(frozen=True, eq=False)
class Entry:
    """One trajectory of the report.

    Attributes
    ----------
    key : str
        Its id in the page (``s0``, ``s1``, ... for strategies, ``f0``, ... for front points).
    label : str
    group : {"strategy", "front"}
    trajectory : Trajectory or None
        None for a bare geometric path.
    track : ndarray, shape (m, 3)
        Ground track and altitude drawn on the map (sampled along the trajectory, or the
        path's points at the problem's altitude).
    times : ndarray, shape (m,) or None
        The times of ``track`` (None for a path).
    row : dict
        ``risk``, ``time``, ``energy``, ``battery_used``, ``verified``, ``status``, ``model``,
        ``reaches_goal`` (the result's own, else measured from the flown end point with
        :func:`riskopt.strategies.goal_reached`) (and ``weight``, ``knee`` for front points).
    source : object
        What was given (a strategy's result, a plan result, a trajectory or a path).
    """

    key: str
    label: str
    group: str
    trajectory: Any
    track: np.ndarray
    times: Any
    row: dict = field(default_factory=dict)
    source: Any = None


def _sig(values: Any, digits: int = 5) -> list:
    """Values rounded to ``digits`` significant digits, as a JSON-ready list (NaN -> None)."""
    arr = np.asarray(values, dtype=float)
    out = np.char.mod(f"%.{digits}g", arr).astype(float).tolist() if arr.size else []
    return [None if (v is None or not math.isfinite(v)) else v for v in out]


def _model_name(traj: Any) -> str:
    if traj is None:
        return "path"
    kind = "quadrotor" if traj.model.kind is ModelKind.QUADROTOR else "point-mass"
    return f"{kind} ({traj.model.vehicle.name})"


def _float(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _entry(key: str, label: str, group: str, obj: Any, problem: Any) -> Entry:
    """An entry from a StrategyResult, a PlanResult, a Trajectory, or a Path."""
    traj = obj if isinstance(obj, Trajectory) else getattr(obj, "trajectory", None)
    path = getattr(obj, "path", None) if not isinstance(obj, (Path, Straight)) else obj
    if isinstance(path, Straight):
        path = Path([path])
    if traj is not None:
        times = np.linspace(traj.t[0], traj.t[-1], SAMPLES)
        track = traj.sample(times)[:, 0:3]
    else:
        times = None
        pts = np.asarray(path.points if path is not None else obj, dtype=float)[:, 0:2]
        track = np.column_stack([pts, np.full(len(pts), float(problem.altitude))])
    direct = not isinstance(obj, Trajectory)
    row: dict[str, Any] = {k: _float(getattr(obj, k, math.nan)) if direct else math.nan
                           for k in ("risk", "time", "energy", "battery_used")}
    missing = [k for k, v in row.items() if not math.isfinite(v)]
    if missing:   # a plan result has no battery_used, a trajectory or a path no metrics
        measured = _metrics(problem, traj, path if traj is None else None)
        measured.setdefault("risk", measured.get("path_risk", math.nan))
        row.update({k: _float(measured.get(k, math.nan)) for k in missing})
    report = getattr(obj, "report", None)
    verified = getattr(obj, "verified", None)
    if verified is None and report is not None:
        verified = bool(getattr(report, "ok", False))
    if verified is None and traj is not None:
        verified = bool(traj.verify().ok)
    row["verified"] = verified
    status = getattr(obj, "status", None)
    row["status"] = "-" if status is None else (status if isinstance(status, str)
                                                else status_name(status))
    row["model"] = _model_name(traj)
    reaches = getattr(obj, "reaches_goal", None)
    if reaches is None:
        reaches = goal_reached(problem, _end_point(traj, path))[0]
    row["reaches_goal"] = bool(reaches)
    return Entry(key, label, group, traj, track, times, row, obj)


def entries_of(problem: Any, results: Any, front: Any) -> list[Entry]:
    """The report's entries: each result (a mapping label -> result, or a sequence of
    results labelled by their strategy), then each point of the front (fastest first)."""
    if results is None:
        items: list[tuple[str, Any]] = []
    elif isinstance(results, dict):
        items = [(str(k), v) for k, v in results.items()]
    elif isinstance(results, (list, tuple)):
        items = [(_label(r, i), r) for i, r in enumerate(results)]
    else:
        items = [(_label(results, 0), results)]
    out = [_entry(f"s{i}", label, "strategy", r, problem) for i, (label, r) in enumerate(items)]
    if front is not None and front.points:
        knee = front.knee()
        weight = {id(p): w for p, w in zip(front.all, front.weights)}
        budget = {id(p): b for p, b in zip(front.all, front.budgets)}
        for i, p in enumerate(front.points):
            w, b = weight.get(id(p), math.nan), budget.get(id(p), math.nan)
            how = (f"risk weight {w:.3g}" if math.isfinite(w) else
                   f"risk budget {b:.3g}" if math.isfinite(b) else "")
            label = f"front {i + 1}" + (" (knee)" if p is knee else "")
            e = _entry(f"f{i}", label, "front", p, problem)
            e.row.update({"knee": p is knee, "how": how})
            out.append(e)
    return out


def _label(res: Any, i: int) -> str:
    strategy = getattr(res, "strategy", None)
    return str(getattr(strategy, "value", strategy)) if strategy is not None else f"result {i}"


def _bounds(problem: Any, entries: list[Entry]) -> tuple[float, float, float, float]:
    boxes = []
    t = problem.terrain
    if t is not None:
        boxes.append((t.x_min, t.y_min, t.x_max, t.y_max))
    if len(problem.zones) and problem.zones.bounds() is not None:
        boxes.append(problem.zones.bounds())
    for e in entries:
        boxes.append((e.track[:, 0].min(), e.track[:, 1].min(), e.track[:, 0].max(),
                      e.track[:, 1].max()))
    s, g = problem.endpoints()
    boxes.append((min(s[0], g[0]), min(s[1], g[1]), max(s[0], g[0]), max(s[1], g[1])))
    b = np.array(boxes, dtype=float)
    x0, y0, x1, y1 = b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max()
    pad = 0.03 * max(x1 - x0, y1 - y0, 1e-9)
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


def _latlon(points: np.ndarray, origin: Any) -> list:
    lla = enu_to_geodetic(np.asarray(points, dtype=float)[..., 0:2], origin)
    return np.round(lla[..., 0:2], 7).tolist()


def _zone_text(i: int, z: Any, origin: Any) -> tuple[np.ndarray, str]:
    """Outline points and hover text of zone ``i``."""
    if isinstance(z, CircleZone):
        a = np.linspace(0.0, 2 * np.pi, 73)
        ring = np.column_stack([z.center[0] + z.radius * np.cos(a),
                                z.center[1] + z.radius * np.sin(a)])
        shape = f"circle, radius {z.radius:.4g} m, centre ({z.center[0]:.4g}, {z.center[1]:.4g})"
        centre = np.asarray(z.center, dtype=float)
    else:
        ring = np.vstack([z.vertices, z.vertices[:1]])
        shape = f"polygon, {len(z.vertices)} vertices"
        centre = ring[:-1].mean(axis=0)
    sigma = getattr(z, "sigma", None)
    text = (f"<b>zone {i + 1}</b><br>{shape}<br>profile {z.profile.value}, weight "
            f"{z.weight:.4g}" + (f", sigma {sigma:.4g} m" if sigma else ""))
    if origin is not None:
        lat, lon = _latlon(centre[None, :], origin)[0]
        text += f"<br>centre {lat:.6f}°, {lon:.6f}°"
    return ring, text


def map_figure(problem: Any, entries: list[Entry], selected: Entry | None, *,
               origin: Any = None, resolution: int = 160) -> dict[str, Any]:
    """The map, as a plotly figure dict: density raster, zone outlines, terrain, every
    strategy's path, the selected trajectory (the trace named ``selected``, which a click on
    the front replaces), S and T."""
    import plotly.graph_objects as go

    x0, y0, x1, y1 = _bounds(problem, entries)
    span = max(x1 - x0, y1 - y0)
    nx = max(10, int(resolution * (x1 - x0) / span))
    ny = max(10, int(resolution * (y1 - y0) / span))
    gx, gy = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
    mx, my = np.meshgrid(gx, gy)
    zones = problem.zones
    dens = (zones.density(np.column_stack([mx.ravel(), my.ravel()])).reshape(my.shape)
            if len(zones) else np.zeros(mx.shape))
    z = np.where(dens > 0, dens, np.nan)
    rate_unit, _ = _risk_units(zones, problem.objective.per.value)
    hover = "x %{x:.1f} m, y %{y:.1f} m<br>density %{z:.4g}"
    custom = None
    if origin is not None:
        custom = _latlon(np.stack([mx, my], axis=-1), origin)
        hover += "<br>%{customdata[0]:.6f}°, %{customdata[1]:.6f}°"
    # the raster goes in as a plain dict, after the figure is serialised: plotly's validation
    # of a 160 x 160 nested list takes seconds
    heat = {"type": "heatmap", "x": _sig(gx), "y": _sig(gy), "z": [_sig(r, 4) for r in z],
            "colorscale": "Reds", "zmin": 0, "hoverongaps": False, "name": "risk density",
            "hovertemplate": hover + "<extra>risk density</extra>",
            "colorbar": {"title": {"text": "risk density", "side": "right"}, "thickness": 12,
                         "len": 0.75}}
    if custom is not None:
        heat["customdata"] = custom
    fig = go.Figure()
    for i, zone in enumerate(zones):
        ring, text = _zone_text(i, zone, origin)
        fig.add_trace(go.Scatter(
            x=_sig(ring[:, 0]), y=_sig(ring[:, 1]), mode="lines", name="zones",
            legendgroup="zones", showlegend=i == 0, line={"color": "darkred", "width": 1},
            hoverinfo="text", hovertext=text, hoverlabel={"bgcolor": "white"}))
    t = problem.terrain
    if t is not None:
        fig.add_trace(go.Scatter(
            x=[t.x_min, t.x_max, t.x_max, t.x_min, t.x_min],
            y=[t.y_min, t.y_min, t.y_max, t.y_max, t.y_min], mode="lines", name="terrain",
            line={"color": "#555", "width": 1, "dash": "dash"}, hoverinfo="skip"))
    for k, e in enumerate(x for x in entries if x.group == "strategy"):
        fig.add_trace(_track_trace(e, origin, name=e.label, color=PALETTE[k % len(PALETTE)],
                                   width=2.2))
    if selected is not None:
        sel = _track_trace(selected, origin, name="selected", color="black", width=3.5)
        sel.update(line={"dash": "dot"}, legendrank=1)
        fig.add_trace(sel)
    s, g = problem.endpoints()
    fig.add_trace(go.Scatter(
        x=[float(s[0]), float(g[0])], y=[float(s[1]), float(g[1])], mode="markers+text",
        text=["S", "T"], textposition="top right", name="start / goal",
        marker={"symbol": ["circle", "star"], "size": [9, 14], "color": "black"},
        hoverinfo="text", hovertext=["start S", "goal T"]))
    fig.update_layout(
        title={"text": f"{problem.name}: terrain, zones and paths", "x": 0.02},
        xaxis={"title": {"text": "x (east), m"}, "range": [x0, x1], "constrain": "domain"},
        yaxis={"title": {"text": "y (north), m"}, "range": [y0, y1], "scaleanchor": "x",
               "scaleratio": 1, "constrain": "domain"},
        legend={"orientation": "h", "y": -0.12, "x": 0, "font": {"size": 11}},
        margin={"l": 55, "r": 10, "t": 45, "b": 10}, height=560, plot_bgcolor="white",
        hovermode="closest")
    out = json.loads(fig.to_json())
    out["data"].insert(0, heat)
    return out


def track_data(e: Entry, origin: Any) -> dict[str, Any]:
    """x, y, customdata and hover template of an entry's track (for a trace or a click)."""
    tr = e.track
    cols = [_sig(tr[:, 2], 4)]
    hover = f"<b>{e.label}</b><br>x %{{x:.1f}} m, y %{{y:.1f}} m<br>altitude %{{customdata[0]}} m"
    if e.times is not None:
        vel = e.trajectory.sample(e.times)[:, 3:6]
        cols += [_sig(e.times, 5), _sig(np.linalg.norm(vel, axis=1), 4)]
        hover += "<br>t %{customdata[1]} s, speed %{customdata[2]} m/s"
    if origin is not None:
        ll = np.asarray(_latlon(tr, origin))
        cols += [ll[:, 0].tolist(), ll[:, 1].tolist()]
        j = len(cols) - 2
        hover += f"<br>%{{customdata[{j}]:.6f}}°, %{{customdata[{j + 1}]:.6f}}°"
    return {"x": _sig(tr[:, 0], 6), "y": _sig(tr[:, 1], 6),
            "customdata": [list(c) for c in zip(*cols)],
            "hovertemplate": hover + "<extra></extra>"}


def _track_trace(e: Entry, origin: Any, *, name: str, color: str, width: float) -> Any:
    import plotly.graph_objects as go

    d = track_data(e, origin)
    return go.Scatter(mode="lines", name=name, line={"color": color, "width": width,
                                                      "dash": "solid" if e.times is not None
                                                      else "dashdot"}, **d)


def front_figure(entries: list[Entry], has_front: bool, per_unit: str) -> Any:
    """Risk against time: the front's points (coloured by energy, the knee a star) and each
    strategy; every marker's ``customdata`` is its entry's key, so a click selects it."""
    import plotly.graph_objects as go

    fig = go.Figure()
    pts = [e for e in entries if e.group == "front"]
    if pts:
        fig.add_trace(go.Scatter(
            x=[e.row["time"] for e in pts], y=[e.row["risk"] for e in pts],
            mode="lines+markers", name="Pareto front", customdata=[e.key for e in pts],
            text=[f"<b>{e.label}</b><br>{e.row.get('how', '')}<br>energy "
                  f"{e.row['energy']:.4g} J<br>status {e.row['status']}" for e in pts],
            hovertemplate="%{text}<br>time %{x:.4g} s<br>risk %{y:.4g}<extra></extra>",
            line={"color": "#999", "width": 1},
            marker={"size": 13, "color": [e.row["energy"] for e in pts],
                    "colorscale": "Viridis", "line": {"width": 1, "color": "black"},
                    "colorbar": {"title": {"text": "energy, J", "side": "right"},
                                 "thickness": 12, "len": 0.7}}))
        knee = [e for e in pts if e.row.get("knee")]
        if knee:
            fig.add_trace(go.Scatter(
                x=[knee[0].row["time"]], y=[knee[0].row["risk"]], mode="markers", name="knee",
                customdata=[knee[0].key], hovertemplate="knee<extra></extra>",
                marker={"symbol": "star", "size": 22, "color": "rgba(0,0,0,0)",
                        "line": {"width": 2, "color": "crimson"}}))
    for k, e in enumerate(x for x in entries if x.group == "strategy"):
        if not (math.isfinite(e.row["time"]) and math.isfinite(e.row["risk"])):
            continue
        # a flight that misses the goal is not comparable: an open marker, named so
        missed = e.row.get("reaches_goal") is False
        fig.add_trace(go.Scatter(
            x=[e.row["time"]], y=[e.row["risk"]], mode="markers",
            name=e.label + (" (does NOT reach the goal)" if missed else ""),
            customdata=[e.key], marker={"symbol": "diamond-open" if missed else "diamond",
                                        "size": 13,
                                        "color": PALETTE[k % len(PALETTE)],
                                        "line": {"width": 1, "color": "black"}},
            hovertemplate=f"<b>{e.label}</b><br>time %{{x:.4g}} s<br>risk %{{y:.4g}}<br>"
                          f"status {e.row['status']}<extra></extra>"))
    title = ("Pareto front: exact risk against flight time" if has_front
             else "Strategies: exact risk against flight time")
    fig.update_layout(
        title={"text": title + " (click a point)", "x": 0.02},
        xaxis={"title": {"text": "flight time, s"}, "gridcolor": "#eee"},
        yaxis={"title": {"text": f"exact risk, {per_unit}"}, "gridcolor": "#eee"},
        legend={"orientation": "h", "y": -0.18, "x": 0, "font": {"size": 11}},
        margin={"l": 60, "r": 10, "t": 45, "b": 10}, height=560, plot_bgcolor="white",
        hovermode="closest", clickmode="event")
    return fig


_PANELS = ("risk rate", "cumulative risk", "speed, m/s", "altitude, m", "rotor thrust, N",
           "battery, %")


def profile_layout(zones: Any, per: str) -> dict[str, Any]:
    """The layout of the profiles panel (3 x 2 subplots sharing time), as a plain dict."""
    from plotly.subplots import make_subplots

    rate_unit, cum_unit = _risk_units(zones, per)
    titles = (f"risk rate, {rate_unit}", f"cumulative risk, {cum_unit}") + _PANELS[2:]
    fig = make_subplots(rows=3, cols=2, shared_xaxes=True, subplot_titles=titles,
                        vertical_spacing=0.09, horizontal_spacing=0.07)
    fig.update_layout(height=600, margin={"l": 55, "r": 10, "t": 30, "b": 40},
                      plot_bgcolor="white", showlegend=False, hovermode="x unified")
    fig.update_xaxes(gridcolor="#eee")
    fig.update_yaxes(gridcolor="#eee")
    for i in (1, 2, 3, 4, 5):
        fig.update_yaxes(rangemode="tozero", row=(i + 1) // 2, col=2 - i % 2)
    for c in (1, 2):
        fig.update_xaxes(title_text="time, s", row=3, col=c)
    return fig.to_plotly_json()["layout"]


def profile_traces(e: Entry, zones: Any, per: str) -> list[dict[str, Any]]:
    """The six profiles of an entry over time (empty for a bare path), as plotly trace
    dicts placed on :func:`profile_layout`'s axes."""
    tr = e.trajectory
    if tr is None:
        return []
    tt, rate, cum = _risk_series(tr, zones, per, n=SAMPLES)
    state = tr.sample(tt)
    u = tr.input_at(tt)
    if tr.model.kind is ModelKind.QUADROTOR:
        thrust = [(nm, u[:, i]) for i, nm in enumerate(tr.model.input_names)]
    else:
        thrust = [("per rotor", tr.model.vehicle.mass * np.linalg.norm(u, axis=1) / 4.0)]
    try:
        bat = tr.battery()
        battery = np.interp(tt, bat.t, bat.percent)
    except Exception:  # a vehicle without a battery model
        battery = np.full(len(tt), np.nan)
    ones = np.ones(len(tt))
    vmax = getattr(tr.model.vehicle, "max_speed", None)
    limits = [("speed limit", vmax * ones, "limit")] if vmax else []
    if tr.model.kind is ModelKind.QUADROTOR:
        lo, hi = tr.model.input_bounds()
        limits_t = [("thrust max", float(hi[0]) * ones, "limit"),
                    ("thrust min", float(lo[0]) * ones, "limit")]
    else:
        limits_t = []
    series = [(1, [("risk rate", rate, "#d62728")]), (2, [("cumulative risk", cum, "#9467bd")]),
              (3, [("speed", np.linalg.norm(state[:, 3:6], axis=1), "black")] + limits),
              (4, [("altitude", state[:, 2], "#1f77b4")]),
              (5, [(nm, v, None) for nm, v in thrust] + limits_t),
              (6, [("battery", battery, "#2ca02c")])]
    t = _sig(tt, 5)
    out = []
    for panel, lines in series:
        axis = "" if panel == 1 else str(panel)
        for name, vals, color in lines:
            d: dict[str, Any] = {"type": "scatter", "mode": "lines", "x": t,
                                 "y": _sig(vals, 5), "name": name, "xaxis": f"x{axis}",
                                 "yaxis": f"y{axis}", "line": {"width": 1.6}}
            if color == "limit":
                d["line"] = {"width": 1, "color": "#d62728", "dash": "dash"}
            elif color:
                d["line"]["color"] = color
            out.append(d)
    return out
