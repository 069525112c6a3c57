# Dynamic positioning (thesis Fig. 5.23): hold the start position and heading (north) against a
# 0.05 m/s current from the south (flowing north), DP PID of eq. 4.24 through the thruster model.
vehicle: minerva
world: open_water
engine: bullet
environment: {water_density: 1025, gravity: 9.81, current_ned: [0.05, 0.0, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 300, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/dp
  modules:
    - {type: dp, name: dp, rate: 10, setpoint: {position_ned: [0, 0, 5], heading_deg: 0}}
