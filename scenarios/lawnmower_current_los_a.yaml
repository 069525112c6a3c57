# Thesis Fig. 5.21b: lawn mower 40 m x 10 m, 0.05 m/s current to the east, path controller guided by
# LOS A (waypoint pairs switched by circle of acceptance, no sideslip compensation).
vehicle: minerva
world: open_water
environment: {current_ned: [0.0, 0.05, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 420, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: lawn_mower, length: 40, width: 10, legs: 4}}
    - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
    - {type: los_a, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5, acceptance_radius: 2.0}
    - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5, acceptance_radius: 2.0}
    - {type: path_controller, name: path_controller, rate: 10, inputs: {guidance: guidance/los_a}}
    - {type: dp, rate: 10}
