# Two BlueROV2 Heavies in one world, each flown by its own ArduSub SITL: `bulletrov sitl
# two_bluerov2_ardusub --ardusub PATH` starts instance 0 for rov1 (MAVLink tcp:127.0.0.1:5760, physics
# udp 9002) and instance 1 for rov2 (5770, 9012); the world steps a frame once both have sent theirs.
# At the surface 5 m apart over the flat bottom at 20 m, fresh water, each with its IMU (read by SITL
# at every step), depth sensor and altimeter (rng_1).
world: flat_seabed
engine: bullet
environment: {water_density: 1000, gravity: 9.82, current_ned: [0, 0, 0]}
simulation: {dt: 0.002, duration: 3600, seed: 0}
output: {rate: 50}
vehicles:
  - name: rov1
    vehicle: bluerov2_heavy
    initial: {position_ned: [0, 0, 0], euler_deg: [0, 0, 0]}
    sensors:
      - {type: imu, rate: 500}
      - {type: depth, rate: 10}
      - {type: altimeter, rate: 10}
  - name: rov2
    vehicle: bluerov2_heavy
    initial: {position_ned: [0, 5, 0], euler_deg: [0, 0, 0]}
    sensors:
      - {type: imu, rate: 500}
      - {type: depth, rate: 10}
      - {type: altimeter, rate: 10}
