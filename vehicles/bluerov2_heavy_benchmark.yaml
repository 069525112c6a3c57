# BlueROV2 Heavy as in the benchmark simulator of von Benzon et al. 2022: the same vehicle with the
# paper's thrust model, a normalised command c in [-1, 1] (ArduSub PWM = 1500 + 400 c us) through its
# thrust curve (eq. 18) and thruster dynamics (eq. 19). Columns and inputs are commands, not RPM.
name: bluerov2_heavy_benchmark
base: bluerov2_heavy
thrusters:
  model: command                  # the K_T keys of the base stay and are unused
  command:
    # F(c) = -140.3 c^9 + 389.9 c^7 - 404.1 c^5 + 176.0 c^3 + 8.9 c [N]; F(1) = 30.4 N (its maximum,
    # 30.6 N, lies at c = 0.97: allocation inverts the rising branch)
    polynomial: [-140.3, 0.0, 389.9, 0.0, -404.1, 0.0, 176.0, 0.0, 8.9, 0.0]
    limit: 1.0
    dynamics:                     # K(s) = (6136 s + 108700) / (s^3 + 89 s^2 + 9258 s + 108700), unit DC gain
      numerator: [6136.0, 108700.0]
      denominator: [1.0, 89.0, 9258.0, 108700.0]
# ArduSub SITL: the paper's command is ArduSub's normalised output itself, c = (PWM - 1500) / 400
ardusub:
  pwm_to_command: {pwm_us: [1100, 1900], command: [-1.0, 1.0]}
