"""bulletrov batch on a real local Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1, started here and stopped by their PIDs. The same rows as the embedded cluster; a worker
killed mid-sweep loses no run; Ctrl-C keeps the finished rows and ``--resume`` completes the rest."""

from __future__ import annotations

import csv
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bulletrov.cli import main
from conftest import stderr_lines

DASK = str(Path(sys.executable).with_name("dask"))
#: a 16-run sweep of short DP runs (about 0.4 s each here)
SWEEP = ["batch", "dp_current", "--set", "simulation.duration=60", "--vary", "environment.current_ned.1=uniform(0, 0.1)",
         "--samples", "16", "--design-seed", "7", "--no-progress", "--no-plots"]
#: columns that depend on the wall clock, not on the run
WALL = ("real_time_factor",)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A scheduler and workers as subprocesses (their output to a log file), stopped by PID."""

    def __init__(self, log: Path) -> None:
        self.log = open(log, "w")
        self.address = f"tcp://127.0.0.1:{free_port()}"
        self.scheduler = self._start([DASK, "scheduler", "--host", "127.0.0.1", "--port",
                                      self.address.rsplit(":", 1)[1], "--no-dashboard"])
        self.workers: list[subprocess.Popen] = []

    def _start(self, cmd: list[str]) -> subprocess.Popen:
        return subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    def add_worker(self) -> subprocess.Popen:
        w = self._start([DASK, "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                         "--no-dashboard", "--no-nanny"])
        self.workers.append(w)
        return w

    def wait_for_workers(self, n: int, timeout: float = 600) -> None:
        from distributed import Client

        with Client(self.address, timeout=timeout, set_as_default=False) as c:
            c.wait_for_workers(n, timeout=timeout)

    def alive(self) -> list[subprocess.Popen]:
        return [w for w in self.workers if w.poll() is None]

    def stop(self) -> None:
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=5)  # a worker may wait on a closing scheduler: no need to be patient
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()
        self.log.close()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask") / "cluster.log")
    try:
        c.add_worker()
        c.add_worker()
        c.wait_for_workers(2)
        yield c
    finally:
        c.stop()


@pytest.fixture
def two_workers(cluster):
    """The cluster with two living workers (a test before may have killed one)."""
    while len(cluster.alive()) < 2:
        cluster.add_worker()
    cluster.wait_for_workers(2)
    return cluster


def rows_of(folder: Path) -> list[dict[str, str]]:
    with open(folder / "batch.csv") as f:
        return list(csv.DictReader(f))


def figures(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """The rows without the wall-clock columns, in run order."""
    return sorted(({k: v for k, v in r.items() if k not in WALL} for r in rows), key=lambda r: int(r["run"]))


@pytest.fixture(scope="module")
def embedded(tmp_path_factory):
    """The sweep on the embedded local cluster (two worker processes): the reference rows."""
    out = tmp_path_factory.mktemp("embedded") / "b"
    assert main([*SWEEP, "--jobs", "2", "--out", str(out)]) == 0
    rows = rows_of(out)
    assert len(rows) == 16 and all(r["status"] == "ok" for r in rows)
    return figures(rows)


def client(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bulletrov", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)


def wait_rows(out: Path, n: int, proc: subprocess.Popen, timeout: float = 600) -> int:
    """Wait until batch.csv holds at least ``n`` rows (or the client ends); the count."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        have = len(rows_of(out)) if (out / "batch.csv").is_file() else 0
        if have >= n or proc.poll() is not None:
            return have
        time.sleep(0.05)
    raise AssertionError(f"no {n} rows in {out}/batch.csv after {timeout} s")


def test_a_sweep_on_a_dask_cluster_gives_the_rows_of_the_embedded_one(two_workers, embedded, tmp_path):
    out = tmp_path / "b"
    assert main([*SWEEP, "--scheduler", two_workers.address, "--out", str(out)]) == 0
    assert figures(rows_of(out)) == embedded
    values = [float(r["environment.current_ned.1"]) for r in embedded]
    assert len(set(values)) == 16 and all(0 <= v <= 0.1 for v in values)
    assert len({r["final_east"] for r in embedded}) > 1  # the runs differ


def test_a_worker_killed_mid_sweep_loses_no_run(two_workers, embedded, tmp_path):
    out = tmp_path / "b"
    proc = client([*SWEEP, "--scheduler", two_workers.address, "--out", str(out)])
    try:
        assert wait_rows(out, 3, proc) < 16, "the sweep ended before a worker could be killed"
        victim = two_workers.alive()[0]
        os.kill(victim.pid, signal.SIGKILL)
        victim.wait()
        _, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, err
    rows = rows_of(out)
    assert sorted(r["key"] for r in rows) == sorted(r["key"] for r in embedded)  # all 16, each once
    assert figures(rows) == embedded


def test_ctrl_c_keeps_the_finished_rows_and_resume_runs_the_rest(two_workers, embedded, tmp_path, capsys):
    out = tmp_path / "b"
    proc = client([*SWEEP, "--scheduler", two_workers.address, "--out", str(out)])
    try:
        assert wait_rows(out, 3, proc) < 16, "the sweep ended before it could be interrupted"
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130
    lines = stderr_lines(err)
    assert len(lines) == 1 and "interrupted" in lines[0] and "--resume" in lines[0], err
    kept = rows_of(out)
    assert 3 <= len(kept) < 16
    by_key = {r["key"]: r for r in embedded}
    assert all({k: v for k, v in r.items() if k not in WALL} == by_key[r["key"]] for r in kept)
    assert '"status": "interrupted"' in (out / "batch.json").read_text()
    capsys.readouterr()
    assert main([*SWEEP, "--scheduler", two_workers.address, "--out", str(out), "--resume"]) == 0
    assert f"({16 - len(kept)} run now" in capsys.readouterr().out
    assert figures(rows_of(out)) == embedded  # every run once, in run order


def test_a_run_that_kills_every_worker_it_lands_on_is_reported_not_retried_forever(tmp_path, capsys):
    """Dask re-runs a task whose worker died (allowed-failures, 3 by default), then gives up: the run's
    row says it was lost, the other runs finish, exit 1."""
    (tmp_path / "crash.py").write_text(
        "import os\n"
        "from bulletrov.control import Module\n"
        "class X(Module):\n"
        "    outputs = {'rpm': 'rpm/x'}\n"
        "    def step(self, t, inputs):\n"
        "        if self.params.get('crash') and t > 0.5:\n"
        "            os._exit(3)  # the worker process dies with the run\n"
        "        return {'rpm': [0, 0, 0, 500, 500]}\n")
    (tmp_path / "s.yaml").write_text("simulation: {duration: 1}\ncontrol:\n  thrusters: rpm/x\n"
                                     "  modules: [{type: crash.py:X, rate: 10, crash: false}]\n")
    out = tmp_path / "b"
    assert main(["batch", str(tmp_path / "s.yaml"), "--vary", "control.modules.0.crash=[false, true, false]",
                 "--out", str(out), "--no-progress", "--no-plots"]) == 1
    rows = rows_of(out)
    assert [r["status"] for r in rows] == ["ok", "error", "ok"]
    assert rows[1]["error"].startswith("lost: KilledWorker"), rows[1]["error"]
