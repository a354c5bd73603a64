"""``hra_envs.make``: one hra env as a ``gymnasium.Env``, and procgen's own game for traces.

``reset(seed=S)`` plays the level that ``Env::reset(S)`` plays in Rust, the same one in hra's
vector envs and training runs: for MiniGrid the level Farama's ``env.reset(seed=S)`` builds, for
Procgen procgen's level seed ``S`` (below 2^31 - 1). A ``reset()`` without a seed plays the next
level of hra's level stream of the last seed given (0 before any): the same sequence as env 0
of ``make_vec(..., seed=S)`` after its first level.

Every id in :data:`hra_envs.registered_ids` is registered with Gymnasium as ``hra/<id>``, so
``gymnasium.make("hra/procgen-coinrun-v0", art="hra")`` and
``gymnasium.make_vec("hra/procgen-coinrun-v0", 64, vectorization_mode="vector_entry_point")``
work too (the latter builds :class:`hra_envs.HraVectorEnv`).
"""

import numbers

import gymnasium as gym
import numpy as np

from . import _native
from ._vector import _count, _default_art, _name, _SpecProperties


def _action(value, num_actions):
    """``value`` as a Python int action, else a ValueError naming ``action``."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"action: expected an integer in 0..{num_actions}, got {value!r}")
    return int(value)


class HraEnv(_SpecProperties, gym.Env):
    """One env of an hra env id; build it with :func:`make` (or ``gymnasium.make("hra/<id>")``).

    Observations are uint8 ``(H, W, C)``: RGB pictures, or MiniGrid's symbolic ``[7, 7, 3]``
    ``image`` encoding with ``obs="symbolic"``. ``terminated`` and ``truncated`` are hra's own
    (the env truncates at its step limit, so no ``TimeLimit`` wrapper is added). Procgen envs
    have :meth:`state`. ``info["level"]`` is the level (reset seed) the episode plays.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}

    def __init__(self, env_id, obs="rgb", *, art=None, distribution_mode=None, num_levels=0,
                 level_start=0, split="train", render_mode=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: hra envs render \"rgb_array\" only, got {render_mode!r}")
        env_id = _name("env_id", env_id)
        self._native = _native.NativeEnv(
            env_id=env_id,
            obs=_name("obs", obs),
            art=_default_art(env_id) if art is None else _name("art", art),
            distribution_mode=None if distribution_mode is None else _name("distribution_mode", distribution_mode),
            num_levels=_count("num_levels", num_levels, 0),
            level_start=_count("level_start", level_start, 0),
            split=_name("split", split),
        )
        shape = self._native.spec.obs_shape
        self.observation_space = gym.spaces.Box(0, 255, shape=shape, dtype=np.uint8)
        self.action_space = gym.spaces.Discrete(self._native.spec.num_actions)
        self.render_mode = render_mode
        self._obs = np.zeros(shape, dtype=np.uint8)

    @property
    def level(self):
        """The level (reset seed) the current episode plays."""
        return self._native.level

    def reset(self, *, seed=None, options=None):
        """Starts an episode on level ``seed`` (None: the next level of the stream)."""
        if options:
            raise ValueError(f"options: hra envs take no reset options, got {options!r}")
        if seed is not None:
            seed = _count("seed", seed, 0)
        super().reset(seed=seed)
        self._native.reset(seed, self._obs)
        return self._obs.copy(), {"level": self._native.level}

    def step(self, action):
        """One step; after ``terminated`` or ``truncated`` call :meth:`reset`."""
        action = _action(action, self._native.spec.num_actions)
        reward, terminated, truncated = self._native.step(action, self._obs)
        return self._obs.copy(), float(reward), terminated, truncated, {"level": self._native.level}

    def render(self):
        """The env's full picture (MiniGrid's whole grid, Crafter's view; Procgen's
        observation), uint8 ``(H, W, 3)``; None without ``render_mode="rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        picture = self._native.render()
        if picture is None:
            return self._obs.copy()
        height, width, pixels = picture
        return np.frombuffer(pixels, dtype=np.uint8).reshape(height, width, 3).copy()

    def state(self):
        """Procgen's game state as the recorded traces hold it: ``level_seed``, ``cur_time``,
        ``step_rand_int``, ``timeout``, ``background_index``, ``bg_pct_x``, ``grid_w``,
        ``grid_h``, ``grid`` (row-major object ids) and ``entities`` (``[type, x, y, vx, vy,
        rx, ry]`` each). ValueError for the other envs."""
        return self._native.state()


def make(env_id, obs="rgb", **options):
    """One env of ``env_id`` as a ``gymnasium.Env``.

    Options (keywords): ``art`` (Procgen's pictures, as in :func:`make_vec`),
    ``distribution_mode`` (Procgen: ``"easy"``/``"hard"``), ``num_levels``, ``level_start``,
    ``split`` (the level set that resets without a seed play), ``render_mode``
    (``"rgb_array"``). Bad arguments raise ``ValueError`` naming the argument.
    """
    allowed = {"art", "distribution_mode", "num_levels", "level_start", "split", "render_mode"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ValueError(f"{unknown[0]}: no such option of hra_envs.make; use {', '.join(sorted(allowed))}")
    return HraEnv(env_id, obs, **options)


class ProcgenGame:
    """Procgen's game with procgen's own options, level sequence and automatic resets, as
    ``procgen.ProcgenGym3Env(num=1, env_name=game, ...)`` plays it: what the traces recorded
    from the real package replay against (``act`` then ``state``). For training use
    :func:`make` or :func:`make_vec`, whose levels follow hra's seeds.
    """

    def __init__(self, game, distribution_mode="easy", start_level=0, num_levels=0, rand_seed=0):
        self._native = _native.NativeProcgenGame(
            _name("game", game), _name("distribution_mode", distribution_mode),
            _count("start_level", start_level, 0), _count("num_levels", num_levels, 0),
            _count("rand_seed", rand_seed, 0))

    def act(self, action):
        """One step with ``action`` (0..15); returns ``(reward, first)``, ``first`` meaning the
        episode ended and the game already plays the next one."""
        return self._native.act(_action(action, 15))

    def state(self):
        """The game state, with the keys of :meth:`HraEnv.state`."""
        return self._native.state()


def _register_all():
    """Registers ``hra/<id>`` with Gymnasium for every hra env id (once per process)."""
    for env_id in _native.registered_ids:
        gym_id = f"hra/{env_id}"
        if gym_id in gym.registry:
            continue
        gym.register(
            id=gym_id,
            entry_point="hra_envs._single:HraEnv",
            vector_entry_point="hra_envs._vector:HraVectorEnv",
            kwargs={"env_id": env_id},
            max_episode_steps=None,
        )
