"""Compiling the kernels (issue 19, deliverable 7): a run compiles what it needs before its loop, says
so on stderr, and Ctrl-C while it compiles ends it at once, keeping what was compiled in the cache.
Subprocess tests of the command as a user runs it, on an empty numba cache of their own."""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

PATIENCE = 600.0  #: [s] the bound of every wait: a first compile on a loaded machine is slow, never this slow


def lines_of(stream) -> "queue.Queue[str]":
    """The lines of a pipe, read on a thread (so that a wait for one has a bound)."""
    q: queue.Queue[str] = queue.Queue()

    def read() -> None:
        for line in stream:
            q.put(line)
        q.put("")

    threading.Thread(target=read, daemon=True).start()
    return q


def until(condition, what: str, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + PATIENCE
    while not condition():
        assert proc.poll() is None, f"the run ended before {what}: {proc.returncode}"
        assert time.monotonic() < deadline, f"no {what} within {PATIENCE:g} s"
        time.sleep(0.05)


def cached(cache: Path, name: str) -> bool:
    """Whether numba's cache folder holds the index of a kernel named ``name``."""
    return any(cache.rglob(f"{name}-*.nbi"))


def test_ctrl_c_while_the_kernels_compile_ends_the_run_at_once_and_keeps_what_is_compiled(tmp_path):
    cache, out = tmp_path / "numba", tmp_path / "o"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), BULLETROV_JIT="1", PYTHONUNBUFFERED="1")
    run = [sys.executable, "-m", "bulletrov", "run", "lawnmower_ekf", "--out", str(out), "--no-plots", "--no-progress"]
    p = subprocess.Popen([*run, "--set", "simulation.duration=1e5"], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        err = lines_of(p.stderr)
        line = err.get(timeout=PATIENCE)
        assert line.startswith("bulletrov: compiling numerical kernels"), line  # said as it begins
        # the run is built (its folder prepared) and compiles the kernels of its loop: Ctrl-C now
        until(lambda: (out / ".bulletrov-run").exists(), "run folder", p)
        assert not cached(cache, "ekf_math.update")  # (the EKF's kernels come last: still to compile)
        p.send_signal(signal.SIGINT)
        p.wait(timeout=PATIENCE)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    rest = "".join(iter(lambda: err.get(timeout=PATIENCE), ""))
    assert p.returncode == 130, rest
    assert rest.strip().splitlines() == ["bulletrov: interrupted while compiling the numerical kernels, before the "
                                         "first step: nothing written (the kernels compiled so far are cached for the "
                                         "next run)"]
    assert not out.exists()  # nothing was written: the folder prepared for the run is gone
    assert not cached(cache, "ekf_math.update")  # it stopped at once, not after compiling the rest
    # what was compiled before Ctrl-C is loaded from the cache by the next process
    probe = ("from bulletrov.frames import quat_from_euler\n"
             "quat_from_euler(0.1, 0.2, 0.3)\n"
             "print(sum(quat_from_euler.stats.cache_hits.values()))\n")
    hits = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=PATIENCE)
    assert hits.returncode == 0 and int(hits.stdout) == 1, hits.stderr
    # the next run compiles the rest before its loop, and nothing inside it
    again = subprocess.run([*run, "--set", "simulation.duration=1"], env=env, capture_output=True, text=True,
                           timeout=PATIENCE)
    assert again.returncode == 0, again.stderr
    assert again.stderr.strip().splitlines() == ["bulletrov: compiling numerical kernels (cached afterwards)"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["kernels"] == "compiled" and summary["compile_time"] == 0.0
    assert cached(cache, "ekf_math.update") and cached(cache, "ekf_math.predict")
