"""Traces of the real procgen 0.10.7 played by a scripted policy that reads the game state.

Same schema as the random-action traces (crates/hra-envs/tests/data/procgen/README.md);
`steps[t].a` is the action taken. The repository keeps them gzip-compressed (`gzip -9 -n`) in
crates/hra-envs/tests/data/procgen/scripted/.
Setup: python3.10 -m venv pg && pg/bin/pip install procgen==0.10.7 "numpy<2"
Usage: pg/bin/python tools/procgen_scripted_traces.py GAME MODE START_LEVEL NUM_LEVELS OUT_DIR MAX_EPISODES
(rand_seed = START_LEVEL, policy noise from numpy RandomState(2000 + START_LEVEL), at most
1500 steps).
"""
import json, os, sys
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # procgen_traces.py
import numpy as np
from procgen import ProcgenGym3Env
import procgen
from procgen_traces import parse_state, ents_compact


def fruitbot_policy(d, rng):
    ents = d['entities']; a = ents[0]
    ax, ay = a['x'], a['y']
    if rng.rand() < 0.15:
        return int(rng.randint(0, 15))
    # the lowest wall row above the agent
    rows = sorted({round(e['y'], 3) for e in ents if e['type'] in (1, 10, 11) and e['y'] > ay - 0.3})
    if not rows:
        return 4
    ry = rows[0]
    row = [e for e in ents if abs(e['y'] - ry) < 1.0 and e['type'] in (1, 10, 11)]
    locks = [e for e in row if e['type'] == 11]
    bars = sorted([e for e in row if e['type'] == 1], key=lambda e: e['x'])
    if locks:
        tx = locks[0]['x']
        if abs(ax - tx) < 0.2:
            return 9
    elif len(bars) >= 2:
        tx = (bars[0]['x'] + bars[0]['rx'] + bars[-1]['x'] - bars[-1]['rx']) / 2
    else:
        tx = ax
    if tx > ax + 0.15: return 7
    if tx < ax - 0.15: return 1
    return 4 if rng.rand() < 0.7 else 9

def plunder_policy(d, rng):
    ents = d['entities']; a = ents[0]
    ax, ay = a['x'], a['y']
    if rng.rand() < 0.1:
        return int(rng.randint(0, 15))
    legend = [e for e in ents if e['type'] == 2][0]
    best = None
    for e in ents:
        if e['type'] == 7 and e['image_theme'] == legend['image_theme']:
            # where the ship will be when a cannonball (vy = 1) fired now reaches its row
            px = e['x'] + e['vx'] * (e['y'] - ay)
            if 0 < px < d['main_width'] and (best is None or abs(px - ax) < abs(best - ax)):
                best = px
    if best is None:
        return 4
    if abs(best - ax) < 0.3:
        # one cannonball in flight at a time
        return 4 if any(e['type'] == 1 for e in ents) else 9
    return 7 if best > ax else 1

POLICIES = {'fruitbot': fruitbot_policy, 'plunder': plunder_policy}

def trace(game, level_seed, steps, mode, num_levels, rand_seed, action_seed, max_episodes):
    env = ProcgenGym3Env(num=1, env_name=game, num_levels=num_levels, start_level=level_seed,
                         distribution_mode=mode, rand_seed=rand_seed)
    rng = np.random.RandomState(action_seed)
    d = parse_state(env.callmethod('get_state')[0])
    out = {
        'game': game, 'distribution_mode': mode, 'start_level': level_seed, 'num_levels': num_levels,
        'rand_seed': rand_seed, 'action_seed': action_seed,
        'actions': 'scripted policy reading the state (see README), randomised by RandomState(action_seed)',
        'reset': {'level_seed': d['level_seed'], 'grid_w': d['grid_w'], 'grid_h': d['grid_h'],
                  'grid': d['grid'], 'entities': ents_compact(d), 'background_index': d['background_index'],
                  'bg_pct_x': d['bg_pct_x'], 'step_rand_int': d['step_rand_int'], 'timeout': d['timeout']},
        'steps': [],
    }
    grid = list(d['grid']); episodes = 0; rewards = []
    for t in range(steps):
        a = POLICIES[game](d, rng)
        env.act(np.array([a], dtype=np.int32))
        rew, _, first = env.observe()
        d = parse_state(env.callmethod('get_state')[0])
        changes = [[i, v] for i, (u, v) in enumerate(zip(grid, d['grid'])) if u != v] \
            if len(grid) == len(d['grid']) else None
        step = {'t': t, 'a': a, 'reward': float(rew[0]), 'first': bool(first[0]), 'level_seed': d['level_seed'],
                'cur_time': d['cur_time'], 'step_rand_int': d['step_rand_int'], 'entities': ents_compact(d)}
        if changes is None or first[0]:
            step['grid'] = d['grid']; step['grid_w'] = d['grid_w']; step['grid_h'] = d['grid_h']
        elif changes:
            step['grid_changes'] = changes
        out['steps'].append(step); rewards.append(float(rew[0]))
        grid = list(d['grid'])
        if first[0]:
            episodes += 1
            if episodes >= max_episodes:
                break
    return out, rewards

if __name__ == '__main__':
    game, mode, seed, nl = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    outdir = sys.argv[5]
    tr, rewards = trace(game, seed, 1500, mode, nl, seed, 2000 + seed, int(sys.argv[6]))
    tr['generator'] = {'procgen': procgen.__version__, 'numpy': np.__version__, 'python': sys.version.split()[0]}
    name = f'{outdir}/{game}-{mode}-L{seed}x{nl}-scripted.json'
    json.dump(tr, open(name, 'w'), separators=(',', ':'))
    types = sorted({e[0] for s in tr['steps'] for e in s['entities']})
    print(name, len(tr['steps']), 'steps', os.path.getsize(name)//1024, 'KiB', 'rewards', {r: rewards.count(r) for r in set(rewards)}, 'types', types)
