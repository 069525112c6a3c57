# Demo: Minerva on thrusters 4 and 5 at 700 and 1000 RPM (thesis Fig. 5.13): it speeds up and circles.
vehicle: minerva
world: open_water
engine: bullet
environment: {water_density: 1025, gravity: 9.81, current_ned: [0, 0, 0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 120, seed: 0}
inputs: {rpm: [0, 0, 0, 700, 1000]}
