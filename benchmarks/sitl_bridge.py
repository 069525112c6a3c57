"""Wall time the ArduSub SITL bridge costs per SITL frame, apart from the simulation's step (issue 21:
"the bridge costs under 50 us of wall time per SITL frame, so SITL's own speed bounds the run").

A stand-in for SITL in this process sends servo packets over loopback UDP to the bridge's socket and
reads each reply (each repeat on a new simulation from the scenario's start: the vehicle dives from the
surface, in free water, the same seconds for every repeat and either bridge); the bridge receives, parses, maps the PWM to thruster commands, steps the simulation
one frame, builds the JSON reply and sends it. Timed per frame, on the bridge's side only: from just
before its ``recvfrom`` (the packet already waiting) to the return of its ``sendto``, minus the time in
``Simulation.step``. The stand-in's own send and receive are SITL's side and left out. Servo values
change every frame (the bridge's cache of unchanged PWM does not help), as in flight. The bridge's
socket is set up as ``Bridge.serve`` sets it (its receive timeout, the default ``--idle``; for REF as
REF's ``serve`` did).

Prints the median over repeats of: the bridge per frame [us] and its parts (receive, accept: check and
unpack the packet, map: PWM to commands into the inputs, reply: the state, IMU and rangefinders read
and written as SITL's JSON, send), the step per frame [us], the bridge / step ratio (the figure to quote on
a loaded machine), and the bridge's CPU time per frame (thread time, which leaves out what other
processes take from it), for bluerov2_ardusub (1 ms steps, IMU at every step, no camera); and the
least of the repeats (on a loaded machine, the repeat others disturbed least).

With ``--against REF`` (a git revision of this repository, e.g. ``4f6627b``, the bridge before it was
made faster) the bridge of REF runs too, repeat by repeat with this one (each on a new simulation), and
the ratios of this one to it are printed (what holds on a machine others load).

    python benchmarks/sitl_bridge.py [--frames 5000] [--repeats 5] [--against REF]
"""

from __future__ import annotations

import argparse
import importlib.util
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bulletrov.config import load_scenario
from bulletrov.simulation import Simulation
from bulletrov.sitl.bridge import MAX_DATAGRAM, Bridge, open_socket, set_receive_timeout
from bulletrov.sitl.command import _rangefinders, servo_map
from bulletrov.sitl.protocol import servo_packet

SENSORS = "sensors=[{type: imu, rate: 1000}, {type: depth, rate: 10}, {type: altimeter, rate: 10}, {type: dvl, rate: 5}]"
PARTS = ("receive", "accept", "map", "reply", "send")
IDLE_S = 5.0  #: the socket's receive timeout, set as ``Bridge.serve`` sets it (the default ``--idle``)


def one_repeat(bridge: Bridge, sim: Simulation, frames: int, first: int) -> dict[str, float]:
    """Per frame [us] over ``frames`` frames: ``bridge`` (as :meth:`Bridge.handle` runs, plus its
    receive), ``step``, ``cpu`` (the bridge's thread time), and each of :data:`PARTS` (a second pass
    through the same frames, part by part)."""
    sitl = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    addr = bridge.sock.getsockname()
    packets = [servo_packet(1000, first + i, [1500 + (i % 200)] * 8 + [1500] * 8) for i in range(frames)]
    step0 = bridge.stats.step_s
    spent = cpu = 0.0
    step_cpu = _StepCpu(sim)
    for raw in packets:
        sitl.sendto(raw, addr)
        t0, c0 = time.perf_counter(), time.thread_time()
        data, where = bridge.sock.recvfrom(MAX_DATAGRAM)
        bridge.handle(data, where)
        spent += time.perf_counter() - t0
        cpu += time.thread_time() - c0
        sitl.recv(4096)
    step_cpu.remove()
    step = bridge.stats.step_s - step0
    out = {"bridge": (spent - step) / frames * 1e6, "step": step / frames * 1e6,
           "cpu": (cpu - step_cpu.total) / frames * 1e6}
    # the parts: the same work as handle() with a clock between them
    parts = dict.fromkeys(PARTS, 0.0)
    clock = time.perf_counter
    replies = getattr(bridge, "replies", None)  # (REF's bridges answered on the receiving socket)
    send = replies.send if replies is not None else bridge.sock.sendto
    for i, raw in enumerate(packets):
        sitl.sendto(servo_packet(1000, first + frames + i, [1500 + (i % 200)] * 8 + [1500] * 8), addr)
        t0 = clock()
        data, where = bridge.sock.recvfrom(MAX_DATAGRAM)
        t1 = clock()
        fields = bridge.accept(data, where)
        t2 = clock()
        n = bridge.apply(fields)  # type: ignore[arg-type]
        t3 = clock()
        sim.step(n)
        t4 = clock()
        reply = bridge.reply()
        t5 = clock()
        send(reply, where)
        t6 = clock()
        for k, dt in zip(PARTS, (t1 - t0, t2 - t1, t3 - t2, t5 - t4, t6 - t5)):
            parts[k] += dt
        sitl.recv(4096)
    sitl.close()
    out.update({k: v / frames * 1e6 for k, v in parts.items()})
    return out


