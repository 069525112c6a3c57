"""Typed, strictly validated models of vehicle, world and scenario files.

Every problem with an input file becomes a :class:`~bulletrov.errors.ConfigError` naming the file and
the dotted key (``scenarios/x.yaml: initial.position_ned: expected 3 numbers, got 2``). Unknown keys
are errors. Relative paths resolve against the folder of the file that names them.
"""

from bulletrov.config.fleet import FleetScenario
from bulletrov.config.loading import (load_any, load_any_dict, load_scenario, load_scenario_dict, load_vehicle,
                                      load_world, read_yaml)
from bulletrov.config.overrides import apply_overrides, parse_override
from bulletrov.config.scenario import (CurrentConfig, EnvironmentConfig, GaussMarkovConfig, InitialConfig,
                                       InputsConfig, OutputConfig, Scenario, ScenarioConfig, ScheduleEntry,
                                       SimulationConfig)
from bulletrov.config.model import build_vehicle_model
from bulletrov.config.vehicle import ThrustersConfig, VehicleConfig

__all__ = ["CurrentConfig", "EnvironmentConfig", "FleetScenario", "GaussMarkovConfig", "InitialConfig", "InputsConfig", "OutputConfig",
           "Scenario", "ScenarioConfig", "ScheduleEntry", "SimulationConfig", "ThrustersConfig", "VehicleConfig",
           "apply_overrides", "build_vehicle_model", "load_any", "load_any_dict", "load_scenario", "load_scenario_dict", "load_vehicle", "load_world", "parse_override",
           "read_yaml"]
