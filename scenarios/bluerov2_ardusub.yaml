# ArduSub SITL flies the BlueROV2 Heavy: `bulletrov sitl bluerov2_ardusub --ardusub PATH/TO/ardusub`
# (docs/ardusub.md). The Heavy at the surface over a flat bottom at 20 m, in fresh water (the paper's
# pool: 0.98 N heavy), with the sensors of a Heavy: its IMU (read by SITL at every physics step), the
# Bar30 depth sensor, a Ping altimeter and a Water Linked DVL (SITL's rangefinders rng_1, rng_2), and
# the forward camera. The run lasts until SITL stops (or the duration below, an hour of simulated time).
vehicle: bluerov2_heavy
world: flat_seabed
engine: bullet
environment: {water_density: 1000, gravity: 9.82, current_ned: [0, 0, 0]}
initial: {position_ned: [0, 0, 0], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
# 1 ms steps: one step per SITL frame (SITL adapts its frame rate to the physics, here 1000 Hz)
simulation: {dt: 0.001, duration: 3600, seed: 0}
output: {rate: 50}
sensors:
  - {type: imu, rate: 1000}
  - {type: depth, rate: 10}
  - {type: altimeter, rate: 10}
  - {type: dvl, rate: 5}
  - {type: camera, name: front, mount: camera, rate: 2, width: 320, height: 240, fov_deg: 80,
     water: ocean, lamps: {power: 0.6, range: 4.0}, png: true}
