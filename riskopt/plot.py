"""Figures (matplotlib, imported on use).

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no global
state, no display needed); save it with ``fig.savefig("out.png")``.

* :func:`plot_terrain` — terrain with zones shaded by risk density and the paths of strategies.
* :func:`plot_risk` — risk rate and cumulative risk over time.
* :func:`plot_controls` — speed and rotor thrusts (or thrust acceleration) over time.
* :func:`plot_pareto` — a Pareto front: risk against time, coloured by energy, knee marked.
* :func:`plot_fig11` — the paper's Fig. 11 panels (risk exposure, cumulative risk, battery
  over time) for two strategies side by side.
* :func:`plot_altitude` — altitude against ground distance, with the zones' floors and
  ceilings where the track is over them.
* :func:`plot_space_time` — the drone's x against time, with the x-extent of every zone
  along the track's y over time (moving, growing, windowed zones; hard ones hatched).
* :func:`save_figure` — write a figure to PNG (or any format matplotlib knows) atomically.
"""

from __future__ import annotations

import io
from collections.abc import Iterator, Mapping
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ._io import atomic_write
from .dynamics import Trajectory
from .errors import RiskoptTypeError, ValidationError
from .geometry import Arc, Path, Straight
from .io._common import _cumulative_risk, _risk_units
from .pareto import plot_pareto
from .zones import CircleZone, as_zoneset

__all__ = ["plot_terrain", "plot_risk", "plot_controls", "plot_pareto", "plot_fig11",
           "plot_altitude", "plot_space_time", "save_figure"]


def save_figure(fig: Any, path: Any, *, dpi: int = 110, overwrite: bool = True, **kwargs: Any):
    """Write ``fig`` to ``path`` atomically (rendered in memory, then a temporary file renamed).

    ``Figure.savefig`` writes straight into the target, so an interrupted or failing render
    leaves a truncated file; this leaves the old file (if any) untouched instead.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path-like
        The format comes from the suffix (``.png``, ``.svg``, ``.pdf``, ...).
    dpi : int, keyword-only
    overwrite : bool, keyword-only
        With ``False`` an existing file raises :class:`~riskopt.errors.ValidationError`.
    **kwargs
        Passed to ``savefig`` (``bbox_inches``, ``transparent``, ...).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt import ZoneSet
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> p = save_figure(plot_terrain(ZoneSet.from_circles([[0, 0]], [1.0])), d / "z.png", dpi=40)
    >>> p.read_bytes()[:4], [f.name for f in d.iterdir()]
    (b'\x89PNG', ['z.png'])
    """
    target = FsPath(path)
    if not overwrite and target.exists():
        raise ValidationError("path", "already exists (pass overwrite/--force to replace it)",
                              str(target))
    fmt = kwargs.pop("format", None) or (target.suffix[1:].lower() or "png")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, **kwargs)
    return atomic_write(target, buf.getvalue(), overwrite=overwrite)


def _figure(w: float = 7.0, h: float = 5.0):
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), layout="constrained")


def _track(obj: Any) -> tuple[np.ndarray, bool]:
    """(points (m, 2), is_trajectory) of a Path, Trajectory, polyline or result object."""

    for attr in ("trajectory", "path"):
        if not isinstance(obj, (Trajectory, Path)) and getattr(obj, attr, None) is not None:
            obj = getattr(obj, attr)
            break
    if isinstance(obj, Trajectory):
        tt = np.linspace(obj.t[0], obj.t[-1], max(200, 20 * obj.n))
        return obj.sample(tt)[:, 0:2], True
    if isinstance(obj, (Straight, Arc)):
        obj = Path([obj])
    if isinstance(obj, Path):
        return obj.points, False
    return np.asarray(obj, dtype=float)[:, 0:2], False


def _trajectory(obj: Any):

    if isinstance(obj, Trajectory):
        return obj
    tr = getattr(obj, "trajectory", None)
    if isinstance(tr, Trajectory):
        return tr

    raise RiskoptTypeError(f"expected a Trajectory or a result with one, got {type(obj).__name__}")


def _items(paths: Any) -> list[tuple[str, Any]]:
    if paths is None:
        return []
    if isinstance(paths, Mapping):
        return list(paths.items())
    if isinstance(paths, (list, tuple)):
        return [(f"path {i}", p) for i, p in enumerate(paths)]
    return [("path", paths)]


