"""The Dask glue of a sweep: a client (an existing scheduler, or an embedded local cluster) and the
loop that submits the runs and hands each finished one on as it arrives.

Resilience is Dask's: a task whose worker dies is re-run on another (up to the scheduler's
``allowed-failures``; then ``KilledWorker`` in its row). A run that fails by itself does not raise
(:mod:`bulletrov.batch.task`), so it is never retried.
"""

from __future__ import annotations

import itertools
import logging
import re
import socket
import sys
import uuid
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Iterable, Iterator

from bulletrov.batch.task import RunSpec, TaskResult, run_task
from bulletrov.errors import ConfigError, excerpt

if TYPE_CHECKING:
    from distributed import Client, LocalCluster

#: how long to wait for an existing scheduler to answer [s]
CONNECT_TIMEOUT = 10.0
#: Dask retries of a task that raised (a task raises only when something outside the run failed)
TASK_RETRIES = 1
#: runs submitted ahead per worker thread (and at least AHEAD_MIN): enough to keep every worker busy
AHEAD_PER_THREAD, AHEAD_MIN = 4, 16

_ADDRESS = re.compile(r"^(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def check_address(text: str) -> str:
    """A scheduler address ``tcp://HOST:PORT`` (or ``tls://``); ConfigError naming --scheduler."""
    m = _ADDRESS.match(text.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise ConfigError(f"expected tcp://HOST:PORT, got {excerpt(text)}", "command line", "--scheduler")
    return text.strip()


def _quiet() -> None:
    """Dask's own log lines (a lost worker, a closing connection) are not the sweep's output."""
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


@dataclass
class Connection:
    """A client, and the local cluster it was made for (None: an existing scheduler's)."""

    client: "Client"
    cluster: "LocalCluster | None" = None

    def close(self) -> None:
        """Close the client, and the local cluster if there is one."""
        try:
            self.client.close(timeout=10)
        finally:
            if self.cluster is not None:
                self.cluster.close(timeout=10)


def connect(scheduler: str | None, jobs: int) -> Connection:
    """A client of ``scheduler``, or of a new local cluster of ``jobs`` one-thread workers (forked on Linux)."""
    from distributed import Client, LocalCluster

    _quiet()
    if scheduler is None:
        if sys.platform == "linux":  # workers forked from here start in 0.2 s, spawned ones in 3 s or more
            import dask

            import bulletrov.batch.worker  # noqa: F401  (the run's modules, inherited by the forked workers)

            dask.config.set({"distributed.worker.multiprocessing-method": "fork"})
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL,
                               preload=["bulletrov.batch.worker"])  # a terminal's Ctrl-C is the client's
        return Connection(Client(cluster, set_as_default=False), cluster)
    address = check_address(scheduler)
    m = _ADDRESS.match(address)
    assert m is not None
    if m.group(1) == "tcp":  # a quick refusal beats waiting for the client's timeout
        host = m.group(2).strip("[]")
        try:
            socket.create_connection((host, int(m.group(3))), timeout=CONNECT_TIMEOUT).close()
        except OSError as e:
            raise ConfigError(f"no Dask scheduler answers at {address}: {e.strerror or e}", "command line",
                              "--scheduler") from None
    try:
        return Connection(Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False))
    except (OSError, TimeoutError) as e:
        raise ConfigError(f"cannot connect to the Dask scheduler at {address}: {e}", "command line",
                          "--scheduler") from None


def threads(client: "Client") -> int:
    """The worker threads the cluster has now."""
    try:
        return sum(client.nthreads().values())
    except Exception:  # the scheduler is going away: no count rather than a crash
        return 0


def run_all(client: "Client", specs: Iterable[tuple[Any, RunSpec]]) -> Iterator[tuple[Any, TaskResult]]:
    """Submit the (tag, spec) pairs and yield (tag, result) as each run finishes, in any order.

    At most :data:`AHEAD_PER_THREAD` per worker thread (and :data:`AHEAD_MIN`) are pending at any time. A
    task Dask could not complete comes back as an error row; closing the generator cancels the pending.
    """
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    pending = iter(specs)
    futures: dict[Any, Any] = {}
    submitted = 0
    ahead = max(AHEAD_MIN, AHEAD_PER_THREAD * threads(client))
    flow = as_completed(loop=client.loop)

    def submit(n: int) -> None:
        nonlocal submitted
        for tag, spec in itertools.islice(pending, n):
            fut = client.submit(run_task, spec, key=f"bulletrov-run-{token}-{submitted}", pure=False,
                                retries=TASK_RETRIES)
            futures[fut] = tag
            flow.add(fut)
            submitted += 1

    try:
        submit(ahead)
        for n, fut in enumerate(flow, start=1):
            tag = futures.pop(fut)
            if fut.status == "finished":
                result = fut.result()
            else:
                exc = fut.exception()
                result = TaskResult({"status": "error", "error": f"lost: {type(exc).__name__}: {exc}"})
            fut.release()
            if n % AHEAD_PER_THREAD == 0:  # workers may have joined (or left) an existing cluster
                ahead = max(AHEAD_MIN, AHEAD_PER_THREAD * threads(client))
            submit(ahead - len(futures))
            yield tag, result
    finally:
        if futures:
            client.cancel(list(futures), force=True)

