"""A real rosmaster for the ROS tests: started on a free port of 127.0.0.1, stopped by its PID, and
`bulletrov ros` nodes run against it."""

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
    for _ in range(200):
        try:
            proxy.getPid("/test")
            break
        except OSError:
            time.sleep(0.05)
    else:
        master.kill()
        pytest.fail("rosmaster did not start")
    yield env
    master.send_signal(signal.SIGTERM)  # (it ignores SIGINT when started in the background)
    try:
        master.wait(timeout=10)
    except subprocess.TimeoutExpired:
        master.kill()
        master.wait()


def node(env, *args, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bulletrov", "ros", *args, "--no-plots"], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(p: subprocess.Popen, timeout: float = 120) -> tuple[int, str, str]:
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    return p.returncode, out, err
