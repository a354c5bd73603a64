"""CleanRL-style PPO on Procgen CoinRun through ``hra_envs``, with HRA in about three lines.

One file, PyTorch, no framework: PPO with the IMPALA CNN and the hyperparameters of CleanRL's
``ppo_procgen.py`` (64 envs x 256 steps, 3 epochs x 8 minibatches, Adam lr 5e-4 eps 1e-5,
gamma 0.999, lambda 0.95, clip 0.2 with value clipping, entropy 0.01, value coefficient 0.5,
gradient norm 0.5, rewards scaled by a running return std and clipped to +-10), playing hra's
Rust Procgen (``hra_envs.make_vec("procgen-coinrun-v0", ...)``, 200 easy training levels).

Turning it into HRA (Horizon Regularized Advantage, Nafi et al. 2024) takes the three places
marked ``# HRA``:

1. the critic has one output per discount, ``nn.Linear(256, len(gammas))``;
2. CleanRL's GAE loop becomes one call of ``hra_envs.advantages(...)``, which returns every head's
   GAE advantages and lambda-returns (``returns [T, N, H]``) and their combination
   (``combined [T, N]``: the mean for HRA-Avg, hyperbolic weights for HRA-Hyp);
3. the clipped value loss runs over ``[batch, H]``: each head regresses its own lambda-return,
   and the value loss is the mean of the per-head losses.

The policy uses the combined advantage. ``--hra-mode ppo`` (one head, gamma 0.999) is plain PPO
computed by the same call. Beyond CleanRL, truncated episodes are bootstrapped: ``make_vec``
auto-resets in the same step (Gymnasium's ``AutoresetMode.SAME_STEP``), so the value of a
truncated episode's true last observation, ``infos["final_obs"]``, is computed by every head and
passed as ``final_values``; terminated episodes are not bootstrapped.

Install (from the repository root; building ``hra_envs`` needs a Rust toolchain)::

    pip install ./crates/hra-py gymnasium torch

Run a few updates (64 x 256 = 16,384 steps per update, so 65,536 steps are 4 updates; on a
busy 2-core CPU one update took about a quarter of an hour, so full runs of 25M steps want a GPU)::

    python examples/python/cleanrl_ppo_procgen.py --total-timesteps 65536 --hra-mode avg \\
        --art hra --torch-threads 2 --eval-episodes 16

``--art procgen`` (the default) draws procgen 0.10.7's own pictures, imported once per machine
with ``python -c "import hra_envs; hra_envs.import_assets()"``; ``--art hra`` needs nothing.
``--hra-mode hyp --hyp-k 0.1`` is HRA-Hyp (reading B of docs/algorithms.md section 4.3 unless
``--gammas-are abscissae``). ``--eval-episodes N`` plays one episode in each of N envs on held-out
levels (``split="test"``) at the end.

This example is not run in CI: PyTorch is gigabytes. hra's own Rust trainer (``hra train``) is
the project's reference implementation; this file shows the Python path.
"""

import argparse
import random
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from torch.distributions import Categorical

import hra_envs

