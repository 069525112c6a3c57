"""``bulletrov ros``: a scenario, of one vehicle or several, as a ROS 1 node (see :mod:`bulletrov.ros.bridge`
and docs/ros.md)."""

from __future__ import annotations

import argparse
import sys

from bulletrov.errors import BulletrovError


def cmd_ros(args: argparse.Namespace) -> int:
    from bulletrov.cli_common import EXIT_BUG, EXIT_OK, fleet_label, interrupted, notice_compiling, out_dir, \
        report_end, speed_text
    from bulletrov.config import FleetScenario, load_any
    from bulletrov.recording import folder
    from bulletrov.recording.fleet_folder import folder_observers
    from bulletrov.ros.bridge import RosLink, lockstep_vehicles, run_bridge, vehicle_nodes
    from bulletrov.ros.rosenv import import_rospy
    from bulletrov.runs import build

    import_rospy()  # a one-line error before anything else when ROS is missing
    sets = list(args.overrides)
    if args.ns is not None:
        sets.append(f"ros.namespace={args.ns}")
    if args.bag is not None:
        sets.append(f"output.bag={args.bag}")
    scenario = load_any(args.scenario, sets)
    several = isinstance(scenario, FleetScenario)
    out = out_dir(args, scenario)  # type: ignore[arg-type]
    observers, per_vehicle = folder_observers(out, scenario, plots=scenario.config.output.plots and not args.no_plots,
                                              overwrite=args.overwrite)
    from bulletrov.view.command import keep_open, start_live_view

    viewer = start_live_view(args, scenario, per_vehicle)
    link = RosLink()
    notice_compiling()  # from here on: building the run compiles kernels too
    with build(scenario, output_dir=out, observers=observers, vehicle_observers=per_vehicle, keep=False) as run:
        nodes = vehicle_nodes(run, link)
        for name, n in nodes.items():
            run.vehicles[name].attach(n)
        if args.sync:
            lockstep_vehicles(run)  # (bad input before the node starts)
        link.connect("bulletrov" if several else "bulletrov_" + scenario.config.ros.vehicle)
        for n in nodes.values():
            n.subscribe_commands()
        folder.prepare(out, overwrite=args.overwrite)
        try:
            run_bridge(run, nodes, sync=args.sync, realtime=args.realtime, wait=args.wait)
        except KeyboardInterrupt as e:
            if viewer is not None:
                viewer.close()
            return interrupted(e, run, out)
        except BulletrovError:
            if run.end is None:  # (bad input found before the run started)
                if viewer is not None:
                    viewer.close()
                raise
        finally:
            link.shutdown()
        run.close_run()
    for name, n in nodes.items():
        for problem in n.rejected[:3]:
            print(f"bulletrov: a command was ignored: {problem}", file=sys.stderr)
    end = run.end
    code = report_end(end, run.observer_errors, out)
    if code is not None or end is None:
        return EXIT_BUG if code is None else code
    if several:
        what = f"{fleet_label(list(nodes))}, "
        commands = "commands: " + ", ".join(f"{name} {n.commands}" for name, n in nodes.items())
    else:
        what, commands = "", f"{next(iter(nodes.values())).commands} commands"
    print(f"ros: {what}{end.steps} steps, {end.t:g} s simulated in {end.wall_time:.2f} s "
          f"({speed_text(end.real_time_factor)} real time), {commands}, {link.published} "
          f"messages published -> {out}")
    if viewer is not None:
        keep_open(viewer)
    return EXIT_BUG if run.observer_errors else EXIT_OK
