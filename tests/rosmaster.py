"""A real rosmaster for the ROS tests: started on a free port of 127.0.0.1, stopped by its PID, and
`bulletrov ros` nodes run against it.

No test guesses how long something takes: a test waits for the event it needs (the master answering,
a node subscribed), each wait with a generous bound (:data:`PATIENCE`) that only a hung process
reaches, and a node that waits for a command (``--wait``) is given as long (``ros.sync_timeout``)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client
from pathlib import Path

import pytest

PATIENCE = 600.0  #: [s] the bound of every wait: a loaded machine compiling kernels is slow, never this slow
#: ``--set`` of a node that waits for a command (``--wait``): the test sends it once the node is listening
WAIT_LONG = ("--set", f"ros.sync_timeout={PATIENCE:g}")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def ros_env(tmp_path_factory):
    """A rosmaster on 127.0.0.1 and the environment that points at it; stopped by its PID."""
    port = free_port()
    home = tmp_path_factory.mktemp("roshome")
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOME=str(home),
               ROS_LOG_DIR=str(home / "log"), PYTHONUNBUFFERED="1")
    master = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    proxy = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
    deadline = time.monotonic() + PATIENCE
    while True:
        try:
            proxy.getPid("/test")
            break
        except OSError:
            if master.poll() is not None or time.monotonic() > deadline:
                master.kill()
                pytest.fail("rosmaster did not start")
            time.sleep(0.05)
    yield env
    master.send_signal(signal.SIGTERM)  # (it ignores SIGINT when started in the background)
    try:
        master.wait(timeout=PATIENCE)
    except subprocess.TimeoutExpired:
        master.kill()
        master.wait()


def node(env, *args, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bulletrov", "ros", *args, "--no-plots"], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def subscribed(env, topic: str, p: subprocess.Popen, node_name: str = "") -> None:
    """Return once a node (named ``node_name...``, or any) subscribes to ``topic`` on the master (``p``,
    the process expected to, is up and listening); fails if ``p`` ends first or after :data:`PATIENCE`."""
    proxy = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
    deadline = time.monotonic() + PATIENCE
    while True:
        _, _, (_, subscriptions, _) = proxy.getSystemState("/test")
        if any(t == topic and any(n.startswith(node_name) for n in nodes) for t, nodes in subscriptions):
            return
        if p.poll() is not None:
            pytest.fail(f"the node ended before it subscribed to {topic}: {p.communicate()}")
        if time.monotonic() > deadline:
            pytest.fail(f"nothing subscribed to {topic} within {PATIENCE:g} s")
        time.sleep(0.1)


def echo_node(p: subprocess.Popen) -> str:
    """The node name of a ``rostopic`` process (``/rostopic_PID_...``)."""
    return f"/rostopic_{p.pid}_"


def until(condition, what: str) -> None:
    """Return once ``condition()`` holds; fails after :data:`PATIENCE`."""
    deadline = time.monotonic() + PATIENCE
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"{what} did not happen within {PATIENCE:g} s")
        time.sleep(0.1)


def finish(p: subprocess.Popen, timeout: float = PATIENCE) -> tuple[int, str, str]:
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    return p.returncode, out, err
