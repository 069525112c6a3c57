"""``bulletrov ros``: a scenario as a ROS 1 node (see :mod:`bulletrov.ros.live` and docs/ros.md)."""

from __future__ import annotations

import argparse
import sys

from bulletrov.errors import BulletrovError


def cmd_ros(args: argparse.Namespace) -> int:
    from bulletrov.cli_common import EXIT_BAD_INPUT, EXIT_BUG, EXIT_OK, interrupted, notice_compiling, out_dir
    from bulletrov.config import load_scenario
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
    scenario = load_scenario(args.scenario, sets)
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
          f"({result.real_time_factor:.0f}x real time), {node.commands} commands, "
          f"{node.published} messages published -> {out}")
    return EXIT_OK
