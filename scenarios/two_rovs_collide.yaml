# Two Minervas in one world, driven head-on into each other (thrusters 4 and 5 at 1000 RPM, 12 m
# apart): Bullet resolves the collision between the two hulls; contacts.csv names both vehicles.
world: open_water
engine: bullet
environment: {water_density: 1025, gravity: 9.81}
simulation: {dt: 0.01, duration: 40, seed: 0}
output: {rate: 10}
vehicles:
  - name: rov1
    vehicle: minerva
    initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
    inputs: {rpm: [0, 0, 0, 1000, 1000]}
  - name: rov2
    vehicle: minerva
    initial: {position_ned: [12, 0, 5], euler_deg: [0, 0, 180]}
    inputs: {rpm: [0, 0, 0, 1000, 1000]}
