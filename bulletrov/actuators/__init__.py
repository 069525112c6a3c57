"""Actuators: compute a body wrench each physics step (MORSE's FluidForces / ThrustForces)."""
