"""Modifiers: functions applied to sensor values (frame conversion, noise, faults)."""
