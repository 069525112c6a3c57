# BlueROV2 Heavy (Blue Robotics; 8 x T200, vectored frame). Rigid body and hydrodynamics: the set
# identified on a Heavy by free-running pool tests, von Benzon et al. 2022 (J. Mar. Sci. Eng. 10, 1898,
# Table A1), see shared/reference/bluerov2-heavy.md. SI units, body FRD at the CO; the CO is the CG.
# Added mass and damping are entered as positive magnitudes (Fossen's coefficients are their negatives).
# Thrust model: the T200 as sold (Blue Robotics "T200 Public Performance Data", 16 V) through K_T;
# bluerov2_heavy_benchmark is the paper's command curve with its thruster dynamics.
name: bluerov2_heavy
urdf: ../urdf/bluerov2_heavy.urdf
mass: 13.5                        # kg, in air
inertia_co:                       # kg m^2 about the CO = CG (from CAD)
  - [0.26, 0.0, 0.0]
  - [0.0, 0.23, 0.0]
  - [0.0, 0.0, 0.37]
cog: [0.0, 0.0, 0.0]              # m
cob: [0.0, 0.0, -0.01]            # m: the CB 1 cm above the CG
# Buoyancy from the displaced volume, B = rho g V, so it follows the scenario's water: the paper's pool
# (fresh water, rho 1000, g 9.82) gives W - B = +0.98 N, slightly heavy, as identified; sea water
# (rho 1025, g 9.81) gives 2.3 N buoyant. The shipped BlueROV2 scenarios state fresh water, rho 1000.
volume: 0.0134                    # m^3
added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]     # kg, kg m^2
linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]          # N s/m, N m s/rad
quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5] # N s^2/m^2, N m s^2/rad^2
thrusters:
  # Geometry (allocation T = columns [d; r x d]); thrusters 1-4 the vectored horizontals at 45 deg,
  # 5-8 the verticals pushing up (-z) for a positive command.
  positions:                      # m, body FRD at the CO
    - [0.156, 0.111, 0.085]
    - [0.156, -0.111, 0.085]
    - [-0.156, 0.111, 0.085]
    - [-0.156, -0.111, 0.085]
    - [0.120, 0.218, 0.0]
    - [0.120, -0.218, 0.0]
    - [-0.120, 0.218, 0.0]
    - [-0.120, -0.218, 0.0]
  directions:                     # thrust direction for a positive command, body FRD (normalised)
    - [0.7071, -0.7071, 0.0]
    - [0.7071, 0.7071, 0.0]
    - [-0.7071, -0.7071, 0.0]
    - [-0.7071, 0.7071, 0.0]
    - [0.0, 0.0, -1.0]
    - [0.0, 0.0, -1.0]
    - [0.0, 0.0, -1.0]
    - [0.0, 0.0, -1.0]
  model: kt
  diameter: 0.076                 # m (T200 propeller)
  # T = K_T rho n^2 D^4 fitted by least squares to the datasheet's thrust and RPM at 16 V (fresh
  # water, rho 1000): forward 0.440 (points 0.416-0.444), reverse 0.353 (0.327-0.359). No K_T(J) curve
  # is published: K_T is held constant in J (bollard values) and the advance velocity plays no part.
  kt_forward: [0.0, 0.0, 0.0, 0.4395]
  kt_reverse: [0.0, 0.0, 0.0, 0.3534]
  advance_velocity: none
  # Datasheet maximum at 16 V: 3533 RPM forward (51.4 N), 3465 reverse (39.9 N). One limit per
  # thruster: 3533 RPM, which lets reverse reach 41.4 N (4 % above the table's 39.9 N).
  max_rpm: 3533
  loss_forward: [1, 1, 1, 1, 1, 1, 1, 1]   # the datasheet is the thruster itself: no installation loss
  loss_reverse: [1, 1, 1, 1, 1, 1, 1, 1]
# Sensor mounts (body FRD [m] from the CO; zyx Euler angles [deg] of the sensor axes). The camera sits
# behind the front dome of the electronics tube and looks ahead (its tilt servo at 0).
mounts:
  camera: {position: [0.19, 0.0, -0.02], euler_deg: [0, 0, 0]}
  dvl: {position: [-0.06, 0.0, 0.19], euler_deg: [0, 0, 0]}        # Water Linked A50, under the frame
  altimeter: {position: [0.10, 0.12, 0.18], euler_deg: [0, 0, 0]}  # Ping echo sounder, looking down
  imu: {position: [0.0, 0.0, -0.02], euler_deg: [0, 0, 0]}         # autopilot in the tube
  depth: {position: [-0.17, 0.05, -0.02], euler_deg: [0, 0, 0]}    # Bar30 in the rear end cap
  heading: {position: [0.0, 0.0, -0.02], euler_deg: [0, 0, 0]}
  usbl: {position: [-0.15, 0.0, -0.19], euler_deg: [0, 0, 0]}      # acoustic locator on top
  sonar: {position: [0.26, 0.0, 0.08], euler_deg: [0, -10, 0]}     # forward-looking multibeam on the front frame
# ArduSub SITL in the loop (bulletrov sitl, docs/ardusub.md). Frame vectored_6dof: ArduPilot's
# AP_Motors6DOF motor matrix for the Heavy, motor n on servo output n (the parameter file below sets
# SERVO1..8_FUNCTION to Motor1..8 and MOT_n_DIRECTION to 1). Signs: ArduSub's positive output of every
# motor pushes opposite to this file's positive thruster direction (motor 1: back and to starboard, the
# horizontals' directions here point forward; motors 5-8: down, the verticals here push up), which the
# wiring reverses: -1 each (checked against the motor matrix in tests/test_sitl.py).
ardusub:
  frame: vectored_6dof            # FRAME_CONFIG 2
  params: bluerov2_heavy.parm     # handed to SITL after its own sub.parm
  servos:
    - {servo: 1, thruster: 1, sign: -1}
    - {servo: 2, thruster: 2, sign: -1}
    - {servo: 3, thruster: 3, sign: -1}
    - {servo: 4, thruster: 4, sign: -1}
    - {servo: 5, thruster: 5, sign: -1}
    - {servo: 6, thruster: 6, sign: -1}
    - {servo: 7, thruster: 7, sign: -1}
    - {servo: 8, thruster: 8, sign: -1}
  # The T200's ESC and motor at 16 V (Blue Robotics "T200 Public Performance Data"): RPM at each PWM,
  # the dead band 1472-1528 us at rest; reverse RPM negative. Thrust then follows from K_T above.
  pwm_to_command:
    pwm_us: [1100, 1200, 1300, 1400, 1472, 1528, 1600, 1700, 1800, 1900]
    command: [-3465, -2865, -2140, -1246, 0, 0, 1237, 2129, 2888, 3533]
