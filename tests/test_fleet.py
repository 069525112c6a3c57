"""Several vehicles in one world (``vehicles:``): one physics world, namespaced bus, outputs per vehicle."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.config import FleetScenario, load_any_dict
from bulletrov.errors import ConfigError
from bulletrov.fleet import Fleet
from bulletrov.observer import Observer
from bulletrov.resources import data_dir
from bulletrov.simulation import Simulation
from conftest import stderr_lines

SCENARIOS = data_dir("scenarios")


def fleet_of(*entries: dict, **shared: object) -> FleetScenario:
    raw = {"simulation": {"dt": 0.01, "duration": 10.0, "seed": 0}, "output": {"rate": 10}, **shared,
           "vehicles": [copy.deepcopy(e) for e in entries]}
    s = load_any_dict(raw)
    assert isinstance(s, FleetScenario)
    return s


def read_csv(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def run_cli(*args: str) -> int:
    return main(["run", *args, "--no-progress", "--no-plots"])


# -- a fleet of one is the single-vehicle run ------------------------------------------------------------
@pytest.mark.parametrize("name", ["demo", "lawnmower_ekf"])
def test_a_fleet_of_one_writes_what_the_single_vehicle_run_writes(tmp_path, name):
    """Same physics, same sensor noise, same control through the namespaced bus: byte-identical logs."""
    raw = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    raw.setdefault("simulation", {})["duration"] = 20.0
    entry = {"name": "rov1", **{k: raw.pop(k) for k in ("vehicle", "initial", "inputs", "sensors", "control")
                                if k in raw}}
    single, fleet = tmp_path / "single.yaml", tmp_path / "fleet.yaml"
    single.write_text(yaml.safe_dump({**raw, **{k: v for k, v in entry.items() if k != "name"}}))
    fleet.write_text(yaml.safe_dump({**raw, "vehicles": [entry]}))
    assert run_cli(str(single), "--out", str(tmp_path / "a")) == 0
    assert run_cli(str(fleet), "--out", str(tmp_path / "b")) == 0
    a, b = tmp_path / "a", tmp_path / "b" / "rov1"
    files = sorted(p.relative_to(a) for p in a.rglob("*.csv"))
    assert Path("timeseries.csv") in files
    for f in files:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


# -- two vehicles driven into each other ---------------------------------------------------------------
def test_two_vehicles_driven_into_each_other_collide_and_log_it(tmp_path):
    out = tmp_path / "run"
    assert run_cli(str(SCENARIOS / "two_rovs_collide.yaml"), "--out", str(out), "--set",
                   "simulation.duration=20") == 0
    a, b = read_csv(out / "rov1" / "timeseries.csv"), read_csv(out / "rov2" / "timeseries.csv")
    assert len(a["t"]) == len(b["t"]) == 201  # both logs complete: 20 s at 10 Hz and the last row
    # Minerva's hull is about 1.5 m long (URDF collision boxes): head-on, the COs stay at least that far apart
    gap = b["north"] - a["north"]
    assert gap.min() > 1.2, gap.min()
    assert gap[0] == pytest.approx(12.0) and gap[-1] < 2.5  # they did meet
    contacts = (out / "contacts.csv").read_text().splitlines()
    assert contacts[0] == "t,body_a,body_b,north,east,down,normal_force"
    pairs = {tuple(line.split(",")[1:3]) for line in contacts[1:]}
    assert pairs == {("rov1", "rov2")}
    first = float(contacts[1].split(",")[0])
    k = int(round(first * 10))
    assert gap[k - 1] < 2.0  # contact when the hulls meet, not before
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["vehicles"]) == {"rov1", "rov2"} and summary["status"] == "ok"
    assert summary["contacts"][0]["body_a"] == "rov1" and summary["contacts"][0]["body_b"] == "rov2"
    assert summary["closest_approach"][0]["min_distance"] == pytest.approx(gap.min(), abs=0.01)
    assert (out / "rov1" / "summary.json").is_file() and (out / "rov2" / "timeseries.csv").is_file()
    for name, other in (("rov1", "rov2"), ("rov2", "rov1")):  # each vehicle's own log names the other
        own = (out / name / "contacts.csv").read_text().splitlines()
        assert len(own) > 1 and {line.split(",")[1] for line in own[1:]} == {other}


def test_a_run_of_several_vehicles_draws_them_together(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(SCENARIOS / "two_rovs_collide.yaml"), "--out", str(out), "--no-progress",
                 "--set", "simulation.duration=3"]) == 0
    for png in ("fleet.png", "rov1/plot.png", "rov2/plot.png"):
        assert (out / png).stat().st_size > 10000, png


def test_the_collision_conserves_momentum_along_the_line():
    """Two equal vehicles head-on at equal thrust: the contact forces on the two (normal and friction)
    are equal and opposite, so the pair's centre stays where it was, through the impact and while they
    go on pushing (the 12 m gap closes about north = 6 m), whichever of the two is listed first."""
    for order in (1, -1):
        raw = yaml.safe_load((SCENARIOS / "two_rovs_collide.yaml").read_text())
        raw["vehicles"] = raw["vehicles"][::order]
        with Fleet(load_any_dict(raw)) as fleet:
            for steps in (1050, 1000, 1000):  # 1 s past the first contact at t = 9.35 s, then 10 s, 20 s more
                fleet.step(steps)
                n1, n2 = fleet["rov1"].state.p_ned[0], fleet["rov2"].state.p_ned[0]
                assert n2 - n1 < 2.5
                assert 0.5 * (n1 + n2) == pytest.approx(6.0, abs=0.01), (order, fleet.t)
            assert abs(fleet["rov1"].engine.tau_contact[0]) > 1.0  # still pushing on each other


# -- a leader and a follower ---------------------------------------------------------------------------
def test_a_follower_keeps_its_distance_to_the_leader(tmp_path):
    """rov2 keeps station 6 m behind and 2 m to starboard of rov1 (sqrt(40) = 6.32 m) while rov1 runs a
    lawn mower: within 1 m of that distance once settled, turns included, and on the station point
    within 0.5 m median."""
    out = tmp_path / "lf"
    assert run_cli(str(SCENARIOS / "leader_follower.yaml"), "--out", str(out), "--set",
                   "simulation.duration=150") == 0
    a, b = read_csv(out / "rov1" / "timeseries.csv"), read_csv(out / "rov2" / "timeseries.csv")
    resolved = yaml.safe_load((out / "scenario.resolved.yaml").read_text())
    follow = resolved["vehicles"][1]["control"]["modules"][0]
    assert follow["type"] == "follow" and len(follow["gains"]["kp"]) == 4  # the gains it derived, shown
    dist = np.hypot(b["north"] - a["north"], b["east"] - a["east"])
    settled = a["t"] > 20
    assert np.abs(dist[settled] - np.sqrt(40.0)).max() < 1.0
    c, s = np.cos(a["yaw"]), np.sin(a["yaw"])
    station_n = a["north"] - 6 * c - 2 * s
    station_e = a["east"] - 6 * s + 2 * c
    err = np.hypot(b["north"] - station_n, b["east"] - station_e)
    assert np.median(err[settled]) < 0.5
    assert np.abs(b["down"][settled] - 5.0).max() < 0.2
    # the leader moved on its path meanwhile
    assert a["north"].max() > 35


def test_two_different_vehicles_run_crossing_lawn_mowers_each_on_its_own_gains(tmp_path):
    """A Minerva and a BlueROV2 Heavy, each with LOS B and the path controller with gains derived from
    its own vehicle, on crossing surveys 2 m apart in depth: both on their paths as when alone
    (single-vehicle LOS B lawn mowers: 0.17 m and 0.18 m RMS), and never in each other's way."""
    out = tmp_path / "lm"
    assert run_cli(str(SCENARIOS / "two_rovs_lawnmowers.yaml"), "--out", str(out), "--set",
                   "simulation.duration=220") == 0
    summary = json.loads((out / "summary.json").read_text())
    for name in ("rov1", "rov2"):
        control = summary["vehicles"][name]["control"]
        assert control["rms_distance_to_path"] < 0.25 and control["rms_depth_error"] < 0.05, (name, control)
    assert summary["vehicles"]["rov2"]["vehicle"] == "bluerov2_heavy"
    assert summary["closest_approach"][0]["min_distance"] > 2.0 and summary["contacts"] == []


