"""hra_envs.make: Gymnasium's env checker on every id, registration, seeds, state(), bad arguments."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hra_envs

MINIGRID = "MiniGrid-MultiRoom-N2-S4-v0"
PROCGEN = "procgen-coinrun-v0"


def _obs_modes(env_id):
    return ["rgb", "symbolic"] if env_id.startswith("MiniGrid") else ["rgb"]


@pytest.mark.parametrize("env_id", hra_envs.registered_ids)
def test_gymnasiums_env_checker_passes_on_every_id(env_id):
    for obs in _obs_modes(env_id):
        env = hra_envs.make(env_id, obs=obs, art="hra")
        assert isinstance(env, gym.Env)
        # skip_render_check: the checker's render check needs render_mode set; see below.
        check_env(env, skip_render_check=True)
        env.close()


@pytest.mark.parametrize("env_id", [MINIGRID, PROCGEN, "Crafter-v1"])
def test_gymnasium_make_builds_the_registered_ids(env_id):
    env = gym.make(f"hra/{env_id}", art="hra", render_mode="rgb_array")
    assert env.unwrapped.env_id == env_id
    obs, info = env.reset(seed=3)
    assert obs in env.observation_space and info["level"] == 3
    picture = env.render()
    assert picture.dtype == np.uint8 and picture.ndim == 3 and picture.shape[2] == 3
    check_env(env.unwrapped)
    env.close()


def test_gymnasium_make_vec_builds_hras_vector_env():
    venv = gym.make_vec(f"hra/{PROCGEN}", 4, vectorization_mode="vector_entry_point", art="hra")
    assert isinstance(venv, hra_envs.HraVectorEnv) and venv.num_envs == 4
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (4, 64, 64, 3)
    venv.close()


def test_reset_seed_plays_the_level_of_that_seed_in_make_vec():
    """make(...).reset(seed=S) and make_vec(..., seed=S)'s env 0 play the same first level
    only if make_vec's stream starts at S, so compare against an explicit level instead: the
    env's state after reset(seed=S) is level S, whatever was played before."""
    env = hra_envs.make(PROCGEN, art="hra")
    env.reset(seed=7)
    fresh = env.state()
    env.reset(seed=11)
    for _ in range(20):
        env.step(3)
    obs, info = env.reset(seed=7)
    assert info["level"] == 7 and env.state() == fresh and fresh["level_seed"] == 7


def test_resets_without_a_seed_follow_the_level_stream_of_the_last_seed():
    def levels(env, seed, count):
        env.reset(seed=seed)
        return [env.reset()[1]["level"] for _ in range(count)]

    env = hra_envs.make(MINIGRID, obs="symbolic", num_levels=10)
    first = levels(env, 4, 30)
    assert first == levels(hra_envs.make(MINIGRID, obs="symbolic", num_levels=10), 4, 30)
    assert all(0 <= level < 10 for level in first) and len(set(first)) > 1
    test_env = hra_envs.make(MINIGRID, obs="symbolic", num_levels=10, split="test")
    assert all(level >= 10 for level in levels(test_env, 4, 30))


def test_same_seed_same_episode():
    def episode(seed):
        env = hra_envs.make(PROCGEN, art="hra")
        obs, _ = env.reset(seed=seed)
        frames, rng = [obs], np.random.default_rng(0)
        for _ in range(200):
            obs, reward, terminated, truncated, _ = env.step(rng.integers(15))
            frames.append(obs)
            if terminated or truncated:
                break
        return np.stack(frames)

    assert np.array_equal(episode(5), episode(5))
    assert not np.array_equal(episode(5)[:1], episode(6)[:1])


def test_minigrid_symbolic_is_the_7x7x3_image():
    env = hra_envs.make(MINIGRID, obs="symbolic")
    assert env.observation_space == gym.spaces.Box(0, 255, (7, 7, 3), np.uint8)
    obs, _ = env.reset(seed=0)
    # MiniGrid's encoding: object index, colour index, state; the agent's own cell is visible.
    assert obs.dtype == np.uint8 and obs[..., 0].max() <= 10 and obs[..., 1].max() <= 5