def _zone_axes(zones: Any, height: float) -> tuple[Any, Any, Any]:
    """The zone set of ``zones`` (a ZoneSet, a Problem or zones), and a new 8 in wide figure of
    ``height`` inches with one axes."""
    zs = as_zoneset(getattr(zones, "zones", zones))
    fig = _figure(8.0, height)
    return zs, fig, fig.add_subplot()


def _tracks(items: Any, n: int) -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
    """``(label, t, p)`` of each trajectory of ``items`` (one, a result, or a mapping / sequence
    of them): ``n`` times (n,) from departure to arrival, s, and its positions (n, 3), m; the
    label adds the homotopy class when it is not the label itself."""
    entries = _items(items) if not isinstance(items, (Trajectory,)) and not hasattr(
        items, "trajectory") else [(str(getattr(items, "homotopy", "") or "trajectory"), items)]
    for lab, obj in entries:
        tr = _trajectory(obj)
        t = np.linspace(tr.t[0], tr.t[-1], n)
        cls = getattr(obj, "homotopy", "")
        yield f"{lab}" + (f" ({cls})" if cls and cls != lab else ""), t, tr.sample(t)[:, 0:3]


def plot_terrain(problem_or_zones: Any, paths: Any = None, *, terrain: Any = None,
                 resolution: int = 300, ax: Any = None, title: str | None = None):
    """Terrain with zones shaded by risk density, and paths or trajectories on top.

    Parameters
    ----------
    problem_or_zones : Problem or ZoneSet
    paths : mapping label -> Path | Trajectory | result, or a sequence, optional
    terrain : Rectangle, optional
        Default: the problem's, else the bounds of zones and paths.
    resolution : int
        Density raster size along the longer side.
    ax : matplotlib Axes, optional
        Draw into it instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from riskopt import ZoneSet, Straight
    >>> fig = plot_terrain(ZoneSet.from_circles([[5, 5]], [2.0]), {"line": Straight([0, 0], [10, 10])})
    >>> len(fig.axes) >= 1
    True
    """
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MplPolygon


    problem = None if hasattr(problem_or_zones, "circle_ids") else problem_or_zones
    zones = as_zoneset(problem.zones if problem is not None else problem_or_zones)
    terrain = terrain if terrain is not None else getattr(problem, "terrain", None)
    items = _items(paths)
    tracks = [(label, *_track(p)) for label, p in items]
    boxes = []
    if terrain is not None:
        boxes.append((terrain.x_min, terrain.y_min, terrain.x_max, terrain.y_max))
    if zones.bounds() is not None:
        boxes.append(zones.bounds())
    for _, pts, _ in tracks:
        boxes.append((pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max()))
    if problem is not None:
        s, g = problem.endpoints()
        boxes.append((min(s[0], g[0]), min(s[1], g[1]), max(s[0], g[0]), max(s[1], g[1])))
    b = np.array(boxes) if boxes else np.array([[0, 0, 1, 1]])
    x0, y0, x1, y1 = b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max()
    pad = 0.03 * max(x1 - x0, y1 - y0, 1e-9)
    x0, y0, x1, y1 = x0 - pad, y0 - pad, x1 + pad, y1 + pad
    fig = None
    if ax is None:
        fig = _figure()
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    span = max(x1 - x0, y1 - y0)
    nx = max(10, int(resolution * (x1 - x0) / span))
    ny = max(10, int(resolution * (y1 - y0) / span))
    gx, gy = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny))
    dens = zones.density(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gy.shape) \
        if len(zones) else np.zeros(gx.shape)
    masked = np.ma.masked_where(dens <= 0, dens)
    im = ax.imshow(masked, origin="lower", extent=(x0, x1, y0, y1), cmap="Reds", alpha=0.85,
                   aspect="equal")
    if len(zones):
        fig.colorbar(im, ax=ax, label="risk density", shrink=0.8)
    for z in zones:
        if isinstance(z, CircleZone):
            ax.add_patch(Circle(z.center, z.radius, fill=False, lw=0.8, color="darkred"))
        else:
            ax.add_patch(MplPolygon(z.vertices, closed=True, fill=False, lw=0.8,
                                    color="darkred"))
    if terrain is not None:
        ax.plot([terrain.x_min, terrain.x_max, terrain.x_max, terrain.x_min, terrain.x_min],
                [terrain.y_min, terrain.y_min, terrain.y_max, terrain.y_max, terrain.y_min],
                color="0.3", lw=1, ls="--", label="terrain")
    for label, pts, is_traj in tracks:
        ax.plot(pts[:, 0], pts[:, 1], lw=1.8, label=label, ls="-" if is_traj else "-.")
    if problem is not None:
        s, g = problem.endpoints()
        ax.plot(*s, "o", color="k", ms=5)
        ax.plot(*g, "*", color="k", ms=9)
        ax.annotate("S", s, textcoords="offset points", xytext=(4, 4))
        ax.annotate("T", g, textcoords="offset points", xytext=(4, 4))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (east), m")
    ax.set_ylabel("y (north), m")
    if tracks:
        ax.legend(loc="best", fontsize="small")
    ax.set_title(title or (problem.name if problem is not None else "zones"))
    return fig


