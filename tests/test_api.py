"""The step API: stepping equals running, reset, open-loop commands, queued ports, user observers."""

import json
import math

import numpy as np
import pytest
import yaml

from bulletrov import Simulation
from bulletrov.cli import main
from bulletrov.observer import Observer
from bulletrov.result import RunResult
from conftest import stderr_lines

SEABED = {"world": "flat_seabed", "initial": {"position_ned": [0, 0, 18.5]},
          "simulation": {"duration": 8}, "inputs": {"wrench_body": [0, 0, 300, 0, 0, 5]},
          "sensors": [{"type": "dvl", "rate": 5}, {"type": "depth", "rate": 10},
                      {"type": "imu", "rate": 50}]}


def folder_files(path):
    """{relative name: bytes} of a run folder, with the wall-clock figures of summary.json removed
    (they differ from run to run) and without pictures."""
    out = {}
    for f in sorted(path.rglob("*")):
        if f.is_file() and f.suffix != ".png":
            data = f.read_bytes()
            if f.name == "summary.json":
                s = json.loads(data)
                for k in ("wall_time", "real_time_factor", "steps_per_second", "scenario", "compile_time"):
                    s.pop(k, None)
                data = json.dumps(s, sort_keys=True).encode()
            out[str(f.relative_to(path))] = data
    return out


def write_scenario(tmp_path, data):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(data))
    return str(p)


@pytest.mark.parametrize("case", ["demo", "controlled with sensors", "seabed with contacts"])
def test_stepping_gives_the_bytes_of_bulletrov_run(tmp_path, case):
    if case == "demo":
        name, sets = "demo", {"simulation.duration": 20}
    elif case == "controlled with sensors":
        name, sets = "lawnmower_ekf", {"simulation.duration": 12}
    else:
        name, sets = write_scenario(tmp_path, SEABED), {}
    cli_sets = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    assert main(["run", name, "--out", str(tmp_path / "cli"), "--no-progress", "--no-plots", *cli_sets]) == 0
    with Simulation.from_file(name, overrides=sets, out=tmp_path / "api", plots=False) as sim:
        sizes = [1, 7, 250, 3, 1000]  # uneven blocks across sensor and control ticks
        i = 0
        while sim.k < sim.steps:
            sim.step(min(sizes[i % len(sizes)], sim.steps - sim.k))
            i += 1
    cli, api = folder_files(tmp_path / "cli"), folder_files(tmp_path / "api")
    assert cli.keys() == api.keys()
    for f in cli:
        assert cli[f] == api[f], f
    if case == "seabed with contacts":
        assert len(cli["contacts.csv"].splitlines()) > 10 and "sensors/imu.csv" in cli


def test_reset_repeats_and_a_new_seed_changes_the_noise():
    sc = {"simulation.duration": 10, "sensors": [{"type": "depth", "rate": 10}, {"type": "imu", "rate": 50}]}
    sim = Simulation.from_file("demo", overrides=sc)
    sim.step(500)
    a = sim.result()
    assert a.steps == 500 and math.isclose(a.times[-1], 5.0)
    sim.reset()
    assert sim.t == 0 and np.allclose(sim.state.p_ned, [0, 0, 5])
    sim.step(500)
    b = sim.result()
    assert np.array_equal(a.data, b.data)
    assert np.array_equal(a.sensor_rows["imu"], b.sensor_rows["imu"])
    sim.reset(seed=7)
    sim.step(500)
    c = sim.result()
    assert np.array_equal(a.data, c.data)  # the truth does not depend on the seed...
    assert not np.array_equal(a.sensor_rows["imu"][:, 1:4], c.sensor_rows["imu"][:, 1:4])  # ... the noise does
    assert np.array_equal(a.sensor_rows["imu"][:, -6:], c.sensor_rows["imu"][:, -6:])  # the true columns
    sim.close()


