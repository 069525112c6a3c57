"""Vector environments on the batched engine: bit for bit SyncVectorEnv of the single environment on the
reference engine (seeding, next-step autoreset, infos), refusals, and domain randomisation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

import bulletrov.gym  # noqa: F401  (registers the environments)
from bulletrov.config import load_scenario
from bulletrov.config.randomize import RandomizeConfig
from bulletrov.engines.reference import ReferenceEngine
from bulletrov.errors import ConfigError
from bulletrov.gym.randomize import Randomizer
from bulletrov.gym.vector import BatchedScenarioEnv


def _pair(env_id: str, n: int, **kwargs):
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, engine="reference", **kwargs) for _ in range(n)])
    return venv, sync


def _same(a, b, what):
    assert a.dtype == b.dtype and a.shape == b.shape, what
    assert a.tobytes() == b.tobytes(), what


def _same_infos(a: dict, b: dict, what: str):
    assert set(a) == set(b), what
    for key, y in b.items():
        x = a[key]
        if isinstance(y, dict):
            _same_infos(x, y, f"{what} {key}")
        elif y.dtype != object:
            _same(x, y, f"{what} info {key}")


def _compare(env_id: str, n: int, steps: int, **kwargs) -> int:
    """Steps both with the same random actions (beyond [-1, 1] too); returns the episodes ended."""
    venv, sync = _pair(env_id, n, **kwargs)
    assert isinstance(venv.unwrapped, gym.vector.VectorEnv) and isinstance(venv, BatchedScenarioEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space == sync.observation_space and venv.action_space == sync.action_space
    try:
        o1, i1 = venv.reset(seed=7)
        o2, i2 = sync.reset(seed=7)
        _same(o1, o2, "reset observation")
        _same_infos(i1, i2, "reset")
        assert list(i1["seed"]) == [7 + i for i in range(n)]
        rng = np.random.default_rng(3)
        ended = 0
        for k in range(steps):
            a = rng.uniform(-1.3, 1.3, venv.action_space.shape).astype(np.float32)
            r1, r2 = venv.step(a), sync.step(a)
            for j, what in enumerate(("observation", "reward", "terminated", "truncated")):
                _same(r1[j], r2[j], f"step {k} {what}")
            _same_infos(r1[4], r2[4], f"step {k}")
            ended += int(r2[2].sum() + r2[3].sum())
        return ended
    finally:
        venv.close()
        sync.close()


def test_station_keeping_is_sync_vector_env_of_the_reference_engine_bit_for_bit():
    """3 sub-environments, 2 s episodes (20 actions): two truncations each, the next-step autoresets
    (reward 0, the seed drawn from the sub-environment's generator) included."""
    ended = _compare("bulletrov/StationKeeping-v0", 3, 45, overrides={"simulation.duration": 2})
    assert ended == 6


def test_depth_hold_and_path_following_are_bit_for_bit_too():
    assert _compare("bulletrov/DepthHold-v0", 2, 12, overrides={"simulation.duration": 1}) == 2
    # the generic path: one copy of the task per sub-environment
    _compare("bulletrov/PathFollowing-v0", 2, 4, overrides={"simulation.duration": 1})


def test_what_the_batched_engine_cannot_run_is_refused_with_its_reason():
    with pytest.raises(ValueError, match="action='rpm'"):
        gym.make_vec("bulletrov/StationKeeping-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     action="wrench")
    with pytest.raises(ValueError, match="no sensors"):
        gym.make_vec("bulletrov/ScenarioEnv-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     scenario="dp_current", observation="sensors")
    with pytest.raises(ValueError, match="current that varies"):
        gym.make_vec("bulletrov/ScenarioEnv-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     scenario="dp_current", overrides={"environment.current.variation": {"std": 0.01,
                                                                                        "time_constant": 60}})


LAWS = {"mass": "normal(0, 5)", "buoyancy": "uniform(-5, 5)", "added_mass_scale": "uniform(0.8, 1.2)",
        "damping_scale": "normal(1, 0.1)", "thruster_gain": "normal(1, 0.05)",
        "cog_offset": [0, 0, "uniform(-0.02, 0.02)"], "current_ned": ["normal(0, 0.1)", "uniform(-0.1, 0.1)", 0]}


@pytest.fixture(scope="module")
def minerva():
    sc = load_scenario("dp_current", [("randomize", LAWS)])
    from bulletrov.config import build_vehicle_model

    return sc, build_vehicle_model(sc.vehicle, sc.config.environment)


def test_draws_follow_their_laws_and_a_seed_gives_the_same_draws(minerva):
    """10,000 episode seeds: each drawn parameter passes a Kolmogorov-Smirnov test against its declared
    law (alpha 0.001), fixed components stay fixed, and seed s draws what seed s drew before."""
    sc, model = minerva
    rz = Randomizer(sc.config.randomize, model, np.zeros(3))
    draws = [rz.draw(s) for s in range(10_000)]
    cases = [("mass", 0, "norm", (0, 5)), ("buoyancy", 0, "uniform", (-5, 10)),
             ("added_mass_scale", 0, "uniform", (0.8, 0.4)), ("damping_scale", 0, "norm", (1, 0.1)),
             ("thruster_gain", 3, "norm", (1, 0.05)), ("cog_offset", 2, "uniform", (-0.02, 0.04)),
             ("current_ned", 0, "norm", (0, 0.1)), ("current_ned", 1, "uniform", (-0.1, 0.2))]
    for name, j, law, args in cases:
        values = np.array([d[name][j] for d in draws])
        assert stats.kstest(values, law, args=args).pvalue > 1e-3, name
    assert all(d["cog_offset"][0] == 0.0 and d["current_ned"][2] == 0.0 for d in draws)
    gains = np.array([d["thruster_gain"] for d in draws])
    assert abs(np.corrcoef(gains[:, 0], gains[:, 1])[0, 1]) < 0.05  # one draw per thruster
    again = rz.draw(1234)
    assert all(np.array_equal(again[k], draws[1234][k]) for k in again)


def test_a_randomised_sub_environment_flies_its_drawn_vehicle(minerva):
    """The parameters reported in a sub-environment's info are those it flies: the reference engine
    built with them (mass, weight, CG, added mass, damping, M^-1; thrust x gain; the current) gives
    the same states."""
    sc, model = minerva
    venv = gym.make_vec("bulletrov/StationKeeping-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        overrides={"simulation.duration": 2, "randomize": LAWS})
    obs, info = venv.reset(seed=11)
    d = info["randomized"]
    assert info["_randomized"].all() and d["mass"][0] != d["mass"][1]
    x_ref = None
    try:
        i = 1
        drawn = Randomizer(sc.config.randomize, model, np.array([0.05, 0, 0])).draw(12)
        assert drawn["mass"][0] == d["mass"][i]
        from bulletrov.hydro import rigid_body_mass

        h = model.hydro
        mass, r_g = h.mass + d["mass"][i], h.r_g + d["cog_offset"][i]
        m_rb, m_a = rigid_body_mass(mass, r_g, h.inertia_co), h.m_a * d["added_mass_scale"][i]
        hydro = h._replace(mass=mass, r_g=r_g, m_rb=m_rb, m_a=m_a, m_inv=np.linalg.inv(m_rb + m_a),
                           d_lin=h.d_lin * d["damping_scale"][i], d_quad=h.d_quad * d["damping_scale"][i],
                           weight=mass * model.gravity, buoyancy=h.buoyancy + d["buoyancy"][i])
        tp = model.thrusters._replace(loss_forward=model.thrusters.loss_forward * d["thruster_gain"][i],
                                      loss_reverse=model.thrusters.loss_reverse * d["thruster_gain"][i])
        ref = ReferenceEngine(type(model)(**{**model.__dict__, "hydro": hydro, "thrusters": tp}),
                              np.array([0.05, 0, 0]) + d["current_ned"][i], 0.01)
        ref.reset(venv.x0)
        rows = np.zeros((10, ref.layout.size))
        a = np.full((2, 5), 0.4, np.float32)
        for _ in range(5):
            venv.step(a)
            ref.advance(a[i].astype(float) * venv.max_rpm, np.zeros(6), 10, rows)
        x_ref = ref.state_ned()
        assert np.abs(venv.engine.x[i, 0:3] - x_ref[0:3]).max() < 1e-9
    finally:
        venv.close()


def test_bad_randomize_is_one_line_naming_the_key():
    with pytest.raises(ConfigError, match=r"randomize\.mass.*uniform\(a, b\) needs a < b"):
        load_scenario("dp_current", [("randomize", {"mass": "uniform(2, 1)"})])
    with pytest.raises(ConfigError, match=r"randomize\.cog_offset.*3 components"):
        load_scenario("dp_current", [("randomize", {"cog_offset": [0, 1]})])
    with pytest.raises(ConfigError, match=r"randomize.*drag"):
        load_scenario("dp_current", [("randomize", {"drag": 1})])
    assert RandomizeConfig(mass=1.0).draws(5)["mass"][0].kind == "fixed"


def test_a_sub_environment_passes_gymnasiums_checker():
    """A sub-environment is, bit for bit (above), the single environment on the reference engine:
    Gymnasium's env checker passes on that one."""
    import warnings

    from gymnasium.utils.env_checker import check_env

    env = gym.make("bulletrov/StationKeeping-v0", engine="reference", overrides={"simulation.duration": 1})
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*infinity.*")
            check_env(env.unwrapped)
    finally:
        env.close()
