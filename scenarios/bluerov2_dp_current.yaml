# Dynamic positioning of the BlueROV2 Heavy (benchmark thrust model: normalised commands through the
# thrust curve and thruster dynamics) against a 0.1 m/s current from the south, in fresh water.
# Gains placed by hand on the linearised model per axis, m_eff x'' + d_l x' = tau with a PID, for a
# critically damped pair at w_n (kp = m_eff w_n^2, kd = 2 w_n m_eff - d_l, ki = kp w_n / 10):
#   north/east w_n = 1 rad/s: m_eff = 13.5 + 6.36 (surge) -> kp 20, kd 26; sway 20.6 -> the same gains
#   down w_n = 1 rad/s: m_eff = 13.5 + 18.68 = 32.2, d_l = 33 -> kp 32, kd 31
#   heading w_n = 1.5 rad/s: I_z + N_rdot = 0.592 -> kp 1.3, kd 1.8
# (explicit gains; gains derived from the vehicle file are a later step of issue 13).
vehicle: bluerov2_heavy_benchmark
world: open_water
engine: bullet
environment: {water_density: 1000, gravity: 9.82, current_ned: [0.1, 0.0, 0.0]}
initial: {position_ned: [0, 0, 5], euler_deg: [0, 0, 0], velocity_body: [0, 0, 0, 0, 0, 0]}
simulation: {dt: 0.01, duration: 120, seed: 0}
output: {rate: 10}
control:
  thrusters: rpm/dp
  modules:
    - type: dp
      name: dp
      rate: 10
      min_thrust: 0.05
      setpoint: {position_ned: [0, 0, 5], heading_deg: 0}
      gains:
        kp: [20.0, 20.0, 32.0, 1.3]
        kd: [26.0, 26.0, 31.0, 1.8]
        ki: [2.0, 2.0, 3.2, 0.2]
        integral_limit: [10.0, 10.0, 10.0, 1.0]
