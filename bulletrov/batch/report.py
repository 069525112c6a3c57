"""The sweep report: ``batch.json`` (what was swept, counts, statistics per figure of merit) and
``batch_FIGURE.png`` per figure (against each varied parameter, and its histogram; Agg, no pyplot)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from bulletrov.batch.table import figures_of, number, statistics


def summary(sweep: dict[str, Any], rows: list[dict[str, Any]], status: str) -> dict[str, Any]:
    """batch.json: the sweep (scenario, overrides, design), its status, the counts and statistics."""
    planned = sweep["design"]["runs"]
    ok = sum(r.get("status") == "ok" for r in rows)
    return {**sweep, "status": status,
            "counts": {"planned": planned, "finished": len(rows), "ok": ok, "failed": len(rows) - ok,
                       "missing": planned - len(rows)},
            "figures_of_merit": figures_of(rows),
            "statistics": statistics(rows)}


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write JSON aside and rename it over ``path`` (a reader never sees half a file)."""
    tmp = Path(path).with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


def _axis(cells: list[Any]) -> tuple[np.ndarray, list[str] | None]:
    """x positions of a varied parameter's cells: the numbers, or category indices and labels."""
    nums = [number(c) for c in cells]
    if all(x is not None for x in nums):
        return np.array(nums, dtype=float), None
    labels = list(dict.fromkeys(str(c) for c in cells))
    return np.array([labels.index(str(c)) for c in cells], dtype=float), labels


def plot_report(out: Path, rows: list[dict[str, Any]], varied: list[str], title: str = "") -> list[Path]:
    """One PNG per figure of merit (against each varied parameter, and its histogram); the files written."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    written = []
    for fig_name in figures_of(rows):
        have = [r for r in rows if number(r.get(fig_name)) is not None]
        y = np.array([number(r[fig_name]) for r in have], dtype=float)
        panels = len(varied) + 1
        fig = Figure(figsize=(4.2 * panels, 3.6))
        FigureCanvasAgg(fig)
        fig.subplots_adjust(left=0.08 / panels * 2, right=0.98, bottom=0.2, top=0.84, wspace=0.3)
        axes = np.atleast_1d(fig.subplots(1, panels))
        for ax, key in zip(axes, varied):
            x, labels = _axis([r.get(key) for r in have])
            ax.plot(x, y, "o", alpha=0.7, markersize=4)
            if labels is not None:
                ax.set_xticks(range(len(labels)), [lab if len(lab) <= 18 else lab[:17] + "…" for lab in labels],
                              rotation=20, fontsize=8)
            ax.set(xlabel=key, ylabel=fig_name)
            ax.grid(alpha=0.3)
        hist = axes[-1]
        hist.hist(y, bins=max(5, min(30, int(np.sqrt(len(y))) + 1)))
        hist.set(xlabel=fig_name, ylabel="runs", title=f"median {np.median(y):.4g}")
        hist.grid(alpha=0.3)
        fig.suptitle(f"{title}: {fig_name} over {len(y)} runs".strip(": "))
        path = Path(out) / f"batch_{fig_name}.png"
        fig.savefig(path, dpi=80)
        written.append(path)
    return written
