"""The Gymnasium environments (bulletrov.gym): the checker, reproducible resets, the DP controller as a
policy, a vector env on two processes, the tasks' math and bad options."""

import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import bulletrov.gym  # noqa: F401  (registers the environments)
from bulletrov import Simulation
from bulletrov.errors import ConfigError
from bulletrov.gym import DPPolicy, ScenarioEnv, Task, rewards
from bulletrov.gym.tasks import STATE

#: a small camera, a noisy depth cell and an IMU on the seabed scenario: the sensors Dict in the checker
SENSORS = {"sensors.0.width": 32, "sensors.0.height": 24, "sensors.0.video": False}


def check(env):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")  # unbounded states are what they are
        check_env(env.unwrapped)


@pytest.mark.parametrize("kwargs", [
    {"id": "bulletrov/StationKeeping-v0"},
    {"id": "bulletrov/StationKeeping-v0", "action": "wrench"},
    {"id": "bulletrov/PathFollowing-v0"},
    {"id": "bulletrov/DepthHold-v0"},
    {"id": "bulletrov/ScenarioEnv-v0", "scenario": "seabed_camera", "observation": "sensors", "overrides": SENSORS},
], ids=["station_keeping", "wrench", "path_following", "depth_hold", "sensors"])
def test_check_env_passes(kwargs):
    env = gym.make(**kwargs)
    try:
        check(env)
    finally:
        env.close()


def test_sensor_observation_has_each_sensor_and_the_camera_image():
    env = gym.make("bulletrov/ScenarioEnv-v0", scenario="seabed_camera", observation="sensors", overrides=SENSORS)
    obs, _ = env.reset(seed=0)
    assert obs["depth"]["valid"][0] == 0 and obs["front"].shape == (24, 32, 3) and not obs["front"].any()
    for _ in range(3):
        obs, *_ = env.step(np.zeros(5, np.float32))
    assert obs["depth"]["valid"][0] == 1 and abs(obs["depth"]["depth"][0] - 19.2) < 0.1  # the cell 0.2 m below the CO at 19 m
    assert obs["front"].dtype == np.uint8 and obs["front"].std() > 1  # the seabed is in view
    assert len(env.unwrapped.sim.sensors[0].frames) == 0  # frames are let go once seen
    env.close()
    state = ScenarioEnv("seabed_camera", overrides=SENSORS)  # also when the camera is not observed
    state.reset(seed=0)
    for _ in range(10):
        state.step(np.zeros(5, np.float32))
    assert state.sim.sensors[0].count == 5 and len(state.sim.sensors[0].frames) == 0  # 5 Hz in 1 s: t = 0, ..., 0.8
    state.close()


def test_an_environment_pickles_as_its_arguments():
    import pickle

    env = ScenarioEnv("dp_current", task="depth_hold", task_kwargs={"depth": 6.0}, action="wrench")
    copy = pickle.loads(pickle.dumps(env))
    assert copy.task.depth == 6.0 and copy.action_mode == "wrench" and copy.sim is not env.sim
    assert np.array_equal(env.reset(seed=1)[0], copy.reset(seed=1)[0])
    a = np.full(6, 0.5, np.float32)
    assert np.array_equal(env.step(a)[0], copy.step(a)[0])
    env.close()
    copy.close()


def test_two_resets_with_the_same_seed_give_the_same_episode():
    """Sensor noise and a varying current make the seed matter: the same seed, the same observations
    and trajectory for the same actions; another seed, other measurements."""
    env = ScenarioEnv("dp_current", observation="sensors", overrides={
        "sensors": [{"type": "depth", "rate": 10, "noise": {"depth": {"std": 0.05}}},
                    {"type": "imu", "rate": 50}],
        "environment.current": {"variation": {"std": 0.05, "time_constant": 20}, "update_period": 0.1}})
    actions = np.random.default_rng(0).uniform(-1, 1, (40, 5)).astype(np.float32)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        states = []
        for a in actions:
            out.append(env.step(a)[0])
            states.append(env.unwrapped.sim.engine.state_ned().copy())
        return out, np.array(states)

    (o1, x1), (o2, x2), (o3, _) = episode(3), episode(3), episode(4)
    assert all(_same(a, b) for a, b in zip(o1, o2)) and np.array_equal(x1, x2)
    assert np.abs(x1[-1, 0:3] - x1[0, 0:3]).max() > 0.01  # it moved
    assert not all(_same(a, b) for a, b in zip(o1, o3))  # the seed reaches the noise
    env.close()


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return np.array_equal(a, b)


