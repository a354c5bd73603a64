"""Scripted-policy dodgeball traces from the real procgen 0.10.7."""
import json, os, sys
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # procgen_traces.py
import numpy as np
from procgen import ProcgenGym3Env
import procgen
from procgen_traces import parse_state, ents_compact

# move actions: a = 3*(dx+1) + (dy+1)
def mv(dx, dy): return 3 * (dx + 1) + (dy + 1)
FIRE = 9

def blocked(ents, ag, dx, dy, step=0.9):
    nx, ny = ag['x'] + dx * step, ag['y'] + dy * step
    if not (ag['rx'] <= nx <= 20 - ag['rx'] and ag['ry'] <= ny <= 20 - ag['ry']): return True
    for e in ents:
        if e['type'] in (1, 4, 6):
            if abs(e['x'] - nx) < e['rx'] + ag['rx'] + 0.3 and abs(e['y'] - ny) < e['ry'] + ag['ry'] + 0.3:
                return True
    return False

def policy(d, rng, st):
    ents = d['entities']; ag = ents[0]
    enemies = [e for e in ents if e['type'] == 4]
    door = next(e for e in ents if e['type'] == 5)
    if rng.rand() < 0.05: return int(rng.randint(0, 9))
    if not enemies:
        tx, ty = door['x'], door['y']
    else:
        e = min(enemies, key=lambda e: abs(e['x'] - ag['x']) + abs(e['y'] - ag['y']))
        dx, dy = e['x'] - ag['x'], e['y'] - ag['y']
        if abs(dy) < 0.6 and abs(dx) > 2.5:
            want = mv(1 if dx > 0 else -1, 0)
            if st.get('last') == want: st['last'] = FIRE; return FIRE
            st['last'] = want; return want
        if abs(dx) < 0.6 and abs(dy) > 2.5:
            want = mv(0, 1 if dy > 0 else -1)
            if st.get('last') == want: st['last'] = FIRE; return FIRE
            st['last'] = want; return want
        tx, ty = (ag['x'], e['y']) if abs(dy) < abs(dx) else (e['x'], ag['y'])
    cands = []
    for ddx in (-1, 0, 1):
        for ddy in (-1, 0, 1):
            if (ddx, ddy) == (0, 0) or blocked(ents, ag, ddx, ddy): continue
            dist = abs(ag['x'] + ddx - tx) + abs(ag['y'] + ddy - ty)
            cands.append((dist + rng.rand() * 0.3, mv(ddx, ddy)))
    a = min(cands)[1] if cands else 4
    st['last'] = a
    return a

def trace(level, mode, steps, seed):
    env = ProcgenGym3Env(num=1, env_name='dodgeball', num_levels=1, start_level=level, distribution_mode=mode, rand_seed=0)
    rng = np.random.RandomState(seed); st = {}
    d = parse_state(env.callmethod('get_state')[0])
    out = {'game': 'dodgeball', 'distribution_mode': mode, 'start_level': level, 'num_levels': 1, 'rand_seed': 0, 'action_seed': seed,
           'actions': 'scripted: line up with the nearest enemy, face it and throw (action 9), walk to the door once no enemy is left, avoid lava, enemies and their balls; 5% uniformly random moves from numpy RandomState(action_seed)',
           'reset': {'level_seed': d['level_seed'], 'grid_w': d['grid_w'], 'grid_h': d['grid_h'], 'grid': d['grid'], 'entities': ents_compact(d),
                     'background_index': d['background_index'], 'bg_pct_x': d['bg_pct_x'], 'step_rand_int': d['step_rand_int'], 'timeout': d['timeout']},
           'steps': []}
    total = 0.0; comp = 0
    for t in range(steps):
        a = policy(d, rng, st)
        env.act(np.array([a], dtype=np.int32))
        rew, _, first = env.observe(); info = env.get_info()[0]
        d = parse_state(env.callmethod('get_state')[0])
        step = {'t': t, 'a': a, 'reward': float(rew[0]), 'first': bool(first[0]), 'level_seed': d['level_seed'], 'cur_time': d['cur_time'], 'step_rand_int': d['step_rand_int'], 'entities': ents_compact(d)}
        if first[0]: step['grid'] = d['grid']; step['grid_w'] = d['grid_w']; step['grid_h'] = d['grid_h']
        out['steps'].append(step); total += float(rew[0])
        if first[0]:
            comp = int(info.get('prev_level_complete', 0)); break
    out['generator'] = {'procgen': procgen.__version__, 'numpy': np.__version__, 'python': sys.version.split()[0]}
    return out, total, comp

if __name__ == '__main__':
    # usage: python tools/procgen_scripted_GAME.py MODE LEVEL[,LEVEL...] OUT_DIR
    mode, out_dir = sys.argv[1], sys.argv[3]
    for lv in [int(x) for x in sys.argv[2].split(',')]:
        for seed in range(3):
            out, total, comp = trace(lv, mode, 1000, seed)
            if comp:
                name = f'{out_dir}/dodgeball-{mode}-L{lv}x1-scripted.json'
                json.dump(out, open(name, 'w'), separators=(',', ':'))
                print(lv, seed, len(out['steps']), 'steps reward', total, os.path.getsize(name)//1024, 'KiB', flush=True)
                break  # the first seed whose episode completes the level
            else:
                print(lv, seed, len(out['steps']), 'reward', total, flush=True)
