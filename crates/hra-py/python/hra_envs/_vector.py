"""``hra_envs.make_vec``: hra-envs' ``VecEnv`` as a ``gymnasium.vector.VectorEnv``.

Rust steps the envs (in parallel on its own threads once that pays, with the GIL released)
straight into NumPy arrays this class owns: the observations of all envs are one uint8 batch
``[N, H, W, C]`` written in place, never copied per env.

Auto-reset is Gymnasium's ``AutoresetMode.SAME_STEP``, because that is what hra's ``VecEnv``
does: an env whose episode ends in ``step`` is reset in that same call, the returned
observation is the new episode's first one, and the episode's true last observation is in
``infos["final_obs"][n]`` (where ``infos["_final_obs"][n]`` is set), as Gymnasium's own
``SyncVectorEnv(autoreset_mode=SAME_STEP)`` reports it. No transition is wasted or fake.
"""

import numbers

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native


def _count(field, value, minimum):
    """``value`` as a Python int ≥ ``minimum``, else a ValueError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{field}: expected an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{field}: must be at least {minimum}, got {value}")
    if value >= 2**64:
        raise ValueError(f"{field}: must be below 2^64, got {value}")
    return int(value)


def _name(field, value):
    if not isinstance(value, str):
        raise ValueError(f"{field}: expected a string, got {value!r}")
    return value


class _SpecProperties:
    """``env_id`` and ``max_episode_steps`` of an env built on a native env (``self._native``)."""

    @property
    def env_id(self):
        """The registered id played (``distribution_mode`` folded in)."""
        return self._native.spec.env_id

    @property
    def max_episode_steps(self):
        """Step limit after which an episode is truncated."""
        return self._native.spec.max_episode_steps


class HraVectorEnv(_SpecProperties, VectorEnv):
    """N envs of one hra env id; build it with :func:`make_vec`.

    ``reset(seed=S)`` rebuilds the envs as ``make_vec(..., seed=S)`` would (the same levels in
    every env); ``reset()`` starts the next level of each env's level stream. With
    ``copy=False``, ``reset`` and ``step`` return the batch Rust writes into, which the next
    call overwrites (copy it to keep it); with ``copy=True`` (the default, as Gymnasium's
    vector envs) they return one copy of the whole batch.
    """

    def __init__(self, env_id, num_envs, *, seed=0, num_levels=0, level_start=0, split="train",
                 distribution_mode=None, obs="rgb", art=None, threads=0, copy=True):
        self._options = dict(
            env_id=_name("env_id", env_id),
            num_envs=_count("num_envs", num_envs, 1),
            num_levels=_count("num_levels", num_levels, 0),
            level_start=_count("level_start", level_start, 0),
            split=_name("split", split),
            distribution_mode=None if distribution_mode is None else _name("distribution_mode", distribution_mode),
            obs=_name("obs", obs),
            art=_default_art(env_id) if art is None else _name("art", art),
            threads=_count("threads", threads, 0),
        )
        self._copy = bool(copy)
        self._native = self._build(_count("seed", seed, 0))
        self.num_envs = self._options["num_envs"]
        shape = self._native.spec.obs_shape
        self.single_observation_space = gym.spaces.Box(0, 255, shape=shape, dtype=np.uint8)
        self.single_action_space = gym.spaces.Discrete(self._native.spec.num_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}
        self.render_mode = None
        self.spec = None
        n = self.num_envs
        self._obs = np.zeros((n, *shape), dtype=np.uint8)
        self._final_obs = np.zeros((n, *shape), dtype=np.uint8)
        self._rewards = np.zeros(n, dtype=np.float32)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._native.observe(self._obs)
        self._reset_batch = None

    def _build(self, seed):
        self._seed = seed
        return _native.NativeVecEnv(seed=seed, **self._options)

    def levels(self):
        """The level (reset seed) each env is playing, as ``uint64`` ``[N]``."""
        return np.asarray(self._native.levels(), dtype=np.uint64)

    def _out(self, array):
        return array.copy() if self._copy else array

    def reset(self, *, seed=None, options=None):
        """New episodes in every env; ``seed`` (an int) restarts every level stream from it."""
        if options:
            raise ValueError(f"options: hra envs take no reset options, got {options!r}")
        self._reset_batch = None
        if seed is None:
            self._native.reset(self._obs)
        else:
            if self._native.pending:
                raise ValueError(f"reset: {self._native.pending} send() calls wait for recv(); "
                                 "receive them first")
            self._native = self._build(_count("seed", seed, 0))
            self._native.observe(self._obs)
        return self._out(self._obs), {}

    def step(self, actions):
        """Steps env ``n`` with ``actions[n]``; finished envs reset in this same step."""
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(f"actions: expected shape ({self.num_envs},), got {actions.shape}")
        if actions.dtype.kind not in "iu":
            raise ValueError(f"actions: expected integers, got dtype {actions.dtype}")
        actions = np.ascontiguousarray(actions, dtype=np.int64)
        self._native.step(actions, self._obs, self._rewards, self._terminated, self._truncated,
                          self._final_obs)
        infos = {}
        finished = self._terminated | self._truncated
        if finished.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for n in np.flatnonzero(finished):
                final_obs[n] = self._final_obs[n].copy()
            infos["final_obs"] = final_obs
            infos["_final_obs"] = finished
        return (self._out(self._obs), self._rewards.copy(), self._terminated.copy(),
                self._truncated.copy(), infos)

    def send(self, actions, env_ids=None):
        """EnvPool's asynchronous step: hands the step of envs ``env_ids`` (all when None; env
        ``env_ids[k]`` takes ``actions[k]``) to a Rust worker thread and returns at once, so the
        caller can compute while they step; :meth:`recv` collects the result. Sends queue up
        (several may be in flight, each env in one at a time); :meth:`step` and :meth:`reset`
        wait until every send is received."""
        actions = np.asarray(actions)
        ids = np.arange(self.num_envs) if env_ids is None else np.asarray(env_ids)
        if ids.ndim != 1 or ids.dtype.kind not in "iu":
            raise ValueError(f"env_ids: expected a 1-d array of env indices, got {env_ids!r}")
        if actions.shape != ids.shape:
            raise ValueError(f"actions: expected shape {ids.shape} (one per env id), got {actions.shape}")
        if actions.dtype.kind not in "iu":
            raise ValueError(f"actions: expected integers, got dtype {actions.dtype}")
        self._native.send(actions.astype(np.int64).tolist(), ids.astype(np.int64).tolist())

    def recv(self):
        """The oldest :meth:`send`'s result, waiting for it: ``(obs, rewards, terminated,
        truncated, infos)`` with one row per env sent, in the order sent, and
        ``infos["env_id"]`` naming them (after :meth:`async_reset`, every env's first
        observation). Finished envs reset in that step, as in :meth:`step`."""
        if self._reset_batch is not None:
            batch, self._reset_batch = self._reset_batch, None
            return batch
        env_ids, obs, rewards, terminated, truncated, final_obs = self._native.recv()
        infos = {"env_id": env_ids}
        finished = terminated | truncated
        if finished.any():
            final = np.full(len(env_ids), None, dtype=object)
            for row in np.flatnonzero(finished):
                final[row] = final_obs[row]
            infos["final_obs"] = final
            infos["_final_obs"] = finished
        return obs, rewards, terminated, truncated, infos

    def async_reset(self, *, seed=None):
        """EnvPool's start of an asynchronous loop: resets every env (as :meth:`reset`) and
        makes their first observations the next :meth:`recv`'s result."""
        obs, _ = self.reset(seed=seed)
        n = self.num_envs
        self._reset_batch = (obs.copy(), np.zeros(n, np.float32), np.zeros(n, np.bool_),
                             np.zeros(n, np.bool_), {"env_id": np.arange(n, dtype=np.int64)})

    def close_extras(self, **kwargs):
        self._native = None


