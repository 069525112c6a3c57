"""Print the path-following figures quoted in the README: RMS distance to the path, LOS A against
LOS B, over the shipped lawn-mower, straight-line, sine (thesis scenarios 1/2) and spiral scenarios
with several currents (``--set environment.current_ned=...``). Run: ``python benchmarks/guidance.py``."""

from __future__ import annotations

import numpy as np

from bulletrov.config import load_scenario
from bulletrov.recording.metrics import control_summary
from bulletrov.simulation import Simulation

#: shape -> (LOS A scenario, LOS B scenario, extra --set for each)
SCENARIOS = {
    "lawn mower 40 m x 10 m": ("lawnmower_current_los_a", "lawnmower_current_los_b", [], []),
    "straight line 120 m": ("straight_current_los_a", "straight_current_los_b", [], []),
    "sine 80 m, 200 waypoints": ("thesis_scenario_2", "thesis_scenario_1", [], []),
    "spiral r = 10 m, 2 turns": ("spiral", "spiral", ["control.modules.4.inputs={guidance: guidance/los_a}"], []),
}
#: currents [north, east, down] m/s per shape (the lawn mower's legs run north-south, the line east)
CURRENTS = {
    "lawn mower 40 m x 10 m": ([0.0, 0.05, 0.0], [0.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, -0.05, 0.0],
                               [0.05, 0.0, 0.0], [0.035, 0.035, 0.0]),
    "straight line 120 m": ([0.05, 0.0, 0.0], [0.0, 0.0, 0.0]),
    "sine 80 m, 200 waypoints": ([0.0, 0.0, 0.0], [0.0, 0.05, 0.0], [0.05, 0.0, 0.0]),
    "spiral r = 10 m, 2 turns": ([0.0, 0.0, 0.0], [0.0, 0.05, 0.0]),
}


def rms_to_path(name: str, overrides: list[str] | None = None) -> tuple[float, float]:
    """(RMS distance of the track to the path until the closest approach to the last waypoint [m], that
    approach [m]), as in the run's summary.json."""
    with Simulation(load_scenario(name, overrides)) as sim:
        c = control_summary(sim.run())
    assert c is not None
    return c["rms_distance_to_path"], c["closest_to_last_waypoint"]


def main() -> None:
    print(f"{'path':<26}{'current N, E [m/s]':>20}{'LOS A [m]':>11}{'LOS B [m]':>11}{'B / A':>7}")
    ratios = []
    for shape, (name_a, name_b, sets_a, sets_b) in SCENARIOS.items():
        for c in CURRENTS[shape]:
            cur = [f"environment.current_ned=[{c[0]}, {c[1]}, {c[2]}]"]
            a, _ = rms_to_path(name_a, sets_a + cur)
            b, _ = rms_to_path(name_b, sets_b + cur)
            ratios.append(b / a)
            print(f"{shape:<26}{f'{c[0]:+.3f} {c[1]:+.3f}':>20}{a:>11.3f}{b:>11.3f}{b / a:>7.2f}")
    print(f"B / A: mean {np.mean(ratios):.2f}, largest {np.max(ratios):.2f}")


if __name__ == "__main__":
    main()
