"""The scenario's ``ros:`` section (the ROS bridge; read by ``bulletrov ros`` and the bag recorder)."""

from __future__ import annotations

import re

from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, Number, Strict

_NAME = re.compile(r"^/?[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*$")


def check_ros_name(name: str, key: str) -> None:
    """A ROS graph resource name (``/rov/odom``, ``rov``): letters, digits, underscores, slashes."""
    if not _NAME.match(name):
        raise KeyProblem(key, f"{name!r} is not a ROS name (letters, digits, _ and /; starting with a letter)")


class RosConfig(Strict):
    """``ros:`` of a scenario: what the bridge publishes and subscribes besides its standard topics."""

    namespace: str = Field("/rov", description="topics of this vehicle: NS/odom, NS/sensors/NAME, NS/thrusters/rpm")
    rate: Number = Field(50.0, gt=0, description="odometry and tf rate [Hz] (must divide the physics step)")
    command_timeout: Number = Field(1.0, ge=0, description="thrusters stop this long after the last command "
                                                           "[s simulated]; 0: never")
    sync_period: Number = Field(0.1, gt=0, description="--sync: simulated time per external command [s]")
    sync_timeout: Number = Field(10.0, gt=0, description="--sync: wall time to wait for a command [s]")
    publish: dict[str, str] = Field(default_factory=dict, description="bus topic -> ROS topic")
    subscribe: dict[str, str] = Field(default_factory=dict, description="bus topic -> ROS topic")

    @model_validator(mode="after")
    def _check(self) -> "RosConfig":
        check_ros_name(self.namespace, "namespace")
        for section in ("publish", "subscribe"):
            for bus_topic, ros_topic in getattr(self, section).items():
                check_ros_name(ros_topic, f"{section}.{bus_topic}")
        return self

    @property
    def vehicle(self) -> str:
        """The namespace without slashes: the prefix of this vehicle's frames (``rov/base_link``)."""
        return self.namespace.strip("/").replace("/", "_") or "rov"

    def topic(self, name: str) -> str:
        """``NS/name`` (absolute)."""
        return "/" + "/".join(p for p in (self.namespace.strip("/"), name.strip("/")) if p)
