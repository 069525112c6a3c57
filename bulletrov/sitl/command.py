"""``bulletrov sitl SCENARIO``: the scenario as ArduPilot SITL's JSON physics backend (see
:mod:`bulletrov.sitl.bridge`), optionally starting ArduSub SITL itself (``--ardusub PATH``)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov._jit import compile_ahead
from bulletrov.cli_common import EXIT_BAD_INPUT, EXIT_BUG, EXIT_OK, end_line, interrupted, notice_compiling, \
    out_dir, report_end
from bulletrov.errors import ConfigError
from bulletrov.observer import Observer, RunEnd
from bulletrov.sitl import ardusub
from bulletrov.sitl.bridge import Bridge, BridgeStats, NoSitl, open_socket, serve_fleet
from bulletrov.sitl.control import TimeControl
from bulletrov.sitl.servos import ServoMap

if TYPE_CHECKING:
    from bulletrov.config import Scenario
    from bulletrov.config.ardusub import ArduSubConfig
    from bulletrov.observer import VehicleView
    from bulletrov.sensors.base import Sensor

FIRST_PACKET_S = 120.0  #: default wait for SITL's first servo packet (it starts once a MAVLink client connects)
IDLE_S = 5.0  #: default: SITL has stopped after this long without a packet (it re-sends every second)


def add_parser(sub: Any) -> None:
    """The ``sitl`` sub-command's arguments."""
    from bulletrov.cli_args import scenario_arguments

    p = sub.add_parser("sitl", help="run a scenario as ArduPilot SITL's JSON physics backend (ArduSub in the loop)")
    scenario_arguments(p, progress=False)
    p.add_argument("--instance", type=_instance, default=0, metavar="N",
                   help="SITL instance (-I N): ports move by 10 x N (default 0)")
    p.add_argument("--port", type=_port, default=None,
                   help="UDP port SITL sends its servo packets to (default 9002 + 10 x instance)")
    p.add_argument("--ardusub", type=Path, default=None, metavar="PATH",
                   help="start this ArduSub SITL binary (and stop it at the end); without it, print its command line")
    p.add_argument("--speedup", type=_positive, default=1.0, help="SITL's --speedup with --ardusub (default 1)")
    p.add_argument("--params", type=Path, action="append", default=[], metavar="FILE",
                   help="another ArduSub parameter file, after the vehicle's (repeatable; LOG_BACKEND_TYPE 0 for "
                        "repeatable scripts: docs/ardusub.md)")
    p.add_argument("--mavlink", default=None, metavar="udp:HOST:PORT",
                   help="with --ardusub, an extra MAVLink stream (QGroundControl: udp:127.0.0.1:14550)")
    p.add_argument("--timeout", type=_positive, default=FIRST_PACKET_S,
                   help=f"seconds to wait for SITL's first packet (default {FIRST_PACKET_S:g}); then exit 2")
    p.add_argument("--idle", type=_positive, default=IDLE_S,
                   help=f"SITL has stopped after this many seconds without a packet (default {IDLE_S:g})")
    p.add_argument("--control", type=_port, default=None, metavar="PORT",
                   help="hold simulated time for a script on UDP 127.0.0.1:PORT: it sends 'until T', the bridge "
                        "answers 'held T FRAMES' there (repeatable MAVLink scripts: docs/ardusub.md)")


def _instance(text: str) -> int:
    from bulletrov.cli_args import nonnegative_int

    n = nonnegative_int(text)
    if n > 5000:
        raise argparse.ArgumentTypeError(f"instance {n} moves the ports beyond 65535")
    return n


def _port(text: str) -> int:
    from bulletrov.cli_args import positive_int

    n = positive_int(text)
    if n > 65535:
        raise argparse.ArgumentTypeError(f"not a port: {n}")
    return n