# -- the step API by vehicle name ----------------------------------------------------------------------
def test_vehicles_are_addressed_by_name_in_the_step_api():
    s = fleet_of({"name": "a", "initial": {"position_ned": [0, 0, 5]}},
                 {"name": "b", "initial": {"position_ned": [0, 20, 5]}})
    with Fleet(s, keep=True) as fleet:
        fleet["b"].set_rpm([0, 0, 0, 1000, 1000])
        fleet.step(500)
        states = fleet.states()
        assert states["a"].p_ned[0] == pytest.approx(0.0, abs=1e-6)  # at rest, neutral trim aside
        assert states["b"].p_ned[0] > 0.5  # pushed forward
        assert fleet.t == pytest.approx(5.0)
        fleet["a"].publish("note", 1.0)
        assert fleet.bus.value("a/note") == 1.0
        # a vehicle is stepped, reset and ended with its fleet: it has no step API of its own
        assert not any(hasattr(fleet["a"], m) for m in ("step", "run", "reset", "close_run", "fail", "interrupt"))
        with pytest.raises(KeyError, match="vehicles: a, b"):
            fleet["c"]
        first = fleet.states()["b"].p_ned.copy()
        fleet.reset()
        assert fleet.t == 0.0 and fleet["b"].state.p_ned[0] == pytest.approx(0.0)
        fleet["b"].set_rpm([0, 0, 0, 1000, 1000])
        fleet.step(500)
        assert np.array_equal(fleet.states()["b"].p_ned, first)  # the same again after reset
        results = fleet.run()
    assert set(results) == {"a", "b"} and results["b"].data.shape[0] == 101


