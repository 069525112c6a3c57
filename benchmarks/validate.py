"""Print the validation figures quoted in the README: Table 5.3, the rise speed, Bullet vs reference.

Run: ``python benchmarks/validate.py`` (about a minute).
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov.result import compare_results
from bulletrov.config import load_scenario_dict
from bulletrov.simulation import Simulation

TABLE_5_3 = {50: 0.37, 100: 0.54, 150: 0.67, 200: 0.78, 250: 0.88, 300: 0.97}
CASES = {
    "(i) 200 N surge + 3 N m yaw from (1, 0)": dict(initial={"position_ned": [1, 0, 5]},
                                                     inputs={"wrench_body": [200, 0, 0, 0, 0, 3]}),
    "(ii) 1 m/s current to the north-east": dict(environment={"current_ned": [math.sqrt(0.5), math.sqrt(0.5), 0]}),
    "(iii) thrusters 4/5 at 700/1000 RPM": dict(inputs={"rpm": [0, 0, 0, 700, 1000]}),
    "(iv) thruster 2 at 1000 RPM": dict(inputs={"rpm": [0, 1000, 0, 0, 0]}),
}


def run(engine: str, **sections):  # type: ignore[no-untyped-def]
    with Simulation(load_scenario_dict(sections), engine=engine) as sim:
        return sim.run()


def main() -> None:
    print("Table 5.3, steady surge speed [m/s] under a constant body force X:")
    print(f"{'X [N]':>6} {'thesis':>7} {'bullet':>8} {'reference':>10}")
    for force, speed in TABLE_5_3.items():
        s = dict(simulation={"duration": 60}, inputs={"wrench_body": [force, 0, 0, 0, 0, 0]})
        ub = run("bullet", **s).column("u")[-1]
        ur = run("reference", **s).column("u")[-1]
        print(f"{force:>6} {speed:>7.2f} {ub:>8.4f} {ur:>10.4f}")
    s = dict(simulation={"duration": 40})
    print(f"rise from rest, terminal heave speed [m/s]: thesis -0.019, bullet {run('bullet', **s).column('w')[-1]:.5f},"
          f" reference {run('reference', **s).column('w')[-1]:.5f}")
    print("\nBullet vs reference, 120 s each (largest differences):")
    for name, c in CASES.items():
        c = dict(c, simulation={"duration": 120})
        a, b = run("bullet", **c), run("reference", **c)
        _, diff, _ = compare_results(a, b)
        path = np.sum(np.linalg.norm(np.diff(b.data[:, 0:3], axis=0), axis=1))
        pos = np.max(np.linalg.norm(diff[:, 0:3], axis=1))
        att = np.degrees(np.max(np.abs(diff[:, 3:6])))
        vel = np.max(np.abs(diff[:, 6:12]) / np.maximum(np.max(np.abs(b.data[:, 7:13]), axis=0), 1e-12)) * 100
        print(f"  {name:<42} path {path:6.1f} m, position {pos * 100:.2f} cm ({pos / path * 100:.3f}% of path), "
              f"attitude {att:.3f} deg, velocity {vel:.2f}% of peak")


if __name__ == "__main__":
    main()
