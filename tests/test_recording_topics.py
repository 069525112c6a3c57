"""Bus recording to topics.mcap: what is recorded, its values, a crashed run, the topics command."""

import math

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.control.messages import Guidance
from bulletrov.recording.topics import TopicRecorder, encode, flatten, read_topics


def test_encode_and_flatten_payloads(tmp_path):
    g = Guidance(heading=0.5, depth=5.0, speed=0.4, index=2, cross_track=-0.1, along_track=3.0)
    assert encode(g) == {"heading": 0.5, "depth": 5.0, "speed": 0.4, "index": 2, "cross_track": -0.1,
                         "along_track": 3.0, "done": False}
    assert encode(np.array([1.0, math.nan])) == [1.0, None]  # JSON has no NaN
    assert flatten({"p": [1, 2], "d": [7.0], "s": {"a": 1}}) == {"p_1": 1, "p_2": 2, "d": 7.0, "s.a": 1}
    rec = TopicRecorder(tmp_path / "t.mcap", ["rpm/*", "sensors/*"])
    rec.record("rpm/dp", np.array([1.0, 2.0]), 0.1, "dp")
    rec.record("nav/truth", {"x": 1}, 0.1)  # not asked for
    for t in (0.1, 0.2, 0.3):  # the same sensor sample on three ticks, then a new one
        rec.record("sensors/depth", (0.1, {"depth": np.array([5.0])}, True), t)
    rec.record("sensors/depth", (0.3, {"depth": np.array([5.1])}, True), 0.3)
    rec.close()
    got = read_topics(tmp_path / "t.mcap")
    assert set(got) == {"rpm/dp", "sensors/depth"}
    assert got["rpm/dp"] == [(pytest.approx(0.1), {"value": [1.0, 2.0]})]
    assert [m["stamp"] for _, m in got["sensors/depth"]] == [0.1, 0.3]


def test_a_control_run_records_every_topic(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "straight_current_los_b", "--out", str(out), "--no-progress", "--no-plots", "--topics",
                 "--set", "simulation.duration=30",
                 "--set", "sensors=[{type: depth, rate: 4}]"]) == 0
    got = read_topics(out / "topics.mcap")
    assert {"nav/truth", "path", "waypoints", "guidance/los_a", "guidance/los_b", "rpm/path", "tau/path", "rpm/dp",
            "sensors/depth", "env/current"} <= set(got)
    assert got["env/current"][-1][1]["value"] == [0.05, 0.0, 0.0]  # the scenario's true current
    assert len(got["guidance/los_b"]) == 300  # 10 Hz for 30 s
    assert 119 <= len(got["sensors/depth"]) <= 121  # each 4 Hz sample once
    ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, max_rows=2000)
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    # the recorded desired heading is the one logged in timeseries.csv at the same instant
    t, msg = got["guidance/los_b"][150]
    row = ts[np.argmin(np.abs(ts[:, 0] - t))]
    assert math.isclose(msg["heading"], row[header.index("heading_desired")], abs_tol=1e-9)
    # and nav/truth is the logged state
    t, nav = got["nav/truth"][200]
    row = ts[np.argmin(np.abs(ts[:, 0] - t))]
    assert np.allclose(nav["p_ned"], row[1:4], atol=1e-8)


def test_a_crashed_run_keeps_a_readable_recording(tmp_path, capsys):
    (tmp_path / "bad.py").write_text(
        "from bulletrov.control import Module\n"
        "class X(Module):\n"
        "    outputs = {'rpm': 'rpm/x'}\n"
        "    def step(self, t, inputs):\n"
        "        if t > 2.0:\n"
        "            raise RuntimeError('boom')\n"
        "        return {'rpm': [0, 0, 0, 500, 500]}\n")
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"simulation": {"duration": 10}, "output": {"topics": True},
                                                     "control": {"thrusters": "rpm/x", "modules": [
                                                         {"type": "bad.py:X", "rate": 10}]}}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    got = read_topics(tmp_path / "o" / "topics.mcap")
    assert got["rpm/x"][-1][0] == pytest.approx(2.0)  # up to the crash


