# The BlueROV2 Heavy (T200 K_T model) on a lawn mower 20 m x 5 m in a 0.1 m/s current to the east,
# across its legs, in fresh water: path controller guided by LOS B (whole path, along-track switching,
# sideslip compensation). No gains given: the path controller derives them from the vehicle file.
vehicle: bluerov2_heavy
world: open_water
environment: {water_density: 1000, gravity: 9.82, current_ned: [0.0, 0.1, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 220, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: lawn_mower, length: 20, width: 5, legs: 4}}
    - {type: los_b, rate: 10, lookahead: 2.5, kd: 0.5, speed: 0.5, acceptance_radius: 1.0}
    - {type: path_controller, name: path_controller, rate: 10, inputs: {guidance: guidance/los_b}}
