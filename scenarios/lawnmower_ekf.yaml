# The lawn mower of lawnmower_current_los_b with the estimator in the loop: LOS B and the path
# controller read nav/estimate, an EKF fed by a USBL (1 Hz), a DVL over the flat seabed, a depth cell,
# a heading reference and an IMU, all with their default noise, each at its mount on Minerva.
vehicle: minerva
world: flat_seabed
environment: {current_ned: [0.0, 0.05, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 420, seed: 0}
output: {rate: 10}
sensors:
  - {type: usbl, rate: 1}
  - {type: dvl, rate: 5}
  - {type: depth, rate: 10}
  - {type: heading, rate: 10}
  - {type: imu, rate: 50}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: lawn_mower, length: 40, width: 10, legs: 4}}
    - {type: ekf, rate: 10, sensors: [sensors/usbl, sensors/dvl, sensors/depth, sensors/heading, sensors/imu]}
    - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5, inputs: {nav: nav/estimate}}
    - {type: path_controller, rate: 10, inputs: {nav: nav/estimate}}
