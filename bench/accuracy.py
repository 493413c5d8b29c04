#!/usr/bin/env python3
"""Accuracy and speed of `isocorr match` on every pair of ../shared/data/pairs.tsv.

Runs the real binary once per pair (N samples, every match kept), reads its JSON result and
prints one table: pair, vertices, D_iso, D_grd (final, GA alone, and the best map onto the same
target samples), share of matches with error > 0.1, seconds per phase, then the means per dataset. With --check, each pairs file is also scored by the
independent evaluator (../shared/evaluator/evaluate.py) and the two D_grd must agree.

    bench/accuracy.py [--binary build/client/isocorr] [--data ../shared/data] [--samples 100]
                      [--seed 1] [--no-adaptive] [--only SUBSTRING] [--check] [--out DIR]
                      [--pairs bench/heldout_pairs.tsv] [--reverse]

--pairs takes another list in pairs.tsv's form (paths relative to --data): bench/heldout_pairs.tsv
holds pairs of the same meshes' other poses that no default was tuned on. --reverse matches every
pair target -> source (e.g. a complete template onto a partial scan).
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def reversed_pair(r, data, out_dir):
    """Row r of a pairs list with source and target exchanged; a dense ground truth (line k: target
    vertex of source vertex k) is inverted into out_dir: line j the first source vertex mapped to j."""
    if r['gt_kind'] not in ('identity', 'dense'):
        raise SystemExit(f"accuracy.py --reverse: {r['source']}: ground truth '{r['gt_kind']}' cannot be inverted")
    out = dict(r, source=r['target'], target=r['source'], n_src=r['n_tgt'], n_tgt=r['n_src'])
    if r['gt_kind'] == 'dense':
        with open(os.path.join(data, r['gt_file'])) as f:
            forward = [int(line) for line in f if line.strip() and not line.startswith('#')]
        inverse = [-1] * int(r['n_tgt'])
        for s, t in enumerate(forward):
            if t >= 0 and inverse[t] < 0:
                inverse[t] = s
        path = os.path.join(out_dir, r['gt_file'].replace('/', '-') + '.inverse.txt')
        with open(path, 'w') as f:
            f.write('\n'.join(map(str, inverse)) + '\n')
        out['gt_file'] = os.path.abspath(path)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--binary', default=os.path.join(ROOT, 'build', 'client', 'isocorr'))
    ap.add_argument('--data', default=os.path.join(ROOT, '..', 'shared', 'data'))
    ap.add_argument('--samples', type=int, default=100)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--no-adaptive', action='store_true')
    ap.add_argument('--only', default='', help='run only pairs whose source or target contains this')
    ap.add_argument('--check', action='store_true', help='cross-check D_grd with the Python evaluator')
    ap.add_argument('--extra', default='', help='extra arguments for isocorr match (one string)')
    ap.add_argument('--out', default='', help='keep JSON and pairs files here')
    ap.add_argument('--pairs', default='', help='pair list (default: DATA/pairs.tsv)')
    ap.add_argument('--reverse', action='store_true',
                    help='match each pair target -> source (identity or dense ground truth only; a dense one is '
                         'inverted: -1 where no source vertex maps to the target vertex)')
    a = ap.parse_args()

    pairs_tsv = a.pairs or os.path.join(a.data, 'pairs.tsv')
    if not os.path.exists(pairs_tsv):
        print(f'accuracy.py: {pairs_tsv} not found (the benchmark data lives in ../shared/data)', file=sys.stderr)
        return 2
    out_dir = a.out or tempfile.mkdtemp(prefix='isocorr-bench-')
    os.makedirs(out_dir, exist_ok=True)
    with open(pairs_tsv) as f:
        rows = [r for r in csv.DictReader(f, delimiter='\t')]
    rows = [r for r in rows if a.only in r['source'] or a.only in r['target']]
    if a.reverse:
        rows = [reversed_pair(r, a.data, out_dir) for r in rows]

    header = (f"{'pair':58s} {'V_src':>6s} {'V_tgt':>6s} {'D_iso':>7s} {'GA_Diso':>7s} {'D_grd':>7s} "
              f"{'GA_grd':>7s} {'oracle':>7s} {'err>0.1':>7s} {'load':>5s} {'geod':>5s} {'phi':>5s} {'GA':>5s} {'AS':>5s} {'total':>6s} {'wall':>6s}"
              + ('  check' if a.check else ''))
    print(header)
    print('-' * len(header))
    results = []
    for r in rows:
        src, tgt = os.path.join(a.data, r['source']), os.path.join(a.data, r['target'])
        name = f"{r['source']} -> {r['target']}"
        stem = (r['source'] + '__' + r['target']).replace('/', '-').replace('.off', '')
        js, pairs = os.path.join(out_dir, stem + '.json'), os.path.join(out_dir, stem + '.pairs')
        cmd = [a.binary, 'match', src, tgt, '--samples', str(a.samples), '--seed', str(a.seed),
               '--json', js, '--pairs', pairs, '--quiet']
        if a.no_adaptive:
            cmd.append('--no-adaptive')
        if a.extra:
            cmd += a.extra.split()
        gt_args = []
        if r['gt_kind'] == 'identity':
            cmd.append('--gt-identity')
        else:
            gt_file = os.path.join(a.data, r['gt_file'])  # an absolute path (--reverse) stays as it is
            cmd += ['--gt', gt_file]
            gt_args = ['--gt', gt_file]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            print(f'{name:58s} FAILED ({p.returncode}): {p.stderr.strip()}')
            continue
        j = json.load(open(js))
        ev, tm = j['evaluation'], j['times']
        res = dict(pair=name, dataset=r['source'].split('/')[0], v_src=j['source']['vertices'],
                   v_tgt=j['target']['vertices'], d_iso=j['D_iso'], ga_d_iso=j['ga_D_iso'],
                   d_grd=ev['D_grd'], flip=ev['frac_err_gt_0.1'], wall=wall, ambiguous=j['ambiguous_symmetry'],
                   reliable=j['confidence']['reliable'], confidence=j['confidence']['score'],
                   part=j['partial']['part'], restarts=len(j['restarts']['runs']),
                   ga_d_grd=ev.get('ga_D_grd', float('nan')), oracle=ev.get('oracle_D_grd', float('nan')),
                   **{k: tm[k] for k in tm})
        line = (f"{name:58s} {res['v_src']:6d} {res['v_tgt']:6d} {res['d_iso']:7.4f} {res['ga_d_iso']:7.4f} "
                f"{res['d_grd']:7.4f} {res['ga_d_grd']:7.4f} {res['oracle']:7.4f} {100 * res['flip']:6.1f}% {tm['loading']:5.2f} {tm['geodesics']:5.2f} "
                f"{tm['initial_bijection']:5.2f} {tm['genetic_algorithm']:5.2f} {tm['adaptive_sampling']:5.2f} "
                f"{tm['total']:6.2f} {wall:6.2f}  {'reliable' if res['reliable'] else 'NOT-RELIABLE'} "
                f"{res['confidence']:.2f}" + (f"  part:{res['part']}" if res['part'] != 'none' else '') +
                (f"  restarts:{res['restarts']}" if res['restarts'] > 1 else '') + ('  ambiguous' if res['ambiguous'] else ''))
        if a.check:
            q = subprocess.run(['/usr/bin/python3', os.path.join(a.data, '..', 'evaluator', 'evaluate.py'),
                                src, tgt, pairs] + gt_args, capture_output=True, text=True)
            if q.returncode == 0:
                e = json.loads(q.stdout)
                res['check_d_grd'] = e['D_grd']
                line += f"  {e['D_grd']:.4f}{'' if abs(e['D_grd'] - res['d_grd']) < 1e-4 else ' MISMATCH'}"
            else:
                line += '  evaluator failed: ' + q.stderr.strip().splitlines()[-1]
        print(line, flush=True)
        results.append(res)

    if not results:
        return 1
    print('-' * len(header))
    groups = {}
    for res in results:
        groups.setdefault(res['dataset'], []).append(res)
    groups['all'] = results
    for g, rs in groups.items():
        m = lambda k: sum(x[k] for x in rs) / len(rs)
        print(f"{'mean ' + g + f' ({len(rs)} pairs)':72s} {m('d_iso'):7.4f} {m('ga_d_iso'):7.4f} {m('d_grd'):7.4f} "
              f"{m('ga_d_grd'):7.4f} {m('oracle'):7.4f} {100 * m('flip'):6.1f}% {m('loading'):5.2f} {m('geodesics'):5.2f} {m('initial_bijection'):5.2f} "
              f"{m('genetic_algorithm'):5.2f} {m('adaptive_sampling'):5.2f} {m('total'):6.2f} {m('wall'):6.2f}")
    flagged = [x for x in results if x['ambiguous']]
    bad = [x for x in results if x['flip'] > 0.05]
    print(f"pairs with > 5% of matches off by more than 0.1: {len(bad)}; of those flagged ambiguous by isocorr: "
          f"{sum(1 for x in bad if x['ambiguous'])}; flagged in all: {len(flagged)}")
    # The confidence check of issue 15: every pair with 10% or more of its matches off by more
    # than 0.1 must be marked not reliable; good pairs (under 5%) marked not reliable are false alarms.
    failed = [x for x in results if x['flip'] >= 0.1]
    good = [x for x in results if x['flip'] < 0.05]
    print(f"confidence: pairs with >= 10% off by more than 0.1: {len(failed)}, of those marked not reliable: "
          f"{sum(1 for x in failed if not x['reliable'])}; good pairs (< 5%) marked not reliable: "
          f"{sum(1 for x in good if not x['reliable'])} of {len(good)}")
    gaps = [x['ga_d_grd'] / x['oracle'] - 1 for x in results if x['oracle'] > 0]
    if gaps:
        print(f"GA alone above the best map onto the same target samples: mean {100 * sum(gaps) / len(gaps):.1f}%, "
              f"worst {100 * max(gaps):.1f}%; pairs within 10%: {sum(1 for g in gaps if g <= 0.10)} of {len(gaps)}")
    worst = max(results, key=lambda x: x['flip'])
    print(f"largest share of matches with error > 0.1: {100 * worst['flip']:.1f}% ({worst['pair']})")
    print(f"files: {out_dir}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
