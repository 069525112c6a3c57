# The BlueROV2 Heavy (T200 K_T model) flown as an ArduSub pilot would in ALT_HOLD, in fresh water with
# a 0.05 m/s current from the west: forward, lateral, throttle and yaw sticks in [-1, 1] (a replayed
# pilot), mixed by ArduSub's vectored_6dof table; depth held on the depth sensor while the throttle
# stick is centred, heading held while the yaw stick is centred, roll and pitch level. Hold gains are
# derived from the vehicle file. Sticks: cruise ahead, a turn to starboard, a sideways leg, a descent.
vehicle: bluerov2_heavy
world: open_water
environment: {water_density: 1000, gravity: 9.82, current_ned: [0.0, 0.05, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0]}
simulation: {dt: 0.01, duration: 60, seed: 0}
output: {rate: 10}
sensors:
  - {type: depth, rate: 10}
control:
  thrusters: rpm/ardusub
  modules:
    - type: pilot
      rate: 10
      schedule:
        - {t: 5, forward: 0.5}
        - {t: 20, forward: 0.5, yaw: 0.5}      # 22.5 deg/s for 4 s: about 90 deg to starboard
        - {t: 24, forward: 0.5}
        - {t: 35, lateral: 0.4}
        - {t: 45, throttle: -0.3}             # down
        - {t: 50}                             # sticks centred: hold here
    - {type: ardusub, rate: 10, mode: alt_hold, depth_sensor: sensors/depth}
