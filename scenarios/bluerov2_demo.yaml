# Demo: the BlueROV2 Heavy (T200 datasheet thrust model) in fresh water, open loop: the four
# horizontals push forward (4 N of surge force) with a yaw moment (unequal RPM), the verticals are off.
# The horizontals sit 8.5 cm below the CG and the CB only 1 cm above it, so the surge thrust pitches the
# vehicle about 17 deg nose up; it settles at 0.13 m/s circling at 7 deg/s and climbs slowly (its
# pitched thrust outweighs its 0.98 N of excess weight). Both engines: `bulletrov compare bluerov2_demo`.
vehicle: bluerov2_heavy
world: open_water
engine: bullet
environment: {water_density: 1000, gravity: 9.82, current_ned: [0, 0, 0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 60, seed: 0}
# RPM per thruster 1..8 (horizontals 1-4: + pushes along its direction; verticals 5-8: + pushes up)
inputs: {rpm: [550, 700, -700, -550, 0, 0, 0, 0]}
