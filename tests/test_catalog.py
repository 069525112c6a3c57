"""The catalog step: every ``type:`` resolved and every entry checked when the scenario loads (a one-line
error naming the file and the key, before anything is built); building only instantiates. The typed
module context. The registry mechanism behind engines, sensors, modules and actuators."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from bulletrov.config import load_any_dict, load_scenario_dict
from bulletrov.errors import ConfigError
from bulletrov.registry import Registry
from bulletrov.sensors.base import Sensor
from bulletrov.simulation import Simulation

PLUGIN = """
from pathlib import Path
from bulletrov.control import Module

Path(__file__).with_suffix(".imported").open("a").write("x")  # one x per import

class Recorder(Module):
    outputs = {"rpm": "rpm/rec"}

    def step(self, t, inputs):
        return {"rpm": [0.0] * self.context.n_thrusters}
"""

DP = {"type": "dp", "rate": 10}
CONTROL = {"thrusters": "rpm/dp", "modules": [DP]}

#: (scenario keys, the key the error names, words of its message): each was refused only when a
#: simulation was built before the catalog step, and is refused when the scenario loads now
AT_LOAD = {
    "module type": ({"control": {"modules": [{"type": "ekff"}]}}, "control.modules.0.type",
                    "unknown module type 'ekff' (did you mean 'ekf'?)"),
    "module entry": ({"control": {"modules": [{"name": "x"}]}}, "control.modules.0.type", "expected a mapping with a 'type'"),
    "module name": ({"control": {"thrusters": "rpm/dp", "modules": [DP, DP]}}, "control.modules.1.name",
                    "two modules named 'dp'"),
    "module rate": ({"control": {"modules": [{**DP, "rate": -1}]}}, "control.modules.0.rate", "positive number"),
    "module rate steps": ({"control": {"modules": [{**DP, "rate": 7}]}}, "control.modules.0.rate",
                          "does not divide the physics rate"),
    "input port": ({"control": {"modules": [{**DP, "inputs": {"navi": "nav/truth"}}]}}, "control.modules.0.inputs.navi",
                   "dp has no input port 'navi' (has: nav)"),
    "topic name": ({"control": {"modules": [{**DP, "outputs": {"rpm": ""}}]}}, "control.modules.0.outputs.rpm",
                   "a topic name is a non-empty string"),
    "params twice": ({"control": {"modules": [{**DP, "min_thrust": 1, "params": {"min_thrust": 2}}]}},
                     "control.modules.0.params.min_thrust", "given both in the entry and in its params"),
    "params model": ({"control": {"modules": [{**DP, "gainz": 1}]}}, "control.modules.0.gainz",
                     "unknown key (did you mean 'gains'?)"),
    "settings check": ({"control": {"modules": [{"type": "planner", "path": {"type": "waypoints", "file": "no.csv"}}]}},
                       "control.modules.0.path.file", "waypoint file not found"),
    "queued port": ({"control": {"modules": [{**DP, "queued": ["navi"]}]}}, "control.modules.0.queued.0",
                    "dp has no input port 'navi'"),
    "two publishers": ({"control": {"modules": [DP, {**DP, "name": "dp2"}]}}, "control.modules.1.outputs",
                       "dp2 and dp both publish on 'rpm/dp'"),
    "unpublished input": ({"control": {"modules": [{**DP, "inputs": {"nav": "nav/estimate"}}]}},
                          "control.modules.0.inputs.nav", "'nav/estimate', which nothing publishes"),
    "unpublished sensor": ({"control": {"modules": [{"type": "ekf", "sensors": ["sensors/dvl"]}]}},
                           "control.modules.0.sensors", "'sensors/dvl', which nothing publishes"),
    "thrusters topic": ({"control": {"thrusters": "rpm/pd", "modules": [DP]}}, "control.thrusters",
                        "the thrusters follow 'rpm/pd', which nothing publishes"),
    "switch module": ({"control": {**CONTROL, "switches": [{"t": 1, "module": "dq", "input": "nav", "topic": "nav/truth"}]}},
                      "control.switches.0.module", "no module named 'dq'"),
    "switch input": ({"control": {**CONTROL, "switches": [{"t": 1, "module": "dp", "input": "navi", "topic": "nav/truth"}]}},
                     "control.switches.0.input", "dp has no input 'navi'"),
    "switch topic": ({"control": {**CONTROL, "switches": [{"t": 1, "thrusters": "rpm/x"}]}},
                     "control.switches.0.thrusters", "the switch names 'rpm/x', which nothing publishes"),
    "another vehicle": ({"control": {"modules": [{**DP, "inputs": {"nav": "/rov2/nav/truth"}}]}},
                        "control.modules.0.inputs.nav", "no vehicle named 'rov2' (vehicles: this scenario has one"),
    "plug-in file": ({"control": {"modules": [{"type": "nothere.py:X"}]}}, "control.modules.0.type",
                     "plug-in file not found"),
    "plug-in import": ({"control": {"modules": [{"type": "broken.py:X"}]}}, "control.modules.0.type",
                       "cannot import plug-in 'broken.py:X': ModuleNotFoundError"),
    "plug-in class": ({"control": {"modules": [{"type": "plugin.py:Nope"}]}}, "control.modules.0.type",
                      "no class 'Nope' in plugin.py"),
    "plug-in base": ({"control": {"modules": [{"type": "plugin.py:Path"}]}}, "control.modules.0.type",
                     "is not a subclass of bulletrov.control.module.Module"),
    "actuator type": ({"actuators": [{"type": "tehter"}]}, "actuators.0.type",
                      "unknown actuator type 'tehter' (did you mean 'tether'?"),
    "actuator plug-in": ({"actuators": [{"type": "plugin.py:Recorder"}]}, "actuators.0.type",
                         "is not a subclass of bulletrov.actuators.base.Actuator"),
    "sensor type": ({"sensors": [{"type": "sonr"}]}, "sensors.0.type", "unknown sensor type 'sonr' (did you mean 'sonar'?"),
    "engine": ({"engine": "bulet"}, "engine", "unknown engine 'bulet' (did you mean 'bullet'?) (known: bullet, reference)"),
}


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "plugin.py").write_text(PLUGIN)
    (tmp_path / "broken.py").write_text("import nosuchmodule_xyz\n")
    return tmp_path


@pytest.mark.parametrize("case", sorted(AT_LOAD))
def test_a_bad_entry_is_refused_when_the_scenario_loads(folder, case):
    raw, key, words = AT_LOAD[case]
    with pytest.raises(ConfigError) as e:
        load_scenario_dict(copy.deepcopy({"simulation": {"duration": 1}, **raw}), folder / "s.yaml")
    assert e.value.key == key and words in e.value.message, (e.value.key, e.value.message)
    assert e.value.file == str(folder / "s.yaml")


def test_the_same_errors_for_a_vehicle_of_a_fleet(folder):
    raw = {"vehicles": [{"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 20, 5]},
                                        "control": {"modules": [{"type": "plugin.py:Nope"}]}}]}
    with pytest.raises(ConfigError) as e:
        load_any_dict(raw, folder / "s.yaml")
    assert e.value.key == "vehicles.1.control.modules.0.type" and "no class 'Nope'" in e.value.message


def test_a_plug_in_is_imported_when_the_scenario_loads_and_building_only_instantiates(folder):
    raw = {"simulation": {"duration": 0.2}, "control": {"thrusters": "rpm/rec", "modules": [{"type": "plugin.py:Recorder"}]}}
    scenario = load_scenario_dict(raw, folder / "s.yaml")
    assert (folder / "plugin.imported").read_text() == "x"
    with Simulation(scenario) as sim:
        sim.run()
        sim.reset()  # a new episode builds the modules again
        sim.run()
    assert (folder / "plugin.imported").read_text() == "x"


def test_modules_know_the_scenario_folder_the_sensors_and_the_fleet(folder):
    raw = {"simulation": {"duration": 0.2}, "sensors": [
        {"type": "depth", "rate": 10, "mount": {"position": [0.5, 0, 0.25]}},
        {"type": "dvl", "name": "dvl_fwd", "rate": 10, "mount": {"position": [1, 0, 0], "euler_deg": [0, 0, 90]}}],
           "control": {"thrusters": "rpm/rec", "modules": [{"type": "plugin.py:Recorder"}]}}
    with Simulation(load_scenario_dict(raw, folder / "s.yaml")) as sim:
        ctx = sim.control.modules[0].context
    assert ctx.base_dir == folder and ctx.vehicles == () and ctx.rate == 10.0
    assert [(s.name, s.type, s.topic) for s in ctx.sensors] == [("depth", "depth", "sensors/depth"),
                                                                 ("dvl_fwd", "dvl", "sensors/dvl_fwd")]
    dvl = ctx.sensor("sensors/dvl_fwd")
    assert np.allclose(dvl.position, [1, 0, 0]) and np.allclose(dvl.rotation @ [1, 0, 0], [0, 1, 0])  # yawed 90 deg
    assert np.allclose(ctx.sensor("sensors/depth").position, [0.5, 0, 0.25]) and ctx.sensor("sensors/x") is None
    assert ctx.vehicle is not None and ctx.vehicle.n_thrusters == ctx.n_thrusters == 5

    from bulletrov.fleet import Fleet

    fleet = {"simulation": {"duration": 0.2}, "vehicles": [
        {"name": "a"}, {"name": "b", "initial": {"position_ned": [0, 20, 5]},
                        "control": {"thrusters": "rpm/rec", "modules": [{"type": "plugin.py:Recorder"}]}}]}
    with Fleet(load_any_dict(fleet, folder / "s.yaml")) as f:
        assert f["b"].control.modules[0].context.vehicles == ("a", "b")


class Widget(Sensor):
    type_name = "widget"


def test_a_registry_names_the_closest_type_and_takes_classes_from_outside():
    reg = Registry("sensor type", "bulletrov.sensors.base:Sensor", {"pose": "bulletrov.sensors.pose:PoseSensor"},
                   schema="Config")
    assert "widget" not in reg and reg.names() == ["pose"]
    with pytest.raises(ConfigError) as e:
        reg.resolve("widgit", "s.yaml", "sensors.0.type")
    assert e.value.key == "sensors.0.type" and e.value.message == "unknown sensor type 'widgit' (known: pose)"
    assert reg.register(Widget) is Widget
    assert reg.resolve("widget", "s.yaml", "k") is Widget and reg.names() == ["pose", "widget"]
    assert "did you mean 'widget'?" in reg.unknown("widgit")
    assert reg["pose"].type_name == "pose" and reg.schema(Widget) is Widget.Config
    with pytest.raises(TypeError):
        reg.register(type("Other", (Sensor,), {"type_name": "widget"}))  # the name is taken
    with pytest.raises(TypeError):
        reg.register(type("NotASensor", (), {"type_name": "thing"}))
    with pytest.raises(ConfigError):  # sensors take no plug-ins
        reg.resolve("plugin.py:Widget", "s.yaml", "k")


@pytest.mark.parametrize("kind", ["ENGINES", "SENSORS", "MODULES", "ACTUATORS"])
def test_every_built_in_type_is_its_class(kind):
    import bulletrov.registry

    reg = getattr(bulletrov.registry, kind)
    for name in reg:
        cls = reg[name]
        assert issubclass(cls, reg.base) and (cls.name if kind == "ENGINES" else cls.type_name) == name
