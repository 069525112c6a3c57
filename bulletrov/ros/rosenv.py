"""Finding ROS 1 (rospy) for the live bridge.

ROS 1 comes from Debian's packages (docs/ros.md) in ``/usr/lib/python3/dist-packages``, which a virtual
environment of the same Python does not see: that folder is then appended to ``sys.path`` (after the
environment's own packages). ``BULLETROV_SYSTEM_ROS=0`` turns that off.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path
from types import ModuleType

from bulletrov.errors import ConfigError, excerpt

SYSTEM_PACKAGES = Path("/usr/lib/python3/dist-packages")
APT_LINE = ("apt-get install -y --no-install-recommends python3-roslaunch python3-rospy python3-rostopic "
            "python3-rosbag python3-std-msgs python3-geometry-msgs python3-nav-msgs python3-sensor-msgs "
            "python3-tf2-msgs python3-rosgraph-msgs")


def check_master_uri() -> None:
    """A ConfigError naming ``ROS_MASTER_URI`` unless it is unset or ``http://HOST[:PORT]`` (port 1..65535)."""
    from urllib.parse import urlsplit

    uri = os.environ.get("ROS_MASTER_URI")
    if uri is None:
        return
    try:
        p = urlsplit(uri.strip())
        good = p.scheme in ("http", "https") and bool(p.hostname) and (p.port is None or p.port >= 1)
    except ValueError:  # a port that is not a number or beyond 65535, a malformed address
        good = False
    if not good:
        raise ConfigError(f"expected http://HOST:PORT with a port number in 1..65535, got {excerpt(uri)}",
                          "environment", "ROS_MASTER_URI")


def import_rospy() -> ModuleType:
    """rospy, or a ConfigError saying what to install (or that ``ROS_MASTER_URI`` is malformed)."""
    check_master_uri()
    with contextlib.suppress(ImportError):
        import rospy

        return rospy
    use_system = os.environ.get("BULLETROV_SYSTEM_ROS", "1") not in ("0", "")
    if use_system and (SYSTEM_PACKAGES / "rospy").is_dir() and sys.version_info[:2] == _system_python():
        sys.path.append(str(SYSTEM_PACKAGES))
        with contextlib.suppress(ImportError):
            import rospy

            return rospy
    raise ConfigError(f"needs ROS 1 (rospy): on Debian, {APT_LINE}; then pip install 'bulletrov[ros]'",
                      "command line", "ros")


def _system_python() -> tuple[int, int]:
    """The version of the Python Debian's packages are built for (that of /usr/bin/python3)."""
    for p in sorted(Path("/usr/lib").glob("python3.*")):
        if (p / "lib-dynload").is_dir():
            major, minor = p.name[len("python"):].split(".")[:2]
            return int(major), int(minor)
    return (0, 0)
