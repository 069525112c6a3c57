"""The command line: outputs, determinism, compare, realtime pacing and bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from conftest import stderr_lines

ROOT = Path(__file__).resolve().parent.parent
CONTRACT = ["t", "north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]


def read_timeseries(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, rows) of a timeseries.csv."""
    return path.read_text().split("\n", 1)[0].split(","), np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def write(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def short_scenario(tmp_path: Path, **extra) -> Path:
    data = {"vehicle": "minerva", "simulation": {"dt": 0.01, "duration": 5},
            "inputs": {"rpm": [0, 0, 0, 700, 1000]}}
    data.update(extra)
    return write(tmp_path / "s.yaml", data)


def test_run_writes_contract_outputs(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(short_scenario(tmp_path)), "--out", str(out), "--no-progress"]) == 0
    header, rows = read_timeseries(out / "timeseries.csv")
    assert header[:13] == CONTRACT
    assert header[13:23] == [f"rpm_{i}" for i in range(1, 6)] + [f"thrust_{i}" for i in range(1, 6)]
    assert rows.shape[0] == 501 and np.allclose(rows[:, 0], np.arange(501) * 0.01)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 500 and summary["simulated_time"] == 5.0 and summary["real_time_factor"] > 0
    assert set(summary["final_state"]) == set(CONTRACT[1:])
    resolved = yaml.safe_load((out / "scenario.resolved.yaml").read_text())
    assert resolved["vehicle"]["mass"] == 460.0 and resolved["inputs"]["rpm"] == [0, 0, 0, 700, 1000]
    assert (out / "plot.png").stat().st_size > 10000


def test_output_rate_decimates(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(short_scenario(tmp_path)), "--out", str(out), "--no-plots", "--no-progress",
                 "--set", "output.rate=10"]) == 0
    _, rows = read_timeseries(out / "timeseries.csv")
    assert rows.shape[0] == 51 and np.allclose(np.diff(rows[:, 0]), 0.1)


def test_two_runs_are_byte_identical(tmp_path):
    s = short_scenario(tmp_path)
    for d in ("a", "b"):
        assert main(["run", str(s), "--out", str(tmp_path / d), "--no-plots", "--no-progress"]) == 0
    assert (tmp_path / "a/timeseries.csv").read_bytes() == (tmp_path / "b/timeseries.csv").read_bytes()


def test_set_overrides_and_engine_flag(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(short_scenario(tmp_path)), "--out", str(out), "--no-plots", "--no-progress",
                 "--engine", "reference", "--set", "initial.velocity_body=[0,0,0.2,0,0,0]",
                 "--set", "inputs.rpm=[0,0,0,0,0]"]) == 0
    _, rows = read_timeseries(out / "timeseries.csv")
    assert rows[0, 9] == 0.2 and np.all(rows[:, 13:18] == 0)
    assert json.loads((out / "summary.json").read_text())["engine"] == "reference"


def test_schedule_switches_inputs(tmp_path):
    s = short_scenario(tmp_path, inputs={"rpm": [0] * 5, "schedule": [{"t": 2.0, "rpm": [0, 0, 0, 1000, 1000]},
                                                                       {"t": 4.0, "wrench_body": [0, 0, 0, 0, 0, 5]}]})
    out = tmp_path / "out"
    assert main(["run", str(s), "--out", str(out), "--no-plots", "--no-progress"]) == 0
    header, rows = read_timeseries(out / "timeseries.csv")
    rpm4 = rows[:, header.index("rpm_4")]
    t = rows[:, 0]
    assert np.all(rpm4[t < 2.0 - 1e-9] == 0) and np.all(rpm4[t >= 2.0 - 1e-9] == 1000)
    tau_n = rows[:, header.index("tau_N")]
    assert np.all(np.abs(tau_n[t < 4.0 - 1e-9]) < 1e-9) and np.all(tau_n[t >= 4.0 - 1e-9] == 5.0)


