"""HraVectorEnv.send / recv / async_reset (EnvPool's asynchronous API)."""

import re

import numpy as np
import pytest

import hra_envs

MINIGRID = "MiniGrid-MultiRoom-N2-S4-v0"


def pair(n=6):
    return (hra_envs.make_vec(MINIGRID, n, seed=3, obs="symbolic"),
            hra_envs.make_vec(MINIGRID, n, seed=3, obs="symbolic"))


def test_send_then_recv_is_a_step():
    sync, asy = pair()
    rng = np.random.default_rng(0)
    finished = 0
    for _ in range(300):
        actions = rng.integers(0, 7, size=6)
        obs, rewards, terminated, truncated, infos = sync.step(actions)
        asy.send(actions)
        a_obs, a_rewards, a_terminated, a_truncated, a_infos = asy.recv()
        assert np.array_equal(a_infos["env_id"], np.arange(6))
        assert np.array_equal(obs, a_obs) and np.array_equal(rewards, a_rewards)
        assert np.array_equal(terminated, a_terminated) and np.array_equal(truncated, a_truncated)
        if "final_obs" in infos:
            finished += 1
            assert np.array_equal(infos["_final_obs"], a_infos["_final_obs"])
            for row in np.flatnonzero(infos["_final_obs"]):
                assert np.array_equal(infos["final_obs"][row], a_infos["final_obs"][row])
    assert finished > 0


def test_sends_of_some_envs_in_any_order_step_just_those():
    sync, asy = pair()
    rng = np.random.default_rng(1)
    for t in range(200):
        actions = rng.integers(0, 7, size=6)
        obs, rewards, terminated, truncated, _ = sync.step(actions)
        halves = [np.array([4, 1]), np.array([0, 5, 2, 3])] if t % 2 else [np.array([3]), np.array([5, 0, 1, 2, 4])]
        for ids in halves:
            asy.send(actions[ids], ids)
        assert asy._native.pending == 2
        for ids in halves:
            a_obs, a_rewards, a_terminated, a_truncated, infos = asy.recv()
            assert np.array_equal(infos["env_id"], ids)
            assert np.array_equal(a_obs, obs[ids]) and np.array_equal(a_rewards, rewards[ids])
            assert np.array_equal(a_terminated, terminated[ids])
            assert np.array_equal(a_truncated, truncated[ids])


def test_the_envpool_loop():
    venv = hra_envs.make_vec(MINIGRID, 4, seed=0, obs="symbolic")
    venv.async_reset()
    obs, rewards, terminated, truncated, infos = venv.recv()
    assert obs.shape == (4, 7, 7, 3) and list(infos["env_id"]) == [0, 1, 2, 3]
    rng = np.random.default_rng(2)
    for _ in range(100):
        ids = infos["env_id"]
        venv.send(rng.integers(0, 7, size=len(ids)), ids)
        obs, rewards, terminated, truncated, infos = venv.recv()
        assert obs.shape == (4, 7, 7, 3)


@pytest.mark.parametrize("call, field", [
    (lambda v: v.recv(), "recv"),
    (lambda v: v.send([1, 1], [0]), "actions"),
    (lambda v: v.send([1], [9]), "env_ids"),
    (lambda v: v.send([1], [-1]), "env_ids"),
    (lambda v: v.send([1, 2], [1, 1]), "env_ids"),
    (lambda v: v.send([7], [0]), "actions[0]"),
    (lambda v: v.send([0.5], [0]), "actions"),
    (lambda v: v.send([1], [0.5]), "env_ids"),
])
def test_bad_sends_are_value_errors(call, field):
    venv = hra_envs.make_vec(MINIGRID, 3, obs="symbolic")
    with pytest.raises(ValueError, match="^" + re.escape(field) + ":"):
        call(venv)


def test_envs_in_flight_wait_for_recv():
    venv = hra_envs.make_vec(MINIGRID, 3, obs="symbolic")
    venv.send([1], [0])
    with pytest.raises(ValueError, match="^env_ids: env 0 is already being stepped"):
        venv.send([1], [0])
    with pytest.raises(ValueError, match="^step: 1 send"):
        venv.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match="^reset: 1 send"):
        venv.reset()
    with pytest.raises(ValueError, match="^reset: 1 send"):
        venv.reset(seed=2)
    venv.recv()
    venv.step(np.zeros(3, dtype=np.int64))
