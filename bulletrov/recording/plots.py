"""Plots of a run (north-east track, depth, attitude, velocities, RPM) and of an engine comparison."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bulletrov.simulation import RunResult


def _figure():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    return plt, fig, axes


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
    for i in range(n):
        axes[1, 2].plot(t, d[:, 13 + i], style, label=f"rpm_{i + 1} {label}".strip())
    axes[1, 2].set(xlabel="t [s]", ylabel="[RPM]", title="thruster RPM")


def plot_run(result: RunResult, path: Path, title: str = "") -> None:
    """plot.png of one run."""
    plt, fig, axes = _figure()
    _draw(axes, result, "")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        if len(ax.lines) > 1 and ax is not axes[0, 0]:
            ax.legend(fontsize=7)
    fig.suptitle(title or f"{result.engine} engine")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_compare(a: RunResult, b: RunResult, path: Path, title: str = "") -> None:
    """compare.png: both engines overlaid (solid: first, dashed: second)."""
    plt, fig, axes = _figure()
    _draw(axes, a, a.engine, "-")
    _draw(axes, b, b.engine, "--")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle(title or f"{a.engine} (solid) vs {b.engine} (dashed)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
