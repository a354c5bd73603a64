"""Scripted-policy bossfight traces from the real procgen 0.10.7 (same schema as procgen_traces.py)."""
import json, os, sys
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # procgen_traces.py
import numpy as np
from procgen import ProcgenGym3Env
import procgen
from procgen_traces import parse_state, ents_compact

LEFT, RIGHT, NOOP, FIRE = 1, 7, 4, 9

def policy(d, rng):
    ents = d['entities']
    ag = ents[0]; boss = next(e for e in ents if e['type'] == 2)
    for e in ents:
        if e['type'] in (4,) and 0 < e['y'] - ag['y'] < 4 and abs(e['x'] - ag['x']) < 1.6:
            return LEFT if e['x'] > ag['x'] else RIGHT
    if rng.rand() < 0.1:
        return int(rng.randint(0, 15))
    if abs(ag['x'] - boss['x']) > 0.6:
        return RIGHT if boss['x'] > ag['x'] else LEFT
    return FIRE

def trace(level, mode, steps, max_eps, seed):
    env = ProcgenGym3Env(num=1, env_name='bossfight', num_levels=1, start_level=level,
                         distribution_mode=mode, rand_seed=0)
    rng = np.random.RandomState(seed)
    d = parse_state(env.callmethod('get_state')[0])
    out = {'game': 'bossfight', 'distribution_mode': mode, 'start_level': level, 'num_levels': 1,
           'rand_seed': 0, 'action_seed': seed,
           'actions': 'scripted: dodge boss bullets, move under the boss and fire (action 9), 10% uniformly random actions from numpy RandomState(action_seed)',
           'reset': {'level_seed': d['level_seed'], 'grid_w': d['grid_w'], 'grid_h': d['grid_h'],
                     'grid': d['grid'], 'entities': ents_compact(d), 'background_index': d['background_index'],
                     'bg_pct_x': d['bg_pct_x'], 'step_rand_int': d['step_rand_int'], 'timeout': d['timeout']},
           'steps': []}
    eps = 0; total = 0.0; done_complete = 0
    for t in range(steps):
        a = policy(d, rng)
        env.act(np.array([a], dtype=np.int32))
        rew, _, first = env.observe()
        info = env.get_info()[0]
        d = parse_state(env.callmethod('get_state')[0])
        step = {'t': t, 'a': a, 'reward': float(rew[0]), 'first': bool(first[0]), 'level_seed': d['level_seed'],
                'cur_time': d['cur_time'], 'step_rand_int': d['step_rand_int'], 'entities': ents_compact(d)}
        if first[0]:
            step['grid'] = d['grid']; step['grid_w'] = d['grid_w']; step['grid_h'] = d['grid_h']
        out['steps'].append(step)
        total += float(rew[0])
        if first[0]:
            eps += 1
            done_complete += int(info.get('prev_level_complete', 0))
            if eps >= max_eps: break
    out['generator'] = {'procgen': procgen.__version__, 'numpy': np.__version__, 'python': sys.version.split()[0]}
    return out, total, done_complete

if __name__ == '__main__':
    # usage: python tools/procgen_scripted_GAME.py MODE LEVEL[,LEVEL...] OUT_DIR
    mode, out_dir = sys.argv[1], sys.argv[3]; levels = [int(x) for x in sys.argv[2].split(',')]
    for lv in levels:
        out, total, comp = trace(lv, mode, 1500, 1, 7)
        name = f'{out_dir}/bossfight-{mode}-L{lv}x1-scripted.json'
        json.dump(out, open(name, 'w'), separators=(',', ':'))
        print(lv, len(out['steps']), 'steps reward', total, 'complete', comp, os.path.getsize(name)//1024, 'KiB')
