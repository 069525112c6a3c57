"""Sensors: read the engine's state in its native frames; modifiers turn the values into NED/FRD."""