def test_each_vehicle_draws_its_own_noise_and_the_first_the_scenario_seed():
    imu = {"type": "imu", "rate": 100}  # its default noise
    s = fleet_of({"name": "a", "sensors": [imu]}, {"name": "b", "initial": {"position_ned": [0, 20, 5]},
                                                   "sensors": [imu]}, simulation={"duration": 1.0})
    seen: dict[str, list] = {"a": [], "b": []}
    with Fleet(s) as fleet:
        for name in seen:
            fleet.bus.subscribe(f"{name}/sensors/imu", lambda m, name=name: seen[name].append(m.value))
        fleet.step(50)
    def forces(values: list) -> np.ndarray:  # (t, {specific_force, angular_rate}, valid) per sample
        return np.array([v[1]["specific_force"] for v in values])

    a, b = forces(seen["a"]), forces(seen["b"])
    assert len(a) == len(b) == 51  # 50 steps at 100 Hz and the sample at the end
    assert np.abs(a - b).min() > 0.0 and not np.allclose(a, b)  # independent streams
    single = load_any_dict({"simulation": {"duration": 1.0, "seed": 0}, "sensors": [imu]})
    got: list = []
    with Simulation(single) as sim:
        sim.bus.subscribe("sensors/imu", lambda m: got.append(m.value))
        sim.step(50)
    assert np.array_equal(forces(got), a)


def test_a_camera_sees_the_other_vehicle():
    """rov2's camera looks straight ahead at rov1 5 m in front: the middle of its range image is the
    front of rov1's hull (CO to CO 5 m, minus about half a hull length of each)."""
    cam = {"type": "camera", "rate": 10, "width": 64, "height": 48, "fov_deg": 40,
           "mount": {"position": [0.8, 0.0, 0.0], "euler_deg": [0, 0, 0]}}
    s = fleet_of({"name": "rov1", "initial": {"position_ned": [5, 0, 5]}},
                 {"name": "rov2", "initial": {"position_ned": [0, 0, 5]}, "sensors": [cam]},
                 simulation={"duration": 0.2})
    frames = []
    with Fleet(s) as fleet:
        fleet["rov2"].sensors[0].take_frame  # the camera is there
        fleet.bus.subscribe("rov2/sensors/camera", lambda m: None)

        class Grab:
            def on_frame(self, sim, sensor, frame):
                frames.append(frame)

        from bulletrov.observer import Observer

        fleet["rov2"].attach(type("G", (Grab, Observer), {})())
        fleet.step(2)
    assert frames
    _, rgb, rng = frames[0]
    centre = float(np.nanmedian(rng[20:28, 28:36]))
    assert 2.5 < centre < 4.8  # rov1's hull, not open water (which is far or empty)
    assert np.nanmedian(rng[:4, :]) > centre + 2 or not np.isfinite(rng[:4, :]).any()


