# Minerva over the flat seabed (20 m) with every navigation sensor on, at their default noise, mounted
# where the vehicle file says. A slow survey leg: 0.3 m/s forward at 12 m depth with a gentle turn.
vehicle: minerva
world: flat_seabed
engine: bullet
environment: {water_density: 1025, gravity: 9.81, current_ned: [0.05, 0.0, 0.0]}
initial: {position_ned: [0, 0, 12], euler_deg: [0, 0, 0], velocity_body: [0.3, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 120, seed: 42}
inputs:
  rpm: [0, 0, 0, 600, 620]
  schedule:
    - {t: 60, rpm: [0, 0, 0, 620, 600]}
output: {rate: 20}
sensors:
  - {type: imu, rate: 100}
  - {type: dvl, rate: 5}
  - {type: depth, rate: 10}
  - {type: altimeter, rate: 10}
  - {type: heading, rate: 20}
  - {type: usbl, rate: 1, transceiver_ned: [0, 0, 0]}
  - {type: pose, rate: 10, noise: {position: {std: 0.05}, euler: {std: 0.005}}}
  - {type: velocity, rate: 10, noise: {linear: {std: 0.01}, angular: {std: 0.002}}}
