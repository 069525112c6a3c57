"""The EKF's models and steps as compiled kernels (pure functions; see :mod:`bulletrov.control.estimators`).

State x = [north, east, down, roll, pitch, yaw, u, v, w, p, q, r, current north, current east]
(the current a random walk, seen through a DVL's water track). Measurement models are numbered
(``MOUNT_POSITION`` ...) and take the sensor's mount point r [m] (body FRD) and its axes R_bs
(body-from-sensor rotation). Jacobians are central differences of these few-line models. Products and solves go through
:mod:`bulletrov.smallmat`, not BLAS, so that the estimate has the same bits compiled and interpreted.
"""

from __future__ import annotations

import numpy as np

from bulletrov._jit import kernel
from bulletrov.frames import cross, euler_from_quat, euler_rate_matrix, rotation_from_euler, rotation_to_quat, \
    wrap_angles
from bulletrov.smallmat import matmul, matvec, solve

N_STATES = 14

MOUNT_POSITION = 0  #: p + R r (pose, USBL)
BODY_EULER = 1  #: Theta (pose)
SENSOR_EULER = 2  #: Euler angles of R R_bs (heading reference)
MOUNT_VELOCITY_BODY = 3  #: v + omega x r (velocity sensor)
BODY_RATE = 4  #: omega (velocity sensor)
MOUNT_VELOCITY_SENSOR = 5  #: R_bs^T (v + omega x r) (DVL)
MOUNT_DEPTH = 6  #: (p + R r)_down (depth cell)
SENSOR_RATE = 7  #: R_bs^T omega (gyro)
MOUNT_WATER_VELOCITY_SENSOR = 8  #: R_bs^T (v + omega x r - R^T c) (DVL water track)


@kernel
def measure(model: int, x: np.ndarray, r: np.ndarray, r_bs: np.ndarray) -> np.ndarray:
    """The predicted measurement of a model at state x."""
    rot = rotation_from_euler(x[3], x[4], x[5])
    if model == MOUNT_POSITION:
        return x[0:3] + matvec(rot, r)
    if model == BODY_EULER:
        return x[3:6].copy()
    if model == SENSOR_EULER:
        return euler_from_quat(rotation_to_quat(np.ascontiguousarray(matmul(rot, r_bs))))
    if model == MOUNT_VELOCITY_BODY:
        return x[6:9] + cross(x[9:12], r)
    if model == BODY_RATE:
        return x[9:12].copy()
    if model == MOUNT_VELOCITY_SENSOR:
        return matvec(r_bs.T, x[6:9] + cross(x[9:12], r))
    if model == MOUNT_DEPTH:
        return np.array([x[2] + matvec(rot, r)[2]])
    if model == SENSOR_RATE:
        return matvec(r_bs.T, x[9:12])
    c = np.array([x[12], x[13], 0.0])  # MOUNT_WATER_VELOCITY_SENSOR
    return matvec(r_bs.T, x[6:9] + cross(x[9:12], r) - matvec(rot.T, c))


@kernel
def measure_jacobian(model: int, x: np.ndarray, r: np.ndarray, r_bs: np.ndarray, is_angle: bool) -> np.ndarray:
    """d measure / d x by central differences."""
    h = 1e-6
    m = measure(model, x, r, r_bs).shape[0]
    jac = np.zeros((m, N_STATES))
    for i in range(N_STATES):
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        d = measure(model, xp, r, r_bs) - measure(model, xm, r, r_bs)
        if is_angle:
            d = wrap_angles(d)
        jac[:, i] = d / (2.0 * h)
    return jac


@kernel
def process_step(x: np.ndarray, dt: float) -> np.ndarray:
    """x after dt: p_dot = R(Theta) v, Theta_dot = T(Theta) omega (forward Euler), velocities constant;
    angles wrapped."""
    out = x.copy()
    out[0:3] += dt * matvec(rotation_from_euler(x[3], x[4], x[5]), x[6:9])
    out[3:6] = wrap_angles(x[3:6] + dt * matvec(euler_rate_matrix(x[3], x[4]), x[9:12]))
    return out


@kernel
def predict(x: np.ndarray, p: np.ndarray, dt: float, q_diag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, P) propagated over dt with the process noise density q_diag (per state). The transition
    Jacobian: identity, dt R and dt T in the velocity columns, central differences in the angle columns."""
    h = 1e-6
    f = np.eye(N_STATES)
    f[0:3, 6:9] += dt * rotation_from_euler(x[3], x[4], x[5])
    f[3:6, 9:12] += dt * euler_rate_matrix(x[3], x[4])
    for i in range(3, 6):
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        d = process_step(xp, dt) - process_step(xm, dt)
        d[3:6] = wrap_angles(d[3:6])
        f[0:6, i] = d[0:6] / (2.0 * h)
    q = np.zeros((N_STATES, N_STATES))
    for i in range(N_STATES):
        q[i, i] = q_diag[i] * dt
    return process_step(x, dt), matmul(matmul(f, p), f.T) + q


@kernel
def update(x: np.ndarray, p: np.ndarray, z: np.ndarray, std: np.ndarray, model: int, is_angle: bool,
           r: np.ndarray, r_bs: np.ndarray, age: float) -> tuple[np.ndarray, np.ndarray]:
    """(x, P) corrected by measurement z of a model with noise std per component (Joseph form). A
    measurement taken ``age`` [s] ago is compared with the state carried back that far by the process
    model (a first-order latency compensation: the correction itself applies to the present)."""
    xm = process_step(x, -age) if age > 0.0 else x
    hj = measure_jacobian(model, xm, r, r_bs, is_angle)
    y = z - measure(model, xm, r, r_bs)
    if is_angle:
        y = wrap_angles(y)
    rm = np.diag(std * std)
    hp = matmul(hj, p)
    s = matmul(hp, hj.T) + rm
    k = solve(s, hp).T  # P H^T S^-1 (S and P symmetric)
    x_new = x + matvec(k, y)
    x_new[3:6] = wrap_angles(x_new[3:6])
    ikh = np.eye(N_STATES) - matmul(k, hj)
    return x_new, matmul(matmul(ikh, p), ikh.T) + matmul(matmul(k, rm), k.T)


#: sensor type -> output field -> (measurement model, is an angle, default std per component); a field is
#: used only from a sample flagged valid, except the DVL's water track (valid without bottom lock)
MODELS: dict[str, dict[str, tuple[int, bool, list[float]]]] = {
    "pose": {"position": (MOUNT_POSITION, False, [0.1] * 3), "euler": (BODY_EULER, True, [0.01] * 3)},
    "velocity": {"linear": (MOUNT_VELOCITY_BODY, False, [0.02] * 3), "angular": (BODY_RATE, False, [0.005] * 3)},
    "dvl": {"velocity": (MOUNT_VELOCITY_SENSOR, False, [0.01] * 3),
            "water_velocity": (MOUNT_WATER_VELOCITY_SENSOR, False, [0.02] * 3)},
    "depth": {"depth": (MOUNT_DEPTH, False, [0.02])},
    "heading": {"attitude": (SENSOR_EULER, True, [0.002, 0.002, 0.01])},
    "usbl": {"position": (MOUNT_POSITION, False, [0.5] * 3)},
    "imu": {"angular_rate": (SENSOR_RATE, False, [0.002] * 3)},
}
WITHOUT_LOCK = {("dvl", "water_velocity")}