# -- bad input ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("raw, key, words", [
    ({"vehicle": "minerva", "vehicles": [{"name": "a"}]}, "vehicle", "each vehicle's entry"),
    ({"vehicles": []}, "vehicles", "at least one"),
    ({"vehicles": None}, "vehicles", "expected a list"),
    ({"vehicles": [{"name": "a"}, {"name": "a"}]}, "vehicles.1.name", "two vehicles named"),
    ({"vehicles": [{"name": "1x"}]}, "vehicles.0.name", "letters"),
    ({"vehicles": [{"name": "a", "speed": 2}]}, "vehicles.0.speed", "not a key"),
    ({"vehicles": [{"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 0]}}]},
     "vehicles.1.initial.position_ned", "3"),
    ({"vehicles": [{"name": "a"}, {"name": "b", "inputs": {"rpm": [1, 2]}}]}, "vehicles.1.inputs.rpm", "5 thrusters"),
    ({"vehicles": [{"name": "a", "ros": {"rate": 10}}]}, "vehicles.0.ros.rate", "top-level ros:"),
    ({"world": "flat_seabed", "vehicles": [{"name": "a"}, {"name": "seabed"}]}, "vehicles.1.name",
     "'seabed' is the name of a body of the world 'flat_seabed'"),
    ({"world": "seabed", "vehicles": [{"name": "rock_3"}]}, "vehicles.0.name", "contacts could not tell"),
    ({"world": "seabed", "vehicles": [{"name": "pipeline"}]}, "vehicles.0.name", "a body of the world"),
    ({"vehicles": [{"name": "rosbag2"}]}, "vehicles.0.name", "ROS 2 bag folder"),
])
def test_bad_fleet_input_names_the_key(raw, key, words):
    with pytest.raises(ConfigError) as e:
        load_any_dict(raw)
    assert e.value.key == key and words in e.value.message


def test_following_a_vehicle_that_is_not_there_names_the_key():
    with pytest.raises(ConfigError) as e:  # refused when the scenario loads
        fleet_of({"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 20, 5]}, "control": {
            "thrusters": "rpm/follow", "modules": [{"type": "follow", "leader": "ghost"}]}})
    assert e.value.key == "vehicles.1.control.modules.0" and "no vehicle named 'ghost' (vehicles: a, b)" in e.value.message


