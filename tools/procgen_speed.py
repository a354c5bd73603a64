#!/usr/bin/env python3
"""hra's procgen port against the real procgen 0.10.7, side by side on this machine.

For each game, alternating runs (real package, hra, real package, hra, ...) measure steps per
CPU-second of 64 envs with 64x64 RGB observations and uniformly random actions, easy mode,
resets included:

- the real package: `procgen.ProcgenGym3Env(num=64, env_name=GAME, distribution_mode="easy")`,
  `env.act(actions)` + `env.observe()` per step, CPU time of its own process (all threads);
- hra: `hra env bench procgen-GAME-v0 --envs 64 --threads 1 --art ART`, the `VecEnv x64
  threads=1` row's steps/CPU-s (`--art procgen`, the default: procgen's real pictures, which need
  `hra env assets procgen`; target >= 3x. `--art hra`: hra's own art; target >= 5x).

The ratio is median(hra) / median(real package) per game. Nothing is divided by a figure
recorded elsewhere: both sides run here, now.

Set-up (procgen has wheels up to Python 3.10 only):
    python3.10 -m venv /tmp/procgen-venv
    /tmp/procgen-venv/bin/pip install procgen==0.10.7 "numpy<2"
    cargo build --release
    python3 tools/procgen_speed.py --python /tmp/procgen-venv/bin/python --out speed.md
"""

import argparse
import platform
import re
import statistics
import subprocess
import sys
import time

GAMES = [
    "bigfish", "bossfight", "caveflyer", "chaser", "climber", "coinrun", "dodgeball", "fruitbot",
    "heist", "jumper", "leaper", "maze", "miner", "ninja", "plunder", "starpilot",
]

REAL = r"""
import sys, time
import numpy as np
from procgen import ProcgenGym3Env
game, envs, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
env = ProcgenGym3Env(num=envs, env_name=game, distribution_mode="easy", rand_seed=0)
rng = np.random.RandomState(0)
acts = [rng.randint(0, 15, size=envs) for _ in range(64)]
env.observe()
t0 = time.process_time()
for i in range(steps // envs):
    env.act(acts[i % 64])
    env.observe()
print((steps // envs) * envs / (time.process_time() - t0))
"""


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def real_rate(python, game, envs, steps):
    out = subprocess.run([python, "-c", REAL, game, str(envs), str(steps)],
                         check=True, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def hra_rate(hra, game, envs, steps, art):
    out = subprocess.run([hra, "env", "bench", f"procgen-{game}-v0", "--envs", str(envs),
                          "--threads", "1", "--steps", str(steps), "--resets", "50",
                          "--art", art],
                         check=True, capture_output=True, text=True)
    for line in out.stdout.splitlines():
        if line.startswith(f"VecEnv x{envs} threads=1"):
            return float(line.split()[-1])
    raise SystemExit(f"hra env bench printed no 'VecEnv x{envs} threads=1' row:\n{out.stdout}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", required=True,
                    help="a Python 3.10 with procgen==0.10.7 installed (see the module doc)")
    ap.add_argument("--hra", default="target/release/hra", help="the hra binary")
    ap.add_argument("--games", default="all", help="comma-separated games, or all")
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--real-steps", type=int, default=128_000,
                    help="steps per real-package run")
    ap.add_argument("--hra-steps", type=int, default=640_000, help="steps per hra run")
    ap.add_argument("--rounds", type=int, default=3, help="alternating runs per side and game")
    ap.add_argument("--art", default="procgen", choices=["procgen", "hra"],
                    help="what hra draws: procgen's real pictures or hra's own art")
    ap.add_argument("--out", help="also write the markdown table to this file")
    args = ap.parse_args()
    games = GAMES if args.games == "all" else args.games.split(",")
    for g in games:
        if g not in GAMES:
            raise SystemExit(f"--games: unknown procgen game `{g}`: use {', '.join(GAMES)}")
    if args.envs < 1 or args.rounds < 1:
        raise SystemExit("--envs and --rounds must be at least 1")

    lines = [
        f"Side by side on {cpu_model()}, {time.strftime('%Y-%m-%d')}: {args.envs} envs, RGB, easy, "
        f"random actions, hra art `{args.art}`, {args.rounds} alternating runs per side (median); "
        f"`python3 tools/procgen_speed.py`.",
        "",
        "| game | procgen 0.10.7 steps/CPU-s | hra steps/CPU-s | ratio |",
        "|---|---:|---:|---:|",
    ]
    print("\n".join(lines), flush=True)
    for g in games:
        real, ours = [], []
        for _ in range(args.rounds):
            real.append(real_rate(args.python, g, args.envs, args.real_steps))
            ours.append(hra_rate(args.hra, g, args.envs, args.hra_steps, args.art))
        r, o = statistics.median(real), statistics.median(ours)
        row = f"| {g} | {r:,.0f} | {o:,.0f} | {o / r:.1f}x |"
        lines.append(row)
        print(row, flush=True)
    if args.out:
        with open(args.out, "w") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
