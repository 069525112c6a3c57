"""Sensor types by name (the scenario's ``type:``)."""

from __future__ import annotations

from bulletrov.sensors.altimeter import AltimeterSensor
from bulletrov.sensors.base import Sensor
from bulletrov.sensors.camera import CameraSensor, DepthCameraSensor
from bulletrov.sensors.depth import DepthSensor
from bulletrov.sensors.dvl import DvlSensor
from bulletrov.sensors.heading import HeadingSensor
from bulletrov.sensors.imu import ImuSensor
from bulletrov.sensors.pose import PoseSensor
from bulletrov.sensors.sonar import SonarSensor
from bulletrov.sensors.usbl import UsblSensor
from bulletrov.sensors.velocity import VelocitySensor

SENSOR_TYPES: dict[str, type[Sensor]] = {
    cls.type_name: cls
    for cls in (PoseSensor, VelocitySensor, DepthSensor, ImuSensor, DvlSensor, AltimeterSensor, HeadingSensor,
                UsblSensor, CameraSensor, DepthCameraSensor, SonarSensor)
}