def test_dp_as_a_policy_holds_station_as_the_scenario_does():
    """The DP module as a policy through the env: within the bounds of the scenario's own DP run
    (test_control.test_dp_holds_position_against_current: 0.25 m, 2 deg after 100 s), and the very
    trajectory of that run (the float32 observation aside): the env is the step API, not a copy."""
    env = gym.make("bulletrov/StationKeeping-v0")
    obs, _ = env.reset(seed=0)
    policy = DPPolicy(env)
    track, done, steps = [obs], False, 0
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        track.append(obs)
        done, steps = terminated or truncated, steps + 1
    track = np.array(track, dtype=float)
    assert truncated and not terminated and steps == 3000 and math.isclose(info["t"], 300.0)  # 300 s at 10 Hz
    late = np.arange(len(track)) * 0.1 > 100
    assert np.max(np.hypot(track[late, 0], track[late, 1])) < 0.25
    assert np.degrees(np.max(np.abs(track[late, 5]))) < 2.0
    with Simulation.from_file("dp_current", overrides={"simulation.duration": 60}) as sim:
        ref = sim.run().data[:, 0:3]  # rows at 10 Hz (output.rate)
    assert np.abs(track[:601, 0:3] - ref).max() < 1e-5


def test_vector_env_of_two_processes_runs():
    """Two environments in spawned processes (picklable arguments, a PyBullet client each): the same
    episode as in this process for the same seed and actions."""
    actions = np.random.default_rng(1).uniform(-1, 1, (10, 2, 5)).astype(np.float32)
    venv = gym.make_vec("bulletrov/StationKeeping-v0", num_envs=2, vectorization_mode="async",
                        vector_kwargs={"context": "spawn"})
    assert isinstance(venv, gym.vector.AsyncVectorEnv)
    try:
        obs, _ = venv.reset(seed=[5, 6])
        for a in actions:
            obs, reward, terminated, truncated, info = venv.step(a)
    finally:
        venv.close()
    env = ScenarioEnv("dp_current")
    single, _ = env.reset(seed=5)
    for a in actions[:, 0]:
        single = env.step(a)[0]
    env.close()
    assert obs.shape == (2, 16) and np.array_equal(obs[0], single) and not np.array_equal(obs[0], obs[1])


def test_the_agent_is_the_only_driver_of_the_thrusters():
    """The scenario's controllers (publishing RPM) and its open-loop RPM are dropped; planners and
    guidance stay on the bus; a zero action leaves the thrusters at rest."""
    env = ScenarioEnv("switch_path_to_dp", task="path_following")
    names = [s.module.name for s in env.sim.control.slots]
    assert "dp" not in names and "path_controller" not in names and "planner" in names
    assert env.sim.control.thruster_topic is None and not env.sim.control.switches
    env.reset(seed=0)
    env.step(np.zeros(5, np.float32))
    assert env.sim.bus.value("path") is not None  # the planner still publishes
    env.close()
    demo = ScenarioEnv("demo", overrides={"inputs.schedule": [{"t": 0.55, "rpm": [0, 0, 0, 1500, 1500]},
                                                               {"t": 1.0, "wrench_body": [0, 0, 0, 0, 0, 0]}]})
    demo.reset(seed=0)  # open loop: thrusters 4 and 5 at 700 and 1000 RPM, then full ahead from 0.55 s (mid-period)
    for _ in range(20):
        demo.step(np.zeros(5, np.float32))
    assert np.hypot(*demo.sim.state.nu[0:2]) < 1e-3
    demo.close()


def test_a_task_of_ones_own():
    class Deeper(Task):
        name = "deeper"
        features = ("depth",)

        def feature_values(self, nav):
            return [nav.p_ned[2]]

        def reward(self, nav, action):
            return float(nav.p_ned[2])

        def terminated(self, nav):
            return nav.p_ned[2] > 5.5

    env = ScenarioEnv("dp_current", task=Deeper(), action="wrench")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (len(STATE) + 1,) and obs[-1] == 5.0
    for _ in range(200):
        obs, reward, terminated, truncated, _ = env.step(np.array([0, 0, 1, 0, 0, 0], np.float32))  # full heave down
        if terminated:
            break
    assert terminated and reward > 5.5 and env.sim.t < 20
    env.close()


# ---- the tasks' math ------------------------------------------------------------------------------

