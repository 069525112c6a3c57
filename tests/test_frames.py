"""Frames: ENU<->NED and FLU<->FRD round trips (property tests) and golden values."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bulletrov import frames as f
from bulletrov.modifiers.ned import state_enu_from_ned, state_ned_from_enu

finite = st.floats(-1e4, 1e4, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
# pitch away from +-90 deg, where zyx Euler angles are singular
pitch = st.floats(-1.5, 1.5, allow_nan=False)
quat = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda q: sum(x * x for x in q) > 1e-3).map(
    lambda q: f.quat_normalize(np.array(q)))


def euler_ned_from_enu(rpy_enu_flu: np.ndarray) -> np.ndarray:
    """zyx Euler angles of FRD in NED from those of FLU in ENU (rad): yaw_ned = pi/2 - yaw_enu (wrapped),
    roll and pitch by the FLU -> FRD flip."""
    q_enu = f.quat_from_euler(float(rpy_enu_flu[0]), float(rpy_enu_flu[1]), float(rpy_enu_flu[2]))
    return f.euler_from_quat(f.quat_ned_frd_from_enu_flu(q_enu))


def same_rotation(qa: np.ndarray, qb: np.ndarray) -> bool:
    return abs(abs(float(np.dot(qa, qb))) - 1.0) < 1e-9


@given(vec3)
def test_position_round_trip(p):
    assert np.allclose(f.ned_to_enu(f.enu_to_ned(p)), p)
    assert np.allclose(f.enu_to_ned(p), f.R_NED_ENU @ p)


@given(vec3)
def test_body_vector_round_trip(v):
    assert np.allclose(f.frd_to_flu(f.flu_to_frd(v)), v)
    assert np.allclose(f.flu_to_frd(v), f.R_FLU_FRD @ v)


@given(quat)
def test_quaternion_round_trip(q):
    q2 = f.quat_enu_flu_from_ned_frd(f.quat_ned_frd_from_enu_flu(q))
    assert same_rotation(q, q2)


@given(quat, vec3)
def test_quaternion_conversion_is_the_frame_change(q_enu_flu, v_flu):
    """R_ned_frd v_frd must equal the NED form of R_enu_flu v_flu (same physical vector)."""
    q_ned_frd = f.quat_ned_frd_from_enu_flu(q_enu_flu)
    world_enu = f.quat_to_rotation(q_enu_flu) @ v_flu
    world_ned = f.quat_to_rotation(q_ned_frd) @ f.flu_to_frd(v_flu)
    assert np.allclose(f.enu_to_ned(world_enu), world_ned, atol=1e-9 * (1 + np.abs(v_flu).max()))


@given(angle, pitch, angle)
def test_euler_round_trip(roll, pitch_, yaw):
    rpy = np.array([roll, pitch_, yaw])
    back = euler_ned_from_enu(euler_ned_from_enu(rpy))  # the map is its own inverse
    assert same_rotation(f.quat_from_euler(*rpy), f.quat_from_euler(*back))
    e = f.euler_from_quat(f.quat_from_euler(roll, pitch_, yaw))
    assert same_rotation(f.quat_from_euler(*e), f.quat_from_euler(roll, pitch_, yaw))
    assert abs(e[1] - pitch_) < 1e-9


@given(quat, vec3, vec3, vec3)
@settings(max_examples=50)
def test_state_round_trip(q, p, v, w):
    x = np.concatenate([p, q, v, w])
    x2 = state_enu_from_ned(state_ned_from_enu(x))
    assert np.allclose(x2[[0, 1, 2, 7, 8, 9, 10, 11, 12]], x[[0, 1, 2, 7, 8, 9, 10, 11, 12]])
    assert same_rotation(x2[3:7], x[3:7])


@given(angle)
def test_level_yaw_golden_relation(yaw_enu):
    """Level vehicle: yaw_NED = pi/2 - yaw_ENU (wrapped), roll = pitch = 0."""
    rpy = euler_ned_from_enu(np.array([0.0, 0.0, yaw_enu]))
    assert abs(rpy[0]) < 1e-9 and abs(rpy[1]) < 1e-9
    assert abs(f.wrap_angle(rpy[2] - (math.pi / 2 - yaw_enu))) < 1e-9


def test_golden_values():
    # Heading north in NED = facing +y in ENU = yaw_ENU of 90 deg.
    assert np.allclose(euler_ned_from_enu(np.array([0.0, 0.0, math.pi / 2])), [0, 0, 0], atol=1e-12)
    # Heading east in NED (yaw 90 deg) = facing +x in ENU (yaw 0).
    assert np.allclose(euler_ned_from_enu(np.array([0.0, 0.0, 0.0])), [0, 0, math.pi / 2], atol=1e-12)
    # Nose up 10 deg: FLU pitch is -10 deg (rotation about the left axis), FRD pitch +10 deg.
    assert np.allclose(euler_ned_from_enu(np.radians([0.0, -10.0, 90.0])), np.radians([0, 10, 0]), atol=1e-12)
    # Starboard down 5 deg: roll +5 deg in both (the forward axis is shared). MORSE swapped roll and yaw.
    assert np.allclose(euler_ned_from_enu(np.radians([5.0, 0.0, 90.0])), np.radians([5, 0, 0]), atol=1e-12)
    # Positions: 1 m east, 2 m north, 3 m up -> N 2, E 1, D -3.
    assert np.allclose(f.enu_to_ned(np.array([1.0, 2.0, 3.0])), [2, 1, -3])
    # Quaternion of a 90 deg yaw in NED, as a rotation matrix: x_body (forward) points east.
    r = f.quat_to_rotation(f.quat_from_euler(0.0, 0.0, math.pi / 2))
    assert np.allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    # PyBullet quaternion order.
    assert np.allclose(f.quat_from_xyzw(np.array([0.1, 0.2, 0.3, 0.9])), [0.9, 0.1, 0.2, 0.3])


@given(quat)
def test_rotation_quaternion_round_trip(q):
    assert same_rotation(f.rotation_to_quat(f.quat_to_rotation(q)), q)
    r = f.quat_to_rotation(q)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12) and abs(np.linalg.det(r) - 1) < 1e-12


def test_quaternion_kinematics_integrates_a_constant_rate():
    q = np.array([1.0, 0.0, 0.0, 0.0])
    w = np.array([0.0, 0.0, 0.1])
    for _ in range(10000):  # 10 s of RK-free Euler with tiny steps
        q = f.quat_normalize(q + 1e-3 * f.quat_kinematics(q, w))
    assert abs(f.euler_from_quat(q)[2] - 1.0) < 1e-4


@given(quat, vec3, vec3)
def test_kinematics_matrix_is_eq_4_12(q, v, w):
    nu = np.concatenate([v, w])
    j = np.zeros((7, 6))  # J_q(q) = blockdiag(R(q), T_q(q))
    j[0:3, 0:3] = f.quat_to_rotation(q)
    w_, x, y, z = q
    j[3:7, 3:6] = 0.5 * np.array([[-x, -y, -z], [w_, -z, y], [z, w_, -x], [-y, x, w_]])  # T_q(q), eq. 2.83
    eta_dot = j @ nu
    assert np.allclose(eta_dot[:3], f.quat_to_rotation(q) @ v)
    assert np.allclose(eta_dot[3:], f.quat_kinematics(q, w), atol=1e-9)
    assert abs(q @ eta_dot[3:]) < 1e-9 * (1 + np.abs(w).max())  # keeps |q| = 1


def test_rotation_from_euler_and_euler_rates():
    """R(Theta) equals the quaternion route; Theta_dot = T(Theta) omega turns R as R_dot = R S(omega)."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        roll, pitch, yaw = rng.uniform(-1.2, 1.2, 3)
        omega = rng.normal(size=3)
        r = f.rotation_from_euler(roll, pitch, yaw)
        assert np.allclose(r, f.quat_to_rotation(f.quat_from_euler(roll, pitch, yaw)), atol=1e-12)
        h = 1e-6
        rates = f.euler_rate_matrix(roll, pitch) @ omega
        r_dot = (f.rotation_from_euler(*(np.array([roll, pitch, yaw]) + h * rates)) - r) / h
        assert np.allclose(r_dot, r @ f.skew(omega), atol=1e-5)
