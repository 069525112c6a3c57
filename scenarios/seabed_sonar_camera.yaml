# Minerva closing on the pipeline of the default seabed (terrain 23-24 m deep here) at 19 m depth, with a
# forward-looking multibeam sonar and a camera; the altimeter reads 3.3 m at the start and 4.6 m at the
# end (the bottom falls away ahead). The sonar (Oculus M750d-like: 130 x 20 deg, 1-40 m, 512 beams;
# under the bow, 10 deg down) hears the bottom from where the lower edge of its aperture meets it, 10.6 m
# ahead at the start and 13.7 m at the end, the pipeline to port as a bright line with its acoustic
# shadow behind it, and rocks; the camera (320x240, forward and 30 deg down, lamps, ocean water) sees
# the pipeline cross its view. 15 s simulated: every file in a few seconds.
vehicle: minerva
world: seabed
engine: bullet
environment: {water_density: 1025, gravity: 9.81, current_ned: [0.0, 0.05, 0]}
initial: {position_ned: [-60, -22, 19], euler_deg: [0, 0, 60], velocity_body: [0.5, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 15, seed: 1}
inputs: {rpm: [0, 0, 0, 900, 900]}
output: {rate: 20}
sensors:
  - {type: sonar, name: fls, mount: sonar, rate: 5, preset: oculus_m750d}
  - {type: camera, name: front, mount: camera, rate: 5, width: 320, height: 240, fov_deg: 70,
     water: ocean, lamps: {power: 0.6, range: 4.0}, png: true, video: true}
  - {type: altimeter, rate: 10}
  - {type: depth, rate: 10}
