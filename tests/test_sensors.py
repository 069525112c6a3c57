"""Pose and velocity sensors through the ENU->NED / FLU->FRD modifiers."""

import math

import numpy as np
import pytest

from bulletrov.sensors.base import Output, Sensor
from bulletrov.sensors.pose import PoseSensor
from bulletrov.sensors.velocity import VelocitySensor
from bulletrov.simulation import Simulation
from conftest import scenario


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_sensors_report_ned_frd(engine):
    """Heading east, pitched 5 deg up, moving forward and turning to starboard: same values on both engines."""
    s = scenario(initial={"position_ned": [10, -3, 7], "euler_deg": [2, 5, 90],
                          "velocity_body": [0.5, 0.1, 0.05, 0.01, 0.02, 0.1]})
    with Simulation(s, engine=engine) as sim:
        pose = PoseSensor(sim.engine).measure(sim.engine)
        vel = VelocitySensor(sim.engine).measure(sim.engine)
        assert np.allclose(pose["position"], [10, -3, 7], atol=1e-12)
        assert np.allclose(pose["euler"], np.radians([2, 5, 90]), atol=1e-12)
        assert np.allclose(vel["linear"], [0.5, 0.1, 0.05], atol=1e-12)
        assert np.allclose(vel["angular"], [0.01, 0.02, 0.1], atol=1e-12)
        if engine == "bullet":  # Bullet itself sees ENU: east is +x, the vehicle faces +x, up is +z
            x_enu = sim.engine.state_enu()
            assert np.allclose(x_enu[0:3], [-3, 10, -7], atol=1e-12)
        # after a second of motion, the sensors still agree with the logged state
        r = sim.run()
        x = sim.engine.state_ned()
        assert np.allclose(PoseSensor(sim.engine).measure(sim.engine)["position"], x[0:3])
        assert np.allclose(r.data[-1, 0:3], x[0:3])


def test_output_declarations_are_checked():
    with pytest.raises(TypeError):
        class Bad(Sensor):  # noqa: F811
            outputs = (Output("a", (3,), "m", "ned"), Output("a", (3,), "m", "ned"))
    with pytest.raises(TypeError):
        Output("x", (3,), "m", "north-ish")
