"""Plots of a run (north-east track, depth, attitude, velocities, RPM) and of an engine comparison."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bulletrov.result import RunResult


_ready: list = []  #: a figure made ahead (:func:`prepare_figure`), taken by the next plot


def prepare_figure() -> None:
    """Make the next run plot's empty figure now (the plot helper does, while the run goes)."""
    if not _ready:
        _ready.append(_new_figure())


def _figure():  # type: ignore[no-untyped-def]
    """A 2 x 3 figure on the Agg canvas (no pyplot: no global state, no display)."""
    return _ready.pop() if _ready else _new_figure()


def _subplots(fig, rows: int, cols: int):  # type: ignore[no-untyped-def]
    """Axes with their titles at a fixed height (with no tick labels on top, matplotlib's search for
    the clear place measures every axis, a fifth of the drawing time, to find the same place) and tick
    labels without an offset (a depth held at 5 m reads 4.999, not +4.999 and -0.001)."""
    import matplotlib

    with matplotlib.rc_context({"axes.titley": 1.0, "axes.formatter.useoffset": False}):  # 4.999, not +4.999
        return fig.subplots(rows, cols)


def _new_figure():  # type: ignore[no-untyped-def]
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 8.5))
    FigureCanvasAgg(fig)
    # fixed margins: tight_layout would measure every label first (a sixth of the drawing time)
    fig.subplots_adjust(left=0.055, right=0.985, bottom=0.07, top=0.92, wspace=0.25, hspace=0.3)
    return fig, _subplots(fig, 2, 3)


def _save(fig, path: Path) -> None:  # type: ignore[no-untyped-def]
    fig.savefig(path, dpi=90)


def _draw(axes: np.ndarray, r: RunResult, label: str, style: str = "-") -> None:
    t = r.times
    d = r.data
    eul = np.degrees(np.unwrap(r.euler(), axis=0))  # continuous yaw for reading
    n = r.n_thrusters
    ax = axes[0, 0]
    ax.plot(d[:, 1], d[:, 0], style, label=label)
    ax.plot(d[:1, 1], d[:1, 0], "o", color=ax.lines[-1].get_color())
    ax.set(xlabel="east [m]", ylabel="north [m]", title="track (north-east)")
    ax.set_aspect("equal", adjustable="datalim")
    axes[0, 1].plot(t, d[:, 2], style, label=label)
    axes[0, 1].set(xlabel="t [s]", ylabel="down [m]", title="depth")
    axes[0, 1].invert_yaxis() if not axes[0, 1].yaxis_inverted() else None
    for i, name in enumerate(("roll", "pitch", "yaw")):
        axes[0, 2].plot(t, eul[:, i], style, label=f"{name} {label}".strip())
    axes[0, 2].set(xlabel="t [s]", ylabel="[deg]", title="attitude")
    for i, name in enumerate(("u", "v", "w")):
        axes[1, 0].plot(t, d[:, 7 + i], style, label=f"{name} {label}".strip())
    axes[1, 0].set(xlabel="t [s]", ylabel="[m/s]", title="linear velocity (body FRD)")
    for i, name in enumerate(("p", "q", "r")):
        axes[1, 1].plot(t, d[:, 10 + i], style, label=f"{name} {label}".strip())
    axes[1, 1].set(xlabel="t [s]", ylabel="[rad/s]", title="angular velocity (body FRD)")
    rpm = d[:, r.layout.rpm]
    cmd = r.layout.command_name
    for i in range(n):
        axes[1, 2].plot(t, rpm[:, i], style, label=f"{cmd}_{i + 1} {label}".strip())
    axes[1, 2].set(xlabel="t [s]", **_command_axis(cmd))


def _command_axis(command_name: str) -> dict[str, str]:
    """Axis label and title of the thruster-command panel (RPM, or the normalised command)."""
    if command_name == "rpm":
        return {"ylabel": "[RPM]", "title": "thruster RPM"}
    return {"ylabel": "[-]", "title": "thruster command (normalised)"}


def plot_run(result: RunResult, path: Path, title: str = "") -> None:
    """plot.png of one run."""
    fig, axes = _figure()
    _draw(axes, result, "")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        if len(ax.lines) > 1 and ax is not axes[0, 0]:
            ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title or f"{result.engine} engine")
    _save(fig, path)


def plot_compare(a: RunResult, b: RunResult, path: Path, title: str = "") -> None:
    """compare.png: both engines overlaid (solid: first, dashed: second)."""
    fig, axes = _figure()
    _draw(axes, a, a.engine, "-")
    _draw(axes, b, b.engine, "--")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle(title or f"{a.engine} (solid) vs {b.engine} (dashed)")
    _save(fig, path)


