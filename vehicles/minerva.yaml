# ROV Minerva (SUB-Fighter 7500, Sperre AS 2003; NTNU AUR-Lab). Data: thesis appendix E and
# shared/reference/minerva.md. SI units, body FRD at the CO (centre of origin).
name: minerva
urdf: ../urdf/minerva.urdf
mass: 460.0                       # kg, in air
inertia_co:                       # kg m^2 about the CO (thesis M_RB, E.3); coupling m S(r_g) follows from cog
  - [105.26, 0.0, 0.0]
  - [0.0, 104.02, 0.0]
  - [0.0, 0.0, 50.31]
cog: [0.0, 0.0, 0.15]             # m from the CO (E.1)
cob: [0.0, 0.0, -0.12]            # m from the CO (E.1)
# 5 N positively buoyant: B = W + 5 N (thesis section 5.1.1; the listed 0.49 m^3 contradicts its own results)
buoyancy: 4517.6                  # N = 460 * 9.81 + 5
added_mass: [293, 302, 326, 52, 52, 57]          # E.4 (kg, kg m^2)
linear_damping: [29, 41, 254, 34, 59, 45]         # E.5
quadratic_damping: [292, 584, 635, 84, 148, 100]  # E.6
thrusters:
  diameter: 0.22                  # m, all thrusters
  kt_forward: [0.5, -0.66, -0.25, 0.24]    # K_T(J) for n > 0, highest power first (E.8)
  kt_reverse: [0.025, -0.28, 0.17, 0.15]   # K_T(J) for n < 0
  advance_velocity: surge         # the thesis' ROS model: V_a = u for every thruster
  # Not given in the thesis; its validation runs go up to 1200 RPM. 1500 RPM leaves headroom for
  # controllers while keeping the K_T fit near its measured range.
  max_rpm: 1500
  allocation:                     # E.7, rows X Y Z K M N, columns thrusters 1..5
    - [0.0,   0.0,  0.0,  0.985,  0.985]
    - [1.0,   0.0,  0.0, -0.174,  0.174]
    - [0.0,   1.0,  1.0,  0.0,    0.0]
    - [0.0,   0.20, -0.20, 0.0,   0.0]
    - [0.0,   0.0,  0.0,  0.0,    0.0]
    - [0.166, 0.0,  0.0,  0.335, -0.335]
  loss_forward: [1.04, 0.58, 0.58, 0.72, 0.72]   # Table E.1
  loss_reverse: [1.04, 0.58, 0.58, 0.53, 0.53]
# Sensor mounts (body FRD [m] from the CO; zyx Euler angles [deg] of the sensor axes). A camera looks
# along its x axis with image "up" towards -z; pitch -30 deg looks forward and down.
mounts:
  camera: {position: [0.75, 0.0, 0.05], euler_deg: [0, -30, 0]}
  dvl: {position: [-0.2, 0.0, 0.38], euler_deg: [0, 0, 0]}
  altimeter: {position: [0.3, 0.0, 0.38], euler_deg: [0, 0, 0]}
  imu: {position: [0.0, 0.0, 0.1], euler_deg: [0, 0, 0]}
  depth: {position: [-0.3, 0.2, 0.2], euler_deg: [0, 0, 0]}
  heading: {position: [0.0, 0.0, 0.0], euler_deg: [0, 0, 0]}
  usbl: {position: [-0.4, 0.0, -0.40], euler_deg: [0, 0, 0]}
  sonar: {position: [0.78, 0.0, 0.2], euler_deg: [0, -10, 0]}      # forward-looking multibeam, under the bow
