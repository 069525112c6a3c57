"""URDF glue: the base link's inertial block generated from the vehicle file (one source of truth)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from bulletrov.errors import ConfigError
from bulletrov.frames import R_FLU_FRD
from bulletrov.vehicle import VehicleModel


def inertial_flu(model: VehicleModel) -> tuple[np.ndarray, float, np.ndarray]:
    """(COG in the FLU link frame [m], mass [kg], inertia about the COG in FLU axes [kg m^2])."""
    cog_flu = R_FLU_FRD @ model.hydro.r_g
    inertia_flu = R_FLU_FRD @ model.inertia_cog @ R_FLU_FRD.T
    return cog_flu, model.hydro.mass, inertia_flu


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
    ET.SubElement(inertial, "origin", xyz=" ".join(_fmt(c) for c in cog), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_fmt(mass))
    ET.SubElement(inertial, "inertia", ixx=_fmt(inertia[0, 0]), ixy=_fmt(inertia[0, 1]), ixz=_fmt(inertia[0, 2]),
                  iyy=_fmt(inertia[1, 1]), iyz=_fmt(inertia[1, 2]), izz=_fmt(inertia[2, 2]))
    link.insert(0, inertial)
    for mesh in root.iter("mesh"):
        fn = mesh.get("filename")
        if fn and not fn.startswith(("/", "package:", "file:")):
            mesh.set("filename", str((path.parent / fn).resolve()))
    return ET.tostring(root, encoding="unicode")


def read_inertial(path: str | Path) -> tuple[np.ndarray, float, np.ndarray]:
    """(origin xyz, mass, inertia matrix) of the root link's <inertial> of a URDF file (FLU)."""
    link = ET.parse(path).getroot().find("link")
    assert link is not None
    inertial = link.find("inertial")
    if inertial is None:
        raise ConfigError("root link has no <inertial>", path)
    origin = inertial.find("origin")
    xyz = np.array([float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()])
    mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr]
    i = inertial.find("inertia")
    assert i is not None
    g = lambda k: float(i.get(k, "0"))  # noqa: E731
    inertia = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]])
    return xyz, mass, inertia
