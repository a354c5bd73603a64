#!/usr/bin/env python3
"""The bookkeeping of tools/gpu/check.sh: what each step found, in one JSON report.

check.sh runs the steps (hra, PyTorch) and calls this file for everything that reads or writes
JSON or CSV, so that the shell script needs nothing beyond bash and coreutils. Python's standard
library only (no numpy): the GPU machines have some Python, not necessarily ours.

Subcommands:
  per-update CONFIG                       steps per update of a run config (num_envs × num_steps)
  backend DEVICES_JSON NAME               `usable<TAB>DEVICE` or `unusable<TAB>WHY`, from
                                          `hra bench devices --json`
  equal FLEX_RUN_DIR GPU_RUN_DIR ROWS     the equality check of two runs' metrics.csv (below):
                                          one JSON object on stdout, exit 0 (equal) or 1
  meta RECORDS KEY VALUE [--json]         one fact of the whole check (device, commit, …)
  record RECORDS --step NAME --status S   one step: ok, failed, timed_out or skipped, with
         [--seconds X] [--reason WHY]     its time, why (skipped or failed), where its figures go
         [--section S --backend B [--key K]] [--result FILE]   (report[S][B][K]) and the JSON
                                          file holding them (a step's stdout)
  report RECORDS OUT                      the report: writes OUT, prints a summary, exits 0 when
                                          every step that ran passed, 1 otherwise

The equality check is tests/train_cli.rs::impala_rollouts_and_updates_on_wgpu_match_flex's: the
same number of rows; `update`, `global_step`, `episodes` and `clip_fraction` exactly equal; every
other column except the timings (`sps`, names ending in `_s`) and the cells flex left empty (NaN)
within 5e-4 × (1 + |flex|). Its figure is the worst |gpu − flex| / (1 + |flex|) over those cells.
"""
import csv, json, math, sys

TOLERANCE = 5e-4
EXACT_COLUMNS = ('update', 'global_step', 'episodes', 'clip_fraction')
STATUSES = ('ok', 'failed', 'timed_out', 'skipped')


def fail_usage(message):
    print(f'check_results.py: {message}', file=sys.stderr)
    sys.exit(2)


def per_update(config_path):
    with open(config_path) as f:
        ppo = json.load(f)['ppo']
    print(ppo['num_envs'] * ppo['num_steps'])


def backend(devices_path, name):
    with open(devices_path) as f:
        reports = json.load(f)['backends']
    for r in reports:
        if r['backend'] == name:
            if r.get('usable'):
                print(f"usable\t{r.get('device', '')}")
            else:
                print(f"unusable\t{r.get('reason') or 'no device'}")
            return
    print(f'unusable\tthis hra does not know the backend {name}')


def read_metrics(run_dir):
    with open(f'{run_dir}/metrics.csv', newline='') as f:
        return list(csv.DictReader(f))


def number(cell):
    try:
        return float(cell)
    except (TypeError, ValueError):
        return math.nan


def equal(flex_dir, gpu_dir, rows):
    """Compares two runs' metrics.csv; the JSON verdict, and whether they agree."""
    flex, gpu = read_metrics(flex_dir), read_metrics(gpu_dir)
    mismatches, worst, worst_at = [], 0.0, None
    if (len(flex), len(gpu)) != (rows, rows):
        mismatches.append(f'rows: flex {len(flex)}, gpu {len(gpu)}, wanted {rows}')
    for u, (f_row, g_row) in enumerate(zip(flex, gpu), start=1):
        for col, f_cell in f_row.items():
            want, got = number(f_cell), number(g_row.get(col))
            if col in EXACT_COLUMNS:
                if not (want == got or (math.isnan(want) and math.isnan(got))):
                    mismatches.append(f'update {u}: {col}: gpu {got} vs flex {want}')
                continue
            if col == 'sps' or col.endswith('_s') or math.isnan(want):
                continue
            rel = abs(got - want) / (1.0 + abs(want))
            if math.isnan(rel):  # the GPU's cell is empty or NaN where flex has a number
                rel = math.inf
            if rel > TOLERANCE:
                mismatches.append(f'update {u}: {col}: gpu {got} vs flex {want}')
            if worst_at is None or rel > worst:
                worst, worst_at = rel, f'update {u}: {col}'
    verdict = {'passed': not mismatches, 'rows': rows, 'tolerance': TOLERANCE,
               'worst_relative_difference': worst if math.isfinite(worst) else None,
               'worst_at': worst_at,
               'mismatches': mismatches[:20]}
    print(json.dumps(verdict))
    return not mismatches


def append(records_path, record):
    with open(records_path, 'a') as f:
        f.write(json.dumps(record) + '\n')


def parse_flags(args, allowed):
    flags = {}
    while args:
        flag = args.pop(0)
        if flag not in allowed or not args:
            fail_usage(f'record: bad flag {flag} (known: {", ".join(allowed)})')
        flags[flag[2:]] = args.pop(0)
    return flags


