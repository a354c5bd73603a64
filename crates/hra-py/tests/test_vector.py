"""hra_envs.make_vec: spaces, determinism, same-step autoreset, in-place batches, bad arguments."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import hra_envs

MINIGRID = "MiniGrid-MultiRoom-N2-S4-v0"
PROCGEN = "procgen-coinrun-v0"


def rollout(venv, steps, action_seed):
    """Observations, rewards and flags of ``steps`` random steps (copied)."""
    rng = np.random.default_rng(action_seed)
    obs, _ = venv.reset()
    record = [obs.copy()]
    for _ in range(steps):
        actions = rng.integers(0, venv.single_action_space.n, size=venv.num_envs)
        obs, rewards, terminated, truncated, _ = venv.step(actions)
        record.extend([obs.copy(), rewards.copy(), terminated.copy(), truncated.copy()])
    return record


def test_registered_ids_cover_every_family():
    ids = hra_envs.registered_ids
    assert MINIGRID in ids and PROCGEN in ids and "procgen-coinrun-hard-v0" in ids
    assert any(i.startswith("Crafter") for i in ids)


@pytest.mark.parametrize("env_id, obs, shape, actions", [
    (MINIGRID, "symbolic", (7, 7, 3), 7),
    (MINIGRID, "rgb", (56, 56, 3), 7),
    (PROCGEN, "rgb", (64, 64, 3), 15),
    ("Crafter-v1", "rgb", (64, 64, 3), 17),
])
def test_spaces_and_dtypes(env_id, obs, shape, actions):
    venv = hra_envs.make_vec(env_id, 3, obs=obs, art="hra")
    assert isinstance(venv, gym.vector.VectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert venv.single_observation_space == gym.spaces.Box(0, 255, shape, np.uint8)
    assert venv.single_action_space == gym.spaces.Discrete(actions)
    assert venv.observation_space.shape == (3, *shape)
    obs_batch, info = venv.reset(seed=1)
    assert obs_batch.dtype == np.uint8 and obs_batch.shape == (3, *shape)
    assert obs_batch in venv.observation_space
    obs_batch, rewards, terminated, truncated, info = venv.step(venv.action_space.sample())
    assert obs_batch in venv.observation_space
    assert rewards.dtype == np.float32 and rewards.shape == (3,)
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    venv.close()


@pytest.mark.parametrize("env_id, obs", [(MINIGRID, "symbolic"), (MINIGRID, "rgb"), (PROCGEN, "rgb")])
def test_same_seed_same_batches(env_id, obs):
    first = rollout(hra_envs.make_vec(env_id, 8, seed=5, obs=obs, art="hra"), 300, action_seed=3)
    second = rollout(hra_envs.make_vec(env_id, 8, seed=5, obs=obs, art="hra", threads=1), 300,
                     action_seed=3)
    assert len(first) == len(second)
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)
    other = rollout(hra_envs.make_vec(env_id, 8, seed=6, obs=obs, art="hra"), 300, action_seed=3)
    assert not np.array_equal(first[0], other[0])


def test_reset_with_seed_replays_make_vec_with_that_seed():
    venv = hra_envs.make_vec(MINIGRID, 4, seed=0, obs="symbolic")
    rollout(venv, 50, action_seed=1)
    venv.reset(seed=9)
    after_reset = [venv.levels()]
    fresh = hra_envs.make_vec(MINIGRID, 4, seed=9, obs="symbolic")
    np.testing.assert_array_equal(after_reset[0], fresh.levels())
    obs_a, _ = venv.reset(seed=9)
    obs_b, _ = fresh.reset(seed=9)
    np.testing.assert_array_equal(obs_a, obs_b)


def test_terminated_and_truncated_are_separate_and_final_obs_is_reported():
    # MultiRoom-N2-S4: 40 steps to the time limit; random play mostly truncates, sometimes wins.
    venv = hra_envs.make_vec(MINIGRID, 16, seed=2, obs="symbolic")
    rng = np.random.default_rng(0)
    venv.reset()
    saw_truncated = saw_terminated = False
    previous = venv.reset()[0]
    for _ in range(2000):
        obs, rewards, terminated, truncated, info = venv.step(rng.integers(0, 7, size=16))
        done = terminated | truncated
        if done.any():
            assert info["_final_obs"].tolist() == done.tolist()
            for n in np.flatnonzero(done):
                assert info["final_obs"][n].shape == (7, 7, 3)
            for n in np.flatnonzero(~done):
                assert info["final_obs"][n] is None
        else:
            assert "final_obs" not in info
        saw_truncated |= bool((truncated & ~terminated).any())
        saw_terminated |= bool((terminated & ~truncated).any())
        # a reward only comes with reaching the goal, which terminates
        assert np.all(rewards[~terminated] == 0)
        assert np.all(rewards[terminated & ~truncated] > 0)
        previous = obs
    assert saw_truncated and saw_terminated
    assert previous.shape == (16, 7, 7, 3)


def test_truncation_at_the_time_limit_resets_in_the_same_step():
    venv = hra_envs.make_vec(MINIGRID, 2, seed=4, obs="symbolic")
    limit = venv.max_episode_steps
    assert limit % 4 == 0  # so `limit` left turns face the way the episode started
    first, _ = venv.reset(seed=4)
    first = first.copy()
    # Turning left forever never reaches the goal: every episode is truncated at the limit.
    for step in range(1, limit + 1):
        obs, rewards, terminated, truncated, info = venv.step(np.zeros(2, dtype=np.int64))
        assert not terminated.any()
        assert truncated.all() == (step == limit)
    # final_obs: the episode's true last view (back where it started); obs: the next level's first
    for n in range(2):
        np.testing.assert_array_equal(info["final_obs"][n], first[n])
    replay = hra_envs.make_vec(MINIGRID, 2, seed=4, obs="symbolic")
    next_first, _ = replay.reset()  # the second level of each env's stream
    np.testing.assert_array_equal(obs, next_first)
    np.testing.assert_array_equal(venv.levels(), replay.levels())


def test_copy_false_returns_the_batch_rust_writes_into():
    venv = hra_envs.make_vec(MINIGRID, 4, obs="symbolic", copy=False)
    first, _ = venv.reset()
    second, *_ = venv.step(np.full(4, 2))
    assert first is second  # one buffer, written in place by Rust
    copied = hra_envs.make_vec(MINIGRID, 4, obs="symbolic")
    a, _ = copied.reset()
    b, *_ = copied.step(np.full(4, 2))
    assert a is not b and not np.shares_memory(a, b)


def test_test_split_never_plays_a_train_level():
    venv = hra_envs.make_vec(MINIGRID, 8, seed=1, num_levels=10, level_start=100, obs="symbolic")
    test = hra_envs.make_vec(MINIGRID, 8, seed=1, num_levels=10, level_start=100, obs="symbolic",
                             split="test")
    for _ in range(5):
        assert np.all((venv.levels() >= 100) & (venv.levels() < 110))
        assert not np.any((test.levels() >= 100) & (test.levels() < 110))
        venv.reset()
        test.reset()


def test_distribution_mode_folds_into_the_procgen_id():
    hard = hra_envs.make_vec(PROCGEN, 1, distribution_mode="hard", art="hra")
    assert hard.env_id == "procgen-coinrun-hard-v0"
    assert hra_envs.make_vec(PROCGEN, 1, distribution_mode="easy", art="hra").env_id == PROCGEN
    assert hra_envs.make_vec(PROCGEN, 1, art="hra").env_id == PROCGEN


@pytest.mark.parametrize("kwargs, field", [
    (dict(env_id="MiniGrid-Nope-v0", num_envs=2), "env_id"),
    (dict(env_id="procgen-nope-v0", num_envs=2), "env_id"),
    (dict(env_id=MINIGRID, num_envs=0), "num_envs"),
    (dict(env_id=MINIGRID, num_envs=-1), "num_envs"),
    (dict(env_id=MINIGRID, num_envs=2.5), "num_envs"),
    (dict(env_id=MINIGRID, num_envs=2, obs="pixels"), "obs"),
    (dict(env_id=PROCGEN, num_envs=2, obs="symbolic"), "obs"),
    (dict(env_id=MINIGRID, num_envs=2, art="fancy"), "art"),
    (dict(env_id=MINIGRID, num_envs=2, art="procgen"), "art"),
    (dict(env_id=MINIGRID, num_envs=2, seed=-1), "seed"),
    (dict(env_id=MINIGRID, num_envs=2, level_start=2**63), "level_start"),
    (dict(env_id=MINIGRID, num_envs=2, level_start=2**63 - 5, num_levels=10), "num_levels"),
    (dict(env_id=MINIGRID, num_envs=2, num_levels=2**64), "num_levels"),
    (dict(env_id=MINIGRID, num_envs=2, split="valid"), "split"),
    (dict(env_id=MINIGRID, num_envs=2, distribution_mode="hard"), "distribution_mode"),
    (dict(env_id=PROCGEN, num_envs=2, distribution_mode="extreme"), "distribution_mode"),
    (dict(env_id="procgen-coinrun-hard-v0", num_envs=2, distribution_mode="easy"), "distribution_mode"),
])
def test_bad_arguments_raise_value_error_naming_the_field(kwargs, field):
    with pytest.raises(ValueError) as error:
        hra_envs.make_vec(**kwargs)
    assert str(error.value).startswith(f"{field}: "), str(error.value)


@pytest.mark.parametrize("actions, field", [
    (np.zeros(3, dtype=np.int64), "actions: "),
    (np.zeros((2, 2), dtype=np.int64), "actions: "),
    (np.array([0, 1, 2, 7]), "actions[3]: "),
    (np.array([0, -1, 2, 1]), "actions[1]: "),
    (np.array([0.5, 1, 2, 1]), "actions: "),
])
def test_bad_actions_raise_value_error(actions, field):
    venv = hra_envs.make_vec(MINIGRID, 4, obs="symbolic")
    with pytest.raises(ValueError) as error:
        venv.step(actions)
    assert str(error.value).startswith(field), str(error.value)
    venv.step(np.zeros(4, dtype=np.int64))  # still usable


def test_reset_rejects_options_and_seed_lists():
    venv = hra_envs.make_vec(MINIGRID, 2, obs="symbolic")
    with pytest.raises(ValueError, match="^options: "):
        venv.reset(options={"level": 3})
    with pytest.raises(ValueError, match="^seed: "):
        venv.reset(seed=[1, 2])


def test_procgen_art_without_imported_assets_names_import_assets(tmp_path):
    # A fresh process with an empty asset cache (the assets load once per process).
    import os
    import subprocess
    import sys

    script = (
        "import hra_envs\n"
        "for art in ({}, {'art': 'procgen'}):\n"
        "    try:\n"
        "        hra_envs.make_vec('procgen-coinrun-v0', 2, **art)\n"
        "    except ValueError as error:\n"
        "        print(error)\n"
        "print(hra_envs.make_vec('MiniGrid-MultiRoom-N2-S4-v0', 2).single_observation_space.shape)\n"
    )
    env = dict(os.environ, HRA_CACHE_DIR=str(tmp_path))
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                            check=True)
    # The default art of a Procgen id is procgen's, as explicit art="procgen"; other envs need none.
    lines = result.stdout.splitlines()
    assert len(lines) == 3, result.stdout + result.stderr
    for line in lines[:2]:
        assert line.startswith("art: ") and "hra_envs.import_assets()" in line, line
    assert lines[2] == "(56, 56, 3)", lines[2]


# Gymnasium's vector wrappers read metadata["autoreset_mode"] from 1.2 on (Python >= 3.10);
# 1.1's RecordEpisodeStatistics assumes NEXT_STEP and drops the step after each episode's end.
@pytest.mark.skipif(tuple(int(p) for p in gym.__version__.split(".")[:2]) < (1, 2),
                    reason="Gymnasium < 1.2's vector wrappers assume NEXT_STEP autoreset")
def test_gymnasium_same_step_wrappers_and_passive_checks_accept_it():
    """Gymnasium's RecordEpisodeStatistics, told SAME_STEP by the metadata, counts the episodes
    the flags delimit; every observation passes Gymnasium's passive observation check."""
    from gymnasium.utils.passive_env_checker import check_obs
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    n = 6
    venv = RecordEpisodeStatistics(hra_envs.make_vec(MINIGRID, n, seed=3, obs="symbolic"))
    obs, _ = venv.reset()
    rng = np.random.default_rng(1)
    returns, lengths = np.zeros(n), np.zeros(n, dtype=np.int64)
    episodes = 0
    for _ in range(400):
        obs, rewards, terminated, truncated, info = venv.step(rng.integers(0, 7, size=n))
        for row in obs:
            check_obs(row, venv.single_observation_space, "step")
        returns += rewards
        lengths += 1
        done = terminated | truncated
        if done.any():
            assert info["_episode"].tolist() == done.tolist()
            np.testing.assert_allclose(info["episode"]["r"][done], returns[done], rtol=1e-6)
            np.testing.assert_array_equal(info["episode"]["l"][done], lengths[done])
            episodes += int(done.sum())
            returns[done], lengths[done] = 0, 0
        else:
            assert "episode" not in info
    assert episodes >= n  # 400 steps and a 40-step limit: every env finished several


