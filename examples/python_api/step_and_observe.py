"""Drive bulletrov from Python: step the demo scenario, command the thrusters, watch every step.

    python examples/python_api/step_and_observe.py          (from anywhere: shipped scenarios by name)
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from bulletrov import Observer, Simulation


class DepthLog(Observer):
    """Keeps the depth of every physics step (rows.data[i] is the sample at the start of step k0 + i)."""

    def __init__(self) -> None:
        self.depth: list[float] = []

    def on_rows(self, sim, rows):
        self.depth.extend(rows.data[:, sim.layout.p_ned][:, 2].tolist())

    def on_end(self, sim, end):
        print(f"run ended: {end.status} after {end.steps} steps ({end.t:g} s)")


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:  # the run's outputs, removed at the end
        run_and_observe(Path(folder) / "api")
    monte_carlo()


def run_and_observe(out: Path) -> None:
    log = DepthLog()
    with Simulation.from_file("demo", overrides={"simulation.duration": 60}, out=out, observers=[log]) as sim:
        sim.step(1000)                          # 10 s on the scenario's inputs (thrusters 4, 5 at 700, 1000 RPM)
        print(f"t = {sim.t:g} s, at {np.round(sim.state.p_ned, 2)} m NED, u = {sim.state.nu[0]:.3f} m/s")
        sim.set_rpm([0, 0, 0, 800, 800])        # straight on from now, held until changed
        sim.step(2000)
        print(f"t = {sim.t:g} s, heading {np.degrees(sim.state.yaw):.1f} deg, u = {sim.state.nu[0]:.3f} m/s")
        sim.set_wrench([0, 0, -30, 0, 0, 0])    # and 30 N upwards on top
        result = sim.run()                      # the rest of the scenario, as `bulletrov run` does
    print(f"{len(log.depth)} samples observed (every step and the last instant), depth {log.depth[0]:.2f} -> "
          f"{log.depth[-1]:.2f} m; "
          f"{result.data.shape[0]} rows kept in memory")
    print(f"outputs: {sorted(p.name for p in out.iterdir())}")


def monte_carlo() -> None:
    """Reset and reseed: a Monte-Carlo loop over sensor noise without rebuilding the world."""
    sim = Simulation.from_file("demo", overrides={"simulation.duration": 5,
                                                  "sensors": [{"type": "depth", "rate": 10}]})
    for seed in (1, 2, 3):
        sim.reset(seed=seed)
        r = sim.run()
        depth = r.sensor_rows["depth"]  # t, depth, pressure, valid, true_depth, true_pressure
        print(f"seed {seed}: depth noise std {np.std(depth[:, 1] - depth[:, 4]) * 100:.2f} cm")
    sim.close()


if __name__ == "__main__":
    main()
