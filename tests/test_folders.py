"""Output folders are checked before anything runs, replaced whole, and never shared by two runs."""

import os
import subprocess
import sys

import pytest

from bulletrov.cli import main
from conftest import stderr_lines

ONE = ["--set", "simulation.duration=1", "--no-plots", "--no-progress"]


def one_line(capsys) -> str:
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1, err
    return err[0]


def test_an_out_that_is_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["run", "demo", "--out", str(tmp_path / "f"), *ONE]) == 2
    assert "is a file, not a folder" in one_line(capsys) and (tmp_path / "f").read_text() == "x"


def test_a_folder_of_other_files_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert main(["run", "demo", "--out", str(out), *ONE]) == 2
    assert "--overwrite" in one_line(capsys) and (out / "notes.txt").exists()
    assert main(["run", "demo", "--out", str(out), "--overwrite", *ONE]) == 0
    assert not (out / "notes.txt").exists() and (out / "timeseries.csv").exists()


def test_a_run_replaces_an_earlier_run_whole(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "seabed_sensors", "--out", str(out), *ONE]) == 0
    assert (out / "sensors").is_dir() and (out / "contacts.csv").exists()
    assert main(["run", "demo", "--out", str(out), *ONE]) == 0  # no stale sensors/ or contacts.csv
    assert sorted(p.name for p in out.iterdir()) == [".bulletrov-run", "scenario.resolved.yaml", "summary.json",
                                                     "timeseries.csv"]


def test_a_folder_in_use_by_a_running_run_is_refused(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "demo", "--out", str(out), *ONE]) == 0
    (out / ".bulletrov-lock").write_text(f"{os.getpid()}\n")  # a living writer: this test's process
    p = subprocess.run([sys.executable, "-m", "bulletrov", "run", "demo", "--out", str(out), *ONE],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "being written by another bulletrov run" in p.stderr
    assert len(stderr_lines(p.stderr)) == 1 and (out / "timeseries.csv").exists()
    (out / ".bulletrov-lock").write_text("999999999\n")  # a stale lock (its run was killed): ignored
    assert main(["run", "demo", "--out", str(out), *ONE]) == 0


@pytest.mark.parametrize("command", [["compare", "demo"], ["capture", "seabed_camera", "--at", "0.5"],
                                     ["batch", "demo", "--seeds", "0-1", "--jobs", "1"]])
def test_every_command_checks_its_folder(tmp_path, capsys, command):
    (tmp_path / "f").write_text("x")
    extra = ["--set", "simulation.duration=1"]
    assert main([*command, "--out", str(tmp_path / "f"), *extra]) == 2
    assert "is a file, not a folder" in one_line(capsys)


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_a_start_inside_the_seabed_is_refused(tmp_path, capsys, engine):
    """flat_seabed is 20 m deep and Minerva's skids reach 0.40 m below its CO: a start at 21.4 m is
    1.8 m inside, one at 19.6 m just touches (allowed)."""
    out = tmp_path / "o"
    args = ["run", "demo", "--set", "world=flat_seabed", "--engine", engine, "--out", str(out), *ONE]
    assert main([*args, "--set", "initial.position_ned=[0, 0, 21.4]"]) == 2
    line = one_line(capsys)
    assert "initial.position_ned: the vehicle starts 1.80 m inside the seabed" in line and not out.exists()
    assert main([*args, "--set", "initial.position_ned=[0, 0, 19.6]"]) == 0


def test_a_start_inside_an_obstacle_is_refused(tmp_path, capsys):
    """A 4 m high block whose top is at 10 m; Minerva's hull reaches 0.40 m below its CO: a start at
    9.7 m is 0.10 m inside (Bullet's penetration depth), one at 9.55 m is 5 cm clear."""
    (tmp_path / "w.yaml").write_text("name: blocks\nobstacles:\n"
                                     "  - {type: box, name: block, position_ned: [0, 0, 12], size: [20, 20, 4]}\n")
    out = tmp_path / "o"
    args = ["run", "demo", "--set", f"world={tmp_path / 'w.yaml'}", "--out", str(out), *ONE]
    assert main([*args, "--set", "initial.position_ned=[0, 0, 9.7]"]) == 2
    line = one_line(capsys)
    assert "initial.position_ned: the vehicle starts 0.10 m inside block" in line and not out.exists()
    assert main([*args, "--set", "initial.position_ned=[0, 0, 9.55]"]) == 0