def test_distribution_mode_folds_into_the_id():
    assert hra_envs.make(PROCGEN, distribution_mode="hard", art="hra").env_id == "procgen-coinrun-hard-v0"


@pytest.mark.parametrize("call, field", [
    (lambda: hra_envs.make("procgen-pong-v0"), "env_id"),
    (lambda: hra_envs.make("MiniGrid-Nope-v0"), "env_id"),
    (lambda: hra_envs.make(PROCGEN, obs="symbolic", art="hra"), "obs"),
    (lambda: hra_envs.make(PROCGEN, obs="depth"), "obs"),
    (lambda: hra_envs.make(PROCGEN, art="pixar"), "art"),
    (lambda: hra_envs.make(MINIGRID, art="procgen"), "art"),
    (lambda: hra_envs.make(MINIGRID, distribution_mode="hard"), "distribution_mode"),
    (lambda: hra_envs.make(PROCGEN, distribution_mode="memory", art="hra"), "distribution_mode"),
    (lambda: hra_envs.make(PROCGEN, num_levels=-1, art="hra"), "num_levels"),
    (lambda: hra_envs.make(PROCGEN, split="val", art="hra"), "split"),
    (lambda: hra_envs.make(PROCGEN, render_mode="human", art="hra"), "render_mode"),
    (lambda: hra_envs.make(PROCGEN, levels=3), "levels"),
    (lambda: hra_envs.make(PROCGEN, art="hra").step(0), "step"),
    (lambda: hra_envs.make(PROCGEN, art="hra").reset(seed=-1), "seed"),
    (lambda: hra_envs.make(PROCGEN, art="hra").reset(options={"x": 1}), "options"),
    (lambda: hra_envs.make(MINIGRID).state(), "state"),
    (lambda: hra_envs.ProcgenGame("pong"), "game"),
    (lambda: hra_envs.ProcgenGame("coinrun", distribution_mode="memory"), "distribution_mode"),
    (lambda: hra_envs.ProcgenGame("coinrun", start_level=-2), "start_level"),
    (lambda: hra_envs.ProcgenGame("coinrun", num_levels=2**31), "num_levels"),
    (lambda: hra_envs.ProcgenGame("coinrun", start_level=2**31 - 2, num_levels=5), "num_levels"),
    (lambda: hra_envs.ProcgenGame("coinrun", rand_seed=1.5), "rand_seed"),
    (lambda: hra_envs.ProcgenGame("coinrun").act(15), "action"),
    (lambda: hra_envs.ProcgenGame("coinrun").act(-1), "action"),
])
def test_bad_arguments_are_value_errors_naming_the_field(call, field):
    with pytest.raises(ValueError) as error:
        call()
    assert str(error.value).startswith(f"{field}:"), str(error.value)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("action", [15, -1, 2.5, "left", True, np.array([1, 2])])
def test_bad_actions_are_value_errors(action):
    env = hra_envs.make(PROCGEN, art="hra")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^action:"):
        env.step(action)


def test_stepping_after_the_end_asks_for_a_reset():
    env = hra_envs.make(MINIGRID, obs="symbolic")
    env.reset(seed=0)
    for _ in range(env.max_episode_steps):
        _, _, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            break
    assert truncated
    with pytest.raises(ValueError, match="^step: the episode has ended; call reset"):
        env.step(0)
    env.reset()
    env.step(0)


@pytest.mark.parametrize("env_id, obs", [(MINIGRID, "symbolic"), (MINIGRID, "rgb"), (PROCGEN, "rgb"),
                                         ("Crafter-v1", "rgb")])
def test_make_and_make_vec_show_the_same_level_alike(env_id, obs):
    """The vector env's env n and a single env reset to env n's level give the same
    observation (MiniGrid's symbolic in MiniGrid's image layout on both paths)."""
    venv = hra_envs.make_vec(env_id, 3, seed=8, obs=obs, art="hra")
    batch, _ = venv.reset(seed=8)
    env = hra_envs.make(env_id, obs=obs, art="hra")
    for n, level in enumerate(venv.levels()):
        single, _ = env.reset(seed=int(level))
        assert np.array_equal(single, batch[n]), (env_id, obs, n)
