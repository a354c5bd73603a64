#!/usr/bin/env python3
"""hra_envs.make_vec against the real minigrid, crafter and procgen packages, side by side.

For each env, alternating runs (real package, hra threads=0, hra threads=1, real package, ...)
measure batched steps of 64 envs with uniformly random actions, resets included, each run in its
own process, so that its CPU time (`time.process_time`, all the process's threads) is its own.
Every run builds its envs and resets them (not timed), takes a few warm-up steps (not timed),
then times a number of batched steps; the actions come from `numpy.random.default_rng(seed)`,
drawn before the clock starts. A row's figure is the median over the rounds.

- hra: `hra_envs.make_vec(ID, 64, ...)` (same-step autoreset) and `envs.step(actions)`, at
  `threads=0` (Rust threads, one per core) and `threads=1` (the calling thread only: one core);
- MiniGrid: `gymnasium.vector.SyncVectorEnv` of 64 `ImgObsWrapper(gymnasium.make(ID))` (the
  7x7x3 image hra's `obs="symbolic"` returns) with `autoreset_mode=AutoresetMode.SAME_STEP`, so
  that every counted step is a real transition as in hra;
- Crafter: 64 `crafter.Env(seed=seed + n)` stepped in a Python loop that resets an env in the
  step its episode ends and stacks the 64 observations into one batch;
- Procgen: `procgen.ProcgenGym3Env(num=64, env_name=GAME, distribution_mode="easy")`,
  `env.act(actions)` + `env.observe()` per step (its default `num_threads=4`), against hra at
  `art="hra"` (hra's own pictures; target >= 5x) and `art="procgen"` (procgen 0.10.7's, imported
  once with `hra_envs.import_assets()`; target >= 3x).

Targets are per CPU-second: >= 100x for MiniGrid and Crafter. The ratio is median(hra) /
median(real package) of steps per CPU-second; nothing is divided by a figure recorded elsewhere.
MiniGrid and Crafter run under `--python`, Procgen under `--procgen-python` (procgen 0.10.7 has
wheels for Python <= 3.10 only, minigrid 3.2.0 needs Python >= 3.11); hra runs under the same
interpreter as the package it is compared with.

Set-up (the hra_envs wheel from `maturin build --release -m crates/hra-py/Cargo.toml`):
    python3.11 -m venv /tmp/pybench311
    /tmp/pybench311/bin/pip install minigrid==3.2.0 gymnasium==1.4.0 crafter==1.8.3 \\
        crates/hra-py/target/wheels/hra_envs-*.whl
    python3.10 -m venv /tmp/pybench310
    /tmp/pybench310/bin/pip install procgen==0.10.7 "numpy<2" gymnasium \\
        crates/hra-py/target/wheels/hra_envs-*.whl
    /tmp/pybench310/bin/python -c "import hra_envs; hra_envs.import_assets()"
    python3 crates/hra-py/benchmarks/speed.py --python /tmp/pybench311/bin/python \\
        --procgen-python /tmp/pybench310/bin/python --out speed.md --json speed.json
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

MINIGRID_IDS = ["MiniGrid-MultiRoom-N4-S5-v0", "MiniGrid-FourRooms-v0"]
CRAFTER_ID = "Crafter-v1"
PROCGEN_GAMES = [
    "bigfish", "bossfight", "caveflyer", "chaser", "climber", "coinrun", "dodgeball", "fruitbot",
    "heist", "jumper", "leaper", "maze", "miner", "ninja", "plunder", "starpilot",
]
FAMILIES = ["minigrid", "crafter", "procgen"]
PACKAGES = ["hra_envs", "numpy", "gymnasium", "minigrid", "crafter", "procgen"]
USES = {"minigrid": {"hra_envs", "numpy", "gymnasium", "minigrid"},
        "crafter": {"hra_envs", "numpy", "crafter"},
        "procgen": {"hra_envs", "numpy", "procgen"}}

# Batched steps (warm-up, timed) per side and family, before --scale: several CPU-seconds per run
# for the real packages, about one or more for hra. Crafter times the same 200 batched steps on
# both sides (a quarter of a CPU-second for hra), from fresh episodes: a longer window would cost
# the real package minutes of world generation per run.
STEPS = {
    ("minigrid", "real"): (5, 300),
    ("minigrid", "hra"): (50, 20_000),
    ("crafter", "real"): (1, 200),
    ("crafter", "hra"): (1, 200),
    ("procgen", "real"): (20, 2_000),
    ("procgen", "hra"): (50, 4_000),
}
TARGETS = {"minigrid": 100.0, "crafter": 100.0, "procgen-hra": 5.0, "procgen-procgen": 3.0}


# ---------------------------------------------------------------------------------------------
# Worker: one side of one comparison, in its own process.


def _hra_env(spec):
    import hra_envs

    envs = hra_envs.make_vec(spec["env_id"], spec["envs"], seed=spec["seed"], **spec["options"])
    envs.reset(seed=spec["seed"])
    return envs.single_action_space.n, envs.step


def _minigrid_env(spec):
    import gymnasium as gym
    import minigrid  # noqa: F401  (registers the MiniGrid ids)
    from gymnasium.vector import AutoresetMode, SyncVectorEnv
    from minigrid.wrappers import ImgObsWrapper

    env_id = spec["env_id"]
    envs = SyncVectorEnv([lambda: ImgObsWrapper(gym.make(env_id)) for _ in range(spec["envs"])],
                         autoreset_mode=AutoresetMode.SAME_STEP)
    envs.reset(seed=spec["seed"])
    return envs.single_action_space.n, envs.step


def _crafter_env(spec):
    import crafter
    import numpy as np

    envs = [crafter.Env(seed=spec["seed"] + n) for n in range(spec["envs"])]
    obs = [env.reset() for env in envs]

    def step(actions):
        rewards = np.zeros(len(envs), dtype=np.float32)
        dones = np.zeros(len(envs), dtype=np.bool_)
        for n, (env, action) in enumerate(zip(envs, actions)):
            obs[n], rewards[n], dones[n], _ = env.step(action)
            if dones[n]:
                obs[n] = env.reset()
        return np.stack(obs), rewards, dones

    return envs[0].action_space.n, step


def _procgen_env(spec):
    from procgen import ProcgenGym3Env

    env = ProcgenGym3Env(num=spec["envs"], env_name=spec["game"], distribution_mode="easy",
                         rand_seed=spec["seed"])
    env.observe()

    def step(actions):
        env.act(actions)
        return env.observe()

    return env.ac_space.eltype.n, step


def versions():
    """Python and package versions of this interpreter (None: not installed)."""
    from importlib import metadata

    found = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def worker(spec):
    """Runs one side: builds and resets the envs, warms up, times; prints one JSON line."""
    import warnings

    import numpy as np

    # minigrid's -v0 ids are "out of date" to gymnasium (hra ports the same -v0 registration).
    warnings.filterwarnings("ignore")
    make = {"hra": _hra_env, "minigrid": _minigrid_env, "crafter": _crafter_env,
            "procgen": _procgen_env}[spec["kind"]]
    num_actions, step = make(spec)
    warmup, steps = spec["warmup"], spec["steps"]
    rng = np.random.default_rng(spec["seed"])
    actions = rng.integers(0, num_actions, size=(warmup + steps, spec["envs"]))
    if spec["kind"] == "crafter":
        actions = actions.tolist()  # plain ints, as a Python agent loop passes them
    for i in range(warmup):
        step(actions[i])
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for i in range(warmup, warmup + steps):
        step(actions[i])
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    print(json.dumps({"steps": steps * spec["envs"], "wall_s": wall, "cpu_s": cpu}))


# ---------------------------------------------------------------------------------------------
# Driver.


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def run_worker(python, spec):
    """One side's run in a fresh process: {"steps", "wall_s", "cpu_s"}; with spec None, the
    interpreter's versions()."""
    arg = json.dumps(spec) if spec else "versions"
    proc = subprocess.run([python, os.path.abspath(__file__), "--worker", arg],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{python}: the run {arg} failed:\n{proc.stderr.strip()}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def comparisons(args):
    """Each comparison: its name, interpreter, the real package's side and hra's sides."""
    envs, seed = args.envs, args.seed

    def spec(family, side, **fields):
        warmup, steps = STEPS[(family, side)]
        return dict(envs=envs, seed=seed, warmup=warmup,
                    steps=max(1, round(steps * args.scale)), **fields)

    def hra_sides(family, env_id, target, label="", **options):
        """hra at threads=0 and threads=1; ``options`` go to ``make_vec``."""
        return [(f"hra_envs{label} threads={t}", target,
                 spec(family, "hra", kind="hra", env_id=env_id, options=dict(options, threads=t)))
                for t in (0, 1)]

    out = []
    if "minigrid" in args.families:
        for env_id in MINIGRID_IDS:
            real = ("minigrid, SyncVectorEnv(SAME_STEP)",
                    spec("minigrid", "real", kind="minigrid", env_id=env_id))
            out.append((f"{env_id}, symbolic 7x7x3", args.python, real,
                        hra_sides("minigrid", env_id, TARGETS["minigrid"], obs="symbolic")))
    if "crafter" in args.families:
        real = ("crafter, loop over crafter.Env", spec("crafter", "real", kind="crafter"))
        out.append((f"{CRAFTER_ID}, RGB 64x64", args.python, real,
                    hra_sides("crafter", CRAFTER_ID, TARGETS["crafter"])))
    if "procgen" in args.families:
        for game in args.procgen_games:
            env_id = f"procgen-{game}-v0"
            real = ("procgen, ProcgenGym3Env", spec("procgen", "real", kind="procgen", game=game))
            sides = []
            for art in ("hra", "procgen"):
                sides += hra_sides("procgen", env_id, TARGETS[f"procgen-{art}"],
                                   label=f" art={art}", art=art,
                                   distribution_mode="easy")
            out.append((f"{env_id}, easy, RGB 64x64", args.procgen_python, real, sides))
    return out


def summary(runs):
    return {
        "runs": runs,
        "wall_sps": statistics.median(r["steps"] / r["wall_s"] for r in runs),
        "cpu_sps": statistics.median(r["steps"] / r["cpu_s"] for r in runs),
    }


def fmt_versions(found, used):
    """One interpreter's versions of the packages its comparisons use."""
    names = [n for n in PACKAGES if n in used and found.get(n)]
    return f"Python {found['python']}: " + ", ".join(f"{n} {found[n]}" for n in names)


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", default=sys.executable,
                    help="interpreter with minigrid, crafter and hra_envs (MiniGrid and Crafter)")
    ap.add_argument("--procgen-python", default=sys.executable,
                    help="interpreter with procgen==0.10.7 and hra_envs (Procgen)")
    ap.add_argument("--families", default=",".join(FAMILIES),
                    help=f"comma-separated, of {','.join(FAMILIES)}")
    ap.add_argument("--procgen-games", default="coinrun,starpilot,maze",
                    help="comma-separated procgen games")
    ap.add_argument("--envs", type=int, default=64, help="envs per side")
    ap.add_argument("--rounds", type=int, default=3, help="alternating runs per side")
    ap.add_argument("--scale", type=float, default=1.0,
                    help="multiplies every side's timed steps (0.1 for a quick check)")
    ap.add_argument("--seed", type=int, default=0, help="env and action seed")
    ap.add_argument("--out", help="also write the markdown table to this file")
    ap.add_argument("--json", help="also write every run and median as JSON to this file")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return args
    args.families = args.families.split(",")
    args.procgen_games = args.procgen_games.split(",")
    for f in args.families:
        if f not in FAMILIES:
            ap.error(f"--families: unknown family `{f}`: use {', '.join(FAMILIES)}")
    for g in args.procgen_games:
        if g not in PROCGEN_GAMES:
            ap.error(f"--procgen-games: unknown procgen game `{g}`: use {', '.join(PROCGEN_GAMES)}")
    if args.envs < 1 or args.rounds < 1 or args.scale <= 0:
        ap.error("--envs and --rounds must be at least 1 and --scale positive")
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.worker:
        if args.worker == "versions":
            print(json.dumps(versions()))
        else:
            worker(json.loads(args.worker))
        return 0

    plan = comparisons(args)
    used = {}
    for family in args.families:
        python = args.procgen_python if family == "procgen" else args.python
        used.setdefault(python, set()).update(USES[family])
    pythons = sorted(used)
    found = {python: run_worker(python, None) for python in pythons}
    load = os.getloadavg()
    lines = [
        f"Side by side on {cpu_model()} ({os.cpu_count()} logical CPUs), "
        f"{time.strftime('%Y-%m-%d')}: {args.envs} envs per side, random actions, resets "
        f"included, {args.rounds} alternating runs per side (median), each in its own process; "
        f"load average {load[0]:.1f} at the start; "
        f"`python3 crates/hra-py/benchmarks/speed.py`.",
        "",
    ]
    lines += [f"- {fmt_versions(found[python], used[python])}" for python in pythons]
    lines += [
        "",
        "| env | side | steps/s (wall) | steps/CPU-s | ratio per CPU-s | ratio wall | target | met |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    print("\n".join(lines), flush=True)
    report = {"cpu": cpu_model(), "logical_cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d"),
              "load_average_start": load, "versions": found, "rounds": args.rounds,
              "envs": args.envs, "seed": args.seed, "scale": args.scale, "comparisons": []}
    for name, python, (real_label, real_spec), sides in plan:
        real_runs, side_runs = [], [[] for _ in sides]
        for _ in range(args.rounds):
            real_runs.append(run_worker(python, real_spec))
            for runs, (_, _, hra_spec) in zip(side_runs, sides):
                runs.append(run_worker(python, hra_spec))
        real = summary(real_runs)
        rows = [f"| {name} | {real_label} | {real['wall_sps']:,.0f} | {real['cpu_sps']:,.0f} "
                f"| 1 | 1 | | |"]
        entry = {"env": name, "real": dict(real, side=real_label, spec=real_spec), "hra": []}
        for runs, (label, target, hra_spec) in zip(side_runs, sides):
            ours = summary(runs)
            ratio = ours["cpu_sps"] / real["cpu_sps"]
            wall_ratio = ours["wall_sps"] / real["wall_sps"]
            met = ratio >= target
            rows.append(f"| | {label} | {ours['wall_sps']:,.0f} | {ours['cpu_sps']:,.0f} "
                        f"| {ratio:,.1f}x | {wall_ratio:,.1f}x | >= {target:g}x "
                        f"| {'yes' if met else '**no**'} |")
            entry["hra"].append(dict(ours, side=label, spec=hra_spec, ratio_cpu=ratio,
                                     ratio_wall=wall_ratio, target=target, met=met))
        report["comparisons"].append(entry)
        lines += rows
        print("\n".join(rows), flush=True)
    report["load_average_end"] = os.getloadavg()
    lines += ["", f"Load average {report['load_average_end'][0]:.1f} at the end."]
    print(lines[-1], flush=True)
    if args.out:
        with open(args.out, "w") as f:
            f.write("\n".join(lines) + "\n")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
