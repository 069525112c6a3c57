"""The ``bulletrov`` command: run, compare, capture, graph, topics, batch, report, view, ros, control, sitl,
bench.

Exit codes: 0 done; 2 bad input (one line on stderr naming the file and key); 1 a bug or a failed run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
import threading
from pathlib import Path
from typing import Any, Callable, Sequence

from bulletrov.engines import ENGINES
from bulletrov.errors import ConfigError, Terminated
from bulletrov.observer import Observer, RunEnd, Rows, VehicleView
from bulletrov.recording import folder

from bulletrov.cli_common import (EXIT_BAD_INPUT, EXIT_BUG, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM,  # noqa: F401
                                  interrupted as _interrupted, notice_compiling as _notice_compiling,
                                  out_dir as _out_dir, end_line, fleet_label, plot_title, report_end)

# The scenario models, engines and kernels load inside the commands, after _choose_kernels.

MAX_ROWS_PRINTED = 100  #: a batch prints its table up to this many runs (batch.csv has them all)


def _parser() -> argparse.ArgumentParser:
    from bulletrov.batch.design import DESIGNS
    from bulletrov.cli_args import (ArgumentParser, VersionAction, finite_time, finite_times, nonnegative_int, out_path,
                                    port_number, positive_int, scenario_arguments, set_argument)

    def server_options(p: argparse.ArgumentParser, prefix: str = "", host: str = "default 127.0.0.1") -> None:
        p.add_argument("--port", type=port_number, default=8080, help=f"{prefix}TCP port (default 8080; 0: any free one)")
        p.add_argument("--host", default="127.0.0.1", help=f"{prefix}address to listen on ({host})")

    def view_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--view", action="store_true",
                       help="show the run live in the browser (3D view, needs bulletrov[view]); open until Ctrl-C")
        server_options(p, "--view: ")

    ap = ArgumentParser(prog="bulletrov", description="ROV simulation on PyBullet.")
    ap.add_argument("--version", action=VersionAction, nargs=0, help="show the version and exit")
    sub = ap.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario headless")
    scenario_arguments(run)
    run.add_argument("--engine", choices=ENGINES.names(), default=None)
    run.add_argument("--realtime", action="store_true", help="pace the loop to the wall clock")
    run.add_argument("--gui", action="store_true", help="PyBullet GUI (needs a display)")
    run.add_argument("--topics", action="store_true", help="record every bus topic to DIR/topics.mcap")
    run.add_argument("--live", action="store_true", help="redraw DIR/live.png (track over the path) every second")
    view_options(run)

    ros = sub.add_parser("ros", help="run a scenario as a ROS 1 node (topics, tf, /clock; commands from ROS)")
    scenario_arguments(ros)
    ros.add_argument("--ns", default=None, help="namespace of the vehicle's topics (default /rov: ros.namespace); "
                                                "with several vehicles, the root of each one's NS/NAME (default none)")
    ros.add_argument("--sync", action="store_true",
                     help="lockstep: step each ros.sync_period only after an external command for it (several "
                          "vehicles: for each one whose thrusters follow ROS)")
    ros.add_argument("--realtime", action="store_true", help="pace the loop to the wall clock")
    ros.add_argument("--wait", action="store_true", help="start only when the first command has arrived")
    ros.add_argument("--bag", choices=["ros1", "ros2"], default=None, help="also record DIR/run.bag or DIR/rosbag2/")
    view_options(ros)

    ctl = sub.add_parser("control", help="run only a scenario's control modules as a ROS 1 node on live topics")
    ctl.add_argument("scenario")
    ctl.add_argument("--ns", default=None, help="namespace of the vehicle's topics (default /rov)")
    set_argument(ctl)
    ctl.add_argument("--duration", type=finite_time, default=None, help="stop after this much ROS time [s]")
    ctl.add_argument("--idle", type=finite_time, default=10.0,
                     help="stop after this long without odometry [s of wall time] (default 10)")

    cmp_ = sub.add_parser("compare", help="run both engines on a scenario and compare them")
    scenario_arguments(cmp_)

    cap = sub.add_parser("capture", help="write camera frames at given simulated times, nothing else")
    cap.add_argument("scenario")
    cap.add_argument("--at", required=True, type=finite_times, help="simulated times [s], comma-separated: --at 5,10.5,30")
    cap.add_argument("--out", type=out_path, default=None)
    cap.add_argument("--overwrite", action="store_true", help="replace a non-run --out folder")
    set_argument(cap)

    graph = sub.add_parser("graph", help="draw the module/topic graph of a scenario (PNG)")
    graph.add_argument("scenario")
    graph.add_argument("--out", type=out_path, default=None, help="PNG file (default: runs/NAME/graph.png)")
    set_argument(graph)

    bat = sub.add_parser("batch", help="run a scenario over a design of overrides and seeds, on Dask")
    bat.add_argument("scenario")
    bat.add_argument("--vary", action="append", default=[], metavar="KEY=[V1, V2, ...] | KEY=uniform(A,B)",
                     help="values of one scenario key (repeat for a grid), or a range to sample: "
                          "uniform(a, b) or normal(mu, sigma) with --samples")
    bat.add_argument("--samples", type=positive_int, default=None, metavar="N", help="points drawn from the --vary ranges")
    bat.add_argument("--design", choices=DESIGNS, default=None, help="how --samples are drawn (default lhs)")
    bat.add_argument("--design-seed", type=nonnegative_int, default=0, metavar="S", help="seed of the sampling (default 0)")
    bat.add_argument("--seeds", default=None, metavar="A-B", help="A-B or a comma-separated list (sets simulation.seed)")
    set_argument(bat)
    bat.add_argument("--jobs", type=positive_int, default=None, metavar="N",
                     help="worker processes of the embedded Dask cluster (default 2)")
    bat.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                     help="run on an existing Dask cluster instead of an embedded one")
    bat.add_argument("--out", type=out_path, default=None, metavar="DIR", help="output folder (default: runs/NAME_batch)")
    bat.add_argument("--overwrite", action="store_true", help="replace a non-run --out folder")
    bat.add_argument("--resume", action="store_true", help="run only the runs missing from --out's batch.csv")
    bat.add_argument("--keep-runs", action="store_true", help="also write each run's folder DIR/run_NNN/")
    bat.add_argument("--no-plots", action="store_true", help="no report plots")
    bat.add_argument("--no-progress", action="store_true")
    bat.add_argument("--engine", choices=["batched"], default=None,
                     help="batched: the open-loop runs (no control modules) step together on the batched engine "
                          "(the reference model, bit for bit), the others on Dask")

    top = sub.add_parser("topics", help="list the topics of a recorded topics.mcap, or export one as CSV")
    top.add_argument("file", type=Path, help="a run's topics.mcap (or its folder)")
    top.add_argument("--csv", metavar="TOPIC", default=None, help="write this topic's messages as CSV")
    top.add_argument("--out", type=out_path, default=None, help="CSV file (default: next to the recording)")

    rep = sub.add_parser("report", help="write one self-contained HTML file of a run folder (plots, summary, "
                                        "scenario, camera and sonar strips, contacts)")
    rep.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run's output folder")
    rep.add_argument("--out", type=out_path, default=None, metavar="FILE", help="HTML file (default: RUN_DIR/report.html)")

    view = sub.add_parser("view", help="serve a 3D replay of a finished run folder in the browser (viser)")
    view.add_argument("run_dir", type=Path, help="a run folder (what bulletrov run --out wrote)")
    server_options(view, host="default 127.0.0.1: this machine only; 0.0.0.0: every interface")

    from bulletrov.sitl.command import add_parser as add_sitl

    add_sitl(sub)

    bench = sub.add_parser("bench", help="print speed figures of both engines and a bare PyBullet loop")
    bench.add_argument("--steps", type=positive_int, default=20000, help="physics steps per timed run")
    bench.add_argument("--repeats", type=positive_int, default=5, help="timed runs per configuration (median)")
    bench.add_argument("--long", action="store_true", help="also a one-hour simulated run (slowdown check)")
    return ap


def cmd_run(args: argparse.Namespace) -> int:
    import os

    if not args.no_plots:
        from bulletrov.recording import plot_process

        plot_process.prestart()  # loads matplotlib on the other core while the scenario loads
    from bulletrov.config import FleetScenario, load_any
    from bulletrov.recording.fleet_folder import folder_observers
    from bulletrov.runs import build
    from bulletrov.view.command import keep_open, start_live_view

    scenario = load_any(args.scenario, [*args.overrides, *(["output.topics=true"] if args.topics else [])])
    if not args.no_plots and not scenario.config.output.plots:
        plot_process.discard_spare()  # output.plots: false
    several = isinstance(scenario, FleetScenario)
    if several:
        for flag in ("gui", "live"):
            if getattr(args, flag):
                raise ConfigError("not for several vehicles yet", "command line", f"--{flag}")
    if args.gui and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError("needs a display (DISPLAY is not set); run headless without --gui", "command line",
                          "--gui")
    out = _out_dir(args, scenario)
    observers, per_vehicle = folder_observers(out, scenario, plots=scenario.config.output.plots and not args.no_plots,
                                              overwrite=args.overwrite)
    first = next(iter(per_vehicle))
    if not args.no_progress:
        per_vehicle[first].append(ProgressBar())
    live = None
    if args.live:
        from bulletrov.recording.live_plot import LiveObserver, LiveView

        live = LiveView(out / "live.png", title=plot_title(scenario))
        per_vehicle[first].append(LiveObserver(live))
        print(f"live view: {out / 'live.png'} (redrawn every second)", file=sys.stderr)
    viewer = start_live_view(args, scenario, per_vehicle)
    _notice_compiling()  # from here on: building the run compiles kernels too
    try:
        with build(scenario, engine=args.engine, gui=args.gui, output_dir=out, observers=observers,
                   vehicle_observers=per_vehicle, keep=False) as run:
            folder.prepare(out, overwrite=args.overwrite)  # checked (and locked) before anything runs
            try:
                run.run(realtime=args.realtime)
            except KeyboardInterrupt as e:
                if viewer is not None:
                    viewer.close()
                return _interrupted(e, run, out)
            finally:
                if live is not None:
                    live.close()
    except BaseException:
        if viewer is not None:
            viewer.close()
        raise
    end = run.end
    code = report_end(end, run.observer_errors, out)
    if code is None and end is not None:
        print(end_line(run.engine_name, end, out, fleet_label(list(run.vehicles)) if several else ""))
        code = EXIT_BUG if run.observer_errors else EXIT_OK
    if viewer is not None:
        keep_open(viewer)
    return EXIT_BUG if code is None else code


class ProgressBar(Observer):
    """A progress bar on stderr (tqdm) of the steps done, for runs that take more than 2 s of wall time."""

    def __init__(self) -> None:
        self._bar: Any = None

    def on_start(self, sim: VehicleView) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=sim.steps, unit="step", unit_scale=True, delay=2.0, mininterval=0.5, leave=False,
                         desc="simulating")

    def on_rows(self, sim: VehicleView, rows: Rows) -> None:
        self._bar.update(len(rows))

    def on_end(self, sim: VehicleView, end: RunEnd) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def cmd_compare(args: argparse.Namespace) -> int:
    import numpy as np

    from bulletrov.config import load_scenario
    from bulletrov.recording.outputs import RunFolder
    from bulletrov.result import STATE_NAMES, compare_results
    from bulletrov.simulation import Simulation

    scenario = load_scenario(args.scenario, args.overrides)
    out = _out_dir(args, scenario)
    results = {}
    for name in ("bullet", "reference"):
        with Simulation(scenario, engine=name, observers=[RunFolder(out / name, scenario, plots=False)]) as sim:
            if name == "bullet":
                folder.prepare(out, overwrite=args.overwrite)
                _notice_compiling()
            try:
                results[name] = sim.run()
            except KeyboardInterrupt as e:
                return _interrupted(e, sim, out / name)
    plots = scenario.config.output.plots and not args.no_plots
    a, b = results["bullet"], results["reference"]
    t, diff, worst = compare_results(a, b)
    header = "t," + ",".join(f"d_{n}" for n in STATE_NAMES)
    np.savetxt(out / "compare.csv", np.column_stack([t, diff]), fmt="%.10g", delimiter=",", header=header,
               comments="")
    (out / "compare.json").write_text(json.dumps({"largest_error_bullet_minus_reference": worst}, indent=2) + "\n")
    folder.release(out)
    if plots:
        from bulletrov.recording.plots import plot_compare

        plot_compare(a, b, out / "compare.png", title=f"{plot_title(scenario)}: bullet - reference")
    print(f"largest |bullet - reference| over {t[-1] if len(t) else 0:g} s -> {out}")
    for n, unit in zip(STATE_NAMES, ["m"] * 3 + ["deg"] * 3 + ["m/s"] * 3 + ["rad/s"] * 3):
        v = math.degrees(worst[n]) if unit == "deg" else worst[n]
        print(f"  {n:>6}: {v:.3e} {unit}")
    bad = [r.error for r in results.values() if r.error]
    if bad:
        print(f"bulletrov: run stopped: {bad[0]}", file=sys.stderr)
        return EXIT_BUG
    return EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    from bulletrov.run_report import write_report

    out = write_report(args.run_dir, Path(args.out) if args.out is not None else None)
    print(f"report: {out}")
    return EXIT_OK


def cmd_capture(args: argparse.Namespace) -> int:
    """Frames of every camera (or of a default one on the ``camera`` mount) at the given times, in DIR/camera/."""
    from bulletrov.config import load_scenario
    from bulletrov.simulation import Simulation

    times = sorted(float(t) for t in args.at.split(",") if t.strip())  # (checked by finite_times)
    scenario = load_scenario(args.scenario, args.overrides)
    cams = [c for c in scenario.sensors if c.type in ("camera", "depth_camera")]
    if not cams:
        from bulletrov.sensors.camera import CameraConfig

        mount = "camera" if "camera" in scenario.vehicle.mounts else None
        cams = [CameraConfig(type="camera", name="camera", mount=mount)]
    dt = scenario.config.simulation.dt
    if times[-1] > scenario.config.simulation.duration + 1e-9:
        raise ConfigError(f"{times[-1]:g} s is after the end of the scenario "
                          f"({scenario.config.simulation.duration:g} s)", "command line", "--at")
    scenario.sensors = [c.model_copy(update={"video": False}) for c in cams]
    scenario.config.simulation.duration = max(times[-1], dt)
    out = _out_dir(args, scenario)
    from bulletrov.recording.images import ImageFiles

    with Simulation(scenario, output_dir=out, observers=[ImageFiles(out)], keep=False) as sim:
        folder.prepare(out, overwrite=args.overwrite, marker=False)
        steps = sorted({int(round(t / dt)) for t in times})
        for cam in sim.sensors:
            cam.capture_steps = steps  # type: ignore[attr-defined]
        try:
            result = sim.run()
        except KeyboardInterrupt as e:
            return _interrupted(e, sim, out)
    if result.error:
        print(f"bulletrov: run stopped: {result.error}", file=sys.stderr)
        return EXIT_BUG
    n = sum(c.count for c in sim.sensors)
    folder.release(out)
    print(f"{n} frames at t = {', '.join(f'{t:g}' for t in times)} s -> {out / 'camera'}")
    return EXIT_OK


def cmd_graph(args: argparse.Namespace) -> int:
    from bulletrov.config import load_scenario
    from bulletrov.recording.graph import draw_graph
    from bulletrov.simulation import Simulation

    scenario = load_scenario(args.scenario, args.overrides)
    if scenario.config.control is None:
        raise ConfigError("the scenario has no control section: there is no module graph", scenario.label,
                          "control")
    out = Path(args.out) if args.out is not None else _out_dir(args, scenario) / "graph.png"
    with Simulation(scenario, keep=False) as sim:
        out.parent.mkdir(parents=True, exist_ok=True)
        draw_graph(sim.control, out, title=f"{plot_title(scenario)}: thrusters <- {sim.control.thruster_topic}")
    print(f"module graph -> {out}")
    return EXIT_OK


def cmd_topics(args: argparse.Namespace) -> int:
    from bulletrov.recording.topics import flatten, read_topics

    path = Path(args.file)
    path = path / "topics.mcap" if path.is_dir() else path
    if not path.is_file():
        raise ConfigError("no such recording (run with --topics or output.topics: true)", str(path))
    try:
        topics = read_topics(path)
    except Exception as e:  # not an MCAP file, or truncated
        raise ConfigError(f"cannot read the recording: {type(e).__name__}: {e}", str(path)) from None
    if args.csv is None:
        print(f"{path}: {len(topics)} topics")
        for name, msgs in sorted(topics.items()):
            t0, t1 = msgs[0][0], msgs[-1][0]
            rate = (len(msgs) - 1) / (t1 - t0) if len(msgs) > 1 and t1 > t0 else 0.0
            fields = ", ".join(list(flatten(msgs[-1][1]))[:8])
            print(f"  {name:<24} {len(msgs):>7} messages  {t0:8.2f}-{t1:8.2f} s  {rate:6.2f} Hz  {fields}")
        return EXIT_OK
    if args.csv not in topics:
        raise ConfigError(f"no topic {args.csv!r} (has: {', '.join(sorted(topics))})", str(path), "--csv")
    from bulletrov.recording.outputs import write_table

    rows = [{"t": t, **flatten(m)} for t, m in topics[args.csv]]
    out = args.out or path.with_name(args.csv.replace("/", "_") + ".csv")
    write_table(out, rows)
    print(f"{args.csv}: {len(rows)} messages -> {out}")
    return EXIT_OK


def cmd_batch(args: argparse.Namespace) -> int:
    from bulletrov.batch import Design, parse_seeds, parse_vary, run_batch
    from bulletrov.batch.dask_exec import check_address
    from bulletrov.batch.table import figures_of, number
    from bulletrov.config import load_scenario

    where = "command line"
    if args.scheduler is not None:
        check_address(args.scheduler)
        if args.jobs is not None:
            raise ConfigError("sets the workers of the embedded cluster; with --scheduler the cluster has its own",
                              where, "--jobs")
    if args.design is not None and args.samples is None:
        raise ConfigError("--design chooses how --samples are drawn: give --samples N", where, "--design")
    if args.resume and args.overwrite:
        raise ConfigError("--resume keeps the folder's rows, --overwrite replaces it: give one", where, "--resume")
    scenario = load_scenario(args.scenario, args.overrides)
    design = Design(tuple(parse_vary(v) for v in args.vary), tuple(parse_seeds(args.seeds)), args.samples,
                    args.design or "lhs", args.design_seed)
    out = Path(args.out) if args.out is not None else Path("runs") / f"{_out_dir(args, scenario).name}_batch"
    if args.resume and not out.is_dir():
        raise ConfigError(f"{out} does not exist: nothing to resume", where, "--resume")
    res = run_batch(args.scenario, args.overrides, design, out, jobs=args.jobs or 2, scheduler=args.scheduler,
                    keep_runs=args.keep_runs, progress=not args.no_progress, overwrite=args.overwrite,
                    resume=args.resume, plots=not args.no_plots, notice=_notice_compiling, engine=args.engine)
    rows = res.rows
    failed = [r for r in rows if r["status"] != "ok"]
    if res.interrupted is not None:
        what = "terminated" if isinstance(res.interrupted, Terminated) else "interrupted"
        print(f"bulletrov: {what}: {len(rows)} of {res.planned} runs finished ({len(failed)} failed) in "
              f"{out}/batch.csv; --resume runs the other {res.planned - len(rows)}", file=sys.stderr)
        return EXIT_SIGTERM if isinstance(res.interrupted, Terminated) else EXIT_SIGINT
    shown = figures_of(rows)[:4]
    keys = [v.key for v in design.varies] + (["seed"] if design.seeds != (None,) else [])
    if len(rows) <= MAX_ROWS_PRINTED:
        print("  ".join(["run", *keys, "status", *shown]))
        for r in rows:
            cells = [str(r["run"]), *(str(r.get(k)) for k in keys), r["status"]]
            cells += [f"{number(r.get(f)):.3f}" if number(r.get(f)) is not None else "-" for f in shown]
            print("  ".join(cells))
    resumed = f" ({res.ran} run now, the others resumed)" if args.resume else ""
    print(f"{len(rows)} runs{resumed}, {len(failed)} failed -> {out}/batch.csv, {out}/batch.json")
    return EXIT_BUG if failed else EXIT_OK


def cmd_bench(args: argparse.Namespace) -> int:
    from bulletrov.bench import run_benchmark

    run_benchmark(steps=args.steps, repeats=args.repeats, long_run=args.long)
    return EXIT_OK


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated()


#: commands that run one scenario in this process, start to end
_ONE_RUN_COMMANDS = ("run", "compare", "graph")


def _choose_kernels(args: argparse.Namespace) -> None:
    """Interpreted kernels for a short run (the same results without loading numba: :mod:`bulletrov._jit`)."""
    if args.command not in _ONE_RUN_COMMANDS or getattr(args, "gui", False):
        return
    from bulletrov.run_size import run_size

    size = run_size(args.scenario, list(args.overrides))
    if size is not None and size.short:
        from bulletrov._jit import use_interpreted

        use_interpreted()


def _check_scenario_file(args: argparse.Namespace) -> None:
    """Refuse the scenario argument by kind and size (:mod:`bulletrov.input_files`) before anything heavy loads."""
    ref = getattr(args, "scenario", None)
    if ref is None:
        return
    from bulletrov.input_files import MAX_YAML_BYTES, check_input
    from bulletrov.resources import scenario_file

    check_input(scenario_file(ref), MAX_YAML_BYTES, "scenario file")


def _prestart_plots(argv: Sequence[str]) -> None:
    """Start the plot helper of a ``bulletrov run`` (matplotlib: 0.35 s to import, on the other core) from
    the raw arguments, before anything else loads; a run that draws nothing ends it."""
    if argv[:1] == ["run"] and not {"--no-plots", "-h", "--help"} & set(argv):
        import numpy  # noqa: F401 - both need it: the helper inherits it (0.05-0.1 s less on its path)

        from bulletrov.recording import plot_process

        plot_process.prestart()


def main(argv: Sequence[str] | None = None) -> int:
    """The command (``argv``: its arguments; None: the process's own, choosing how the kernels run too)."""
    command = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    if command:
        _prestart_plots(argv)
    args = _parser().parse_args(argv)
    if command:
        _choose_kernels(args)
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        _check_scenario_file(args)
        return _command(args.command)(args)
    except ConfigError as e:
        print(f"bulletrov: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as e:
        from bulletrov._jit import compile_was_interrupted

        during = (" while compiling the numerical kernels (those compiled so far are cached for the next run)"
                  if compile_was_interrupted() is not None else "")
        print(f"bulletrov: {'terminated' if isinstance(e, Terminated) else 'interrupted'}{during}", file=sys.stderr)
        return EXIT_SIGTERM if isinstance(e, Terminated) else EXIT_SIGINT
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return EXIT_OK
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if command:
            _leave_compiling()


def _leave_compiling() -> None:
    """After Ctrl-C stopped a compilation the command ends at once, output flushed (the compilation may
    still run on its thread, and the interpreter's end would spend seconds collecting its objects)."""
    from bulletrov._jit import compile_was_interrupted, compiling

    if compile_was_interrupted() is not None or compiling():
        import os

        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(OSError, ValueError):
                stream.flush()
        os._exit(EXIT_SIGTERM if isinstance(compile_was_interrupted(), Terminated) else EXIT_SIGINT)


#: the commands whose code lives in a driver of their own, imported when one is run
_DRIVER_COMMANDS = {"ros": "bulletrov.ros.command:cmd_ros", "control": "bulletrov.ros.control_node:cmd_control",
                    "view": "bulletrov.view.command:cmd_view", "sitl": "bulletrov.sitl.command:cmd_sitl"}


def _command(name: str) -> Callable[[argparse.Namespace], int]:
    """The function of the command ``name`` (a driver's imported now)."""
    if name in _DRIVER_COMMANDS:
        import importlib

        module, func = _DRIVER_COMMANDS[name].split(":")
        return getattr(importlib.import_module(module), func)  # type: ignore[no-any-return]
    return globals()[f"cmd_{name}"]  # type: ignore[no-any-return]


if __name__ == "__main__":
    sys.exit(main())
