"""bulletrov batch: a grid of overrides and seeds in parallel, one table; bad input before any run."""

import csv
import json

import yaml

from bulletrov.cli import main
from conftest import stderr_lines


def test_batch_over_currents_and_seeds(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["batch", "straight_current_los_b", "--set", "simulation.duration=60",
                 "--vary", "environment.current_ned=[[0, 0, 0], [0.1, 0, 0]]", "--seeds", "3-4", "--jobs", "2",
                 "--out", str(out), "--no-progress", "--keep-runs"]) == 0
    rows = list(csv.DictReader(open(out / "batch.csv")))
    assert [(r["environment.current_ned"], r["seed"]) for r in rows] == [
        ("[0, 0, 0]", "3"), ("[0, 0, 0]", "4"), ("[0.1, 0, 0]", "3"), ("[0.1, 0, 0]", "4")]
    assert all(r["status"] == "ok" for r in rows)
    # a current across the line pushes the vehicle off it: worse path following than still water
    calm, cross = float(rows[0]["mean_abs_cross_track"]), float(rows[2]["mean_abs_cross_track"])
    assert cross > calm
    stats = json.loads((out / "batch.json").read_text())
    assert stats["status"] == "done" and stats["counts"] == {"planned": 4, "finished": 4, "ok": 4, "failed": 0,
                                                             "missing": 0}
    assert "rms_distance_to_path" in stats["statistics"] and stats["design"]["design"] == "grid"
    assert (out / "batch_rms_distance_to_path.png").is_file()  # the report's plots
    assert (out / "run_002" / "summary.json").is_file()  # --keep-runs
    resolved = yaml.safe_load((out / "run_003" / "scenario.resolved.yaml").read_text())
    assert resolved["environment"]["current_ned"] == [0.1, 0, 0] and resolved["simulation"]["seed"] == 4


def test_batch_checks_every_run_before_starting(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["batch", "dp_current", "--vary", "simulation.dt=[0.01, -1]", "--out", str(out)]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and "simulation.dt" in err[0] and not out.exists()
    assert main(["batch", "dp_current", "--vary", "simulation.dt=0.01", "--out", str(out)]) == 2
    assert "YAML list" in capsys.readouterr().err
    assert main(["batch", "dp_current", "--seeds", "x", "--out", str(out)]) == 2


def test_a_failing_run_is_reported_and_the_others_finish(tmp_path, capsys):
    (tmp_path / "bad.py").write_text(
        "from bulletrov.control import Module\n"
        "class X(Module):\n"
        "    outputs = {'rpm': 'rpm/x'}\n"
        "    def step(self, t, inputs):\n"
        "        if self.params.get('fail') and t > 1.0:\n"
        "            raise RuntimeError('boom')\n"
        "        return {'rpm': [0, 0, 0, 500, 500]}\n")
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"simulation": {"duration": 3}, "control": {
        "thrusters": "rpm/x", "modules": [{"type": "bad.py:X", "rate": 10, "fail": False}]}}))
    out = tmp_path / "b"
    assert main(["batch", str(tmp_path / "s.yaml"), "--vary", "control.modules=[[{type: bad.py:X, fail: false}],"
                 " [{type: bad.py:X, fail: true}]]", "--set", "control.thrusters=rpm/x", "--out", str(out),
                 "--no-progress"]) == 1
    rows = list(csv.DictReader(open(out / "batch.csv")))
    assert [r["status"] for r in rows] == ["ok", "error"] and "boom" in rows[1]["error"]


def test_list_entries_by_index_in_set_and_vary(tmp_path, capsys):
    """``control.modules.3.lookahead``: one module's parameter, in --set and in a batch sweep."""
    out = tmp_path / "b"
    assert main(["batch", "straight_current_los_b", "--set", "simulation.duration=40",
                 "--vary", "control.modules.3.lookahead=[2.0, 8.0]", "--out", str(out), "--no-progress",
                 "--keep-runs"]) == 0
    rows = list(csv.DictReader(open(out / "batch.csv")))
    assert [r["control.modules.3.lookahead"] for r in rows] == ["2.0", "8.0"]
    for i, la in enumerate((2.0, 8.0)):
        resolved = yaml.safe_load((out / f"run_00{i}" / "scenario.resolved.yaml").read_text())
        assert resolved["control"]["modules"][3]["lookahead"] == la
    for bad, words in (("control.modules.9.lookahead=3", "out of range"), ("control.modules.x.rate=3", "no such"),
                       ("initial.position_ned.1=2.5", None)):
        code = main(["run", "straight_current_los_b", "--out", str(tmp_path / "o"), "--no-progress", "--no-plots",
                     "--set", "simulation.duration=1", "--set", bad])
        err = capsys.readouterr().err
        assert (code == 2 and words in err) if words else code == 0, (bad, err)