def test_set_rpm_at_60_s_equals_a_scheduled_input(tmp_path):
    scheduled = {"inputs.schedule": [{"t": 60, "rpm": [0, 0, 0, 1000, 1000]}], "simulation.duration": 100}
    with Simulation.from_file("demo", overrides=scheduled, out=tmp_path / "a", plots=False) as sim:
        sim.run()
    with Simulation.from_file("demo", overrides={"simulation.duration": 100}, out=tmp_path / "b", plots=False) as sim:
        sim.step(6000)
        assert math.isclose(sim.t, 60.0)
        sim.set_rpm([0, 0, 0, 1000, 1000])
        sim.step(4000)
    a, b = (tmp_path / "a" / "timeseries.csv").read_bytes(), (tmp_path / "b" / "timeseries.csv").read_bytes()
    assert a == b
    # and the command changed something: yaw rate differs from the constant-RPM run
    with Simulation.from_file("demo", overrides={"simulation.duration": 100}) as sim:
        c = sim.run()
    assert not np.allclose(c.data[-1, 0:3], np.loadtxt(tmp_path / "a" / "timeseries.csv", delimiter=",",
                                                      skiprows=1)[-1, 1:4])


def test_set_wrench_and_state():
    """A 200 N surge force from rest: after 1 s the surge speed is F / (m + X_udot) to first order."""
    with Simulation.from_file("demo", overrides={"inputs.rpm": [0, 0, 0, 0, 0]}, engine="reference") as sim:
        sim.set_wrench([200, 0, 0, 0, 0, 0])
        sim.step(10)  # 0.1 s
        u = sim.state.nu[0]
        m = sim.model.hydro.m_inv  # (M_RB + M_A)^-1
        assert math.isclose(u, 0.1 * 200 * m[0, 0], rel_tol=0.05)
        with pytest.raises(ValueError):
            sim.set_wrench([1, 2, 3])


PLUGINS = """
from bulletrov.control import Module


class Counter(Module):
    inputs = {"imu": "sensors/imu", "nav": "nav/truth"}
    outputs = {"n": "count/imu"}
    queued = frozenset({"imu"})

    def __init__(self, name, params, context):
        super().__init__(name, params, context)
        self.got = []

    def step(self, t, inputs):
        self.got.append((t, [(m.t, m.stamp) for m in inputs["imu"]], inputs["nav"].t))
        return {"n": len(inputs["imu"])}


class Echo(Module):
    inputs = {"cmd": "ext/cmd"}
    outputs = {"rpm": "rpm/ext"}

    def step(self, t, inputs):
        return {"rpm": inputs["cmd"]} if inputs["cmd"] is not None else {}
"""


def test_a_queued_port_receives_every_sample_with_its_time(tmp_path):
    (tmp_path / "mods.py").write_text(PLUGINS)
    path = write_scenario(tmp_path, {"simulation": {"duration": 3},
                                     "sensors": [{"type": "imu", "rate": 100, "latency": 0.03}],
                                     "control": {"modules": [{"type": "mods.py:Counter", "rate": 10}]}})
    with Simulation.from_file(path) as sim:
        sim.run()
        got = sim.control.slots[0].module.got
    assert len(got) == 30
    assert [len(m) for _, m, _ in got[:2]] == [0, 8]  # the first sample arrives 30 ms late
    for t, msgs, _ in got[2:]:
        assert len(msgs) == 10  # 100 Hz into a 10 Hz module: all ten since the previous tick
        published = [m[0] for m in msgs]
        stamps = [m[1] for m in msgs]
        assert published == sorted(published) and published[-1] == pytest.approx(t)
        assert all(p - s == pytest.approx(0.03) for p, s in zip(published, stamps))  # taken 30 ms earlier
        assert len(set(stamps)) == 10
    # the latest-value port still sees one message
    assert all(nav_t == pytest.approx(t) for t, _, nav_t in got)


