#!/usr/bin/env python3
"""A score file for `hra report --scores` from a fresh `hra eval` of each run's final checkpoint.

The evaluations `hra train` makes along the way are small (`eval.episodes`); this script plays
more episodes on each run's newest checkpoint (`hra eval RUN --levels test --episodes N --json`,
`--jobs` at a time), groups the runs by `algo/advantage.mode` as `hra report` does, and writes
`{"tasks": [ENV], "scores": {label: [[score], ...]}, "reps": R}` with score = the `--metric`
field of hra eval's JSON times `--scale` (e.g. `crafter_score_percent` × 0.01). It also keeps
every run's hra eval JSON next to the score file (`OUT.evals.json`); `--evals FILE` reads such a
file instead of evaluating again (another metric of the same evaluations).

Usage: python3 tools/results/scores_from_eval.py RUN_DIR... --out scores.json
           [--episodes 128] [--metric return_mean] [--scale 1] [--seed 0] [--jobs 2]
           [--hra target/release/hra] [--evals OTHER.evals.json]
"""
import argparse, json, subprocess
from concurrent.futures import ThreadPoolExecutor

from train_test_table import label  # the `algo/advantage.mode` label hra report groups by


def main():
    p = argparse.ArgumentParser()
    p.add_argument('runs', nargs='+')
    p.add_argument('--out', required=True)
    p.add_argument('--episodes', type=int, default=128)
    p.add_argument('--metric', default='return_mean', help="a number in hra eval's JSON")
    p.add_argument('--scale', type=float, default=1.0)
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--jobs', type=int, default=2)
    p.add_argument('--hra', default='target/release/hra')
    p.add_argument('--reps', type=int, default=50000)
    p.add_argument('--evals', help='an earlier OUT.evals.json of the same runs: no new evaluation')
    a = p.parse_args()

    def evaluate(run):
        cmd = [a.hra, 'eval', run, '--levels', 'test', '--episodes', str(a.episodes),
               '--seed', str(a.seed), '--json']
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            raise SystemExit(f"{run}: hra eval failed: {out.stderr.strip()}")
        return json.loads(out.stdout)

    if a.evals:
        by_run = {e['run_dir']: e for e in json.load(open(a.evals))}
        missing = [r for r in a.runs if r not in by_run]
        if missing:
            raise SystemExit(f"{a.evals}: no evaluation of {missing[0]}; evaluate it (drop --evals)")
        evals = [by_run[r] for r in a.runs]
    else:
        with ThreadPoolExecutor(a.jobs) as pool:
            evals = list(pool.map(evaluate, a.runs))
    tasks = sorted({e['env'] for e in evals})
    if len(tasks) != 1:
        raise SystemExit(f"the runs are on {len(tasks)} environments ({', '.join(tasks)}): "
                         "pass the runs of one environment")
    scores = {}
    for run, e in zip(a.runs, evals):
        if e.get(a.metric) is None:
            raise SystemExit(f"{run}: hra eval's JSON has no number `{a.metric}`")
        scores.setdefault(label(run, []), []).append([e[a.metric] * a.scale])
    with open(a.out, 'w') as f:
        json.dump({'tasks': tasks, 'scores': scores, 'reps': a.reps}, f, indent=1)
    if not a.evals:
        with open(a.out.removesuffix('.json') + '.evals.json', 'w') as f:
            json.dump(evals, f, indent=1)
    for name, xs in scores.items():
        print(f"{name}: {len(xs)} runs, {a.metric} × {a.scale}: "
              + ", ".join(f"{x[0]:.4f}" for x in xs))


if __name__ == '__main__':
    main()