def _risk_series(traj: Any, zones: Any, per: str, n: int = 600):
    tt = np.linspace(traj.t[0], traj.t[-1], n)
    state = traj.sample(tt)
    rho = np.asarray(zones.density(state[:, 0:2]), dtype=float) if len(zones) else np.zeros(n)
    rate = rho * np.linalg.norm(state[:, 3:5], axis=1) if per == "distance" else rho
    cum = _cumulative_risk(traj, tt, zones, per) if len(zones) else np.zeros(n)
    return tt, rate, cum


def plot_risk(trajectories: Any, zones: Any, *, per: str = "distance"):
    """Risk rate and cumulative risk over time for one or several trajectories.

    Parameters
    ----------
    trajectories : mapping label -> Trajectory (or result), or one trajectory
    zones : ZoneSet
    per : {"distance", "time"}

    Returns
    -------
    matplotlib.figure.Figure
        Two axes sharing time: the risk rate (top) and the cumulative risk (bottom), one line
        per trajectory in each; the axis labels give the units (see :func:`riskopt.export`).

    Examples
    --------
    >>> import numpy as np
    >>> from riskopt import PointMass, Trajectory, ZoneSet
    >>> t = np.linspace(0, 10, 11)
    >>> x = np.zeros((11, 6)); x[:, 0] = 2 * t; x[:, 2] = 5; x[:, 3] = 2      # 2 m/s east
    >>> traj = Trajectory(t, x, np.tile([0, 0, 9.81], (10, 1)), PointMass("crazyflie"))
    >>> fig = plot_risk({"east": traj}, ZoneSet.from_circles([[10, 0]], [3.0]))
    >>> top, bottom = fig.axes
    >>> len(top.lines), round(float(bottom.lines[0].get_ydata()[-1]), 6)    # through the centre: r²
    (1, 9.0)
    >>> bottom.get_ylabel()
    'cumulative risk, m^2'
    """

    zs = as_zoneset(zones)
    rate_unit, cum_unit = _risk_units(zs, per)
    fig = _figure(7, 5)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for label, obj in _items(trajectories if isinstance(trajectories, (Mapping, list, tuple))
                             else {"trajectory": trajectories}):
        tr = _trajectory(obj)
        tt, rate, cum = _risk_series(tr, zs, per)
        ax1.plot(tt, rate, label=label)
        ax2.plot(tt, cum, label=label)
    ax1.set_ylabel(f"risk rate, {rate_unit}")
    ax2.set_ylabel(f"cumulative risk, {cum_unit}")
    ax2.set_xlabel("time, s")
    ax1.legend(fontsize="small")
    return fig


