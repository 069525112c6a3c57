"""URDF glue: the base link's inertial block generated from the vehicle file (one source of truth)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from bulletrov.errors import ConfigError
from bulletrov.frames import R_FLU_FRD, euler_from_quat, rotation_to_quat
from bulletrov.vehicle import VehicleModel


def inertial_flu(model: VehicleModel) -> tuple[np.ndarray, float, np.ndarray]:
    """(COG in the FLU link frame [m], mass [kg], inertia about the COG in FLU axes [kg m^2])."""
    cog_flu = R_FLU_FRD @ model.hydro.r_g
    inertia_flu = R_FLU_FRD @ model.inertia_cog @ R_FLU_FRD.T
    return cog_flu, model.hydro.mass, inertia_flu


def principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(principal moments, zyx Euler angles [rad] of the principal axes) of a 3x3 inertia.

    URDF loaders diagonalise off-diagonal inertias themselves, with an iterative solver good to about
    1e-9 relative; diagonalising here to machine precision keeps Bullet's body equal to the file's M_RB.
    """
    off = inertia - np.diag(np.diag(inertia))
    if not off.any():
        return np.diag(inertia).copy(), np.zeros(3)
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return moments, euler_from_quat(rotation_to_quat(np.ascontiguousarray(axes)))


def _fmt(v: float) -> str:
    return repr(float(v))


def urdf_text(model: VehicleModel) -> str:
    """The vehicle's URDF with the root link's <inertial> replaced; mesh paths made absolute."""
    path = Path(model.urdf)
    try:
        tree = ET.parse(path)
    except (OSError, ET.ParseError) as e:
        raise ConfigError(f"cannot parse URDF: {e}", path) from None
    root = tree.getroot()
    link = root.find("link")
    if link is None:
        raise ConfigError("URDF has no <link>", path)
    for old in link.findall("inertial"):
        link.remove(old)
    cog, mass, inertia = inertial_flu(model)
    inertial = ET.Element("inertial")
    moments, rpy = principal_axes(inertia)
    ET.SubElement(inertial, "origin", xyz=" ".join(_fmt(c) for c in cog), rpy=" ".join(_fmt(a) for a in rpy))
    ET.SubElement(inertial, "mass", value=_fmt(mass))
    ET.SubElement(inertial, "inertia", ixx=_fmt(moments[0]), ixy="0", ixz="0", iyy=_fmt(moments[1]), iyz="0",
                  izz=_fmt(moments[2]))
    link.insert(0, inertial)
    for mesh in root.iter("mesh"):
        fn = mesh.get("filename")
        if fn and not fn.startswith(("/", "package:", "file:")):
            mesh.set("filename", str((path.parent / fn).resolve()))
    return ET.tostring(root, encoding="unicode")
