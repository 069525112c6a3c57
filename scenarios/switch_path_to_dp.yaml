# A scheduled module switch: the path controller follows a straight line, and at t = 60 s the
# thrusters switch to the DP controller's topic, which holds the position and heading of that moment.
vehicle: minerva
world: open_water
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 120, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/path
  modules:
    - {type: planner, rate: 1, path: {type: straight, to_ned: [80, 0, 5], spacing: 5}}
    - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
    - {type: los_a, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5}
    - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_b}}
    - {type: dp, rate: 10, setpoint: {hold_at_switch: true}}
  switches:
    - {t: 60, thrusters: rpm/dp}