def test_compare_writes_differences(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(short_scenario(tmp_path)), "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "north" in printed and "yaw" in printed
    worst = json.loads((out / "compare.json").read_text())["largest_error_bullet_minus_reference"]
    assert worst["north"] < 0.01 and worst["yaw"] < 0.001
    assert (out / "compare.png").is_file() and (out / "bullet/timeseries.csv").is_file()
    assert (out / "reference/timeseries.csv").is_file() and (out / "compare.csv").is_file()


@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_realtime_is_paced_to_the_wall_clock(tmp_path, capsys, dt):
    """--realtime is never faster than the wall clock, up to a 1 kHz loop (how far it lags on a loaded
    machine is the benchmark's business: the pacing itself is checked on a clock of the test's own below)."""
    s = short_scenario(tmp_path, simulation={"dt": dt, "duration": 1.0})
    out = tmp_path / "rt"
    assert main(["run", str(s), "--out", str(out), "--no-plots", "--no-progress", "--realtime"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["wall_time"] >= 0.95 and summary["realtime"]["max_lag"] >= 0.0


def test_realtime_makes_up_a_stall_and_reports_it_as_the_largest_lag(tmp_path, monkeypatch, capsys):
    """On a clock the test drives (each reading costs 10 us, one 0.2 s stall 0.3 s in): the run waits
    for the wall clock, falls 0.2 s behind at the stall, catches up without waiting and ends on time."""
    import bulletrov.world_run as world_run

    class Clock:
        now, stalled = 0.0, False

        def perf_counter(self) -> float:
            self.now += 1e-5
            if not self.stalled and self.now > 0.3:
                self.stalled, self.now = True, self.now + 0.2
            return self.now

        def sleep(self, seconds: float) -> None:
            self.now += seconds

    monkeypatch.setattr(world_run, "time", Clock())
    s = short_scenario(tmp_path, simulation={"dt": 0.01, "duration": 1.0})
    out = tmp_path / "rt"
    assert main(["run", str(s), "--out", str(out), "--no-plots", "--no-progress", "--realtime"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    # the stall less the block it fell in (10 ms steps), not more: the schedule is absolute
    assert 0.2 - 0.0105 <= summary["realtime"]["max_lag"] <= 0.2 + 1e-3
    assert 1.0 <= summary["wall_time"] < 1.01  # paced, and the stall made up by the end


# ---- bad input: exit 2, one line naming file and key, no traceback, nothing in --out -------------

VALID = {"vehicle": "minerva", "simulation": {"duration": 1}}


def bad_cases(tmp_path: Path):
    good_vehicle = yaml.safe_load((ROOT / "vehicles/minerva.yaml").read_text())
    good_vehicle["urdf"] = str(ROOT / "urdf/minerva.urdf")
    neg = dict(good_vehicle, mass=-5.0)
    cols = dict(good_vehicle, thrusters=dict(good_vehicle["thrusters"], loss_forward=[1.0, 1.0]))
    return {
        "missing file": ([str(tmp_path / "nope.yaml")], "nope.yaml", "not found"),
        "yaml syntax": ([str(write(tmp_path / "syn.yaml", "simulation: {dt: 0.01\n"))], "syn.yaml", "YAML"),
        "unknown key": ([str(write(tmp_path / "unk.yaml", dict(VALID, simulaton={})))], "simulaton", "unknown key"),
        "wrong shape": ([str(write(tmp_path / "shape.yaml", dict(VALID, initial={"position_ned": [0, 0]})))],
                        "initial.position_ned", "3 numbers"),
        "negative mass": ([str(write(tmp_path / "neg.yaml", dict(VALID, vehicle=str(write(tmp_path / "v.yaml", neg)))))],
                          "v.yaml: mass", "positive"),
        "allocation columns": ([str(write(tmp_path / "col.yaml",
                                          dict(VALID, vehicle=str(write(tmp_path / "vc.yaml", cols)))))],
                               "thrusters.loss_forward", "5 thrusters"),
        "set unknown key": ([str(write(tmp_path / "ok.yaml", VALID)), "--set", "simulation.dtt=0.1"],
                            "simulation.dtt", "no such"),
        "rpm length": ([str(write(tmp_path / "rpm.yaml", dict(VALID, inputs={"rpm": [1, 2]})))], "inputs.rpm",
                       "5 thrusters"),
        "negative dt": ([str(write(tmp_path / "dt.yaml", dict(VALID, simulation={"dt": -0.01})))], "simulation.dt",
                        "positive"),
        "unknown vehicle": ([str(write(tmp_path / "veh.yaml", dict(VALID, vehicle="nosuchrov")))], "vehicle",
                            "not found"),
    }


@pytest.mark.parametrize("case", ["missing file", "yaml syntax", "unknown key", "wrong shape", "negative mass",
                                  "allocation columns", "set unknown key", "rpm length", "negative dt",
                                  "unknown vehicle"])
def test_bad_input_exit_2_one_line(tmp_path, capsys, case):
    args, where, what = bad_cases(tmp_path)[case]
    out = tmp_path / "out"
    code = main(["run", *args, "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(stderr_lines(err)) == 1 and where in err and what in err, err
    assert not out.exists()


def test_bad_input_from_the_real_command(tmp_path):
    """The installed entry point: exit code 2, a single stderr line, no traceback."""
    s = write(tmp_path / "bad.yaml", dict(VALID, initial={"euler_deg": [0, 0, "north"]}))
    p = subprocess.run([sys.executable, "-m", "bulletrov", "run", str(s), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and len(stderr_lines(p.stderr)) == 1
    assert "bad.yaml: initial.euler_deg" in p.stderr
    assert not (tmp_path / "o").exists()


def test_gui_without_display_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", str(short_scenario(tmp_path)), "--gui", "--out", str(tmp_path / "o")]) == 2
    assert "--gui" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_shipped_scenario_by_name(tmp_path):
    assert main(["run", "demo", "--out", str(tmp_path / "d"), "--no-plots", "--no-progress",
                 "--set", "simulation.duration=1"]) == 0


def test_an_unknown_scenario_name_lists_every_shipped_one(capsys):
    from bulletrov.resources import data_dir

    assert main(["run", "nosuch", "--no-progress"]) == 2
    err = stderr_lines(capsys.readouterr().err)
    names = sorted(p.stem for p in data_dir("scenarios").glob("*.yaml"))
    assert len(err) == 1 and len(names) > 20 and all(n in err[0] for n in names), err


@pytest.mark.parametrize("data, sets, key, hint", [
    ({"simulation": {"duraton": 5}}, [], "simulation.duraton", "'duration'"),
    ({"initial": {"velocity_bdy": [0] * 6}}, [], "initial.velocity_bdy", "'velocity_body'"),
    ({"sensors": [{"type": "imu", "rat": 10}]}, [], "sensors.0.rat", "'rate'"),
    ({}, ["simulaton.duration=5"], "simulaton.duration", "'simulation'"),
    ({}, ["simulation.duraton=5"], "simulation.duraton", "'duration'"),
])
def test_a_mistyped_key_names_the_closest_one(tmp_path, capsys, data, sets, key, hint):
    path = write(tmp_path / "s.yaml", {"vehicle": "minerva", **data})
    args = [a for s in sets for a in ("--set", s)]
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress", *args]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and f"{key}: " in err[0] and f"(did you mean {hint}?)" in err[0], err
    assert not (tmp_path / "o").exists()
