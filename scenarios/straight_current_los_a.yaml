# Thesis Fig. 5.22 (upper): straight line with a 0.05 m/s current to the north, LOS A.
vehicle: minerva
world: open_water
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 280, seed: 0}
output: {rate: 10}
environment: {current_ned: [0.05, 0.0, 0.0]}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: straight, to_ned: [0, 120, 5], spacing: 5}}
    - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
    - {type: los_a, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_a}}
    - {type: dp, rate: 10}