def test_path_location_and_rewards_by_hand():
    path = np.array([[0, 0, 5], [10, 0, 5], [10, 10, 7]], float)
    cum = rewards.path_lengths(path)
    assert np.allclose(cum, [0, 10, 20])
    pt = rewards.locate_on_path(path, cum, np.array([4.0, -1.0, 5.0]))  # 1 m to port of the first leg
    assert pt.segment == 0 and math.isclose(pt.along, 4) and math.isclose(pt.cross, -1) and pt.tangent == 0
    pt = rewards.locate_on_path(path, cum, np.array([11.0, 5.0, 6.0]), start=1)  # 1 m off the second, eastward
    assert pt.segment == 1 and math.isclose(pt.along, 15) and math.isclose(pt.cross, -1)
    assert math.isclose(pt.tangent, math.pi / 2) and math.isclose(pt.depth, 6.0)
    e = rewards.pose_error(np.array([3.0, 4.0, 5.0]), math.radians(350), np.array([0.0, 0.0, 5.0]), 0.0)
    assert np.allclose(e, [3, 4, 0, math.radians(-10)])
    assert math.isclose(rewards.station_keeping_reward(e, 0.5, 1.0, 0.1), -(5 + math.radians(10) + 0.05))
    assert rewards.effort(np.array([1.0, -1.0])) == 1.0 and rewards.effort(np.zeros(3)) == 0.0
    assert math.isclose(rewards.path_reward(0.4, -1.0, 0.2, 0.0, 0.5, 0.5), 0.4 - 0.5 - 0.1)
    assert math.isclose(rewards.depth_reward(-2.0, 0.1, 0.0, 0.5), -2.05)


def test_path_following_observes_the_scenarios_path():
    env = gym.make("bulletrov/PathFollowing-v0")
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    assert np.allclose(obs[12:], [0, 0, 0, u.task.length], atol=1e-5) and math.isclose(u.task.length, 190)
    for _ in range(50):  # 5 s full ahead on thrusters 4 and 5 (surge; about 4 m from rest)
        obs, reward, *_ , info = env.step(np.array([0, 0, 0, 1, 1], np.float32))
    assert info["along_track"] > 3 and reward > 0 and obs[-1] < 187
    env.close()


# ---- bad input -----------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, error, says", [
    ({"scenario": "no_such_scenario"}, ConfigError, "no such file, nor a shipped scenario"),
    ({"overrides": {"simulation.nope": 1}}, ConfigError, "simulation.nope"),
    ({"overrides": 5}, ValueError, "overrides: expected a mapping of dotted keys"),
    ({"scenario": 3}, ValueError, "scenario: expected a scenario file"),
    ({"task": "depth_hold", "task_kwargs": {"max_error": -1}}, ValueError, "task_kwargs: max_error must be > 0"),
    ({"action": "torque"}, ValueError, "action: expected one of rpm, wrench, got 'torque'"),
    ({"action_period": 0.015}, ValueError, "action_period: 0.015 s is not a whole number of physics steps"),
    ({"action_period": -1}, ValueError, "action_period: expected a positive number"),
    ({"observation": "pixels"}, ValueError, "observation: expected one of state, sensors"),
    ({"observation": "sensors"}, ValueError, "has no sensors"),
    ({"task": "fly"}, ValueError, "task: expected a Task or one of"),
    ({"task_kwargs": {"radius": 3}}, ValueError, "task_kwargs:"),
    ({"task": "path_following"}, ValueError, "task path_following: scenario"),
    ({"engine": "ode"}, ValueError, "engine: expected bullet or reference"),
    ({"render_mode": "human"}, ValueError, "render_mode:"),
])
def test_bad_options_are_one_clear_error(kwargs, error, says):
    with pytest.raises(error) as e:
        gym.make("bulletrov/ScenarioEnv-v0", **kwargs)
    assert says in str(e.value) and "\n" not in str(e.value)


def test_bad_action_is_a_clear_error():
    env = ScenarioEnv("dp_current")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action: expected 5 finite values"):
        env.step([0, 0, float("nan"), 0, 0])
    env.close()


def test_bulletrov_imports_without_gymnasium_and_bulletrov_gym_says_what_to_install():
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "import bulletrov, bulletrov.simulation, bulletrov.cli\n"
            "try:\n    import bulletrov.gym\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "bulletrov.gym needs gymnasium: pip install 'bulletrov[gym]'"


def test_the_example_of_docs_gymnasium_runs(capsys):
    """The first code block of docs/gymnasium.md, as a user copies it."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "gymnasium.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exec(compile(code, "docs/gymnasium.md", "exec"), {})
    random_line, dp_line = capsys.readouterr().out.strip().splitlines()
    assert random_line.startswith("random: return") and dp_line.startswith("DP:     return")
    assert float(dp_line.split()[3]) < 0.25  # m from the setpoint at the end
