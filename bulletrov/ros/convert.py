"""Simulation data as ROS message fields (pure: no ROS import; plain nested dicts of ROS field names).

Frames follow REP-103/105 as MAVROS does for ArduSub: ``odom`` is ENU, ``NAME/base_link`` FLU, with the
simulator's NED and FRD frames beside them as static transforms (``odom_ned``, ``NAME/base_link_frd``).
A sensor's measurements are in its frame ``NAME/SENSOR_link`` (its mounted axes turned to x forward,
y left, z up). Every builder returns ``(type_name, fields)``, ``fields`` a dict that
:mod:`bulletrov.ros.messages` turns into a message; stamps are simulated seconds (float).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from bulletrov.frames import (quat_enu_flu_from_ned_frd, quat_from_euler, quat_multiply, quat_ned_frd_from_enu_flu,
                              rotation_to_quat)

Fields = dict[str, Any]
SQRT_HALF = math.sqrt(0.5)
#: (w, x, y, z) of NED in ENU, and of FRD in FLU (a half turn about x)
Q_ENU_NED = np.array([0.0, SQRT_HALF, SQRT_HALF, 0.0])
Q_FLU_FRD = np.array([0.0, 1.0, 0.0, 0.0])
#: sensor axes (FRD-like) -> ROS sensor axes (FLU-like), as a rotation matrix
R_FLU_FRD = np.diag([1.0, -1.0, -1.0])


def ned_to_enu(v: np.ndarray) -> list[float]:
    return [float(v[1]), float(v[0]), -float(v[2])]


def frd_to_flu(v: np.ndarray) -> list[float]:
    return [float(v[0]), -float(v[1]), -float(v[2])]


def header(stamp: float, frame_id: str) -> Fields:
    return {"stamp": float(stamp), "frame_id": frame_id}


def xyz(v: Any) -> Fields:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def quaternion(q_wxyz: np.ndarray) -> Fields:
    return {"x": float(q_wxyz[1]), "y": float(q_wxyz[2]), "z": float(q_wxyz[3]), "w": float(q_wxyz[0])}


def diagonal_covariance(variances: Any, size: int = 3) -> tuple[float, ...]:
    """Row-major size x size covariance of diagonal ``variances`` (NaN: unknown, -1 first, as sensor_msgs)."""
    if isinstance(variances, (int, float)):
        return _diagonal((float(variances),) * size)
    v = np.asarray(variances, dtype=float).ravel().tolist()
    if len(v) == 1:
        v = v * size
    elif len(v) != size:
        raise ValueError(f"{len(v)} variances for a {size} x {size} covariance")
    return _diagonal(tuple(v))


@functools.lru_cache(maxsize=256)
def _diagonal(v: tuple[float, ...]) -> tuple[float, ...]:
    size = len(v)
    m = np.zeros((size, size))
    np.fill_diagonal(m, v)
    if not all(math.isfinite(x) for x in v):
        m[:] = 0.0
        m[0, 0] = -1.0
    return tuple(m.ravel().tolist())


def sensor_rotation_flu(r_body_sensor: np.ndarray) -> np.ndarray:
    """(w x y z) of the ROS sensor frame in base_link: R_flu_frd R_body_sensor R_frd_flu."""
    return rotation_to_quat(np.ascontiguousarray(R_FLU_FRD @ r_body_sensor @ R_FLU_FRD))


# -- state ---------------------------------------------------------------------------------------------
def odometry(t: float, x: np.ndarray, name: str, pose_var: float = 0.0, twist_var: float = 0.0) -> tuple[str, Fields]:
    """nav_msgs/Odometry of the 13-state ``x``: pose in ``odom`` (ENU), twist in ``NAME/base_link`` (FLU)."""
    q_enu_flu = quat_enu_flu_from_ned_frd(np.ascontiguousarray(x[3:7]))
    return "nav_msgs/Odometry", {
        "header": header(t, "odom"), "child_frame_id": f"{name}/base_link",
        "pose": {"pose": {"position": xyz(ned_to_enu(x[0:3])), "orientation": quaternion(q_enu_flu)},
                 "covariance": diagonal_covariance(pose_var, 6)},
        "twist": {"twist": {"linear": xyz(frd_to_flu(x[7:10])), "angular": xyz(frd_to_flu(x[10:13]))},
                  "covariance": diagonal_covariance(twist_var, 6)},
    }


def state_from_odometry(msg: Any) -> np.ndarray:
    """The 13-state (p NED, q NED/FRD, nu FRD) of a nav_msgs/Odometry object (pose ENU, twist FLU)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return np.concatenate([[p.y, p.x, -p.z], quat_ned_frd_from_enu_flu(np.array([q.w, q.x, q.y, q.z])),
                           [v.x, -v.y, -v.z, w.x, -w.y, -w.z]])