def _default_art(env_id):
    """``art=None``: procgen's pictures for a Procgen id (as hra's Procgen configs default to),
    hra's for the other envs, which have no choice of pictures."""
    return "procgen" if isinstance(env_id, str) and env_id.startswith("procgen-") else "hra"


def make_vec(env_id, num_envs, seed=0, num_levels=0, level_start=0, distribution_mode=None,
             obs="rgb", art=None, *, split="train", threads=0, copy=True):
    """``num_envs`` envs of ``env_id`` as a ``gymnasium.vector.VectorEnv`` (same-step autoreset).

    - ``seed``: the run seed; env ``n`` plays the levels hra's ``LevelSampler`` streams for
      ``(seed, n)``, so the same seed gives the same levels and observations as in Rust.
    - ``num_levels``, ``level_start``, ``split``: the level set, Procgen's convention:
      ``split="train"`` plays ``level_start .. level_start + num_levels`` (0 = unbounded),
      ``split="test"`` only levels that train set never holds (the held-out protocol).
    - ``distribution_mode``: Procgen only, ``"easy"`` or ``"hard"`` (folded into the id as hra's
      configs do: ``procgen-coinrun-v0`` with ``"hard"`` plays ``procgen-coinrun-hard-v0``);
      ``None`` plays the id as named.
    - ``obs``: ``"rgb"`` or ``"symbolic"`` (MiniGrid's ``[7, 7, 3]`` image encoding).
    - ``art``: Procgen's pictures, ``"procgen"`` (procgen 0.10.7's own, the default for Procgen
      ids: import them once with ``hra_envs.import_assets()``) or ``"hra"`` (hra's own, no
      assets); ``None`` means ``"procgen"`` for a Procgen id and nothing for the other envs.
    - ``threads``: Rust threads stepping the envs (0: one per core; 1: the calling thread).
    - ``copy``: return copies of the observation batch (True) or the batch Rust writes into.
    """
    return HraVectorEnv(env_id, num_envs, seed=seed, num_levels=num_levels,
                        level_start=level_start, split=split,
                        distribution_mode=distribution_mode, obs=obs, art=art,
                        threads=threads, copy=copy)