ENV_ID = "procgen-coinrun-v0"
DEFAULT_GAMMAS = {"ppo": "0.999", "avg": "0.9,0.95,0.97,0.98,0.99", "hyp": "0.9,0.95,0.97,0.98,0.99"}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--total-timesteps", type=int, default=25_000_000)
    p.add_argument("--num-levels", type=int, default=200, help="training levels (0: unbounded)")
    p.add_argument("--distribution-mode", default="easy", choices=["easy", "hard"])
    p.add_argument("--art", default="procgen", choices=["procgen", "hra"],
                   help="procgen's pictures (needs hra_envs.import_assets()) or hra's own")
    p.add_argument("--hra-mode", default="ppo", choices=["ppo", "avg", "hyp"],
                   help="ppo: one head; avg: HRA-Avg; hyp: HRA-Hyp")
    p.add_argument("--gammas", default=None,
                   help="comma-separated head discounts, ascending; default 0.999 for ppo, "
                        "the paper's 0.9,0.95,0.97,0.98,0.99 for avg and hyp")
    p.add_argument("--hyp-k", type=float, default=0.1, help="HRA-Hyp's exponent k")
    p.add_argument("--gammas-are", default="head-discounts", choices=["head-discounts", "abscissae"],
                   help="HRA-Hyp: the list is the heads' discounts (reading B) or the Riemann abscissae (A)")
    p.add_argument("--learning-rate", type=float, default=5e-4)
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--num-steps", type=int, default=256)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--num-minibatches", type=int, default=8)
    p.add_argument("--update-epochs", type=int, default=3)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.01)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--reward-norm-gamma", type=float, default=0.999,
                   help="discount of the running return that scales rewards (the same for every mode)")
    p.add_argument("--eval-episodes", type=int, default=0,
                   help="at the end, one episode in each of this many envs on held-out levels (0: none)")
    p.add_argument("--torch-threads", type=int, default=0, help="torch.set_num_threads (0: torch's default)")
    p.add_argument("--cpu", action="store_true", help="do not use CUDA even where it is available")
    args = p.parse_args()
    args.gammas = [float(g) for g in (args.gammas or DEFAULT_GAMMAS[args.hra_mode]).split(",")]
    if args.hra_mode == "ppo" and len(args.gammas) != 1:
        p.error(f"--hra-mode ppo has one value head: give one discount, got --gammas {args.gammas}")
    args.batch_size = args.num_envs * args.num_steps
    if args.batch_size % args.num_minibatches:
        p.error("--num-envs x --num-steps must be divisible by --num-minibatches")
    args.minibatch_size = args.batch_size // args.num_minibatches
    args.num_updates = args.total_timesteps // args.batch_size
    if args.num_updates < 1:
        p.error(f"--total-timesteps must be at least one update, {args.batch_size} steps")
    return args


def orthogonal(layer, gain):
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


class Residual(nn.Module):
    """x + conv(relu(conv(relu(x)))), 3x3 same convolutions (CleanRL's block; the HRA author's
    PyTorch code carries relu(x) on the skip path instead, hra's ``net.relu_skip``)."""

    def __init__(self, channels):
        super().__init__()
        self.first = nn.Conv2d(channels, channels, 3, padding=1)
        self.second = nn.Conv2d(channels, channels, 3, padding=1)

    def forward(self, x):
        return x + self.second(F.relu(self.first(F.relu(x))))


def impala_stage(in_channels, out_channels):
    """conv 3x3 -> max-pool 3/2 (halves H and W, rounding up) -> two residual blocks."""
    return nn.Sequential(nn.Conv2d(in_channels, out_channels, 3, padding=1),
                         nn.MaxPool2d(3, stride=2, padding=1),
                         Residual(out_channels), Residual(out_channels))


class Agent(nn.Module):
    """IMPALA CNN (16, 32, 32 channels) -> 256 features -> policy logits and ``heads`` values."""

    def __init__(self, obs_shape, num_actions, heads):
        super().__init__()
        h, w, c = obs_shape
        stages, channels = [], c
        for out in (16, 32, 32):
            stages.append(impala_stage(channels, out))
            channels, h, w = out, (h + 1) // 2, (w + 1) // 2
        self.trunk = nn.Sequential(*stages, nn.Flatten(), nn.ReLU(),
                                   nn.Linear(channels * h * w, 256), nn.ReLU())
        self.actor = orthogonal(nn.Linear(256, num_actions), 0.01)
        self.critic = orthogonal(nn.Linear(256, heads), 1.0)  # HRA: one value column per discount

    def features(self, obs):
        return self.trunk(obs.permute(0, 3, 1, 2).float() / 255.0)  # uint8 NHWC -> float NCHW in [0, 1]

    def value(self, obs):
        return self.critic(self.features(obs))  # [B, H]

    def act(self, obs, action=None):
        hidden = self.features(obs)
        dist = Categorical(logits=self.actor(hidden))
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action), dist.entropy(), self.critic(hidden)


def listed(numbers, spec):
    return "[" + " ".join(format(x, spec) for x in numbers) + "]"


def make_envs(args, num_envs, split="train"):
    return hra_envs.make_vec(ENV_ID, num_envs, seed=args.seed, num_levels=args.num_levels,
                             distribution_mode=args.distribution_mode, art=args.art, split=split)


