#!/usr/bin/env python3
"""Runs `hra bench` and the PyTorch peers alternately on one machine and prints the ratios.

Each case (mode, size, batch, threads) is measured in `--rounds` rounds; a round runs hra, then
PyTorch, each reporting the median of its timed blocks. The table gives the median over rounds of
each side and the ratio of the medians, so a noisy neighbour shows as spread, not as a bias toward
whichever ran first. Writes the raw rounds as JSON (`--out`) and a Markdown table to stdout.

Usage: python3 tools/peers/compare.py --python peer/bin/python [--hra target/release/hra]
           [--cases train:64:256:2,infer:64:64:1,...] [--rounds 3] [--backend flex]
           [--kernels nhwc|burn] [--out bench.json]
"""
import argparse, json, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CASES = ','.join(
    [f'train:{s}:{b}:{t}' for s in (64, 56) for b in (256, 2048) for t in (1, 2)]
    + [f'infer:{s}:64:{t}' for s in (64, 56) for t in (1, 2)])


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out[out.index('{'):])


def main():
    p = argparse.ArgumentParser()
    p.add_argument('--python', required=True, help='a Python with torch (see torch_impala_step.py)')
    p.add_argument('--hra', default='target/release/hra')
    p.add_argument('--cases', default=DEFAULT_CASES, help='mode:size:batch:threads,...')
    p.add_argument('--rounds', type=int, default=3)
    p.add_argument('--backend', default='flex')
    p.add_argument('--kernels', default=None, help='hra bench --kernels (nhwc or burn)')
    p.add_argument('--heads', type=int, default=5)
    p.add_argument('--out', default=None)
    a = p.parse_args()
    rows, raw = [], []
    for case in a.cases.split(','):
        mode, size, batch, threads = case.split(':')
        hra_cmd = [a.hra, 'bench', 'train-step' if mode == 'train' else 'infer', '--net', 'impala',
                   '--size', size, '--batch', batch, '--threads', threads, '--heads', str(a.heads),
                   '--backend', a.backend, '--blocks', '3', '--json']
        if a.kernels:
            hra_cmd += ['--kernels', a.kernels]
        peer = 'torch_impala_step.py' if mode == 'train' else 'torch_impala_infer.py'
        torch_cmd = [a.python, os.path.join(HERE, peer), '--size', size, '--batch', batch,
                     '--threads', threads, '--heads', str(a.heads), '--repeat', '3']
        ours, theirs = [], []
        for _ in range(a.rounds):
            ours.append(run_json(hra_cmd)['samples_per_s'])
            theirs.append(run_json(torch_cmd)['samples_per_s'])
            print(f'{case}: hra {ours[-1]:.1f}, torch {theirs[-1]:.1f}', file=sys.stderr, flush=True)
        o, t = statistics.median(ours), statistics.median(theirs)
        raw.append({'case': case, 'backend': a.backend, 'kernels': a.kernels, 'hra': ours, 'torch': theirs})
        rows.append(f'| {mode} | {size}×{size} | {batch} | {threads} | {o:.0f} ({min(ours):.0f}–{max(ours):.0f}) '
                    f'| {t:.0f} ({min(theirs):.0f}–{max(theirs):.0f}) | {o / t:.2f}× |')
    side = a.backend + (f', {a.kernels} kernels' if a.kernels else '')
    print(f'| step | obs | batch | threads | hra {side} samples/s | PyTorch samples/s | ratio |')
    print('|---|---|---|---|---|---|---|')
    print('\n'.join(rows))
    if a.out:
        with open(a.out, 'w') as f:
            json.dump(raw, f, indent=1)


if __name__ == '__main__':
    main()
