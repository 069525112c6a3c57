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
    cols = [result.times, d[:, 0:3], result.euler(), d[:, 7:13], d[:, 13:13 + 2 * n], d[:, 13 + 2 * n:19 + 2 * n],
            d[:, 3:7]]
    log = result.extra.get("control_log")
    if log is not None and len(log):
        header += CONTROL_COLUMNS
        cols.append(hold(log, result.times))
    table = 0.0 + np.column_stack(cols)  # 0.0 + : no "-0" in the file
    return header, table


#: with a control system: the active guidance (nan while none, e.g. under DP)
CONTROL_COLUMNS = ["heading_desired", "depth_desired", "speed_desired", "waypoint_index", "cross_track_error"]


def hold(log: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Control-tick values (t in column 0) held until the next tick, at each row time."""
    idx = np.searchsorted(log[:, 0], times + 1e-9, side="right") - 1
    out = np.full((len(times), log.shape[1] - 1), np.nan)
    ok = idx >= 0
    out[ok] = log[idx[ok], 1:]
    return out


def write_timeseries(result: RunResult, path: Path) -> None:
    """Write timeseries.csv (10 significant digits; byte-identical for identical runs)."""
    header, table = timeseries_table(result)
    np.savetxt(path, table, fmt="%.10g", delimiter=",", header=",".join(header), comments="")


def read_timeseries(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, rows) of a timeseries.csv."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
