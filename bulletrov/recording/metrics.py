"""Path-following figures of a control run, for ``summary.json`` and benchmarks (pure functions).

The run counts until the vehicle is closest to the last waypoint after the guidance first steered
towards it (so a closed path, which ends where it starts, is not cut short).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bulletrov.control.paths import distance_to_path
from bulletrov.frames import wrap_angles

SAMPLE_PERIOD = 0.1  #: [s] the track is compared with the path at this period (or the rows' own)


def path_following(times: np.ndarray, track_ned: np.ndarray, yaw: np.ndarray, path_ned: np.ndarray,
                   log: np.ndarray) -> dict[str, Any]:
    """Figures of a run with a planner.

    ``times`` (rows,) [s], ``track_ned`` (rows, 3) CO positions, ``yaw`` (rows,) [rad], ``path_ned``
    (n, 3) waypoints, ``log`` (ticks, 6): t, heading_desired, depth_desired, speed_desired, waypoint index,
    cross-track error (the control system's log). Returns RMS / largest horizontal distance to the path
    (track sampled every ``SAMPLE_PERIOD``)
    [m], mean |cross-track| [m], RMS depth and heading errors [m, deg], the closest approach to the last
    waypoint [m] and when [s], and whether the guidance reached the last leg.
    """
    last = len(path_ned) - 1
    reach = np.linalg.norm(track_ned[:, 0:2] - path_ned[-1, 0:2], axis=1)
    on_last = log[:, 4] >= last if log.size else np.zeros(0, dtype=bool)
    t_last = float(log[on_last, 0][0]) if on_last.any() else math.inf
    after = times >= t_last
    if after.any():
        end = int(np.flatnonzero(after)[np.argmin(reach[after])])
    else:
        end = len(times) - 1
    row_dt = float(times[1] - times[0]) if len(times) > 1 else 1.0
    keep = slice(0, end + 1, max(1, int(round(SAMPLE_PERIOD / row_dt))))
    d = np.concatenate([distance_to_path(track_ned[keep][i:i + 2000, 0:2], path_ned[:, 0:2])
                        for i in range(0, len(times[keep]), 2000)])
    ticks = (log[:, 0] <= times[end]) & np.isfinite(log[:, 1]) if log.size else np.zeros(0, dtype=bool)
    lt = log[ticks]
    depth_err = np.interp(lt[:, 0], times, track_ned[:, 2]) - lt[:, 2] if len(lt) else np.zeros(0)
    yaw_t = np.interp(lt[:, 0], times, np.unwrap(yaw)) if len(lt) else np.zeros(0)
    head_err = wrap_angles(np.ascontiguousarray(yaw_t - lt[:, 1])) if len(lt) else np.zeros(0)

    def rms(x: np.ndarray) -> float | None:
        return float(np.sqrt(np.mean(x**2))) if len(x) else None

    return {
        "rms_distance_to_path": rms(d),
        "max_distance_to_path": float(d.max()) if len(d) else None,
        "mean_abs_cross_track": float(np.mean(np.abs(lt[:, 5]))) if len(lt) else None,
        "rms_depth_error": rms(depth_err),
        "rms_heading_error_deg": None if rms(head_err) is None else math.degrees(rms(head_err)),  # type: ignore[arg-type]
        "reached_last_leg": bool(on_last.any()),
        "closest_to_last_waypoint": float(reach[end]),
        "time_at_closest": float(times[end]),
    }


def control_summary(result: Any) -> dict[str, Any] | None:
    """The ``control`` entry of summary.json for a run with a control section (None without)."""
    log = result.extra.get("control_log")
    if log is None:
        return None
    out: dict[str, Any] = {"switches": [{"t": t, "what": what} for t, what in result.extra.get("switches", [])]}
    path = result.extra.get("path")
    if path is not None and result.data.shape[0] > 1:
        out.update(path_following(result.times, result.data[:, 0:3], result.euler()[:, 2], np.asarray(path),
                                  np.asarray(log)))
    nav = result.extra.get("nav_log")
    if nav is not None and len(nav) and result.data.shape[0] > 1:
        out.update(navigation_error(result.times, result.data[:, 0:3], np.asarray(nav)))
    return out


def navigation_error(times: np.ndarray, track_ned: np.ndarray, nav_log: np.ndarray) -> dict[str, float]:
    """RMS / largest horizontal and RMS vertical error [m] of the position the loop navigated by
    (``nav_log`` rows t, north, east, down) against the true track."""
    truth = np.column_stack([np.interp(nav_log[:, 0], times, track_ned[:, i]) for i in range(3)])
    err = nav_log[:, 1:4] - truth
    horizontal = np.hypot(err[:, 0], err[:, 1])
    return {"rms_navigation_error_horizontal": float(np.sqrt(np.mean(horizontal**2))),
            "max_navigation_error_horizontal": float(horizontal.max()),
            "rms_navigation_error_depth": float(np.sqrt(np.mean(err[:, 2] ** 2)))}
