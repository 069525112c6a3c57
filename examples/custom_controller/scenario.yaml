# Runs the plug-in controller of my_controller.py (relative paths resolve against this folder):
#   bulletrov run examples/custom_controller/scenario.yaml
vehicle: minerva
world: open_water
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 120, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/custom
  modules:
    - {type: "my_controller.py:HeadingDepthHold", name: hold, rate: 10, heading_deg: 45, depth: 8,
       surge_force: 60}