def transform(t: float, parent: str, child: str, translation: Any, q_wxyz: np.ndarray) -> Fields:
    """geometry_msgs/TransformStamped fields."""
    return {"header": header(t, parent), "child_frame_id": child,
            "transform": {"translation": xyz(translation), "rotation": quaternion(q_wxyz)}}


def body_transform(t: float, x: np.ndarray, name: str) -> Fields:
    """odom -> NAME/base_link of the 13-state ``x``."""
    return transform(t, "odom", f"{name}/base_link", ned_to_enu(x[0:3]),
                     quat_enu_flu_from_ned_frd(np.ascontiguousarray(x[3:7])))


def static_transforms(name: str, mounts: dict[str, tuple[np.ndarray, np.ndarray]]) -> list[Fields]:
    """The NED/FRD frames beside the ROS ones, and each sensor's frame (position FRD [m], R body <- sensor)."""
    out = [transform(0.0, "odom", "odom_ned", [0, 0, 0], Q_ENU_NED),
           transform(0.0, f"{name}/base_link", f"{name}/base_link_frd", [0, 0, 0], Q_FLU_FRD)]
    for sensor, (position, r_body_sensor) in mounts.items():
        out.append(transform(0.0, f"{name}/base_link", f"{name}/{sensor}_link", frd_to_flu(position),
                             sensor_rotation_flu(np.asarray(r_body_sensor, dtype=float))))
    return out


def merge_transforms(known: dict[str, Fields], transforms: list[Fields]) -> list[Fields]:
    """Add ``transforms`` to ``known`` (by child frame: a frame given again takes the new value); all of them."""
    for tf in transforms:
        known[tf["child_frame_id"]] = tf
    return list(known.values())


def clock(t: float) -> tuple[str, Fields]:
    return "rosgraph_msgs/Clock", {"clock": float(t)}


# -- sensors -------------------------------------------------------------------------------------------
def imu(t: float, frame: str, specific_force: np.ndarray, angular_rate: np.ndarray, accel_var: Any,
        gyro_var: Any) -> tuple[str, Fields]:
    """sensor_msgs/Imu without orientation: specific force and rate in the sensor frame turned to FLU."""
    return "sensor_msgs/Imu", {
        "header": header(t, frame), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": [-1.0] + [0.0] * 8,
        "angular_velocity": xyz(frd_to_flu(angular_rate)), "angular_velocity_covariance": diagonal_covariance(gyro_var),
        "linear_acceleration": xyz(frd_to_flu(specific_force)),
        "linear_acceleration_covariance": diagonal_covariance(accel_var),
    }


def heading(t: float, frame: str, euler_ned_frd: np.ndarray, var: Any) -> tuple[str, Fields]:
    """sensor_msgs/Imu with the orientation only (an AHRS): the sensor frame in ENU, rates unknown."""
    q_ned_s = quat_from_euler(float(euler_ned_frd[0]), float(euler_ned_frd[1]), float(euler_ned_frd[2]))
    q = quat_multiply(quat_multiply(Q_ENU_NED, q_ned_s), Q_FLU_FRD)
    return "sensor_msgs/Imu", {
        "header": header(t, frame), "orientation": quaternion(q), "orientation_covariance": diagonal_covariance(var),
        "angular_velocity": xyz([0, 0, 0]), "angular_velocity_covariance": [-1.0] + [0.0] * 8,
        "linear_acceleration": xyz([0, 0, 0]), "linear_acceleration_covariance": [-1.0] + [0.0] * 8,
    }


def fluid_pressure(t: float, frame: str, pressure_pa: float, var: float) -> tuple[str, Fields]:
    return "sensor_msgs/FluidPressure", {"header": header(t, frame), "fluid_pressure": float(pressure_pa),
                                         "variance": float(var)}


def range_msg(t: float, frame: str, value: float, min_range: float, max_range: float,
              fov_rad: float = 0.05) -> tuple[str, Fields]:
    """sensor_msgs/Range (ULTRASOUND) of a depth below the vehicle or an altitude (NaN: +inf, no return)."""
    return "sensor_msgs/Range", {"header": header(t, frame), "radiation_type": 0, "field_of_view": float(fov_rad),
                                 "min_range": float(min_range), "max_range": float(max_range),
                                 "range": float(value) if math.isfinite(value) else math.inf}