def test_reading_a_topic_another_vehicle_does_not_have_names_the_key():
    reader = {"thrusters": "rpm/dp", "modules": [{"type": "dp", "inputs": {"nav": "/a/nav/estimat"}}]}
    with pytest.raises(ConfigError) as e:  # refused when the scenario loads
        fleet_of({"name": "a", "sensors": [{"type": "depth", "rate": 10}]},
                 {"name": "b", "initial": {"position_ned": [0, 20, 5]}, "control": reader})
    assert e.value.key == "vehicles.1.control.modules.0.inputs.nav"
    assert "'/a/nav/estimat', which a does not publish (it publishes: nav/truth, sensors/depth)" in e.value.message
    reader["modules"][0]["inputs"]["nav"] = "/a/nav/truth"  # what a has: fine
    Fleet(fleet_of({"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 20, 5]}, "control": reader})).close()


def test_an_observer_the_fleet_cannot_serve_is_refused():
    class Sensors(Observer):
        def on_sensor(self, sim, sensor, row):
            pass

    with Fleet(fleet_of({"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 20, 5]}})) as fleet:
        with pytest.raises(TypeError, match="implements on_sensor, which Fleet's observers do not hear"):
            fleet.attach(Sensors())
        fleet["a"].attach(Sensors())  # a vehicle's observers hear every hook


def test_a_vehicle_starting_inside_another_is_refused(tmp_path, capsys):
    f = tmp_path / "overlap.yaml"
    f.write_text(yaml.safe_dump({"vehicles": [{"name": "a", "initial": {"position_ned": [0, 0, 5]}},
                                              {"name": "b", "initial": {"position_ned": [0.5, 0, 5]}}]}))
    assert run_cli(str(f), "--out", str(tmp_path / "o")) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and "vehicles.1.initial.position_ned" in err[0] and "inside a" in err[0]
    assert not (tmp_path / "o").exists()


def test_a_single_vehicle_command_refuses_a_fleet_in_one_line(tmp_path, capsys):
    assert main(["compare", str(SCENARIOS / "two_rovs_collide.yaml"), "--out", str(tmp_path / "c")]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and "vehicles" in err[0]


def test_a_new_episode_releases_the_sensors_of_the_previous_one():
    """Each episode builds its sensors anew (a fleet builds its vehicles' twice at the start): the old
    ones are closed, so a camera's GL renderer and image writer do not pile up."""
    cam = {"type": "camera", "rate": 10, "width": 32, "height": 24}
    closed: list[str] = []
    s = fleet_of({"name": "a", "sensors": [cam]}, simulation={"duration": 0.2})
    with Fleet(s) as fleet:
        first = fleet["a"].sensors[0]
        assert first is not None
        original = type(first).close

        def counting_close(self):  # noqa: ANN001
            closed.append(self.name)
            original(self)

        type(first).close = counting_close
        try:
            fleet.reset()
            assert closed == ["camera"] and fleet["a"].sensors[0] is not first
        finally:
            type(first).close = original


def test_a_paced_fleet_run_reports_its_lag_for_every_vehicle(tmp_path):
    out = tmp_path / "o"
    assert run_cli("two_rovs_collide", "--out", str(out), "--realtime", "--set", "simulation.duration=0.3") == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["wall_time"] >= 0.28  # paced
    lags = [summary["realtime"]["max_lag"], *(v["realtime"]["max_lag"] for v in summary["vehicles"].values())]
    assert len(set(lags)) == 1 and lags[0] >= 0  # (a first run in a process may lag by loading the kernels)
    for name in ("rov1", "rov2"):
        assert json.loads((out / name / "summary.json").read_text())["realtime"]["max_lag"] == lags[0]


def test_a_vehicles_result_ends_the_fleets_run():
    with Fleet(fleet_of({"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 20, 5]}})) as fleet:
        assert fleet["a"].result().steps == 0 and fleet.end is None  # before a step: no rows, nothing ended
        fleet.step(50)
        r = fleet["a"].result()  # as Simulation.result(): the run ends here, for every vehicle
        assert fleet.end is not None and fleet.end.steps == 50 and r.steps == 50
        assert fleet["b"].result().steps == 50
        assert set(fleet.reset()) == {"a", "b"} and fleet.t == 0


def test_the_resolved_fleet_scenario_shows_the_ros_bridge_as_it_runs():
    s = load_any_dict({"ros": {"namespace": "/sea", "rate": 20}, "vehicles": [
        {"name": "a", "ros": {"publish": {"nav/truth": "odom"}}}, {"name": "b"}]})
    r = s.resolved()
    assert r["ros"] == {"namespace": "/sea", "rate": 20.0, "sync_period": 0.1, "sync_timeout": 10.0}
    assert r["vehicles"][0]["ros"]["publish"] == {"nav/truth": "/sea/a/odom"}
    assert r["vehicles"][1]["ros"] == {"publish": {}, "subscribe": {}, "command_timeout": 1.0}
    assert "namespace" not in load_any_dict({"vehicles": [{"name": "a"}]}).resolved()["ros"]  # none: /a


# -- many vehicles: work linear in the vehicles (no pair loops), short last line ------------------------
def test_the_closest_approaches_of_many_vehicles_are_those_of_every_pair_without_the_pairs():
    """Past PAIRS_UP_TO vehicles summary.json lists each vehicle's closest approach (a KD-tree per row):
    the same distances and times as the pairwise minimum over every pair, each pair once."""
    from bulletrov.observer import Rows
    from bulletrov.recording.fleet_folder import PAIRS_UP_TO, Separations

    rng = np.random.default_rng(3)
    n, steps = PAIRS_UP_TO + 8, 50
    paths = rng.normal(scale=20.0, size=(n, 1, 3)) + np.cumsum(rng.normal(size=(n, steps, 3)), axis=1)
    names = [f"v{i}" for i in range(n)]
    seps = Separations(stride=1)
    for k0 in range(0, steps, 20):  # in blocks, as the loop gives them
        seps.add({name: Rows(k0, 0.1, np.pad(paths[i, k0:k0 + 20], ((0, 0), (0, 10)))) for i, name in enumerate(names)})
    got = {(e["vehicle_a"], e["vehicle_b"]): (e["min_distance"], e["t"]) for e in seps.as_list()}
    d = np.linalg.norm(paths[:, None] - paths[None, :], axis=-1)  # (n, n, steps)
    d[np.arange(n), np.arange(n)] = np.inf
    for i in range(n):  # each vehicle's closest approach is listed, as its pair's
        j = int(np.argmin(d[i].min(axis=1)))
        a, b = sorted((i, j))
        k = int(np.argmin(d[i, j]))
        assert got[(names[a], names[b])] == pytest.approx((d[i, j, k], k * 0.1))
    assert len(got) <= n


def test_a_fleet_of_many_names_its_count_and_draws_one_figure(tmp_path):
    from bulletrov.cli_common import fleet_label
    from bulletrov.recording.plots import plot_fleet

    assert fleet_label(["rov1", "rov2"]) == "2 vehicles (rov1, rov2)"
    assert fleet_label([f"rov{i}" for i in range(200)]) == "200 vehicles"
    out = tmp_path / "o"
    assert main(["run", str(write_many(tmp_path, 14)), "--out", str(out), "--no-progress"]) == 0
    assert (out / "fleet.png").stat().st_size > 10000
    summary = json.loads((out / "summary.json").read_text())
    assert 1 <= len(summary["closest_approach"]) <= 14 and min(e["min_distance"] for e in summary["closest_approach"]) > 9.0


def write_many(tmp_path, n: int):
    """n Minervas 10 m apart in open water, for 0.5 s."""
    doc = {"world": "open_water", "simulation": {"dt": 0.01, "duration": 0.5}, "output": {"rate": 10},
           "vehicles": [{"name": f"rov{i + 1}", "vehicle": "minerva",
                         "initial": {"position_ned": [10.0 * (i // 6), 10.0 * (i % 6), 5.0]}} for i in range(n)]}
    path = tmp_path / "many.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_a_fleets_figures_are_drawn_side_by_side_and_one_that_fails_is_said(tmp_path, monkeypatch, capsys):
    """Every vehicle's plot.png and fleet.png drawn by the fleet's few helpers by the time the command
    returns; a figure that fails is said on stderr (exit 1) and the others are drawn all the same; no
    helper is left."""
    import multiprocessing

    from bulletrov.recording import plot_process

    real = plot_process.draw

    def draw(out, label, result):  # (the helpers are forked after this: they draw with it)
        if out.name == "rov2":
            raise ValueError("no ink")
        real(out, label, result)

    monkeypatch.setattr(plot_process, "draw", draw)
    out = tmp_path / "o"
    assert main(["run", str(write_many(tmp_path, 4)), "--out", str(out), "--no-progress"]) == 1
    assert "an output was not finished: FleetFolder: RuntimeError: ValueError: no ink" in capsys.readouterr().err
    assert all((out / f"rov{i}" / "plot.png").stat().st_size > 10000 for i in (1, 3, 4))
    assert not (out / "rov2" / "plot.png").exists() and (out / "fleet.png").stat().st_size > 10000
    assert multiprocessing.active_children() == []
