# Two ROVs on crossing lawn mowers in one world: rov1, a Minerva, surveys 40 m legs north-south at 5 m
# depth; rov2, a BlueROV2 Heavy, 20 m legs east-west at 7 m across the same area. Each has its own
# planner, LOS B guidance and path controller (gains derived from its own vehicle) on its own
# namespace of the bus (rov1/..., rov2/...).
world: open_water
engine: bullet
environment: {water_density: 1025, gravity: 9.81, current_ned: [0.0, 0.05, 0.0]}
simulation: {dt: 0.01, duration: 420, seed: 0}
output: {rate: 10}
vehicles:
  - name: rov1
    vehicle: minerva
    initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
    control:
      thrusters: rpm/path
      modules:
        - {type: planner, rate: 1, path: {type: lawn_mower, length: 40, width: 10, legs: 4}}
        - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
        - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.5, acceptance_radius: 2.0}
        - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_b}}
  - name: rov2
    vehicle: bluerov2_heavy
    initial: {position_ned: [10, -5, 7], euler_deg: [0, 0, 90]}
    control:
      thrusters: rpm/path
      modules:
        - {type: planner, rate: 1, path: {type: lawn_mower, length: 20, width: 5, legs: 4}}
        - {type: los_b, rate: 10, lookahead: 2.5, kd: 0.5, speed: 0.5, acceptance_radius: 1.0}
        - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_b}}
