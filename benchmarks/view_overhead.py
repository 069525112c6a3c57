"""What the live view (``bulletrov run --view``) costs a run: the run's stepping wall time with the view
and a browser watching it, against the same run without, in the same process, interleaved.

    python benchmarks/view_overhead.py                       # demo, 120 s simulated, 5 pairs
    python benchmarks/view_overhead.py --scenario seabed_sonar_camera --duration 15 --repeats 3

Each repeat runs the scenario twice (its run folder written, plots off), once plain and once with the
live view's observers and a headless Debian chromium (``/usr/bin/chromium``) showing the page, in
alternating order; it prints each pair and the median of the ratios (view / plain). Without chromium
the view runs with no page open (``--no-browser`` forces that). ``--pin`` puts this process on the first
core and chromium on the second, as when the browser runs on the viewer's own machine (its software
WebGL rendering then does not compete with the run for a core).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"


def one_run(scenario: str, duration: float, out: Path, view: bool, browser: bool, pin: bool = False) -> float:
    from bulletrov.config import load_any
    from bulletrov.recording.fleet_folder import folder_observers
    from bulletrov.runs import build

    scenario_obj = load_any(scenario, [f"simulation.duration={duration:g}"])
    observers, per_vehicle = folder_observers(out, scenario_obj, plots=False, overwrite=True)
    viewer, chrome = None, None
    if view:
        from bulletrov.view.build import live

        viewer, live_obs = live(scenario_obj, port=0)
        for name, obs in live_obs.items():
            per_vehicle[name].append(obs)
        if browser:
            chrome = subprocess.Popen([CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
                                       "--disable-background-networking", "--disable-component-update",
                                       "--disable-sync", "--no-first-run", f"--user-data-dir={out}-chrome",
                                       viewer.url], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      preexec_fn=(lambda: os.sched_setaffinity(0, {1})) if pin else None)
            deadline = time.monotonic() + 600
            while not viewer.server.get_clients() and time.monotonic() < deadline:
                time.sleep(0.2)
    try:
        with build(scenario_obj, output_dir=out, observers=observers, vehicle_observers=per_vehicle, keep=False) as run:
            run.run()
        assert run.end is not None
        return run.end.wall_time
    finally:
        if chrome is not None:
            chrome.terminate()
            chrome.wait(timeout=60)
        if viewer is not None:
            viewer.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="demo")
    ap.add_argument("--duration", type=float, default=120.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--pin", action="store_true", help="this process on core 0, chromium on core 1")
    args = ap.parse_args()
    if args.pin:
        os.sched_setaffinity(0, {0})
    browser = not args.no_browser and os.access(CHROMIUM, os.X_OK)
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        one_run(args.scenario, min(args.duration, 2.0), Path(tmp) / "warm", False, False)  # kernels, caches
        for k in range(args.repeats):
            order = (False, True) if k % 2 == 0 else (True, False)
            times = {v: one_run(args.scenario, args.duration, Path(tmp) / f"r{k}{int(v)}", v, browser, args.pin)
                     for v in order}
            ratios.append(times[True] / times[False])
            print(f"repeat {k + 1}: plain {times[False]:.2f} s, with the view{' and a browser' if browser else ''} "
                  f"{times[True]:.2f} s: {ratios[-1]:.3f}x", flush=True)
    print(f"{args.scenario}, {args.duration:g} s simulated: the view costs {100 * (statistics.median(ratios) - 1):+.1f}% "
          f"of the run's wall time (median of {len(ratios)} ratios, {min(ratios):.3f}-{max(ratios):.3f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
