"""Print the figures of the controllers whose gains are derived from the vehicle model, quoted in the
README: the derived gains of each vehicle, Minerva's DP and path-following figures, the BlueROV2's
station keeping, lawn mower and ALT_HOLD depth/heading hold, and every shipped controller scenario run
on both vehicles (``--set vehicle=...``). Run: ``python benchmarks/fit_controllers.py``."""

from __future__ import annotations

import numpy as np

from bulletrov.config import EnvironmentConfig, load_scenario, load_vehicle
from bulletrov.control.controllers import DpController, PathController
from bulletrov.control.module import ModuleContext
from bulletrov.recording.metrics import control_summary
from bulletrov.simulation import Simulation

CONTROL_SCENARIOS = ("dp_current", "thesis_scenario_1", "thesis_scenario_2", "thesis_scenario_3",
                     "lawnmower_current_los_a", "lawnmower_current_los_b", "straight_current_los_a",
                     "straight_current_los_b", "sine", "spiral", "switch_path_to_dp", "lawnmower_ekf",
                     "bluerov2_dp_current", "bluerov2_lawnmower_los_b")
VEHICLES = ("minerva", "bluerov2_heavy", "bluerov2_heavy_benchmark")


def run(name: str, sets: list[str] | None = None):
    with Simulation(load_scenario(name, sets or [])) as sim:
        r = sim.run()
        return r, r.path


def path_figures(r, path) -> str:
    """summary.json's path figures of the run (bulletrov.recording.metrics)."""
    f = control_summary(r)
    return (f"RMS {f['rms_distance_to_path']:.3f} m, max {f['max_distance_to_path']:.3f} m to the path, "
            f"last waypoint {f['closest_to_last_waypoint']:.2f} m at {f['time_at_closest']:.0f} s")


def hold_figures(r) -> str:
    p0 = r.data[0, 0:3]
    err = np.linalg.norm(r.data[:, 0:3] - p0, axis=1)
    late = r.times > 0.5 * r.times[-1]
    return (f"max {err.max():.4f} m, second half {err[late].max():.4f} m, heading within "
            f"{np.degrees(np.abs(r.euler()[:, 2] - r.euler()[0, 2])).max():.2f} deg")


def main() -> None:
    print("derived gains (10 Hz):")
    from bulletrov.config import build_vehicle_model

    for v in VEHICLES:
        env = EnvironmentConfig() if v == "minerva" else EnvironmentConfig(water_density=1000, gravity=9.82)
        model = build_vehicle_model(load_vehicle(v), env)
        ctx = ModuleContext(0.01, model.n_thrusters, model, rate=10.0)
        dp, pc = DpController("dp", {}, ctx), PathController("p", {}, ctx)
        g = dp.settings.gains
        print(f"  {v}: DP kp {g.kp} kd {g.kd} ki {g.ki} limit {g.integral_limit}, attitude "
              f"{dp.settings.attitude.kp} / {dp.settings.attitude.kd}, min_thrust {dp.settings.min_thrust:.3g} N")
        pg = pc.settings.gains
        print(f"    path: heading {pg.heading.kp}/{pg.heading.kd}/{pg.heading.ki}, depth {pg.depth.kp}/"
              f"{pg.depth.kd}/{pg.depth.ki}, speed {pg.speed.kp}/{pg.speed.ki}")
    print("BlueROV2 station keeping, 0.1 m/s current (bluerov2_dp_current, 120 s):")
    for v in ("bluerov2_heavy_benchmark", "bluerov2_heavy"):
        for engine in ("bullet", "reference"):
            r, _ = run("bluerov2_dp_current", [f"vehicle={v}", f"engine={engine}"])
            print(f"  {v} {engine}: {hold_figures(r)}")
    print("BlueROV2 lawn mower 20 m x 5 m, 0.1 m/s across (bluerov2_lawnmower_los_b):")
    for v in ("bluerov2_heavy", "bluerov2_heavy_benchmark"):
        r, path = run("bluerov2_lawnmower_los_b", [f"vehicle={v}"])
        print(f"  {v}: {path_figures(r, path)}, depth within {np.abs(r.data[:, 2] - 5).max():.3f} m")
    r, _ = run("bluerov2_depth_heading_hold")
    t, e = r.times, np.degrees(r.euler())
    cruise, turned = (t > 2) & (t < 20), (t > 27) & (t < 45)
    held = e[(t > 26) & (t < 27), 2].mean()
    released = r.data[np.searchsorted(t, 50.0), 2]
    print(f"BlueROV2 ALT_HOLD (bluerov2_depth_heading_hold): cruise depth within "
          f"{np.abs(r.data[cruise, 2] - 5).max():.3f} m, heading {np.abs(e[cruise, 2]).max():.2f} deg, "
          f"speed {r.data[(t > 15) & (t < 20), 7].mean():.3f} m/s; after the turn heading within "
          f"{np.abs(e[turned, 2] - held).max():.2f} deg of {held:.1f}, depth {np.abs(r.data[turned, 2] - 5).max():.3f} m; "
          f"after the descent {np.abs(r.data[t > 53, 2] - released).max():.3f} m; roll/pitch "
          f"{np.abs(e[t > 1, 0:2]).max():.2f} deg")
    print("every controller scenario on both vehicles:")
    for name in CONTROL_SCENARIOS:
        for v in ("minerva", "bluerov2_heavy"):
            r, path = run(name, [f"vehicle={v}"])
            what = path_figures(r, path) if path is not None and name != "switch_path_to_dp" else hold_figures(r)
            tilt = np.degrees(np.abs(r.euler()[:, 0:2])).max()
            print(f"  {name:26s} {v:15s} {'ok' if r.error is None else r.error}: {what}; roll/pitch {tilt:.1f} deg")


if __name__ == "__main__":
    main()