def test_a_queued_port_named_in_the_scenario(tmp_path):
    (tmp_path / "mods.py").write_text(PLUGINS)
    base = {"simulation": {"duration": 1}, "sensors": [{"type": "depth", "rate": 50}],
            "control": {"modules": [{"type": "mods.py:Counter", "rate": 10, "inputs": {"imu": "sensors/depth"}}]}}
    with Simulation.from_file(write_scenario(tmp_path, base)) as sim:
        sim.run()
        assert [len(m) for _, m, _ in sim.control.slots[0].module.got][1:] == [5] * 9
    base["control"]["modules"][0]["queued"] = ["nope"]
    assert main(["run", write_scenario(tmp_path, base), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def test_the_ekf_uses_every_imu_sample():
    with Simulation.from_file("lawnmower_ekf", overrides={"simulation.duration": 10}) as sim:
        sim.run()
        ekf = next(s.module for s in sim.control.slots if s.module.type_name == "ekf")
        used = dict(zip(ekf.settings.sensors, ekf.samples_used.values()))
    # every sample delivered up to the last tick at 9.9 s: 50 Hz from 0 to 9.9 s, 5 Hz, 1 Hz
    assert used["sensors/imu"] == 496 and used["sensors/dvl"] == 50 and used["sensors/usbl"] == 10


def test_publish_drives_a_module_from_outside(tmp_path):
    (tmp_path / "mods.py").write_text(PLUGINS)
    path = write_scenario(tmp_path, {"simulation": {"duration": 5},
                                     "control": {"thrusters": "rpm/ext", "modules": [
                                         {"type": "mods.py:Echo", "rate": 10}]}})
    from bulletrov.errors import ConfigError

    with pytest.raises(ConfigError, match="ext/cmd"):
        Simulation.from_file(path)  # nothing publishes ext/cmd: a configuration error ...
    path = write_scenario(tmp_path, {"simulation": {"duration": 5},
                                     "control": {"thrusters": "rpm/ext", "external": ["ext/cmd"], "modules": [
                                         {"type": "mods.py:Echo", "rate": 10}]}})  # ... unless fed from outside
    with Simulation.from_file(path) as sim:
        sim.step(100)
        assert abs(sim.state.nu[0]) < 1e-6  # no command yet: no surge
        sim.publish("ext/cmd", [0, 0, 0, 1000, 1000])
        sim.step(300)
        assert sim.state.nu[0] > 0.1  # the module passed it to the thrusters


class Spy(Observer):
    def __init__(self):
        self.starts, self.rows, self.steps, self.ticks, self.ends = 0, 0, [], 0, []

    def on_start(self, sim):
        self.starts += 1

    def on_rows(self, sim, rows):
        self.rows += len(rows)
        self.steps.extend(rows.steps.tolist())

    def on_tick(self, sim, t):
        self.ticks += 1

    def on_end(self, sim, end):
        self.ends.append(end)


def test_a_user_observer_hears_every_step_and_the_end():
    spy = Spy()
    with Simulation.from_file("dp_current", overrides={"simulation.duration": 3}, observers=[spy]) as sim:
        r = sim.run()
    assert isinstance(r, RunResult) and r.error is None
    assert spy.starts == 1 and spy.rows == 301 and spy.steps == list(range(301))  # every step and the last sample
    assert spy.ticks == 30 and len(spy.ends) == 1 and spy.ends[0].status == "ok" and spy.ends[0].steps == 300


def test_a_finished_run_cannot_step_until_reset():
    from bulletrov.simulation import RunEnded

    with Simulation.from_file("demo", overrides={"simulation.duration": 1}) as sim:
        sim.run()
        with pytest.raises(RunEnded):
            sim.step()
        sim.reset()
        sim.step(3)
        assert sim.k == 3


def test_closing_after_reset_keeps_the_finished_run(tmp_path):
    with Simulation.from_file("demo", overrides={"simulation.duration": 2}, out=tmp_path / "o", plots=False) as sim:
        sim.run()
        rows = (tmp_path / "o" / "timeseries.csv").read_bytes().count(b"\n")
        sim.reset()  # nothing stepped after this: closing must not start (and empty) a new run
    assert rows == 202 and (tmp_path / "o" / "timeseries.csv").read_bytes().count(b"\n") == rows
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["steps"] == 200


def test_stepping_to_the_end_then_reset_ends_the_run_as_a_run_does(tmp_path):
    with Simulation.from_file("demo", overrides={"simulation.duration": 1}, out=tmp_path / "o", plots=False) as sim:
        sim.step(100)
        sim.reset()  # the run is done: it ends as `bulletrov run` ends it (the last row, status ok)
        summary = json.loads((tmp_path / "o" / "summary.json").read_text())
        assert summary["status"] == "ok" and summary["rows"] == 101 and summary["seed"] == 0


def test_commands_every_step_cost_constant_memory():
    with Simulation.from_file("demo", overrides={"simulation.duration": 100}, engine="reference") as sim:
        for i in range(3000):
            sim.set_rpm([0, 0, 0, 700 + i % 5, 1000])
            sim.step()
        assert len(sim.inputs.segments) == 1  # the passed segments are forgotten
        assert sim.inputs.at_step(sim.k)[0][3] == 700 + 2999 % 5


def test_a_rewired_queued_port_leaves_its_old_topic(tmp_path):
    (tmp_path / "mods.py").write_text(PLUGINS)
    path = write_scenario(tmp_path, {"simulation": {"duration": 1},
                                     "sensors": [{"type": "imu", "rate": 100}, {"type": "depth", "rate": 50}],
                                     "control": {"modules": [{"type": "mods.py:Counter", "rate": 10}],
                                                 "switches": [{"t": 0.5, "module": "Counter", "input": "imu",
                                                               "topic": "sensors/depth"}]}})
    with Simulation.from_file(path) as sim:
        sim.run()
        got = [len(m) for _, m, _ in sim.control.slots[0].module.got]
        subscribers = {t: len(s) for t, s in sim.bus._subscribers.items()}
    assert got[2:5] == [10, 10, 10] and got[6:] == [5, 5, 5, 5]  # IMU at 100 Hz, then depth at 50 Hz
    assert subscribers.get("sensors/imu", 0) == 0 and subscribers["sensors/depth"] == 1


def test_a_queued_port_must_be_an_input():
    from bulletrov.control import Module

    with pytest.raises(TypeError, match="queued"):
        class Bad(Module):  # noqa: F841
            inputs = {"imu": "sensors/imu"}
            queued = frozenset({"imu_typo"})


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_a_diverging_run_stops_at_its_first_unphysical_step(tmp_path, engine, capsys):
    """A 2 MN surge force drives Minerva past 50 m/s (its terminal speed: 83 m/s) within a few hundredths of a second: the run stops at
    the first sample beyond it (found here by stepping the engine alone), exit 1, the rows before it kept,
    no NaN."""
    from bulletrov.config import load_scenario

    push, fine = "inputs.wrench_body=[2.0e+6, 0, 0, 0, 0, 0]", "simulation.dt=0.001"
    sc = load_scenario("demo", [push, fine, f"engine={engine}"])
    with Simulation(sc, keep=False) as sim:  # the same physics without the loop's checks
        eng, first = sim.engine, None
        for k in range(1000):
            x = eng.step(np.array([0, 0, 0, 700, 1000.0]), np.array([2.0e6, 0, 0, 0, 0, 0]))[0:13]
            if np.abs(x[7:10]).max() > 50 or not np.isfinite(x).all():
                first = k
                break
    assert first is not None and 2 < first < 100
    out = tmp_path / "o"
    assert main(["run", "demo", "--set", push, "--set", fine, "--engine", engine, "--out", str(out),
                 "--no-progress", "--no-plots"]) == 1
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and f"diverged at t = {first * 0.001:g} s: a speed of" in err[0]
    ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    assert len(ts) == first and np.isfinite(ts).all()
    assert json.loads((out / "summary.json").read_text())["status"] == "error"


def test_a_module_that_blocks_is_stopped_by_the_watchdog(tmp_path):
    (tmp_path / "slow.py").write_text(
        "import time\n"
        "from bulletrov.control import Module\n"
        "class Slow(Module):\n"
        "    outputs = {'rpm': 'rpm/x'}\n"
        "    def step(self, t, inputs):\n"
        "        if t > 0.45:\n"
        "            try:\n"
        "                time.sleep(600)  # blocks (and swallows ordinary exceptions)\n"
        "            except Exception:\n"
        "                pass\n"
        "        return {'rpm': [0, 0, 0, 500, 500]}\n")
    path = write_scenario(tmp_path, {"simulation": {"duration": 5}, "control": {
        "thrusters": "rpm/x", "tick_timeout": 1.0, "modules": [{"type": "slow.py:Slow", "name": "slow", "rate": 10}]}})
    out = tmp_path / "o"
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "bulletrov", "run", path, "--out", str(out), "--no-progress",
                        "--no-plots"], capture_output=True, text=True, timeout=600)
    err = stderr_lines(p.stderr)
    assert p.returncode == 1 and len(err) == 1
    assert "module slow did not finish its tick at t = 0.5 s within 1 s of wall time" in err[0]
    ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert ts[-1, 0] == pytest.approx(0.49)  # the log up to the tick that hung


