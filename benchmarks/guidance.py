"""Print the path-following figures quoted in the README: RMS distance to the path for the lawn mower
and the straight line with current, LOS A against LOS B. Run: ``python benchmarks/guidance.py``."""

from __future__ import annotations

import numpy as np

from bulletrov.config import load_scenario
from bulletrov.control.paths import distance_to_path
from bulletrov.simulation import Simulation


def rms_to_path(name: str) -> tuple[float, float, float]:
    """(RMS distance to the path until the closest approach to the last waypoint [m], that approach [m],
    mean |cross-track| over the last half of the way [m])."""
    with Simulation(load_scenario(name)) as sim:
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


if __name__ == "__main__":
    main()
