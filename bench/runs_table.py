#!/usr/bin/env python3
"""Tables of `bench/accuracy.py --csv` runs, as the issues' closing notes report them.

    bench/runs_table.py table RUNS.csv [RUNS2.csv ...] [--seed 1] [--lists partial_wide,partial,complete]
        one markdown row per pair: for each mode the files hold (full, landmarks), D_grd / share of
        matches off by more than 0.1 / probability / reliable / wall seconds.

    bench/runs_table.py compare OLD.csv NEW.csv [--seeds 1,2,3] [--lists ...] [--changed 0.05]
        per list, mode and seed: the pairs "wrong" (full: at least 10% of the matches off by more than
        0.1; landmarks: any landmark off), mean D_grd, wrong ones marked reliable, before -> after;
        then every pair that went from right to wrong or back, or whose share off moved by more than
        --changed. Pairs are matched by list, source, target, mode and seed; pairs in one file only
        are counted in neither.

Rows are read as accuracy.py writes them (its CSV_FIELDS); a list's name is the `list` column
(`complete` for ../shared/data/pairs.tsv). Standard library only.
"""

import argparse
import csv
import statistics
import sys

WRONG_SHARE = 0.1  # a full match is wrong when at least this share of its matches is off (issue 26)


def load(paths):
    rows = {}
    for path in paths:
        with open(path) as f:
            for r in csv.DictReader(f):
                if r['off_share'] == '':
                    continue  # no ground truth known
                rows[(r['list'], r['source'], r['target'], r['mode'], r['seed'])] = r
    return rows


def is_wrong(r):
    off = float(r['off_share'])
    return off >= WRONG_SHARE if r['mode'] == 'full' else off > 0


def name(path):
    """The mesh's folder and file name without extension (faust/tr_reg_000 and faust_5k/tr_reg_000
    are different pairs)."""
    return '/'.join(path.split('/')[-2:]).rsplit('.', 1)[0]


def cell(r):
    if r is None:
        return '—'
    return '{:.3f} / {:.0f}% / {:.2f} / {} / {:.1f}'.format(float(r['d_grd']), 100 * float(r['off_share']),
                                                       float(r['probability']),
                                                       'yes' if r['reliable'] == '1' else 'NO', float(r['wall']))


def ordered_lists(rows, wanted):
    present = sorted({k[0] for k in rows})
    if not wanted:
        return present
    return [l for l in wanted if l in present]


def table(a):
    rows = load(a.runs)
    modes = [m for m in ('full', 'landmarks') if any(k[3] == m for k in rows)]
    head = ' | '.join(f'{m}: D_grd / off / p / reliable / s' for m in modes)
    print(f'| list | pair | {head} |')
    print('|---|---|' + '---|' * len(modes))
    for lst in ordered_lists(rows, a.lists):
        pairs = sorted({(k[1], k[2]) for k in rows if k[0] == lst and k[4] == a.seed})
        for source, target in pairs:
            cells = ' | '.join(cell(rows.get((lst, source, target, m, a.seed))) for m in modes)
            print(f'| {lst} | {name(source)} → {name(target)} | {cells} |')


def compare(a):
    old, new = load([a.old]), load([a.new])
    common = sorted(k for k in new if k in old)
    seeds = a.seeds or sorted({k[4] for k in common})
    for lst in ordered_lists({k: None for k in common}, a.lists):
        for mode in ('full', 'landmarks'):
            for seed in seeds:
                keys = [k for k in common if k[0] == lst and k[3] == mode and k[4] == seed]
                if not keys:
                    continue
                w_old = sum(is_wrong(old[k]) for k in keys)
                w_new = sum(is_wrong(new[k]) for k in keys)
                r_old = sum(is_wrong(old[k]) and old[k]['reliable'] == '1' for k in keys)
                r_new = sum(is_wrong(new[k]) and new[k]['reliable'] == '1' for k in keys)
                d_old = statistics.mean(float(old[k]['d_grd']) for k in keys)
                d_new = statistics.mean(float(new[k]['d_grd']) for k in keys)
                print(f'{lst} {mode} seed {seed}: {len(keys)} pairs, wrong {w_old} -> {w_new}, '
                      f'wrong marked reliable {r_old} -> {r_new}, mean D_grd {d_old:.4f} -> {d_new:.4f}')
    for k in common:
        if k[0] not in ordered_lists({k: None for k in common}, a.lists) or (a.seeds and k[4] not in a.seeds):
            continue
        o, n = old[k], new[k]
        moved = abs(float(o['off_share']) - float(n['off_share'])) > a.changed
        if is_wrong(o) != is_wrong(n) or moved:
            print(f'  {k[0]} {name(k[1])} → {name(k[2])} {k[3]} seed {k[4]}: off {float(o["off_share"]):.2f} -> '
                  f'{float(n["off_share"]):.2f}, D_grd {float(o["d_grd"]):.4f} -> {float(n["d_grd"]):.4f}, '
                  f'p {float(o["probability"]):.2f} -> {float(n["probability"]):.2f}')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='command', required=True)
    t = sub.add_parser('table', help='one markdown row per pair')
    t.add_argument('runs', nargs='+')
    t.add_argument('--seed', default='1')
    t.add_argument('--lists', type=lambda s: s.split(','), default=None)
    c = sub.add_parser('compare', help='two sets of runs, before -> after')
    c.add_argument('old')
    c.add_argument('new')
    c.add_argument('--seeds', type=lambda s: s.split(','), default=None)
    c.add_argument('--lists', type=lambda s: s.split(','), default=None)
    c.add_argument('--changed', type=float, default=0.05, help='report pairs whose share off moved more than this')
    a = ap.parse_args()
    if a.command == 'table':
        table(a)
    else:
        compare(a)
    return 0


if __name__ == '__main__':
    sys.exit(main())