def test_the_watchdog_does_not_count_compilation(tmp_path):
    """A module whose first tick compiles a kernel (as the EKF's does on the first run after install)
    takes longer than a 50 ms limit to compile it: the clock stops while numba compiles."""
    (tmp_path / "jitty.py").write_text(
        "import numba\n"
        "from bulletrov.control import Module\n"
        "@numba.njit(cache=False)\n"
        "def gain(x):\n"
        "    s = 0.0\n"
        "    for i in range(10):\n"
        "        s += x * i\n"
        "    return s\n"
        "class Jitty(Module):\n"
        "    outputs = {'rpm': 'rpm/x'}\n"
        "    def step(self, t, inputs):\n"
        "        return {'rpm': [0, 0, 0, gain(1.0), 500]}\n")
    path = write_scenario(tmp_path, {"simulation": {"duration": 1}, "control": {
        "thrusters": "rpm/x", "tick_timeout": 0.05, "modules": [{"type": "jitty.py:Jitty", "name": "j", "rate": 10}]}})
    assert main(["run", path, "--out", str(tmp_path / "o"), "--no-progress", "--no-plots"]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert 0.0 < summary["compile_time"] <= summary["wall_time"]  # the summary says where the time went


def test_a_failed_csv_write_ends_the_file_there_without_a_gap(tmp_path, monkeypatch):
    """The writer thread's third block fails (a full disk): the run ends with an error, and the file holds
    the rows before that block, none after a gap."""
    import bulletrov.recording.timeseries as ts

    calls = {"n": 0}
    real = ts.format_block

    def failing(block):
        calls["n"] += 1
        if calls["n"] == 4:  # (the first call warms the writer up)
            raise OSError(28, "No space left on device")
        return real(block)

    monkeypatch.setattr(ts, "format_block", failing)
    with Simulation.from_file("demo", overrides={"simulation.duration": 100}, out=tmp_path / "o", plots=False) as sim:
        r = sim.run()
    assert r.error is not None and "No space left on device" in r.error
    t = np.loadtxt(tmp_path / "o" / "timeseries.csv", delimiter=",", skiprows=1)[:, 0]
    assert len(t) > 100 and np.allclose(np.diff(t), 0.01) and t[-1] < 99


@pytest.mark.parametrize("seed", [-1, 2**63, 2**70, 1.5, True])
def test_reset_takes_the_seeds_a_scenario_takes(seed):
    """One seed rule for simulation.seed, batch --seeds and reset(seed): 0 <= seed < 2^63, whole."""
    with Simulation.from_file("demo", overrides={"simulation.duration": 1}) as sim:
        sim.step(10)
        with pytest.raises(ValueError, match="seed"):
            sim.reset(seed=seed)
        assert sim.k == 10 and sim.end is None  # the run in progress untouched
        sim.reset(seed=2**63 - 1)
        assert sim.k == 0 and sim.seed == 2**63 - 1
