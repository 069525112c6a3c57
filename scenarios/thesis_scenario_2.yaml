# Thesis scenario 2 (listing 5.2): as scenario 1 with LOS A in the loop instead of LOS B.
vehicle: minerva
world: open_water
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 200, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: sine, length: 80, amplitude: 5, wavelength: 40, count: 200}}
    - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
    - {type: los_a, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_a}}
    - {type: dp, rate: 10}
