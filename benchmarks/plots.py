"""How long the plots of a run take to draw, against another checkout (the code before a change).

    python benchmarks/plots.py --baseline /path/to/other/checkout [--repeats 7]

Runs a few shipped scenarios once (the rows a run's plots receive: decimated to at most PLOT_ROWS),
pickles their results, then in fresh processes, alternating between this checkout and the baseline,
draws and saves each figure (``plot.png``, ``control.png`` and ``fleet.png`` with their figures made
beforehand where the checkout's plot helper makes them while the run goes; ``compare.png``, which the
command draws itself), best of 3 per process, and prints
the medians over the repeats and their ratio. Only the drawing after the run is timed (matplotlib is
imported and warmed up before), which is what a run waits for at its end.
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import pickle, sys, time, io
sys.path.insert(0, sys.argv[1])
from bulletrov._jit import use_interpreted
use_interpreted()
from bulletrov.recording import plots
from bulletrov.recording.plot_process import _warm_up
_warm_up()
data = pickle.load(open(sys.argv[2], "rb"))
out = {}
def best(fn, before=lambda: None):
    times = []
    for _ in range(3):
        before()  # untimed: plot.png's figure is made while the run goes
        t0 = time.perf_counter(); fn(); times.append(time.perf_counter() - t0)
    return min(times)
out["plot.png"] = best(lambda: plots.plot_run(data["demo"], io.BytesIO(), title="demo.yaml (bullet)"), plots.prepare_figure)
# control.png and fleet.png: made ahead too where the checkout's plot helper does (FIGURE_KINDS)
ahead = plots.prepare_figure if hasattr(plots, "FIGURE_KINDS") else (lambda: None)
out["control.png"] = best(lambda: plots.plot_control(data["control"], io.BytesIO(), title="lawnmower_current_los_b.yaml (bullet)"), ahead)
out["fleet.png"] = best(lambda: plots.plot_fleet(data["fleet"], io.BytesIO(), title="two_rovs_lawnmowers.yaml"), ahead)
out["compare.png"] = best(lambda: plots.plot_compare(data["bullet"], data["reference"], io.BytesIO(), title="demo.yaml"))
print(repr(out))
"""


def make_results(path: Path) -> None:
    """Pickle the results the figures draw: the demo (120 s), the LOS B lawn mower (200 s), both engines
    on the demo (compare), two vehicles of two_rovs_lawnmowers (120 s), as a run's plots get them."""
    from bulletrov import Fleet, Simulation
    from bulletrov.config import load_any
    from bulletrov.recording.fleet_folder import fleet_folders
    from bulletrov.recording.outputs import PLOT_ROWS
    from bulletrov.result import ResultRecorder

    def plotted(name: str, **overrides: float):  # what RunFolder's plot recorder keeps
        rec = ResultRecorder(max_rows=PLOT_ROWS, details=False)
        with Simulation.from_file(name, overrides=overrides, observers=[rec]) as sim:
            sim.run()
        return rec.result

    data = {"demo": plotted("demo"), "control": plotted("lawnmower_current_los_b", **{"simulation.duration": 200})}
    for engine in ("bullet", "reference"):
        with Simulation.from_file("demo", engine=engine) as sim:
            data[engine] = sim.run()
    scenario = load_any("two_rovs_lawnmowers", ["simulation.duration=120"])
    with tempfile.TemporaryDirectory() as tmp:
        _, members = fleet_folders(Path(tmp) / "f", scenario, plots=True)
        with Fleet(scenario, vehicle_observers={n: [m] for n, m in members.items()}) as fleet:
            fleet.run()
        data["fleet"] = {n: m.plot_data.result for n, m in members.items()}
    path.write_bytes(pickle.dumps(data))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", type=Path, required=True, help="another checkout (its folder holds bulletrov/)")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        results = Path(tmp) / "results.pkl"
        make_results(results)
        got: dict[str, dict[str, list[float]]] = {"baseline": {}, "this": {}}
        env = dict(os.environ, MPLBACKEND="Agg")
        for _ in range(args.repeats):
            for name, root in (("baseline", args.baseline.resolve()), ("this", ROOT)):
                p = subprocess.run([sys.executable, "-c", CHILD, str(root), str(results)], capture_output=True,
                                   text=True, env=env, check=True)
                for fig, t in eval(p.stdout.strip().splitlines()[-1]).items():  # noqa: S307 - our own child's repr
                    got[name].setdefault(fig, []).append(t)
    print(f"drawing and saving each figure, best of 3 per process, median of {args.repeats} processes [ms]:")
    print(f"{'figure':<12} {'baseline':>9} {'this':>9} {'this / baseline':>16}")
    for fig in got["this"]:
        a, b = statistics.median(got["baseline"][fig]), statistics.median(got["this"][fig])
        print(f"{fig:<12} {a * 1e3:9.1f} {b * 1e3:9.1f} {b / a:16.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
