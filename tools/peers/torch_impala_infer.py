#!/usr/bin/env python3
"""PyTorch CPU reference for rollout inference of the IMPALA CNN: the forward pass (actor logits
and critic heads) at the rollout batch under `torch.inference_mode()`, the peer of
`hra bench infer` (docs/performance.md). The net is the one of torch_impala_step.py.

Setup: python3 -m venv peer && peer/bin/pip install torch numpy (or `just peer-venv`)
Usage: peer/bin/python torch_impala_infer.py --size 64 --batch 64 --threads 2 [--heads 5] [--repeat 5]
"""
import argparse, json, statistics, time

import torch

from torch_impala_step import Impala


def main():
    p = argparse.ArgumentParser()
    p.add_argument('--size', type=int, default=64); p.add_argument('--batch', type=int, default=64)
    p.add_argument('--threads', type=int, default=2); p.add_argument('--heads', type=int, default=1)
    p.add_argument('--actions', type=int, default=15); p.add_argument('--repeat', type=int, default=5)
    a = p.parse_args()
    torch.set_num_threads(a.threads); torch.manual_seed(0)
    net = Impala(a.size, a.actions, a.heads).eval()
    obs = torch.rand(a.batch, 3, a.size, a.size)

    def step():
        with torch.inference_mode():
            net(obs)

    for _ in range(3): step()                       # warm-up
    t = time.perf_counter(); step(); n = max(1, int(2.0 / (time.perf_counter() - t)))
    rates = []
    for _ in range(a.repeat):
        w = time.perf_counter()
        for _ in range(n): step()
        rates.append(n * a.batch / (time.perf_counter() - w))
    print(json.dumps({'peer': 'torch', 'torch': torch.__version__, 'net': 'impala', 'mode': 'infer',
                      'size': a.size, 'batch': a.batch, 'threads': a.threads, 'heads': a.heads,
                      'steps_per_block': n, 'samples_per_s': round(statistics.median(rates), 1),
                      'samples_per_s_all': [round(r, 1) for r in rates]}))


if __name__ == '__main__':
    main()