class RewardScaler:
    """Divides rewards by the running std of a discounted return and clips them to +-``clip``
    (Gymnasium's ``NormalizeReward`` + ``ClipReward``, as CleanRL wraps Procgen). Written out here
    so it is right for SAME_STEP autoreset whatever the Gymnasium version: the return restarts
    right after the step that ended an episode. Every head sees the same scaled rewards."""

    def __init__(self, num_envs, gamma, clip=10.0, epsilon=1e-8):
        self.ret = np.zeros(num_envs)
        self.gamma, self.clip, self.epsilon = gamma, clip, epsilon
        self.mean, self.var, self.count = 0.0, 1.0, 1e-4

    def __call__(self, reward, done):
        self.ret = self.ret * self.gamma + reward
        # Chan et al.'s parallel update of the running mean and variance with this batch.
        batch_mean, batch_var, batch_count = self.ret.mean(), self.ret.var(), len(self.ret)
        delta, total = batch_mean - self.mean, self.count + batch_count
        self.var = (self.var * self.count + batch_var * batch_count
                    + delta**2 * self.count * batch_count / total) / total
        self.mean, self.count = self.mean + delta * batch_count / total, total
        self.ret[done] = 0.0
        return np.clip(reward / np.sqrt(self.var + self.epsilon), -self.clip, self.clip)


def evaluate(agent, args, device):
    """Mean raw return of the first episode of each of ``--eval-episodes`` envs on held-out levels
    (one per env, so short episodes are not over-counted), actions sampled from the policy."""
    envs = make_envs(args, args.eval_episodes, split="test")
    obs, _ = envs.reset()
    running = np.zeros(args.eval_episodes)
    returns = np.full(args.eval_episodes, np.nan)
    while np.isnan(returns).any():
        with torch.no_grad():
            action, _, _, _ = agent.act(torch.from_numpy(obs).to(device))
        obs, reward, term, trunc, _ = envs.step(action.cpu().numpy())
        running += reward
        first = (term | trunc) & np.isnan(returns)
        returns[first] = running[first]
        running[term | trunc] = 0.0
    envs.close()
    return float(returns.mean())