def plot_controls(trajectory: Any):
    """Speed, and rotor thrusts (quadrotor) or thrust acceleration (point mass), over time.

    A quadrotor's four rotor thrusts nearly coincide (they differ by the small differential
    that makes the torques), so they are drawn as the mean rotor thrust (collective thrust / 4)
    with the rotor bounds, and, on a third axis, each rotor's departure from that mean.

    Parameters
    ----------
    trajectory : Trajectory or a result with one

    Returns
    -------
    matplotlib.figure.Figure
        Axes sharing time: the speed with the vehicle's limit (top); for a quadrotor the mean
        rotor thrust with the thrust bounds, then ``T0 - mean`` ... ``T3 - mean``; for a point
        mass one line per input.

    Examples
    --------
    >>> from riskopt import Quadrotor, Trajectory
    >>> q = Quadrotor("crazyflie")
    >>> hover = Trajectory([0.0, 2.0], [q.hover_state()] * 2, [q.hover_input()], q)
    >>> speed, thrust, spread = plot_controls(hover).axes
    >>> thrust.get_ylabel(), [ln.get_label() for ln in spread.lines]
    ('rotor thrust, N', ['T0 - mean', 'T1 - mean', 'T2 - mean', 'T3 - mean'])
    >>> float(max(speed.lines[0].get_ydata()))                                # hovering
    0.0
    """
    tr = _trajectory(trajectory)
    quad = tr.model.nu == 4
    fig = _figure(7, 6.5 if quad else 5)
    axes = fig.subplots(3 if quad else 2, 1, sharex=True)
    ax1, ax2 = axes[0], axes[1]
    tt = np.linspace(tr.t[0], tr.t[-1], max(400, 10 * tr.n))
    state = tr.sample(tt)
    ax1.plot(tt, np.linalg.norm(state[:, 3:6], axis=1), color="k")
    vmax = getattr(tr.model.vehicle, "max_speed", None)
    if vmax:
        ax1.axhline(vmax, color="r", ls="--", lw=1, label="limit")
        ax1.legend(fontsize="small")
    ax1.set_ylabel("speed, m/s")
    u = tr.input_at(tt)
    if quad:
        mean = u.mean(axis=1)
        ax2.plot(tt, mean, color="k", drawstyle="steps-post",
                 label="mean rotor thrust (collective / 4)")
        lo, hi = tr.model.input_bounds()
        ax2.axhline(float(hi[0]), color="r", ls="--", lw=1, label="rotor bounds")
        ax2.axhline(float(lo[0]), color="r", ls="--", lw=1)
        ax2.set_ylabel("rotor thrust, N")
        ax2.legend(fontsize="small")
        ax3 = axes[2]
        for i, nm in enumerate(tr.model.input_names):
            ax3.plot(tt, u[:, i] - mean, label=f"{nm} - mean", drawstyle="steps-post",
                     ls=("-", "--", "-.", ":")[i % 4])
        ax3.set_ylabel("rotor - mean, N")
        ax3.legend(fontsize="small", ncol=4)
        ax3.set_xlabel("time, s")
    else:
        for i, nm in enumerate(tr.model.input_names):
            ax2.plot(tt, u[:, i], label=nm, drawstyle="steps-post")
        ax2.set_ylabel("thrust acceleration, m/s²")
        ax2.legend(fontsize="small", ncol=4)
        ax2.set_xlabel("time, s")
    return fig


def plot_fig11(first: Any, second: Any, zones: Any, *, labels: tuple[str, str] = (
        "rectilinear", "curvilinear"), per: str = "distance"):
    """The paper's Fig. 11 panels for two strategies side by side.

    Rows: risk exposure (rate), cumulative risk, battery used (%) over time; one column per
    strategy.  "Battery used" is the state of charge at take-off minus the state of charge, as
    the tables' ``battery_used``: SwarmLab's battery model starts a pack with
    ``initial_charge_used`` already drawn (0.034 Ah of 1.2 Ah: 97.2 % at take-off), which the
    figure's note gives.

    Parameters
    ----------
    first, second : Trajectory or a result with one (a strategy's, a plan's, a smoothing's)
    zones : ZoneSet
    labels : (str, str), keyword-only
        Column titles (each followed by the flight time, risk and battery used, %).
    per : {"distance", "time"}, keyword-only

    Returns
    -------
    matplotlib.figure.Figure
        Six axes, row by row (``fig.axes[0]`` and ``[1]`` are the risk rates).

    Examples
    --------
    >>> import numpy as np
    >>> from riskopt import PointMass, Trajectory, ZoneSet
    >>> def east(y):
    ...     t = np.linspace(0, 10, 11)
    ...     x = np.zeros((11, 6)); x[:, 0] = 2 * t; x[:, 1] = y; x[:, 2] = 5; x[:, 3] = 2
    ...     return Trajectory(t, x, np.tile([0, 0, 9.81], (10, 1)), PointMass("crazyflie"))
    >>> fig = plot_fig11(east(0.0), east(4.0), ZoneSet.from_circles([[10, 0]], [3.0]),
    ...                  labels=("through", "beside"))
    >>> len(fig.axes), fig.axes[0].get_title().startswith("through: 10.0 s, risk 9")
    (6, True)
    >>> float(max(fig.axes[3].lines[0].get_ydata()))                  # beside: no risk
    0.0
    """

    zs = as_zoneset(zones)
    fig = _figure(10, 7)
    axes = fig.subplots(3, 2, sharex="col")
    starts: list[str] = []
    for col, (obj, label) in enumerate(((first, labels[0]), (second, labels[1]))):
        tr = _trajectory(obj)
        tt, rate, cum = _risk_series(tr, zs, per)
        bat = tr.battery()
        used = bat.percent[0] - bat.percent          # as the tables' battery_used
        starts.append(f"{label} {bat.percent[0]:.1f} %")
        axes[0, col].plot(tt, rate, color="tab:red")
        axes[1, col].plot(tt, cum, color="tab:purple")
        axes[2, col].plot(bat.t, used, color="tab:green")
        axes[0, col].set_title(f"{label}: {tr.duration:.1f} s, risk {cum[-1]:.4g}, "
                               f"battery used {used[-1]:.2f} %", fontsize="small")
        axes[2, col].set_xlabel("time, s")
    axes[0, 0].set_ylabel("risk exposure (rate)")
    axes[1, 0].set_ylabel("cumulative risk")
    axes[2, 0].set_ylabel("battery used, %")
    fig.supxlabel("battery used since take-off (SwarmLab's battery model; state of charge at "
                  "take-off: " + ", ".join(starts) + ")", fontsize="x-small", x=0.01, ha="left")
    return fig


