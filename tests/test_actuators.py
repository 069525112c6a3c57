"""Actuators besides the thrusters and the water: the tether, and a plug-in force model, on both engines."""

import math

import numpy as np
import pytest
import yaml

from bulletrov import Simulation
from bulletrov.cli import main
from conftest import scenario, stderr_lines

K, C_LINE = 200.0, 150.0  # tether stiffness [N/m], axial damping [N s/m]


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_a_tether_holds_the_vehicle_against_a_current(engine):
    """Anchored 2 m south, 2 m of line, 0.2 m/s of current to the north: at rest the line is stretched by
    the water's drag over its stiffness, X(c) / k = (X_u c + X_uu c^2) / k (neutral vehicle, line at the CO)."""
    s = scenario(vehicle={"base": "minerva", "buoyancy": 460 * 9.81}, simulation={"duration": 300},
                 environment={"current_ned": [0.2, 0, 0]},
                 actuators=[{"type": "tether", "anchor_ned": [-2, 0, 5], "length": 2.0, "stiffness": K,
                             "damping": C_LINE}])
    with Simulation(s, engine=engine) as sim:
        r = sim.run()
        d_lin, d_quad = sim.model.hydro.d_lin[0, 0], sim.model.hydro.d_quad[0, 0]
        tension = sim.engine.actuators[0].tension
    drag = d_lin * 0.2 + d_quad * 0.04
    assert r.error is None
    assert np.allclose(r.data[-1, 0:3], [drag / K, 0.0, 5.0], atol=2e-3)  # north of the anchor by 2 m + X / k
    assert math.isclose(tension, drag, rel_tol=0.01)
    assert np.max(np.abs(r.data[-500:, 7:13])) < 1e-3  # at rest
    assert math.isclose(r.column("tau_x")[-1], -drag, rel_tol=0.01)  # the line's pull is in the external wrench


def test_a_slack_tether_does_nothing():
    free = scenario(simulation={"duration": 20}, inputs={"rpm": [0, 0, 0, 700, 1000]})
    tied = scenario(simulation={"duration": 20}, inputs={"rpm": [0, 0, 0, 700, 1000]},
                    actuators=[{"type": "tether", "anchor_ned": [0, 0, 5], "length": 50.0, "stiffness": K}])
    with Simulation(free, engine="reference") as a, Simulation(tied, engine="reference") as b:
        ra, rb = a.run(), b.run()
    assert np.array_equal(ra.data, rb.data)


def test_a_plug_in_actuator_and_bad_entries(tmp_path, capsys):
    (tmp_path / "push.py").write_text(
        "import numpy as np\n"
        "from bulletrov.actuators.base import Actuator\n"
        "class Push(Actuator):\n"
        "    def wrench(self, x_ned, current_ned):\n"
        "        return np.array([float(self.params['x']), 0, 0, 0, 0, 0])\n")
    pushed = scenario(simulation={"duration": 30}, actuators=[{"type": str(tmp_path / "push.py") + ":Push", "x": 100}])
    wrench = scenario(simulation={"duration": 30}, inputs={"wrench_body": [100, 0, 0, 0, 0, 0]})
    with Simulation(pushed, engine="reference") as a, Simulation(wrench, engine="reference") as b:
        ra, rb = a.run(), b.run()
    assert np.allclose(ra.data, rb.data, rtol=0, atol=1e-12)  # the same as a body wrench of 100 N
    for entry, key in (({"type": "tether", "anchor_ned": [0, 0, 5], "length": -1, "stiffness": 1}, "actuators.0.length"),
                       ({"type": "rope"}, "actuators.0.type"),
                       ({"type": "tether", "anchor_ned": [0, 0], "length": 1, "stiffness": 1}, "actuators.0.anchor_ned")):
        path = tmp_path / "s.yaml"
        path.write_text(yaml.safe_dump({"simulation": {"duration": 1}, "actuators": [entry]}))
        assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
        err = stderr_lines(capsys.readouterr().err)
        assert len(err) == 1 and f": {key}: " in err[0], err
        assert not (tmp_path / "o").exists()