def main():
    args = parse_args()
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    if args.torch_threads:
        torch.set_num_threads(args.torch_threads)
    device = torch.device("cuda" if torch.cuda.is_available() and not args.cpu else "cpu")

    envs = make_envs(args, args.num_envs)
    scale_rewards = RewardScaler(args.num_envs, args.reward_norm_gamma)
    T, N, H = args.num_steps, args.num_envs, len(args.gammas)
    obs_shape = envs.single_observation_space.shape  # (64, 64, 3), uint8
    agent = Agent(obs_shape, envs.single_action_space.n, H).to(device)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)
    advantage_options = dict(gammas=args.gammas, lam=args.gae_lambda, bootstrap_truncated=True,
                             combine="hyperbolic" if args.hra_mode == "hyp" else "mean")
    if args.hra_mode == "hyp":
        advantage_options.update(k=args.hyp_k, gammas_are=args.gammas_are)
    print(f"{ENV_ID} ({args.distribution_mode}, {args.num_levels} levels, art={args.art}), "
          f"{N} envs x {T} steps, {args.num_updates} updates, mode {args.hra_mode}, gammas {args.gammas}, "
          f"device {device}, torch {torch.__version__}, {torch.get_num_threads()} threads", flush=True)

    # Rollout storage, time-major. values has T + 1 rows: row T is the bootstrap value of the
    # observation after the last step. final_values holds V(final_obs) of truncated episodes.
    obs = torch.zeros((T, N, *obs_shape), dtype=torch.uint8, device=device)
    actions = torch.zeros((T, N), dtype=torch.long, device=device)
    logprobs = torch.zeros((T, N), device=device)
    rewards = np.zeros((T, N), dtype=np.float32)
    terminated = np.zeros((T, N), dtype=bool)
    truncated = np.zeros((T, N), dtype=bool)
    values = np.zeros((T + 1, N, H), dtype=np.float32)
    final_values = np.zeros((T, N, H), dtype=np.float32)

    global_step, start = 0, time.time()
    running_return = np.zeros(N)
    next_obs, _ = envs.reset()
    next_obs = torch.from_numpy(next_obs).to(device)
    for update in range(1, args.num_updates + 1):
        episode_returns = []
        final_values[:] = 0.0
        for t in range(T):
            global_step += N
            obs[t] = next_obs
            with torch.no_grad():
                action, logprob, _, value = agent.act(next_obs)
            values[t] = value.cpu().numpy()
            actions[t], logprobs[t] = action, logprob
            step_obs, reward, term, trunc, infos = envs.step(action.cpu().numpy())
            done = term | trunc
            rewards[t], terminated[t], truncated[t] = scale_rewards(reward, done), term, trunc
            running_return += reward  # raw rewards, for the log
            episode_returns += running_return[done].tolist()
            running_return[done] = 0.0
            # SAME_STEP autoreset: step_obs is already the next episode's first observation.
            # A truncated (not terminated) episode is bootstrapped from its true last one.
            cut = trunc & ~term
            if cut.any():
                final_obs = torch.from_numpy(np.stack(infos["final_obs"][cut])).to(device)
                with torch.no_grad():
                    final_values[t, cut] = agent.value(final_obs).cpu().numpy()
            next_obs = torch.from_numpy(step_obs).to(device)
        with torch.no_grad():
            values[T] = agent.value(next_obs).cpu().numpy()

        # HRA: every head's GAE and lambda-return and their combination, in one call.
        out = hra_envs.advantages(rewards=rewards, values=values, terminated=terminated,
                                  truncated=truncated, final_values=final_values, **advantage_options)
        b_advantages = torch.from_numpy(out["combined"]).to(device).reshape(-1)  # [T*N]
        b_returns = torch.from_numpy(out["returns"]).to(device).reshape(-1, H)  # [T*N, H]
        b_values = torch.from_numpy(values[:T]).to(device).reshape(-1, H)  # [T*N, H]
        b_obs = obs.reshape(-1, *obs_shape)
        b_actions, b_logprobs = actions.reshape(-1), logprobs.reshape(-1)

        for _ in range(args.update_epochs):
            stats = []  # per minibatch of the last epoch, for the log
            order = torch.randperm(args.batch_size, device=device)
            for mb in order.split(args.minibatch_size):
                _, newlogprob, entropy, newvalue = agent.act(b_obs[mb], b_actions[mb])
                logratio = newlogprob - b_logprobs[mb]
                ratio = logratio.exp()

                adv = b_advantages[mb]
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                pg_loss = torch.max(-adv * ratio,
                                    -adv * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)).mean()

                # HRA: the clipped value loss elementwise over [minibatch, H], each head against
                # its own lambda-return and clipped around its own old value; then the mean of
                # the per-head losses.
                old, target = b_values[mb], b_returns[mb]
                clipped = old + (newvalue - old).clamp(-args.clip_coef, args.clip_coef)
                head_loss = 0.5 * torch.max((newvalue - target) ** 2, (clipped - target) ** 2).mean(0)
                v_loss = head_loss.mean()
                entropy_loss = entropy.mean()
                loss = pg_loss - args.ent_coef * entropy_loss + args.vf_coef * v_loss

                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
                with torch.no_grad():
                    stats.append(dict(pg_loss=pg_loss.item(), v_loss=v_loss.item(),
                                      head_loss=head_loss.cpu().numpy(), entropy=entropy_loss.item(),
                                      approx_kl=((ratio - 1) - logratio).mean().item(),
                                      clipfrac=((ratio - 1).abs() > args.clip_coef).float().mean().item()))

        mean = {key: np.mean([row[key] for row in stats], axis=0) for key in stats[0]}
        with np.errstate(divide="ignore", invalid="ignore"):
            explained = 1 - np.var(out["returns"] - values[:T], axis=(0, 1)) / np.var(out["returns"], axis=(0, 1))
        episodes = "n/a (no episode ended)"
        if episode_returns:
            episodes = (f"{np.mean(episode_returns):.2f} over {len(episode_returns)} episodes "
                        f"({int((truncated & ~terminated).sum())} truncated)")
        print(f"update {update}/{args.num_updates} steps {global_step} "
              f"SPS {int(global_step / (time.time() - start))} return {episodes} | last epoch: "
              f"pg_loss {mean['pg_loss']:.4f} v_loss {mean['v_loss']:.4f} per head {listed(mean['head_loss'], '.4f')} "
              f"entropy {mean['entropy']:.3f} approx_kl {mean['approx_kl']:.4f} clipfrac {mean['clipfrac']:.3f} "
              f"explained_var {listed(explained, '.2f')}", flush=True)

    envs.close()
    if args.eval_episodes:
        print(f"test levels: mean return {evaluate(agent, args, device):.2f} "
              f"over {args.eval_episodes} episodes", flush=True)


if __name__ == "__main__":
    main()
