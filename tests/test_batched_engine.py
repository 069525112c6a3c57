"""The batched engine: N vehicles stepped together follow the reference engine bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from bulletrov.config import build_vehicle_model, load_scenario
from bulletrov.engines.batched import BatchedEngine
from bulletrov.engines.reference import ReferenceEngine
from bulletrov.simulation import Simulation
from bulletrov.state import make_state


def _model(vehicle: str):
    sc = load_scenario("dp_current", [("vehicle", vehicle)])
    return build_vehicle_model(sc.vehicle, sc.config.environment)


@pytest.mark.parametrize("vehicle", ["minerva", "bluerov2_heavy_benchmark"])
def test_vehicles_with_own_commands_follow_the_reference_engine_bit_for_bit(vehicle):
    """Three vehicles, each with its own random commands (beyond saturation), a current across them and
    a tilted, moving start: every state of every vehicle equals the reference engine's, every period."""
    model = _model(vehicle)
    current = np.array([0.05, -0.03, 0.01])
    x0 = make_state(np.array([0.0, 0.0, 5.0]), np.radians([5.0, -3.0, 20.0]), np.array([0.1, 0, 0, 0, 0, 0.01]))
    limit = model.thrusters.max_rpm if model.command_name == "rpm" else model.thrusters.command_limit
    cmds = np.random.default_rng(1).uniform(-1.1, 1.1, (30, 3, model.n_thrusters)) * limit
    batched = BatchedEngine(model, 3, 0.01, current)
    batched.reset(x0)
    refs = [ReferenceEngine(model, current, 0.01) for _ in range(3)]
    for e in refs:
        e.reset(x0)
    rows = np.zeros((10, refs[0].layout.size))
    for period in cmds:
        batched.advance(period, None, 10)
        for i, e in enumerate(refs):
            e.advance(period[i], np.zeros(6), 10, rows)
            assert batched.x[i].tobytes() == e.state_ned().tobytes()
            assert batched.applied[i].tobytes() == rows[-1, e.layout.rpm].tobytes()
    moved = float(np.linalg.norm(batched.x[:, 0:3] - x0[0:3], axis=1).min())
    assert moved > 0.05  # the test moved the vehicles


@pytest.mark.parametrize("scenario", ["demo", "bluerov2_benchmark_demo"])
def test_shipped_manoeuvres_match_the_reference_simulation(scenario):
    """The open-loop manoeuvres of the shipped demos (Minerva's turn; the BlueROV2 benchmark's command
    model with thruster dynamics), 4 s: the batched engine ends where ``bulletrov run --engine
    reference`` ends, within 1e-9 m (in fact to the bit)."""
    with Simulation.from_file(scenario, {"simulation.duration": 4}, engine="reference", keep=False) as sim:
        sim.run()
        x_ref = sim.engine.state_ned()
        model, x0, steps = sim.model, sim.x0, sim.steps
        cfg = sim.scenario.config
    command = np.array(cfg.inputs.rpm, dtype=float)
    batched = BatchedEngine(model, 2, float(cfg.simulation.dt), cfg.environment.current_ned)
    batched.reset(x0)
    batched.advance(np.tile(command, (2, 1)), None, steps)
    assert np.abs(batched.x[:, 0:3] - x_ref[0:3]).max() < 1e-9
    assert batched.x[0].tobytes() == x_ref.tobytes()
    assert np.linalg.norm(x_ref[0:3] - x0[0:3]) > 0.1