def test_import_assets_rejects_a_file_that_is_not_the_wheel(tmp_path, monkeypatch):
    monkeypatch.setenv("HRA_CACHE_DIR", str(tmp_path / "cache"))
    with pytest.raises(ValueError, match="^wheel: .*cannot read it"):
        hra_envs.import_assets(tmp_path / "missing.whl")
    fake = tmp_path / "procgen-0.10.7-cp310-cp310-manylinux_2_17_x86_64.manylinux2014_x86_64.whl"
    fake.write_bytes(b"not a wheel")
    with pytest.raises(ValueError, match="^wheel: .*SHA-256"):
        hra_envs.import_assets(fake)


@pytest.mark.skipif("HRA_PROCGEN_WHEEL" not in __import__("os").environ,
                    reason="set HRA_PROCGEN_WHEEL to procgen 0.10.7's wheel to import it")
def test_import_assets_then_procgen_art(tmp_path):
    # A fresh process with a fresh cache: import, then step the real pictures.
    import os
    import subprocess
    import sys

    script = (
        "import os, hra_envs, numpy as np\n"
        "info = hra_envs.import_assets(os.environ['HRA_PROCGEN_WHEEL'])\n"
        "assert info['files'] > 1000, info\n"
        "venv = hra_envs.make_vec('procgen-coinrun-v0', 4, art='procgen')\n"
        "obs, _ = venv.reset(seed=0)\n"
        "hra, _ = hra_envs.make_vec('procgen-coinrun-v0', 4, art='hra').reset(seed=0)\n"
        "assert obs.shape == (4, 64, 64, 3) and not np.array_equal(obs, hra)\n"
        "venv.step(np.zeros(4, dtype=np.int64))\n"
        "print('ok')\n"
    )
    env = dict(os.environ, HRA_CACHE_DIR=str(tmp_path))
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert result.stdout.strip() == "ok", result.stdout + result.stderr
