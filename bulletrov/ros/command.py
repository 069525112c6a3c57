"""``bulletrov ros``: a scenario as a ROS 1 node (see :mod:`bulletrov.ros.live` and docs/ros.md)."""

from __future__ import annotations

import argparse
import sys

from typing import TYPE_CHECKING

from bulletrov.errors import BulletrovError

if TYPE_CHECKING:
    from bulletrov.config import FleetScenario


def cmd_ros(args: argparse.Namespace) -> int:
    from bulletrov.cli_common import (EXIT_BAD_INPUT, EXIT_BUG, EXIT_OK, interrupted, notice_compiling, out_dir,
                                      speed_text)
    from bulletrov.config import FleetScenario, load_any
    from bulletrov.recording import folder
    from bulletrov.recording.outputs import RunFolder
    from bulletrov.ros.live import RosNode, run_node
    from bulletrov.ros.rosenv import import_rospy
    from bulletrov.simulation import Simulation

    import_rospy()  # a one-line error before anything else when ROS is missing
    sets = list(args.overrides)
    if args.ns is not None:
        sets.append(f"ros.namespace={args.ns}")
    if args.bag is not None:
        sets.append(f"output.bag={args.bag}")
    scenario = load_any(args.scenario, sets)
    if isinstance(scenario, FleetScenario):
        return _cmd_ros_fleet(args, scenario)
    out = out_dir(args, scenario)
    node = RosNode(scenario.config.ros, n_thrusters=0)
    node.sync = bool(args.sync)
    observers = [RunFolder(out, scenario, plots=scenario.config.output.plots and not args.no_plots,
                           overwrite=args.overwrite), node]
    with Simulation(scenario, output_dir=out, observers=observers, keep=False) as sim:
        node.n_thrusters = sim.model.n_thrusters
        node.connect(name="bulletrov_" + scenario.config.ros.vehicle)
        folder.prepare(out, overwrite=args.overwrite)
        notice_compiling()
        try:
            run_node(sim, node, sync=args.sync, realtime=args.realtime, wait=args.wait)
        except KeyboardInterrupt as e:
            return interrupted(e, sim, out)
        except BulletrovError:
            pass  # the run ended with it; reported below from the result
        finally:
            node.shutdown()
        result = sim.result()
    for problem in node.rejected[:3]:
        print(f"bulletrov: a command was ignored: {problem}", file=sys.stderr)
    if result.error:
        print(f"bulletrov: run stopped: {result.error} (log so far in {out})", file=sys.stderr)
        return EXIT_BAD_INPUT if result.error_is_config else EXIT_BUG
    print(f"ros: {result.steps} steps, {result.simulated_time:g} s simulated in {result.wall_time:.2f} s "
          f"({speed_text(result.real_time_factor)} real time), {node.commands} commands, "
          f"{node.published} messages published -> {out}")
    return EXIT_OK


def _cmd_ros_fleet(args: argparse.Namespace, scenario: "FleetScenario") -> int:
    """``bulletrov ros`` of a scenario of several vehicles: one node, each vehicle under ``NS/NAME``."""
    from bulletrov.cli_common import EXIT_BUG, EXIT_OK, interrupted, notice_compiling, out_dir, \
        fleet_label, report_end, speed_text
    from bulletrov.fleet import Fleet
    from bulletrov.recording import folder
    from bulletrov.recording.fleet_folder import fleet_folders
    from bulletrov.ros.live import RosLink, fleet_nodes, lockstep_vehicles, run_fleet_node

    out = out_dir(args, scenario)  # type: ignore[arg-type]
    top, members = fleet_folders(out, scenario, plots=scenario.config.output.plots and not args.no_plots,
                                 overwrite=args.overwrite)
    per_vehicle: dict[str, list] = {name: [member] for name, member in members.items()}
    link = RosLink()
    with Fleet(scenario, output_dir=out, observers=[top], vehicle_observers=per_vehicle, keep=False) as fleet:
        nodes = fleet_nodes(fleet, link)
        for name, n in nodes.items():
            fleet[name].attach(n)
        if args.sync:
            lockstep_vehicles(fleet)  # (bad input before the node starts)
        link.connect("bulletrov")
        for n in nodes.values():
            n.subscribe_commands()
        folder.prepare(out, overwrite=args.overwrite)
        notice_compiling()
        try:
            run_fleet_node(fleet, nodes, sync=args.sync, realtime=args.realtime, wait=args.wait)
        except KeyboardInterrupt as e:
            return interrupted(e, fleet, out)
        except BulletrovError:
            if fleet.end is None:  # (bad input found before the run started)
                raise
        finally:
            link.shutdown()
        fleet.close_run()
    for name, n in nodes.items():
        for problem in n.rejected[:3]:
            print(f"bulletrov: a command was ignored: {problem}", file=sys.stderr)
    end = fleet.end
    code = report_end(end, fleet.observer_errors, out)
    if code is not None or end is None:
        return EXIT_BUG if code is None else code
    commands = ", ".join(f"{name} {n.commands}" for name, n in nodes.items())
    print(f"ros: {fleet_label(list(nodes))}, {end.steps} steps, {end.t:g} s simulated in {end.wall_time:.2f} s "
          f"({speed_text(end.real_time_factor or None)} real time), commands: {commands}, {link.published} "
          f"messages published -> {out}")
    return EXIT_BUG if fleet.observer_errors else EXIT_OK