def test_topics_command(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "dp_current", "--out", str(out), "--no-progress", "--no-plots", "--topics",
                 "--set", "simulation.duration=5"]) == 0
    capsys.readouterr()
    assert main(["topics", str(out)]) == 0
    listing = capsys.readouterr().out
    assert "rpm/dp" in listing and "10.00 Hz" in listing
    assert main(["topics", str(out / "topics.mcap"), "--csv", "rpm/dp", "--out", str(tmp_path / "rpm.csv")]) == 0
    lines = (tmp_path / "rpm.csv").read_text().splitlines()
    assert lines[0] == "t,value_1,value_2,value_3,value_4,value_5" and len(lines) == 51
    assert main(["topics", str(out), "--csv", "nope"]) == 2
    assert "no topic 'nope'" in capsys.readouterr().err
    assert main(["run", "demo", "--out", str(tmp_path / "d"), "--topics"]) == 2  # no control section
    assert "output.topics" in capsys.readouterr().err and not (tmp_path / "d").exists()


def test_path_following_figures_of_a_made_up_run():
    """A track 0.3 m beside a 20 m straight path, 1 deg off in heading and 0.1 m too deep, ending at
    x = 19.95 m; the guidance switches to the last leg at t = 20 s."""
    from bulletrov.recording.metrics import PathFollowing

    def path_following(t, track, path, log):  # the truth at each tick: depth 5.1 m, yaw 0
        acc = PathFollowing(0.1)
        acc.set_path(path)
        for row in log:
            acc.tick(float(row[0]), row[1:6], 5.1, 0.0)
        acc.rows(t, track[:, 0], track[:, 1])
        return acc.figures()

    t = np.arange(0.0, 40.0, 0.1)
    track = np.column_stack([0.5 * t, np.full(len(t), 0.3), np.full(len(t), 5.1)])
    path = np.array([[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], [20.0, 0.0, 5.0]])
    log = np.column_stack([t, np.full(len(t), math.radians(1.0)), np.full(len(t), 5.0), np.full(len(t), 0.5),
                           np.where(t < 20, 1, 2), np.full(len(t), 0.3)])
    f = path_following(t, track, path, log)
    assert math.isclose(f["rms_distance_to_path"], 0.3, rel_tol=1e-9)
    assert math.isclose(f["max_distance_to_path"], 0.3, rel_tol=1e-9)
    assert math.isclose(f["mean_abs_cross_track"], 0.3, rel_tol=1e-9)
    assert math.isclose(f["rms_depth_error"], 0.1, rel_tol=1e-9)
    assert math.isclose(f["rms_heading_error_deg"], 1.0, rel_tol=1e-9)
    assert f["reached_last_leg"] and math.isclose(f["closest_to_last_waypoint"], math.hypot(0.05, 0.3), rel_tol=1e-6)
    assert math.isclose(f["time_at_closest"], 39.9, abs_tol=1e-9)
    # never on the last leg: the whole run counts, and it says so
    log[:, 4] = 1
    assert not path_following(t, track, path, log)["reached_last_leg"]


def test_live_view_redraws_while_running(tmp_path):
    from bulletrov.config import load_scenario
    from bulletrov.recording.live_plot import LiveObserver, LiveView
    from bulletrov.simulation import Simulation

    live = LiveView(tmp_path / "live.png", period=0.0)  # every block the observers hear
    with Simulation(load_scenario("straight_current_los_b", ["simulation.duration=3"]),
                    observers=[LiveObserver(live)]) as sim:
        sim.run()
        east_now = float(sim.engine.state_ned()[1])
    assert live.updates >= 30  # 300 steps in blocks cut at the control system's 10 Hz ticks, plus the end
    assert (tmp_path / "live.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(live._path_line.get_xdata()) > 2 and math.isclose(live._track.get_xdata()[-1], east_now,
                                                                 abs_tol=0.2)
    live.close()
    assert not list(tmp_path.glob("*.tmp.png"))


def test_navigation_error_of_an_estimate():
    from bulletrov.recording.metrics import navigation_error

    t = np.arange(0.0, 10.0, 0.1)
    track = np.column_stack([t, np.zeros_like(t), np.full_like(t, 5.0)])
    nav = np.column_stack([t[::10], t[::10] + 0.3, np.full(10, 0.4), np.full(10, 5.2)])  # 0.5 m off, 0.2 m deep
    f = navigation_error(t, track, nav)
    assert math.isclose(f["rms_navigation_error_horizontal"], 0.5) and math.isclose(f["max_navigation_error_horizontal"], 0.5)
    assert math.isclose(f["rms_navigation_error_depth"], 0.2)