def _positive(text: str) -> float:
    from bulletrov.cli_args import finite_time

    x = finite_time(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return x


class SitlRecord(Observer):
    """Adds the bridge's figures (:class:`~bulletrov.sitl.bridge.BridgeStats`) to the run folder's
    ``summary.json`` as ``sitl`` (attached after the run folder, which writes it first)."""

    def __init__(self, out: Path, stats: BridgeStats, extra: dict[str, Any]) -> None:
        self.out = out
        self.stats = stats
        self.extra = extra

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        path = self.out / "summary.json"
        if not path.is_file():
            return
        summary = json.loads(path.read_text())
        summary["sitl"] = {**self.stats.as_dict(), **self.extra}
        path.write_text(json.dumps(summary, indent=2) + "\n")


def servo_map(cfg: "ArduSubConfig", n_thrusters: int) -> ServoMap:
    """The vehicle file's ``ardusub`` section as a :class:`ServoMap`."""
    return ServoMap(servo=np.array([s.servo - 1 for s in cfg.servos], dtype=int),
                    thruster=np.array([s.thruster - 1 for s in cfg.servos], dtype=int),
                    sign=np.array([float(s.sign) for s in cfg.servos]),
                    pwm_us=np.array(cfg.pwm_to_command.pwm_us, dtype=float),
                    command=np.array(cfg.pwm_to_command.command, dtype=float), n_thrusters=n_thrusters)


def _imu_index(scenario: "Scenario") -> int:
    """The scenario's IMU (the first), which must measure at every physics step."""
    dt = float(scenario.config.simulation.dt)
    for i, s in enumerate(scenario.sensors):
        if s.type == "imu":
            if abs(float(s.rate) * dt - 1.0) > 1e-6:
                raise ConfigError(f"SITL reads the IMU at every physics step: give rate {1.0 / dt:g} (1 / "
                                  f"simulation.dt), got {float(s.rate):g}", scenario.label, f"sensors.{i}.rate")
            return i
    raise ConfigError("bulletrov sitl needs an imu sensor (SITL's accelerometers and gyros), at rate 1 / "
                      "simulation.dt", scenario.label, "sensors")


def _rangefinders(sensors: "list[Sensor]") -> list[tuple["Sensor", str]]:
    """rng_1: the first altimeter's altitude; rng_2: the first DVL's."""
    out = []
    for kind in ("altimeter", "dvl"):
        found = next((s for s in sensors if s.type_name == kind), None)
        if found is not None:
            out.append((found, "altitude"))
    return out


def cmd_sitl(args: argparse.Namespace) -> int:
    from bulletrov.config import FleetScenario, load_any
    from bulletrov.recording import folder
    from bulletrov.recording.fleet_folder import folder_observers
    from bulletrov.runs import build

    scenario = load_any(args.scenario, list(args.overrides))
    several = isinstance(scenario, FleetScenario)
    members = list(scenario.members) if several else [(scenario.vehicle.name, scenario)]  # type: ignore[union-attr]
    if several and args.port is not None:
        raise ConfigError("one port per vehicle: give --instance N (vehicle i on instance N + i)", "command line",
                          "--port")
    imus = []
    for i, (name, member) in enumerate(members):
        key = f"vehicles.{i}." if several else ""
        if member.vehicle.ardusub is None:
            raise ConfigError(f"vehicle {member.vehicle.name} has no ardusub section (how SITL's servos drive its "
                              "thrusters: docs/ardusub.md)", scenario.label, f"{key}vehicle")
        try:
            imus.append(_imu_index(member))
        except ConfigError as e:
            raise ConfigError(e.message, scenario.label, f"{key}{e.key}") from None
    if args.ardusub is not None and not (args.ardusub.is_file() and os.access(args.ardusub, os.X_OK)):
        raise ConfigError(f"not an executable file: {args.ardusub}", "command line", "--ardusub")
    for extra in args.params:
        if not extra.is_file():
            raise ConfigError(f"no such parameter file: {extra}", "command line", "--params")
    if args.mavlink is not None and args.ardusub is None:
        raise ConfigError("needs --ardusub (without it, give ArduSub its own --serial1)", "command line", "--mavlink")
    mavlink_udp = None
    if args.mavlink is not None:
        if not args.mavlink.startswith("udp:") or args.mavlink.count(":") != 2:
            raise ConfigError(f"expected udp:HOST:PORT, got {args.mavlink}", "command line", "--mavlink")
        mavlink_udp = args.mavlink[len("udp:"):]
    instances = [args.instance + i for i in range(len(members))]
    ports = [args.port if args.port is not None else ardusub.json_port(n) for n in instances]
    socks = []
    where = "--port" if args.port is not None else "--instance"
    try:
        for port in ports:
            socks.append(open_socket(port))
        if args.control is not None:
            where, port = "--control", args.control
            socks.append(open_socket(port))
    except OSError as e:
        for s in socks:
            s.close()
        raise ConfigError(f"cannot listen on UDP 127.0.0.1:{port}: {e.strerror}", "command line", where) from None
    control = TimeControl(socks[-1]) if args.control is not None else None
    binary = args.ardusub if args.ardusub is not None else Path("ardusub")
    plans = []
    for i, (name, member) in enumerate(members):
        sub = member.vehicle.ardusub
        assert sub is not None
        params = ([Path(sub.params)] if sub.params is not None else []) + [e.resolve() for e in args.params]
        yaw_deg = float(member.config.initial.euler_deg[2])
        udp = mavlink_udp
        if udp is not None and i:  # each vehicle's stream on the next port (QGroundControl listens on several)
            host, _, p = udp.rpartition(":")
            udp = f"{host}:{int(p) + i}"
        plans.append(ardusub.plan_for(binary, instances[i], params, yaw_deg, args.speedup, udp))
    out = out_dir(args, scenario)  # type: ignore[arg-type]
    stats = [BridgeStats() for _ in members]
    plots = scenario.config.output.plots and not args.no_plots
    observers, per_vehicle = folder_observers(out, scenario, plots=plots, overwrite=args.overwrite)
    for i, (name, _) in enumerate(members):
        where = out / name if several else out
        per_vehicle[name].append(SitlRecord(where, stats[i], {
            "port": ports[i], "instance": instances[i], "mavlink_tcp": ardusub.mavlink_port(instances[i]),
            "ardusub": plans[i].text() if args.ardusub else None}))
    notice_compiling()
    processes: list[ardusub.ArduSubProcess] = []
    bridges: list[Bridge] = []
    try:
        with build(scenario, output_dir=out, observers=observers, vehicle_observers=per_vehicle, keep=False) as run:
            folder.prepare(out, overwrite=args.overwrite)
            for i, (name, member) in enumerate(members):
                v = run.vehicles[name]
                b = Bridge(run, socks[i], servo_map(member.vehicle.ardusub, v.model.n_thrusters),  # type: ignore[arg-type]
                           v.sensors[imus[i]], _rangefinders(v.sensors), vehicle=v, control=control)
                b.stats = stats[i]
                bridges.append(b)
            # the kernels compiled (or loaded) before ArduSub starts: its first reply late by a compile (tens of
            # seconds where the cache is cold) leaves ArduSub SITL stuck in its start-up
            try:
                compile_ahead([w for v in run.vehicles.values() for w in v.warm_ups()])
            except KeyboardInterrupt as e:
                run.interrupt()
                return interrupted(e, run, out)
            for i, plan in enumerate(plans):
                label = f" for {members[i][0]}" if several else ""
                if args.ardusub is not None:
                    log = (out / members[i][0] if several else out) / "ardusub.log"
                    processes.append(ardusub.ArduSubProcess(plan, log=log))
                    print(f"bulletrov: ArduSub SITL{label} started (PID {processes[-1].pid}); MAVLink on "
                          f"tcp:127.0.0.1:{ardusub.mavlink_port(plan.instance)}"
                          f"{', udp:' + plan.mavlink_udp if plan.mavlink_udp else ''}; physics on "
                          f"udp:127.0.0.1:{ports[i]}", flush=True)
                else:
                    print(f"bulletrov: waiting for ArduSub SITL{label} on udp:127.0.0.1:{ports[i]}; start it with\n"
                          f"  {_user_command(plan, ports[i], plan.instance)}", flush=True)
            if control is not None:
                print(f"bulletrov: simulated time held at the first frame for a script: send 'until T' to "
                      f"udp:127.0.0.1:{args.control}", flush=True)
            try:
                how = (serve_fleet(run, bridges, args.timeout, args.idle) if several
                       else bridges[0].serve(args.timeout, args.idle))
            except NoSitl as e:
                folder.abandon(out)
                print(f"bulletrov: {e}: nothing written (is ArduSub SITL running with --model JSON"
                      f"{' -I ' + str(args.instance) if args.instance else ''}?)", file=sys.stderr)
                return EXIT_BAD_INPUT
            except KeyboardInterrupt as e:
                run.interrupt()
                return interrupted(e, run, out)
            if run.end is None:
                run.close_run("ended" if how == "ended" else "ok")
    finally:
        for s in socks:
            s.close()
        for b in bridges:
            b.close()
        for p in processes:
            p.stop()
    end = run.end
    code = report_end(end, run.observer_errors, out)
    if code is not None or end is None:
        return EXIT_BUG if code is None else code
    what = f"ArduSub SITL, {stats[0].frames} frames ({stats[0].ended})"
    if several:
        what = f"{len(members)} vehicles with ArduSub SITL each, {stats[0].frames} frames ({stats[0].ended})"
    print(end_line(run.engine_name, end, out, what))
    return EXIT_BUG if run.observer_errors else EXIT_OK


def _user_command(plan: ardusub.LaunchPlan, port: int, instance: int) -> str:
    """The ArduSub command line a user runs (``sub.parm`` from their ArduPilot tree)."""
    text = plan.text()
    if not any(p.name == ardusub.SUB_PARM for p in plan.defaults):
        text = text.replace("--defaults ", f"--defaults ARDUPILOT/Tools/autotest/default_params/{ardusub.SUB_PARM},", 1)
    if port != ardusub.json_port(instance):
        text += f" --sim-port-out {port}"
    return text