def plot_altitude(items: Any, zones: Any, *, n: int = 800):
    """Altitude against ground distance flown, for one or more trajectories (or results).

    Where a track is over a zone's disk (at the time it is there: moving zones move), the
    zone's band is shaded up to its ceiling (or down to its floor), hatched for hard zones.

    Parameters
    ----------
    items : Trajectory, result, or mapping / sequence of them
    zones : ZoneSet, Problem or sequence of zones
    n : int
        Samples per trajectory.

    Returns
    -------
    matplotlib.figure.Figure
    """
    zs, fig, ax = _zone_axes(zones, 4.0)
    top = 0.0
    for k, (lab, t, p) in enumerate(_tracks(items, n)):
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p[:, 0:2], axis=0).T))])
        ax.plot(s, p[:, 2], lw=1.8, label=lab)
        top = max(top, float(p[:, 2].max()))
        for z in zs:
            if not isinstance(z, CircleZone):
                continue
            c = z.center_at(t)
            over = (np.hypot(p[:, 0] - c[:, 0], p[:, 1] - c[:, 1]) < z.radius_at(t)) \
                & z.active_at(t)
            if not over.any():
                continue
            lo = z.floor if np.isfinite(z.floor) else 0.0
            hi = z.ceiling if np.isfinite(z.ceiling) else max(top, float(p[:, 2].max())) * 1.1
            ax.fill_between(s, lo, hi, where=over, color=f"C{k}", alpha=0.15,
                            hatch="//" if z.hard else None, lw=0)
    ax.set_xlabel("ground distance flown (m)")
    ax.set_ylabel("altitude z (m)")
    ax.set_title("Altitude profile (shaded: a zone's band under the track; hatched: hard)")
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_space_time(items: Any, zones: Any, *, n: int = 400):
    """Space-time plot: x of the drone against time, and each zone's x-extent at the drone's y.

    For every sample time ``t`` the zone's disk (centre and radius at ``t``, shown only while
    active) is cut by the line ``y = y_drone(t)``; the cut is shaded, so a zone that drifts
    across the route is a band sloping in time and the drone's curve must stay out of the hard
    ones (hatched).

    Parameters
    ----------
    items : Trajectory, result, or mapping / sequence of them
    zones : ZoneSet, Problem or sequence of zones
    n : int
        Time samples.

    Returns
    -------
    matplotlib.figure.Figure
    """
    zs, fig, ax = _zone_axes(zones, 4.5)
    for k, (lab, t, p) in enumerate(_tracks(items, n)):
        for j, z in enumerate(zs):
            if not isinstance(z, CircleZone):
                continue
            c = z.center_at(t)
            r = z.radius_at(t)
            half = np.sqrt(np.maximum(r ** 2 - (p[:, 1] - c[:, 1]) ** 2, 0.0))
            live = (half > 0) & z.active_at(t) & z.in_band(p[:, 2])
            if not live.any():
                continue
            ax.fill_between(t, c[:, 0] - half, c[:, 0] + half, where=live,
                            color="k" if z.hard else f"C{k}", alpha=0.18 if z.hard else 0.1,
                            hatch="//" if z.hard else None, lw=0,
                            label=(z.name or f"zone {j}") + (" (hard)" if z.hard else "")
                            if k == 0 else None)
        ax.plot(t, p[:, 0], lw=1.8, color=f"C{k}", label=lab)
    ax.set_xlabel("time from departure (s)")
    ax.set_ylabel("x (m)")
    ax.set_title("Space-time: the drone's x and each zone's extent along its y")
    ax.legend(loc="best", fontsize=8)
    return fig
