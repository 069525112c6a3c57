"""The scenario's ``control:`` section: the modules on the bus, the thruster topic, the switches.

Each module entry is checked at load by :mod:`bulletrov.config.catalog` against its class (its ports,
its ``Params``); the control system (:mod:`bulletrov.control.system`) runs them.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, NonNegative, Number, Strict

#: the keys of a module entry that are not its parameters
COMMON_KEYS = {"type", "name", "rate", "inputs", "outputs", "queued"}


class SwitchConfig(Strict):
    """``{t, thrusters: TOPIC}`` or ``{t, module: NAME, input: PORT, topic: TOPIC}``."""

    t: Number
    thrusters: str | None = None
    module: str | None = None
    input: str | None = None
    topic: str | None = None

    @model_validator(mode="after")
    def _check(self) -> "SwitchConfig":
        if (self.thrusters is None) == (self.module is None):
            raise KeyProblem("thrusters", "a switch sets either 'thrusters' or 'module' + 'input' + 'topic'")
        if self.module is not None and (self.input is None or self.topic is None):
            raise KeyProblem("input", "a module switch needs 'input' and 'topic'")
        return self


class ControlConfig(Strict):
    thrusters: str | None = Field(None, description="topic whose RPM drives the thrusters")
    modules: list[dict[str, Any]] = Field(default_factory=list)
    switches: list[SwitchConfig] = Field(default_factory=list)
    external: list[str] = Field(default_factory=list, description="topics published from outside the "
                                "scenario (Simulation.publish, a ROS node): modules may read them")
    tick_timeout: NonNegative = Field(10.0, description="the longest one module's tick may take [s of wall time]; "
                                      "0: no limit")
