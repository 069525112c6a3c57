"""timeseries.csv: the contract columns first, then extras (DESIGN.md, Contracts)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bulletrov.simulation import RunResult

STATE_COLUMNS = ["north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]
WRENCH_COLUMNS = ["tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N"]
QUAT_COLUMNS = ["q_w", "q_x", "q_y", "q_z"]


def timeseries_table(result: RunResult) -> tuple[list[str], np.ndarray]:
    """(header, rows) of timeseries.csv: t, CO pose NED + zyx Euler [rad], body FRD velocities,
    rpm_1..N, thrust_1..N [N], then the external body wrench [N, N m] and the attitude quaternion."""
    n = result.n_thrusters
    d = result.data
    header = (["t"] + STATE_COLUMNS + [f"rpm_{i + 1}" for i in range(n)] + [f"thrust_{i + 1}" for i in range(n)]
              + WRENCH_COLUMNS + QUAT_COLUMNS)
    table = 0.0 + np.column_stack([result.times, d[:, 0:3], result.euler(), d[:, 7:13], d[:, 13:13 + 2 * n],
                                   d[:, 13 + 2 * n:19 + 2 * n], d[:, 3:7]])  # 0.0 + : no "-0" in the file
    return header, table


def write_timeseries(result: RunResult, path: Path) -> None:
    """Write timeseries.csv (10 significant digits; byte-identical for identical runs)."""
    header, table = timeseries_table(result)
    np.savetxt(path, table, fmt="%.10g", delimiter=",", header=",".join(header), comments="")


def read_timeseries(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, rows) of a timeseries.csv."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
