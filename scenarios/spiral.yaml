# Spiral path (Table 4.2): a circle of 10 m radius to starboard, 5 m deeper per two turns, LOS B.
vehicle: minerva
world: open_water
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 320, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: spiral, radius: 10, turns: 2, depth_change: 5, spacing: 2}}
    - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
    - {type: los_a, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_b}}
    - {type: dp, rate: 10}
