"""Sensor types by name (the scenario's ``type:``)."""

from __future__ import annotations

from bulletrov.sensors.altimeter import AltimeterSensor
from bulletrov.sensors.base import Sensor
from bulletrov.sensors.camera import CameraSensor
from bulletrov.sensors.depth import DepthSensor
from bulletrov.sensors.dvl import DvlSensor
from bulletrov.sensors.heading import HeadingSensor
from bulletrov.sensors.imu import ImuSensor
from bulletrov.sensors.pose import PoseSensor
from bulletrov.sensors.usbl import UsblSensor
from bulletrov.sensors.velocity import VelocitySensor

SENSOR_TYPES: dict[str, type[Sensor]] = {
    cls.type_name: cls
    for cls in (PoseSensor, VelocitySensor, DepthSensor, ImuSensor, DvlSensor, AltimeterSensor, HeadingSensor,
                UsblSensor, CameraSensor)
}


def register_sensor(cls: type[Sensor]) -> type[Sensor]:
    """Add a sensor type (class decorator); its ``type_name`` becomes a scenario ``type:``."""
    if not cls.type_name or cls.type_name in SENSOR_TYPES:
        raise ValueError(f"sensor type name {cls.type_name!r} is empty or taken")
    SENSOR_TYPES[cls.type_name] = cls
    return cls
