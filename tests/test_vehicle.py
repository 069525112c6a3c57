"""Vehicle file, URDF and model: one source of truth for the rigid body."""

import numpy as np
import pytest

from bulletrov.config import EnvironmentConfig, load_vehicle
from bulletrov.errors import ConfigError
from bulletrov.resources import data_dir
from bulletrov.urdf import inertial_flu
from bulletrov.config import build_vehicle_model
from conftest import read_inertial


def test_minerva_file_matches_reference_data():
    v = load_vehicle("minerva")
    m = build_vehicle_model(v, EnvironmentConfig())
    assert m.hydro.mass == 460 and np.allclose(np.diag(m.hydro.inertia_co), [105.26, 104.02, 50.31])
    assert np.allclose(np.diag(m.hydro.m_a), [293, 302, 326, 52, 52, 57])
    assert np.isclose(m.hydro.buoyancy - m.hydro.weight, 5.0)  # 5 N positively buoyant (minerva.md)
    assert m.thrusters.allocation.shape == (6, 5)


def test_shipped_urdf_inertial_agrees_with_vehicle_file():
    """The URDF copy of the inertial (for other tools) equals what bulletrov generates from minerva.yaml."""
    m = build_vehicle_model(load_vehicle("minerva"), EnvironmentConfig())
    xyz, mass, inertia = read_inertial(data_dir("urdf") / "minerva.urdf")
    cog, mass_v, inertia_v = inertial_flu(m)
    assert np.allclose(xyz, cog) and mass == mass_v
    assert np.allclose(inertia, inertia_v, atol=1e-9)


def test_volume_gives_buoyancy_rho_g_v():
    v = load_vehicle({"base": "minerva", "buoyancy": None, "volume": 0.49})
    m = build_vehicle_model(v, EnvironmentConfig(water_density=1025, gravity=9.81))
    assert np.isclose(m.hydro.buoyancy, 1025 * 9.81 * 0.49)


def test_variant_overrides_only_what_it_gives():
    v = load_vehicle({"base": "minerva", "mass": 470.0, "thrusters": {"max_rpm": 1200}})
    assert v.mass == 470.0 and v.thrusters.max_rpm == 1200
    assert v.thrusters.allocation[0][3] == 0.985  # the rest comes from the base


def test_unphysical_inertia_is_rejected():
    with pytest.raises(ConfigError, match="inertia_co"):
        load_vehicle({"base": "minerva", "inertia_co": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]})