def twist_with_covariance(t: float, frame: str, velocity_sensor: np.ndarray, var: Any) -> tuple[str, Fields]:
    """geometry_msgs/TwistWithCovarianceStamped of a DVL's bottom-track velocity in its frame (FLU axes)."""
    v = np.asarray(var, dtype=float) * np.ones(3)
    cov = np.zeros((6, 6))
    cov[:3, :3] = np.diag(v)
    cov[3:, 3:] = np.diag([-1.0, -1.0, -1.0])  # no angular part
    return "geometry_msgs/TwistWithCovarianceStamped", {
        "header": header(t, frame),
        "twist": {"twist": {"linear": xyz(frd_to_flu(velocity_sensor)), "angular": xyz([0, 0, 0])},
                  "covariance": cov.ravel().tolist()}}


def point(t: float, frame: str, p_enu: Any) -> tuple[str, Fields]:
    return "geometry_msgs/PointStamped", {"header": header(t, frame), "point": xyz(p_enu)}


def contacts_state(t: float, name: str, contacts: list[tuple[str, list[float], float]]) -> tuple[str, Fields]:
    """gazebo_msgs/ContactsState of one step's contacts ``[(other body, point ENU [m], normal force [N])]``: a
    ContactState per body touched, the normal forces (no direction) in ``info`` (``normal_force_N: f1 ...``)."""
    bodies: dict[str, list[tuple[list[float], float]]] = {}
    for body, p_enu, force in contacts:
        bodies.setdefault(body, []).append((p_enu, force))
    states = [{"info": "normal_force_N: " + " ".join(f"{f:.6g}" for _, f in points),
               "collision1_name": f"{name}/base_link", "collision2_name": body,
               "contact_positions": [xyz(p) for p, _ in points]} for body, points in bodies.items()]
    return "gazebo_msgs/ContactsState", {"header": header(t, "odom"), "states": states}


def vector3(t: float, frame: str, v: Any) -> tuple[str, Fields]:
    return "geometry_msgs/Vector3Stamped", {"header": header(t, frame), "vector": xyz(v)}


def wrench(t: float, frame: str, force: Any, torque: Any) -> tuple[str, Fields]:
    return "geometry_msgs/WrenchStamped", {"header": header(t, frame), "wrench": {"force": xyz(force),
                                                                                     "torque": xyz(torque)}}


def float_array(values: Any) -> tuple[str, Fields]:
    """std_msgs/Float64MultiArray of a flat list (one dimension, labelled)."""
    data = [float(v) for v in np.ravel(values)]
    return "std_msgs/Float64MultiArray", {
        "layout": {"dim": [{"label": "values", "size": len(data), "stride": len(data)}], "data_offset": 0},
        "data": data}


def image(t: float, frame: str, pixels: np.ndarray) -> tuple[str, Fields]:
    """sensor_msgs/Image of an (h, w, 3) uint8 array (rgb8), (h, w) uint8 (mono8) or (h, w) float (32FC1)."""
    h, w = int(pixels.shape[0]), int(pixels.shape[1])
    if pixels.ndim == 3:
        encoding, data, step = "rgb8", np.ascontiguousarray(pixels, dtype=np.uint8), 3 * w
    elif pixels.dtype == np.uint8:
        encoding, data, step = "mono8", np.ascontiguousarray(pixels), w
    else:
        encoding, data, step = "32FC1", np.ascontiguousarray(pixels, dtype="<f4"), 4 * w
    return "sensor_msgs/Image", {"header": header(t, frame), "height": h, "width": w, "encoding": encoding,
                                 "is_bigendian": 0, "step": step, "data": data.tobytes()}


def camera_info(t: float, frame: str, width: int, height: int, fov_y_deg: float) -> tuple[str, Fields]:
    """sensor_msgs/CameraInfo of a pinhole camera with square pixels and a vertical field of view."""
    f = 0.5 * height / math.tan(math.radians(fov_y_deg) / 2.0)
    cx, cy = (width - 1) / 2.0, (height - 1) / 2.0
    return "sensor_msgs/CameraInfo", {
        "header": header(t, frame), "height": int(height), "width": int(width), "distortion_model": "plumb_bob",
        "D": [0.0] * 5, "K": [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0], "R": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
        "P": [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0], "binning_x": 0, "binning_y": 0,
        "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}}
