# Demo: the BlueROV2 Heavy with the benchmark thrust model (von Benzon et al. 2022: normalised command
# through the thrust curve and third-order thruster dynamics) in fresh water, open loop: horizontals
# forward with a yaw moment, as bluerov2_demo. Inputs and the command_1..8 columns are normalised
# commands (ArduSub PWM = 1500 + 400 c us).
vehicle: bluerov2_heavy_benchmark
world: open_water
engine: bullet
environment: {water_density: 1000, gravity: 9.82, current_ned: [0, 0, 0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 60, seed: 0}
inputs: {command: [0.11, 0.15, -0.15, -0.11, 0, 0, 0, 0]}
