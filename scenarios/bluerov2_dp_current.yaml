# Dynamic positioning of the BlueROV2 Heavy (benchmark thrust model: normalised commands through the
# thrust curve and thruster dynamics) against a 0.1 m/s current from the south, in fresh water.
# No gains given: the DP derives them from the vehicle file (bulletrov.control.tuning; the values used
# are in the run's scenario.resolved.yaml). --set vehicle=bluerov2_heavy runs the T200 (K_T) variant.
vehicle: bluerov2_heavy_benchmark
world: open_water
engine: bullet
environment: {water_density: 1000, gravity: 9.82, current_ned: [0.1, 0.0, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 120, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/dp
  modules:
    - {type: dp, name: dp, rate: 10, setpoint: {position_ned: [0, 0, 5], heading_deg: 0}}
