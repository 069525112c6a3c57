# Minerva cruising over the default seabed 1-5 m above it (the altimeter reads 1.0-4.9 m over the 60 s,
# half the time below 1.8 m), a 320x240 camera looking forward
# and down (the vehicle's camera mount, pitched 30 deg down), ocean water, frames as PNG and MP4.
vehicle: minerva
world: seabed
engine: bullet
environment: {water_density: 1025, gravity: 9.81, current_ned: [0.0, 0.05, 0]}
initial: {position_ned: [-40, -20, 19], euler_deg: [0, 0, 20], velocity_body: [0.4, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 60, seed: 1}
inputs: {rpm: [0, 0, 0, 800, 800]}
output: {rate: 20}
sensors:
  - {type: camera, name: front, mount: camera, rate: 5, width: 320, height: 240, fov_deg: 70,
     water: ocean, lamps: {power: 0.6, range: 4.0}, png: true, video: true, depth_image: true}
  - {type: altimeter, rate: 10}
  - {type: depth, rate: 10}