def plot_control(result: RunResult, path_png: Path, title: str = "") -> None:
    """control.png: trajectory over the path (thesis Fig. 5.21 style), cross-track error, heading,
    depth and speed against their desired values, RPM per thruster."""
    from bulletrov.recording.timeseries import hold

    fig, axes = _figure()
    d, t = result.data, result.times
    log = result.control_log
    held = hold(log, t) if log is not None and len(log) else np.full((len(t), 5), np.nan)
    path = result.path
    ax = axes[0, 0]
    if path is not None:
        ax.plot(np.asarray(path)[:, 1], np.asarray(path)[:, 0], "k--", lw=1, label="path")
        ax.plot(np.asarray(path)[:, 1], np.asarray(path)[:, 0], "k.", ms=3)
    ax.plot(d[:, 1], d[:, 0], label="vehicle")
    nav = result.nav_log
    if nav is not None and len(nav):
        ax.plot(nav[:, 2], nav[:, 1], ":", lw=1.2, label="navigation estimate")
    ax.set(xlabel="east [m]", ylabel="north [m]", title="trajectory over the path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="upper right")
    axes[0, 1].plot(t, held[:, 4])
    axes[0, 1].set(xlabel="t [s]", ylabel="[m]", title="cross-track error")
    yaw = np.degrees(np.unwrap(result.euler()[:, 2]))
    axes[0, 2].plot(t, yaw, label="yaw")
    axes[0, 2].plot(t, np.degrees(np.unwrap(np.nan_to_num(held[:, 0]))) * np.where(np.isnan(held[:, 0]), np.nan, 1),
                    "--", label="desired")
    axes[0, 2].set(xlabel="t [s]", ylabel="[deg]", title="heading")
    axes[0, 2].legend(fontsize=7, loc="upper right")
    axes[1, 0].plot(t, d[:, 2], label="depth")
    axes[1, 0].plot(t, held[:, 1], "--", label="desired")
    axes[1, 0].invert_yaxis()
    axes[1, 0].set(xlabel="t [s]", ylabel="[m]", title="depth")
    axes[1, 0].legend(fontsize=7, loc="upper right")
    axes[1, 1].plot(t, d[:, 7], label="u")
    axes[1, 1].plot(t, held[:, 2], "--", label="desired")
    axes[1, 1].set(xlabel="t [s]", ylabel="[m/s]", title="speed")
    axes[1, 1].legend(fontsize=7, loc="upper right")
    rpm = d[:, result.layout.rpm]
    cmd = result.layout.command_name
    for i in range(result.n_thrusters):
        axes[1, 2].plot(t, rpm[:, i], label=f"{cmd}_{i + 1}")
    axes[1, 2].set(xlabel="t [s]", **_command_axis(cmd))
    axes[1, 2].legend(fontsize=7, loc="upper right")
    for a in axes.flat:
        a.grid(True, alpha=0.3)
    fig.suptitle(title or "control")
    _save(fig, path_png)


#: a fleet figure names its vehicles in legends up to this many (beyond, the lines alone)
LEGEND_UP_TO = 12


def nearest_distances(points: np.ndarray) -> np.ndarray:
    """(times, vehicles): the distance of each vehicle to its nearest other, from ``points`` (times,
    vehicles, dims), by a KD-tree per time (n log n in the vehicles, not n^2)."""
    from scipy.spatial import cKDTree

    out = np.empty(points.shape[:2])
    for k, at in enumerate(points):
        out[k] = cKDTree(at).query(at, k=2)[0][:, 1]
    return out


def plot_fleet(results: dict[str, RunResult], path: Path, title: str = "") -> None:
    """Several vehicles of one run: their north-east tracks together, depth, speed over ground, and how
    close they come (the vehicles' decimated rows, on the first one's times): for two the distance
    between them, for up to :data:`LEGEND_UP_TO` each one's distance to its nearest other, for more the
    closest two and the median of those distances. Time and memory linear in the vehicles."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 8.5))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.055, right=0.985, bottom=0.07, top=0.92, wspace=0.22, hspace=0.3)
    track, depth, speed, gap = _subplots(fig, 2, 2).ravel()
    names = list(results)
    named = len(names) <= LEGEND_UP_TO
    for name, r in results.items():
        d = r.data
        label = name if named else None
        line, = track.plot(d[:, 1], d[:, 0], label=label)
        track.plot(d[:1, 1], d[:1, 0], "o", color=line.get_color())
        depth.plot(r.times, d[:, 2], label=label)
        speed.plot(r.times, np.hypot(d[:, 7], d[:, 8]), label=label)
    gap.set_title("horizontal distance between vehicles (CO to CO)")
    t = results[names[0]].times
    if len(names) > 1 and len(t) > 1 and all(len(r.times) > 1 for r in results.values()):
        at = np.stack([np.column_stack([np.interp(t, r.times, r.data[:, 0]), np.interp(t, r.times, r.data[:, 1])])
                       for r in results.values()], axis=1)  # (times, vehicles, north-east)
        if len(names) == 2:
            gap.plot(t, np.hypot(*(at[:, 0] - at[:, 1]).T), label=f"{names[0]} - {names[1]}")
            what = "between vehicles"
        elif named:
            for name, d in zip(names, nearest_distances(at).T):
                gap.plot(t, d, label=name)
            what = "of each vehicle to its nearest other"
        else:
            nearest = nearest_distances(at)
            gap.plot(t, nearest.min(axis=1), label="the closest two")
            gap.plot(t, np.median(nearest, axis=1), label="median of each vehicle's nearest")
            what = f"between the {len(names)} vehicles"
        gap.set_title(f"horizontal distance {what} (CO to CO)")
    track.set(xlabel="east [m]", ylabel="north [m]",
              title="tracks (north-east; o: start)" if named else f"tracks of {len(names)} vehicles (north-east; o: start)")
    track.set_aspect("equal", adjustable="datalim")
    depth.set(xlabel="t [s]", ylabel="down [m]", title="depth")
    depth.invert_yaxis()
    speed.set(xlabel="t [s]", ylabel="[m/s]", title="speed over ground, hypot(u, v)")
    gap.set(xlabel="t [s]", ylabel="[m]")
    for ax in (track, depth, speed, gap):
        ax.grid(alpha=0.3)
        if any(line.get_label()[:1] not in ("", "_") for line in ax.lines):
            ax.legend(fontsize=8)
    fig.suptitle(title)
    _save(fig, path)
