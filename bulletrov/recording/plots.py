"""Plots of a run (``plot.png``), of its control system (``control.png``), of several vehicles of one
world (``fleet.png``) and of an engine comparison (``compare.png``), on matplotlib's Agg canvas.

What each panel draws comes from :mod:`bulletrov.recording.plot_series` (pure). A ``*_figure`` function
returns each figure (the tests read its lines back, finding axes by label: :func:`axis`), the ``plot_*``
function of the same name saves it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov.recording import plot_series as series

if TYPE_CHECKING:
    from bulletrov.result import RunResult

FIGSIZE = (15, 8.5)  #: [in] every figure of a run
DPI = 90
#: the fixed margins of a 2 x 3 figure: tight_layout would measure every label first (a sixth of the time)
MARGINS = dict(left=0.055, right=0.985, bottom=0.07, top=0.92, wspace=0.25, hspace=0.3)
START_STYLE = dict(marker="o", ms=6, ls="none")  #: the start of a track
END_STYLE = dict(marker="X", ms=8, ls="none", mec="k", mew=0.6)  #: the end of a track
#: a compare figure draws at most this many rows (the runs' own plots draw at most PLOT_ROWS)
COMPARE_ROWS = 4000

#: figures made ahead by kind ("run", "control", "fleet"; :func:`prepare_figure`), taken by the next one
_ready: dict[str, tuple[Any, dict[str, Any]]] = {}
PRETICKS = 9  #: ticks per axis made ahead (matplotlib makes them at the first draw: a third of its time)


FIGURE_KINDS = ("run", "control", "fleet")  #: what :func:`prepare_figure` makes, in this order


def prepare_figure(kind: str | None = None) -> None:
    """Make the empty figure of plot.png, control.png or fleet.png (``kind``; None: all three) now."""
    panels = {"run": RUN_PANELS, "control": CONTROL_PANELS, "fleet": FLEET_PANELS}
    for name in (FIGURE_KINDS if kind is None else (kind,)):
        if name not in _ready:
            fig = _new_figure(**FLEET_MARGINS) if name == "fleet" else _new_figure()
            axes = _grid(fig, panels[name])
            for ax in axes.values():
                ax.xaxis.get_major_ticks(PRETICKS)
                ax.yaxis.get_major_ticks(PRETICKS)
            _ready[name] = (fig, axes)


def _take(kind: str, panels: list[list[str]], **margins: float) -> tuple[Any, dict[str, Any]]:
    """The figure prepared for ``kind``, or a new one."""
    ready = _ready.pop(kind, None)
    if ready is not None:
        return ready
    fig = _new_figure(**margins)
    return fig, _grid(fig, panels)


def _rc() -> Any:
    """Titles at a fixed height (matplotlib's search for a clear place costs a fifth of the drawing
    time) and tick labels without an offset (a depth held at 5 m reads 4.999, not +4.999 and -0.001)."""
    import matplotlib

    return matplotlib.rc_context({"axes.titley": 1.0, "axes.formatter.useoffset": False})


def _new_figure(**margins: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(**{**MARGINS, **margins})
    return fig


def _grid(fig: Any, labels: list[list[str]]) -> dict[str, Any]:
    """Axes of a 2 x 3 figure by label; a cell labelled ``top/bottom`` holds two axes stacked (sharing t)."""
    axes: dict[str, Any] = {}
    with _rc():
        outer = fig.add_gridspec(len(labels), len(labels[0]))
        for i, row in enumerate(labels):
            for j, label in enumerate(row):
                if "/" in label:
                    top_label, bottom_label = label.split("/")
                    inner = outer[i, j].subgridspec(2, 1, hspace=0.12)
                    top = fig.add_subplot(inner[0], label=top_label)
                    axes[top_label] = top
                    axes[bottom_label] = fig.add_subplot(inner[1], sharex=top, label=bottom_label)
                    top.tick_params(labelbottom=False)
                else:
                    axes[label] = fig.add_subplot(outer[i, j], label=label)
    return axes


RUN_PANELS = [["track", "depth", "attitude/yaw"], ["velocity", "rate", "thrusters"]]
CONTROL_PANELS = [["path", "cross_track", "heading"], ["depth", "speed", "thrusters"]]
FLEET_PANELS = [["track", "depth"], ["speed", "gap"]]
FLEET_MARGINS = dict(wspace=0.22)


def _save(fig: Any, path: Path) -> None:
    fig.savefig(path, dpi=DPI)


def _finish(axes: dict[str, Any], legend_loc: str = "upper right") -> None:
    """A light grid on every axis and a small legend where it has more than one named line."""
    for ax in axes.values():
        ax.grid(True, alpha=0.3)
        named = [line for line in ax.lines if not line.get_label().startswith("_")]
        if len(named) > 1:
            ax.legend(fontsize=7, loc=legend_loc)


def draw_track(ax: Any, north: np.ndarray, east: np.ndarray, label: str | None = None, **style: Any) -> Any:
    """A north-east track in equal aspect, its start (o) and end (X) marked in its colour."""
    line, = ax.plot(east, north, label=label, **style)
    (e0, n0), (e1, n1) = series.track_ends(north, east)
    ax.plot([e0], [n0], color=line.get_color(), label="_start", **START_STYLE)
    ax.plot([e1], [n1], color=line.get_color(), label="_end", **END_STYLE)
    ax.set_aspect("equal", adjustable="datalim")
    return line


def draw_attitude(roll_pitch: Any, yaw: Any, t: np.ndarray, euler_rad: np.ndarray) -> None:
    """Roll and pitch on their own axis, yaw on its own wrapped to [-180, 180) deg (broken at wraps)."""
    lines = series.attitude_lines(t, euler_rad)
    roll_pitch.plot(*lines["roll"], label="roll")
    roll_pitch.plot(*lines["pitch"], label="pitch")
    roll_pitch.set(ylabel="roll, pitch [deg]", title="attitude")
    yaw.plot(*lines["yaw"], color="C2", label="yaw")
    _yaw_axis(yaw)


def _yaw_axis(ax: Any, what: str = "yaw") -> None:
    ax.set(xlabel="t [s]", ylabel=f"{what} [deg]", ylim=(-190.0, 190.0), yticks=[-180, -90, 0, 90, 180])


def _draw_thrusters(ax: Any, r: "RunResult") -> None:
    rpm = r.data[:, r.layout.rpm]
    cmd = r.layout.command_name
    for i in range(r.n_thrusters):
        ax.plot(r.times, rpm[:, i], label=f"{cmd}_{i + 1}")
    if cmd == "rpm":
        ax.set(xlabel="t [s]", ylabel="[RPM]", title="thruster RPM")
    else:
        ax.set(xlabel="t [s]", ylabel="[-]", title="thruster command (normalised)")


# -- plot.png ---------------------------------------------------------------------------------------
def run_figure(result: "RunResult", title: str = "") -> Any:
    """plot.png of one run: track, depth, roll and pitch, yaw, body velocities, angular rates, thrusters."""
    fig, ax = _take("run", RUN_PANELS)
    t, d = result.times, result.data
    draw_track(ax["track"], d[:, 0], d[:, 1])
    ax["track"].set(xlabel="east [m]", ylabel="north [m]", title="track (north-east; o start, X end)")
    ax["depth"].plot(t, d[:, 2])
    ax["depth"].invert_yaxis()
    ax["depth"].set(xlabel="t [s]", ylabel="down [m]", title="depth")
    draw_attitude(ax["attitude"], ax["yaw"], t, result.euler())
    for i, name in enumerate(("u", "v", "w")):
        ax["velocity"].plot(t, d[:, 7 + i], label=name)
    ax["velocity"].set(xlabel="t [s]", ylabel="[m/s]", title="linear velocity (body FRD)")
    for i, name in enumerate(("p", "q", "r")):
        ax["rate"].plot(t, np.degrees(d[:, 10 + i]), label=name)
    ax["rate"].set(xlabel="t [s]", ylabel="[deg/s]", title="angular velocity (body FRD)")
    _draw_thrusters(ax["thrusters"], result)
    _finish(ax)
    fig.suptitle(title or f"{result.engine} engine")
    return fig


def plot_run(result: "RunResult", path: Path, title: str = "") -> None:
    """plot.png of one run (:func:`run_figure`)."""
    _save(run_figure(result, title), path)


# -- compare.png ------------------------------------------------------------------------------------
COMPARE_PANELS = [["track", "position", "attitude"], ["velocity", "rate", "thrusters"]]


def compare_figure(a: "RunResult", b: "RunResult", title: str = "") -> Any:
    """compare.png: both tracks, then the differences ``a - b`` (angles wrapped) of position [cm], attitude
    [deg], body velocities [cm/s] and angular rates [deg/s]; the thruster commands (both runs' inputs)."""
    from bulletrov.result import STATE_NAMES, compare_results

    fig = _new_figure()
    ax = _grid(fig, COMPARE_PANELS)
    t, diff, _ = compare_results(a, b)
    keep = slice(None, None, max(1, -(-len(t) // COMPARE_ROWS)))
    t, shown = t[keep], series.difference_in_display_units(diff[keep], STATE_NAMES)
    draw_track(ax["track"], a.data[:, 0], a.data[:, 1], label=a.engine)
    draw_track(ax["track"], b.data[:, 0], b.data[:, 1], label=b.engine, ls="--")
    ax["track"].set(xlabel="east [m]", ylabel="north [m]", title="track (north-east; o start, X end)")
    what = f"{a.engine} - {b.engine}"
    quantities = [("position", "[cm]", "position"), ("attitude", "[deg]", "attitude"),
                  ("velocity", "[cm/s]", "body velocity"), ("rate", "[deg/s]", "angular velocity")]
    for j, (panel, unit, quantity) in enumerate(quantities):  # STATE_NAMES three by three
        for i in range(3 * j, 3 * j + 3):
            ax[panel].plot(t, shown[:, i], label=STATE_NAMES[i])
        if panel == "position":
            ax[panel].plot(t, np.hypot(shown[:, 0], shown[:, 1]), "k:", lw=1, label="horizontal distance")
        ax[panel].set(xlabel="t [s]", ylabel=unit, title=f"{quantity} difference ({what})")
    _draw_thrusters(ax["thrusters"], a)
    ax["thrusters"].set_title(f"{ax['thrusters'].get_title()} (the inputs of both)")
    _finish(ax)
    fig.suptitle(title or what)
    return fig


def plot_compare(a: "RunResult", b: "RunResult", path: Path, title: str = "") -> None:
    """compare.png (:func:`compare_figure`)."""
    _save(compare_figure(a, b, title), path)


# -- control.png ------------------------------------------------------------------------------------


def control_figure(result: "RunResult", title: str = "") -> Any:
    """control.png: the trajectory over the path (thesis Fig. 5.21 style), the cross-track error per
    segment (:func:`draw_cross_track`), heading, depth and speed against their desired values, thrusters."""
    from bulletrov.recording.timeseries import hold

    fig, ax = _take("control", CONTROL_PANELS)
    d, t = result.data, result.times
    log = result.control_log
    held = hold(log, t) if log is not None and len(log) else np.full((len(t), 5), np.nan)
    path = np.asarray(result.path) if result.path is not None else None
    if path is not None:
        ax["path"].plot(path[:, 1], path[:, 0], "k--", lw=1, label="path")
        ax["path"].plot(path[:, 1], path[:, 0], "k.", ms=3, label="_waypoints")
    draw_track(ax["path"], d[:, 0], d[:, 1], label="vehicle")
    nav = result.nav_log
    if nav is not None and len(nav):
        ax["path"].plot(nav[:, 2], nav[:, 1], ":", lw=1.2, label="navigation estimate")
    ax["path"].set(xlabel="east [m]", ylabel="north [m]", title="trajectory over the path (o start, X end)")
    ax["path"].legend(fontsize=7, loc="upper right")
    draw_cross_track(ax["cross_track"], t, held[:, 4], held[:, 3],
                     series.distance_to_path(d[:, 0], d[:, 1], path) if path is not None else None)
    ax["heading"].plot(*series.wrapped_angle_line(t, result.euler()[:, 2]), label="yaw")
    ax["heading"].plot(*series.wrapped_angle_line(t, held[:, 0]), "--", label="desired")
    _yaw_axis(ax["heading"], "heading")
    ax["heading"].set_title("heading")
    ax["depth"].plot(t, d[:, 2], label="depth")
    ax["depth"].plot(t, held[:, 1], "--", label="desired")
    ax["depth"].invert_yaxis()
    ax["depth"].set(xlabel="t [s]", ylabel="[m]", title="depth")
    ax["speed"].plot(t, d[:, 7], label="u")
    ax["speed"].plot(t, held[:, 2], "--", label="desired")
    ax["speed"].set(xlabel="t [s]", ylabel="[m/s]", title="speed")
    _draw_thrusters(ax["thrusters"], result)
    _finish(ax)
    fig.suptitle(title or "control")
    return fig


def draw_cross_track(ax: Any, t: np.ndarray, cross_track: np.ndarray, index: np.ndarray,
                     distance: np.ndarray | None) -> None:
    """The cross-track error per segment (broken and dotted at each switch), the distance to the path (grey)."""
    even, odd = series.cross_track_by_parity(t, cross_track, index)
    ax.plot(*even, color="C0", label="_cross-track, even segments")
    ax.plot(*odd, color="C1", label="_cross-track, odd segments")
    if distance is not None:
        ax.plot(t, distance, color="0.55", lw=0.9, label="_distance to the path")
    switches = series.switch_times(t, index)
    if len(switches):
        ax.vlines(switches, 0, 1, transform=ax.get_xaxis_transform(), colors="0.6", linestyles=":", lw=0.8)
    ax.set(xlabel="t [s]", ylabel="[m]", title="cross-track error per segment (colours; dotted: switches; "
                                               "grey: distance to the path)" if distance is not None else
           "cross-track error per segment (colours; dotted: waypoint switches)")


def plot_control(result: "RunResult", path_png: Path, title: str = "") -> None:
    """control.png (:func:`control_figure`)."""
    _save(control_figure(result, title), path_png)


# -- fleet.png --------------------------------------------------------------------------------------
#: a fleet figure names its vehicles in legends up to this many (beyond, the lines alone)
LEGEND_UP_TO = 12


def nearest_distances(points: np.ndarray) -> np.ndarray:
    """(times, vehicles): each vehicle's distance to its nearest other in ``points`` (times, vehicles, dims)."""
    from scipy.spatial import cKDTree

    out = np.empty(points.shape[:2])
    for k, at in enumerate(points):
        out[k] = cKDTree(at).query(at, k=2)[0][:, 1]
    return out


def fleet_figure(results: "dict[str, RunResult]", title: str = "") -> Any:
    """Several vehicles of one world: tracks, depth, speed over ground, and how close they come: for two
    their distance, up to :data:`LEGEND_UP_TO` each one's to its nearest, beyond the closest two and the
    median. One line per vehicle, never per pair."""
    fig, ax = _take("fleet", FLEET_PANELS, **FLEET_MARGINS)
    track, depth, speed, gap = ax["track"], ax["depth"], ax["speed"], ax["gap"]
    names = list(results)
    named = len(names) <= LEGEND_UP_TO
    for name, r in results.items():
        d = r.data
        label = name if named else "_" + name
        line = draw_track(track, d[:, 0], d[:, 1], label=label)
        depth.plot(r.times, d[:, 2], color=line.get_color(), label=label)
        speed.plot(r.times, np.hypot(d[:, 7], d[:, 8]), color=line.get_color(), label=label)
    gap.set_title("horizontal distance between vehicles (CO to CO)")
    t = results[names[0]].times
    if len(names) > 1 and len(t) > 1 and all(len(r.times) > 1 for r in results.values()):
        at = np.stack([np.column_stack([np.interp(t, r.times, r.data[:, 0]), np.interp(t, r.times, r.data[:, 1])])
                       for r in results.values()], axis=1)  # (times, vehicles, north-east)
        if len(names) == 2:
            gap.plot(t, np.hypot(*(at[:, 0] - at[:, 1]).T), label=f"{names[0]} - {names[1]}")
            what = "between the vehicles"
        elif named:
            for name, dist in zip(names, nearest_distances(at).T):
                gap.plot(t, dist, label=name)
            what = "of each vehicle to its nearest other"
        else:
            nearest = nearest_distances(at)
            gap.plot(t, nearest.min(axis=1), label="the closest two")
            gap.plot(t, np.median(nearest, axis=1), label="median of each vehicle's nearest")
            what = f"between the {len(names)} vehicles"
        gap.set_title(f"horizontal distance {what} (CO to CO)")
    track.set(xlabel="east [m]", ylabel="north [m]",
              title="tracks (north-east; o start, X end)" if named else
              f"tracks of {len(names)} vehicles (north-east; o start, X end)")
    depth.set(xlabel="t [s]", ylabel="down [m]", title="depth")
    depth.invert_yaxis()
    speed.set(xlabel="t [s]", ylabel="[m/s]", title="speed over ground, hypot(u, v)")
    gap.set(xlabel="t [s]", ylabel="[m]")
    for a in ax.values():
        a.grid(alpha=0.3)
        if any(not line.get_label().startswith("_") for line in a.lines):
            a.legend(fontsize=8)
    fig.suptitle(title)
    return fig


def plot_fleet(results: "dict[str, RunResult]", path: Path, title: str = "") -> None:
    """fleet.png (:func:`fleet_figure`)."""
    _save(fleet_figure(results, title), path)


def axis(fig: Any, label: str) -> Any:
    """The axis of a figure made here by its label ("track", "attitude", "yaw", "cross_track", ...)."""
    for ax in fig.axes:
        if ax.get_label() == label:
            return ax
    raise KeyError(label)
