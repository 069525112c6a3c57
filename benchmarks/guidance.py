"""Print the path-following figures quoted in the README: RMS distance to the path, LOS A against
LOS B, for the shipped lawn-mower and straight-line scenarios and for the lawn mower under other
currents (``--set environment.current_ned=...``). Run: ``python benchmarks/guidance.py``."""

from __future__ import annotations

import numpy as np

from bulletrov.config import load_scenario
from bulletrov.control.paths import distance_to_path
from bulletrov.simulation import Simulation

#: lawn-mower currents [north, east, down] m/s beside the shipped 0.05 m/s east (legs run north-south)
CURRENTS = ([0.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, -0.05, 0.0], [0.05, 0.0, 0.0], [0.035, 0.035, 0.0])


def rms_to_path(name: str, overrides: list[str] | None = None) -> tuple[float, float, float]:
    """(RMS distance to the path until the closest approach to the last waypoint [m], that approach [m],
    mean |cross-track| over the last half of the way [m])."""
    with Simulation(load_scenario(name, overrides)) as sim:
        r = sim.run()
        path = sim.control.path
        log = np.array(sim.control.log)
    reach = np.linalg.norm(r.data[:, 0:2] - path[-1, :2], axis=1)
    end = int(np.argmin(reach))
    d = distance_to_path(r.data[:end:10, 0:2], path[:, :2])
    t_end = r.times[end]
    late = (log[:, 0] > 0.5 * t_end) & (log[:, 0] < t_end)
    return float(np.sqrt(np.mean(d**2))), float(reach.min()), float(np.mean(np.abs(log[late, 5])))


def main() -> None:
    for pair in (("lawnmower_current_los_a", "lawnmower_current_los_b"),
                 ("straight_current_los_a", "straight_current_los_b")):
        for name in pair:
            rms, reach, late = rms_to_path(name)
            print(f"{name:<26} RMS distance to path {rms:.3f} m, closest to the last waypoint {reach:.2f} m, "
                  f"mean |cross-track| over the second half {late:.3f} m")
    print("lawn mower 40 m x 10 m, other currents (north, east m/s): RMS LOS A, LOS B, ratio")
    for current in CURRENTS:
        sets = [f"environment.current_ned=[{current[0]}, {current[1]}, {current[2]}]"]
        a = rms_to_path("lawnmower_current_los_a", sets)[0]
        b = rms_to_path("lawnmower_current_los_b", sets)[0]
        print(f"  current {current[0]:+.3f} {current[1]:+.3f}: {a:.3f} m  {b:.3f} m  {b / a:.2f}")


if __name__ == "__main__":
    main()