def record(records_path, args):
    f = parse_flags(args, ('--step', '--status', '--seconds', '--reason', '--section', '--backend',
                           '--key', '--result'))
    if f.get('status') not in STATUSES or 'step' not in f:
        fail_usage(f'record needs --step and --status {"|".join(STATUSES)}')
    rec = {'step': f['step'], 'status': f['status']}
    if 'seconds' in f:
        rec['seconds'] = round(float(f['seconds']), 2)
    if 'reason' in f:
        rec['reason'] = f['reason']
    for k in ('section', 'backend', 'key'):
        if k in f:
            rec[k] = f[k]
    if 'result' in f:
        try:
            with open(f['result']) as r:
                text = r.read()
            rec['result'] = json.loads(text[text.index('{'):]) if '{' in text else text.strip()
        except (OSError, ValueError) as e:
            rec['status'] = 'failed'
            rec['reason'] = f'its output is not one JSON object: {e}'
    append(records_path, rec)
    took = f" ({rec['seconds']} s)" if 'seconds' in rec else ''
    why = f": {rec['reason']}" if 'reason' in rec else ''
    print(f"  {rec['status']:9} {rec['step']}{took}{why}", flush=True)


def meta(records_path, key, value, as_json):
    append(records_path, {'meta': key, 'value': json.loads(value) if as_json else value})


# What the issue asks of an H100-class GPU (issue 26, "Targets"); the report says where each stands.
TARGET_TORCH_RATIO = 1.0
TARGET_ROLLOUT_SPS = 3500.0


def targets(report):
    if report.get('mode') == 'quick':
        return {'note': 'not evaluated: --quick measures toy sizes'}
    step = report.get('train_step', {})
    torch_2048 = step.get('torch-cuda', {}).get('2048', {}).get('samples_per_s')
    out = {'impala_64_batch_2048_vs_torch_cuda': {'want': f'>= {TARGET_TORCH_RATIO}x'},
           'rollout_steps_per_s': {'want': f'>= {TARGET_ROLLOUT_SPS:.0f} (update_steps_per_s)'},
           'rollout_config_first_update_equal_to_flex': {'want': 'passed'}}
    for name, batches in step.items():
        ours = batches.get('2048', {}).get('samples_per_s')
        if name != 'torch-cuda' and ours and torch_2048:
            ratio = ours / torch_2048
            out['impala_64_batch_2048_vs_torch_cuda'][name] = {
                'ratio': round(ratio, 3), 'met': ratio >= TARGET_TORCH_RATIO}
    for name, r in report.get('rollout', {}).items():
        sps = r.get('update_steps_per_s')
        if sps:
            out['rollout_steps_per_s'][name] = {'update_steps_per_s': round(sps, 1),
                                                'met': sps >= TARGET_ROLLOUT_SPS}
    for name, checks in report.get('equality', {}).items():
        if 'rollout-config' in checks:
            out['rollout_config_first_update_equal_to_flex'][name] = checks['rollout-config'].get('passed')
    return out


def report(records_path, out_path):
    rep = {'check': 'tools/gpu/check.sh'}
    steps = []
    with open(records_path) as f:
        for line in f:
            r = json.loads(line)
            if 'meta' in r:
                rep[r['meta']] = r['value']
                continue
            steps.append(r)
            if 'section' in r and r['status'] == 'ok' and isinstance(r.get('result'), dict):
                place = rep.setdefault(r['section'], {})
                if 'key' in r:
                    place = place.setdefault(r['backend'], {})
                    place[r['key']] = r['result']
                else:
                    place[r['backend']] = r['result']
    # An equality check that ran and disagreed is a finding, not a crash: its verdict is kept.
    for r in steps:
        if r.get('section') == 'equality' and r['status'] == 'failed' and isinstance(r.get('result'), dict):
            rep.setdefault('equality', {}).setdefault(r['backend'], {})[r['key']] = r['result']
    rep['targets'] = targets(rep)
    rep['steps'] = [{k: v for k, v in r.items() if k != 'result'} for r in steps]
    rep['skipped'] = [{'step': r['step'], 'reason': r.get('reason', '')} for r in steps if r['status'] == 'skipped']
    rep['failed'] = [{'step': r['step'], 'status': r['status'], 'reason': r.get('reason', '')}
                     for r in steps if r['status'] in ('failed', 'timed_out')]
    ran = [r for r in steps if r['status'] != 'skipped']
    gpu_ran = any(r.get('backend') not in (None, 'flex') and r['status'] == 'ok' for r in steps)
    rep['passed'] = bool(ran) and gpu_ran and not rep['failed']
    if not gpu_ran:
        rep['failed'].append({'step': 'all', 'status': 'failed', 'reason': 'no GPU step ran'})
    with open(out_path, 'w') as f:
        json.dump(rep, f, indent=1)
        f.write('\n')
    for r in rep['failed']:
        print(f"failed: {r['step']}: {r['reason']}")
    print(f"check: {'passed' if rep['passed'] else 'FAILED'}; report {out_path}")
    return rep['passed']


def main(argv):
    if len(argv) < 2:
        fail_usage('a subcommand: per-update, backend, equal, meta, record or report')
    cmd, args = argv[1], argv[2:]
    if cmd == 'per-update' and len(args) == 1:
        per_update(args[0])
    elif cmd == 'backend' and len(args) == 2:
        backend(*args)
    elif cmd == 'equal' and len(args) == 3:
        sys.exit(0 if equal(args[0], args[1], int(args[2])) else 1)
    elif cmd == 'meta' and len(args) in (3, 4):
        meta(args[0], args[1], args[2], args[3:] == ['--json'])
    elif cmd == 'record' and args:
        record(args[0], args[1:])
    elif cmd == 'report' and len(args) == 2:
        sys.exit(0 if report(*args) else 1)
    else:
        fail_usage(f'bad arguments to {cmd}: {" ".join(args)}')


if __name__ == '__main__':
    main(sys.argv)