class _StepCpu:
    """CPU time of this thread inside ``sim.step`` (wrapped for the measurement)."""

    def __init__(self, sim: Simulation) -> None:
        self.sim, self.total = sim, 0.0
        self._step = sim.step

        def timed(n: int = 1) -> None:
            c = time.thread_time()
            self._step(n)
            self.total += time.thread_time() - c

        sim.step = timed  # type: ignore[method-assign]

    def remove(self) -> None:
        del self.sim.step


def ref_modules(ref: str) -> dict[str, Any]:
    """The bridge, protocol and servo modules of git revision ``ref``, loaded from git."""
    root = Path(__file__).resolve().parents[1]
    folder = Path(tempfile.mkdtemp(prefix="bulletrov-sitl-ref-"))
    modules = {}
    for name in ("protocol", "servos", "bridge"):
        text = subprocess.run(["git", "-C", str(root), "show", f"{ref}:bulletrov/sitl/{name}.py"], check=True,
                              capture_output=True, text=True).stdout
        for dep in ("protocol", "servos"):
            text = text.replace(f"from bulletrov.sitl.{dep} import", f"from ref_sitl_{dep} import")
        path = folder / f"ref_sitl_{name}.py"
        path.write_text(text)
        spec = importlib.util.spec_from_file_location(f"ref_sitl_{name}", path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        modules[name] = module
    return modules


def build(scenario: Any, ref: dict[str, Any] | None = None) -> tuple[Simulation, Any]:
    """A new simulation of ``scenario`` and its bridge (this one's, or the one of ``ref``'s modules), the
    socket set up as its ``serve()`` sets it."""
    sim = Simulation(scenario, keep=False)
    sock = open_socket(0)
    m = servo_map(scenario.vehicle.ardusub, sim.model.n_thrusters)
    imu, ranges = sim.sensors[0], _rangefinders(sim.sensors)
    if ref is None:
        set_receive_timeout(sock, IDLE_S)
        return sim, Bridge(sim, sock, m, imu, ranges)
    ref_map = ref["servos"].ServoMap(m.servo, m.thruster, m.sign, m.pwm_us, m.command, m.n_thrusters)
    if hasattr(ref["bridge"], "set_receive_timeout"):
        ref["bridge"].set_receive_timeout(sock, IDLE_S)
    else:  # (as its serve() had it: CPython's socket timeout)
        sock.settimeout(IDLE_S)
    return sim, ref["bridge"].Bridge(sim, sock, ref_map, imu, ranges)


def measure(scenario: Any, frames: int, first: int, ref: dict[str, Any] | None = None) -> dict[str, float]:
    """:func:`one_repeat` on a new simulation and bridge, after a warm-up of 500 frames."""
    sim, bridge = build(scenario, ref)
    try:
        one_repeat(bridge, sim, 500, first)  # warm up: caches filled
        return one_repeat(bridge, sim, frames, first + 500)
    finally:
        bridge.sock.close()
        if hasattr(bridge, "close"):
            bridge.close()
        sim.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--against", default=None, metavar="REF", help="also run the bridge of this git revision")
    args = ap.parse_args()
    scenario = load_scenario("bluerov2_ardusub", [SENSORS])
    ref = ref_modules(args.against) if args.against else None
    measure(scenario, 500, 1)  # kernels compiled or loaded
    results, ref_results = [], []
    for r in range(args.repeats):
        if ref is not None:
            ref_results.append(measure(scenario, args.frames, 1_000_000 * (r + 1), ref))
        results.append(measure(scenario, args.frames, 1_000_000 * (r + 1)))
    med = {k: statistics.median(r[k] for r in results) for k in results[0]}
    print(f"bluerov2_ardusub, {args.frames} frames x {args.repeats} repeats (median):")
    print(f"  bridge per SITL frame (receive, parse, PWM map, reply, send): {med['bridge']:.1f} us")
    print("    parts: " + ", ".join(f"{k} {med[k]:.1f}" for k in PARTS) + " us")
    print(f"  simulation step per frame (1 ms, IMU every step):             {med['step']:.1f} us")
    print(f"  bridge / step: {med['bridge'] / med['step']:.2f}")
    print(f"  bridge CPU time per frame (this thread; leaves out what other processes take): {med['cpu']:.1f} us")
    least = {k: min(r[k] for r in results) for k in ("bridge", "cpu")}
    print(f"  least over the repeats (the repeat others disturbed least): bridge {least['bridge']:.1f} us, "
          f"CPU {least['cpu']:.1f} us")
    if ref_results:
        old = {k: statistics.median(r[k] for r in ref_results) for k in ref_results[0]}
        print(f"  against {args.against}, repeat by repeat, each on a simulation of its own (this / that):")
        print("    " + ", ".join(f"{k} {med[k] / old[k]:.2f}" for k in ("bridge", "cpu", *PARTS)))
        its = {k: min(r[k] for r in ref_results) for k in ("bridge", "cpu")}
        print(f"    its bridge / step: {old['bridge'] / old['step']:.2f} (its bridge {old['bridge']:.1f} us; least over "
              f"the repeats {its['bridge']:.1f} us, CPU {its['cpu']:.1f} us)")


if __name__ == "__main__":
    main()