def test_flat_bottom_holds_a_heavy_vehicle_where_its_spring_carries_the_net_weight():
    """A vehicle 50 N heavy in water settles on the bottom where the penalty spring carries W - B:
    penetration (W - B) / k, at rest."""
    model = _model("minerva")
    from dataclasses import replace

    hydro = model.hydro._replace(buoyancy=model.hydro.weight - 50.0)
    batched = BatchedEngine(replace(model, hydro=hydro), 1, 0.01, bottom_depth=6.0)
    batched.reset(make_state(np.array([0.0, 0.0, 5.0]), np.zeros(3), np.zeros(6)))
    batched.advance(np.zeros((1, model.n_thrusters)), None, 6000)
    k = batched.bottom[0, 2]
    lowest = batched.x[0, 2] + model.hydro.hull_bottom
    assert lowest - 6.0 == pytest.approx(50.0 / k, rel=0.02)
    assert abs(batched.x[0, 9]) < 1e-4


def test_the_parallel_kernel_steps_as_the_serial_one():
    """From PARALLEL_MIN vehicles on the engine runs the prange kernel over the cores: 80 vehicles with
    their own commands and currents end where the one-thread kernel takes them, bit for bit."""
    from bulletrov import batched_physics as bp

    model = _model("minerva")
    rng = np.random.default_rng(5)
    n = max(80, bp.PARALLEL_MIN)
    batched = BatchedEngine(model, n, 0.01)
    assert batched._kernel is bp.advance
    batched.reset(make_state(np.array([0.0, 0.0, 5.0]), np.zeros(3), np.zeros(6)))
    batched.current[:] = rng.uniform(-0.1, 0.1, (n, 3))
    cmd = rng.uniform(-1, 1, (n, model.n_thrusters)) * model.thrusters.max_rpm
    x, motor = batched.x.copy(), batched.motor.copy()
    batched.advance(cmd, None, 50)
    out = np.zeros_like(batched.applied)
    bp.advance_serial(batched.hydro, batched.thr, batched.lag, batched.gain, batched.bottom, batched._sparse, x, motor,
                      cmd, np.zeros((n, 6)), batched.current, batched.rho, 0.01, 50, np.ones(n, np.bool_), out,
                      np.zeros_like(out))
    assert x.tobytes() == batched.x.tobytes()
    assert np.ptp(batched.x[:, 0]) > 0.01


def test_a_chunk_of_mixed_advance_modes_and_inactive_vehicles_steps_each_as_the_reference():
    """Vehicles whose thrusters take their advance speed differently (surge, axial, none: a batch of
    several vehicle files) cannot share a chunk's loops and are stepped one by one; an inactive vehicle
    keeps its state. Each active one still ends where the reference engine takes its own model."""
    from dataclasses import replace

    from bulletrov.thrusters import ADVANCE_AXIAL, ADVANCE_NONE, ADVANCE_SURGE, pack_thrusters

    base = _model("minerva")
    models = [replace(base, thrusters=base.thrusters._replace(advance=a))
              for a in (ADVANCE_SURGE, ADVANCE_AXIAL, ADVANCE_NONE, ADVANCE_SURGE)]
    x0 = make_state(np.array([0.0, 0.0, 5.0]), np.radians([4.0, -2.0, 10.0]), np.array([0.3, 0.05, 0, 0, 0, 0.02]))
    current = np.array([0.1, 0.05, 0.0])
    batched = BatchedEngine(base, 4, 0.01, current)
    for i, m in enumerate(models):
        batched.thr[i] = pack_thrusters(m.thrusters)
    batched.set_dirty()
    batched.reset(x0)
    cmd = np.random.default_rng(3).uniform(-1, 1, (4, base.n_thrusters)) * base.thrusters.max_rpm
    active = np.array([True, True, True, False])
    resting = batched.x[3].copy()
    batched.advance(cmd, None, 200, active)
    assert batched.x[3].tobytes() == resting.tobytes()
    for i in range(3):
        ref = ReferenceEngine(models[i], current, 0.01)
        ref.reset(x0)
        rows = np.zeros((200, ref.layout.size))
        ref.advance(cmd[i], np.zeros(6), 200, rows)
        assert batched.x[i].tobytes() == ref.state_ned().tobytes(), i
    assert not np.array_equal(batched.x[0], batched.x[1])  # the modes made a difference
