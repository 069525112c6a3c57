"""Runs that are interrupted (Ctrl-C, SIGTERM, kill -9) keep what they did; memory stays flat with the
duration. Subprocess tests of the command as a user runs it."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import stderr_lines

LONG = ["--set", "simulation.duration=1.0e+6", "--no-progress"]


def start(out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bulletrov", "run", *args, "--out", str(out), *LONG],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def complete_rows(path: Path) -> int:
    """Rows of timeseries.csv that end with a newline (the header not counted)."""
    return max(0, path.read_bytes().count(b"\n") - 1) if path.exists() else 0


PATIENCE = 600.0  #: [s] the bound of every wait (a first run compiles its kernels; a loaded machine is slow)


def wait_for_rows(proc: subprocess.Popen, path: Path, rows: int, timeout: float = PATIENCE) -> None:
    t0 = time.monotonic()
    while complete_rows(path) < rows:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "the run wrote nothing"
        time.sleep(0.05)


@pytest.mark.parametrize("sig, code, word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_a_signal_ends_the_run_and_keeps_its_outputs(tmp_path, sig, code, word):
    out = tmp_path / "o"
    p = start(out, "lawnmower_current_los_b", "--topics")
    wait_for_rows(p, out / "timeseries.csv", 2000)  # 200 s simulated (rows at 10 Hz)
    p.send_signal(sig)
    _, err = p.communicate(timeout=PATIENCE)
    assert p.returncode == code
    lines = stderr_lines(err)
    assert len(lines) == 1 and lines[0].startswith(f"bulletrov: {word} at t = ") and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] >= 20000
    ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert len(ts) == summary["rows"] and np.allclose(np.diff(ts[:, 0]), 0.1)  # every row (10 Hz), no gaps
    assert ts[-1, 0] == pytest.approx(summary["simulated_time"])  # the state at t is the last row, as in a whole run
    assert summary["control"]["rms_distance_to_path"] is not None  # the figures of what ran
    for png in ("plot.png", "control.png"):
        assert (out / png).stat().st_size > 10000
    listing = subprocess.run([sys.executable, "-m", "bulletrov", "topics", str(out)], capture_output=True, text=True)
    assert listing.returncode == 0 and "guidance/los_b" in listing.stdout


def test_kill_9_leaves_a_readable_log_and_recording(tmp_path):
    out = tmp_path / "o"
    p = start(out, "lawnmower_current_los_b", "--topics")
    wait_for_rows(p, out / "timeseries.csv", 2000)
    time.sleep(1.5)
    before = complete_rows(out / "timeseries.csv")  # what was on disk a second and more before the kill
    time.sleep(1.2)
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=PATIENCE)
    data = (out / "timeseries.csv").read_bytes()
    complete = data[:data.rfind(b"\n") + 1].decode()
    ts = np.loadtxt(complete.splitlines()[1:], delimiter=",")
    assert len(ts) >= before > 0 and np.allclose(np.diff(ts[:, 0]), 0.1)
    listing = subprocess.run([sys.executable, "-m", "bulletrov", "topics", str(out)], capture_output=True, text=True)
    assert listing.returncode == 0, listing.stderr
    assert "guidance/los_b" in listing.stdout and "nav/truth" in listing.stdout


def peak_rss_mb(tmp_path: Path, duration: float) -> float:
    code = ("import resource, sys\n"
            "from bulletrov.cli import main\n"
            f"assert main(['run', 'demo', '--out', sys.argv[1], '--no-progress', '--engine', 'reference', "
            f"'--set', 'simulation.duration={duration}']) == 0\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)\n")
    out = tmp_path / f"run_{int(duration)}"
    p = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=PATIENCE)
    assert p.returncode == 0, p.stderr
    rows = complete_rows(out / "timeseries.csv")
    assert rows == round(duration / 0.01) + 1  # every row written (the default output rate)
    os.remove(out / "timeseries.csv")
    return float(p.stdout.strip().splitlines()[-1])


def test_memory_stays_flat_with_the_simulated_duration(tmp_path):
    """10 minutes and 2 hours simulated at 100 Hz rows: the same peak memory within 50 MB."""
    short, long = peak_rss_mb(tmp_path, 600.0), peak_rss_mb(tmp_path, 7200.0)
    assert long - short < 50.0, (short, long)


def test_ctrl_c_ends_a_run_of_several_vehicles_and_keeps_every_folder(tmp_path):
    out = tmp_path / "o"
    p = start(out, "two_rovs_lawnmowers", "--topics")
    wait_for_rows(p, out / "rov2" / "timeseries.csv", 1000)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=PATIENCE)
    assert p.returncode == 130
    lines = stderr_lines(err)
    assert len(lines) == 1 and lines[0].startswith("bulletrov: interrupted at t = ") and "Traceback" not in err
    top = json.loads((out / "summary.json").read_text())
    assert top["status"] == "interrupted" and set(top["vehicles"]) == {"rov1", "rov2"}
    for name in ("rov1", "rov2"):
        summary = top["vehicles"][name]
        assert summary["status"] == "interrupted" and summary["steps"] == top["steps"]
        ts = np.loadtxt(out / name / "timeseries.csv", delimiter=",", skiprows=1)
        assert len(ts) == summary["rows"] and np.allclose(np.diff(ts[:, 0]), 0.1)
        assert ts[-1, 0] == pytest.approx(summary["simulated_time"])
    listing = subprocess.run([sys.executable, "-m", "bulletrov", "topics", str(out)], capture_output=True, text=True)
    assert listing.returncode == 0 and "rov1/guidance/los_b" in listing.stdout and "rov2/nav/truth" in listing.stdout
