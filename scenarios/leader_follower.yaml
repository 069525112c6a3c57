# A leader-follower pair: rov1 runs a lawn mower with LOS B; rov2 keeps station 6 m behind and 2 m to
# starboard of it (in rov1's heading frame), reading rov1's truth from the bus (/rov1/nav/truth) with
# the follow controller (DP on the moving station, the leader's velocity as damping reference).
world: open_water
engine: bullet
environment: {water_density: 1025, gravity: 9.81}
simulation: {dt: 0.01, duration: 240, seed: 0}
output: {rate: 10}
vehicles:
  - name: rov1
    vehicle: minerva
    initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
    control:
      thrusters: rpm/path
      modules:
        - {type: planner, rate: 1, path: {type: lawn_mower, length: 40, width: 10, legs: 3}}
        - {type: waypoint_publisher, rate: 10, acceptance_radius: 2.0}
        - {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0, speed: 0.4, acceptance_radius: 2.0}
        - {type: path_controller, rate: 10, inputs: {guidance: guidance/los_b}}
  - name: rov2
    vehicle: minerva
    initial: {position_ned: [-6, 2, 5], euler_deg: [0, 0, 0]}
    control:
      thrusters: rpm/follow
      modules:
        - {type: follow, rate: 10, leader: rov1, offset: [-6, 2, 0]}
