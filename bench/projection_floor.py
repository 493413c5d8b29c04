#!/usr/bin/env python3
"""Could any map found from the shapes come within 10% of the best bijection onto the GA's samples?

The best bijection onto the GA's target samples (the "oracle" of bench/accuracy.py) knows where
each source sample's true image lies inside its target sample's cell. A map found from the
shapes only knows that within its own error. This measures how much that costs: for each pair
with results in both directories, the final map of the whole pipeline (FULL_DIR, `bench/accuracy.py
--out FULL_DIR`: vertices, not samples) is projected back onto the GA's target samples (GA_DIR,
`bench/accuracy.py --no-adaptive --out GA_DIR`, same seed) by the one-to-one assignment that
minimises the summed geodesic distance from each final vertex to its target sample (Hungarian
method). Printed per pair: D_grd of the final map, of the GA's map, of the projection and of the
oracle, and both above the oracle. If even the projection of a map twice as accurate as the GA's
stays well above the oracle, no search over the same samples can get within 10% of it.

With --from-truth, the same is done for the lowest-error map the matching energy allows: sample-
by-sample descent on it (locality-weighted L1, sigma 0.2, the target at the surface-area scale, as
bench/descent_floor.py --scale area) started from the ground-truth images, projected likewise
("truth->", "projected truth->"; slow on the 50K-vertex pairs, use --only).

    bench/projection_floor.py GA_DIR FULL_DIR [--from-truth] [--only SUBSTRING ...] [--data ../shared/data]

Needs Debian's python3-numpy and python3-scipy (/usr/bin/python3) and ../shared/evaluator.
"""

import os
import sys

import numpy as np

from bench_pairs import evaluator, keep_only, pair_files, pairs_dir_parser, result_pairs
from descent_floor import ScaledGeodesics, descend, weights_of
from distance_scale import mesh_area
from formulas import area_scale_ratio


def main():
    ap = pairs_dir_parser(__doc__)
    ap.add_argument('full_dir')
    ap.add_argument('--from-truth', action='store_true')
    a = ap.parse_args()
    M = evaluator(a.data)
    from scipy.optimize import linear_sum_assignment

    keep = keep_only(a.only)
    rows = []
    for stem, gs, gt, s, t, g in result_pairs(M, a.data, a.pairs_dir, keep):
        path = os.path.join(a.full_dir, stem + '.pairs')
        if not os.path.exists(path):
            continue
        fs, ft = [np.array(v) for v in M.read_corr(path)[:2]]
        if not np.array_equal(fs, s):
            print(f'projection_floor.py: {stem}: the two results have different source samples '
                  '(not the same seed?)', file=sys.stderr)
            continue
        known = g >= 0
        n = int(known.sum())
        ident = np.arange(n)
        # Source samples with unknown truth are left out; every target sample stays available
        # (as isocorr's oracle does).
        truth = gt.normalized(gt.rows(g[known]))             # n x V: distances from each true image
        sample_rows = gt.normalized(gt.rows(t))              # N x V: distances from each target sample
        _, oracle = linear_sum_assignment(truth[:, t])
        _, projected = linear_sum_assignment(sample_rows[:, ft[known]].T)
        grd = lambda targets: float(np.mean(truth[ident, targets]))
        r = dict(final=grd(ft[known]), ga=grd(t[known]), projected=grd(t[projected]), oracle=grd(t[oracle]))
        line = (f"{stem[:52]:52s} final {r['final']:.4f} GA {r['ga']:.4f} projected {r['projected']:.4f} "
                f"oracle {r['oracle']:.4f}  GA {r['ga'] / r['oracle'] - 1:+6.1%}  projected "
                f"{r['projected'] / r['oracle'] - 1:+6.1%}")
        if a.from_truth:
            src, tgt = pair_files(a.data)[stem]
            area = lambda f: mesh_area(M.load_off(os.path.join(a.data, f)))
            ratio = area_scale_ratio(area(src), gs.diameter(), area(tgt), gt.diameter())
            ds = gs.normalized(gs.rows(s[known]))[:, s[known]]
            floor = descend('l1', ds, weights_of(ds, 0.2), ScaledGeodesics(gt, ratio), g[known], truth / ratio)
            _, from_floor = linear_sum_assignment(sample_rows[:, floor].T)
            r['truth->'], r['projected truth->'] = grd(floor), grd(t[from_floor])
            line += (f"  truth-> {r['truth->']:.4f} projected {r['projected truth->']:.4f} "
                     f"{r['projected truth->'] / r['oracle'] - 1:+6.1%}")
        rows.append(r)
        print(line, flush=True)
    if not rows:
        print('projection_floor.py: no pair has results in both directories', file=sys.stderr)
        return 1
    mean = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    above = lambda k: 100 * float(np.mean([r[k] / r['oracle'] - 1 for r in rows]))
    within = lambda k: sum(r[k] <= 1.1 * r['oracle'] for r in rows)
    line = (f"mean over {len(rows)} pairs: final {mean['final']:.4f} GA {mean['ga']:.4f} projected "
            f"{mean['projected']:.4f} oracle {mean['oracle']:.4f}; above the oracle: GA {above('ga'):.1f}%, "
            f"projected {above('projected'):.1f}% (within 10%: {within('projected')} of {len(rows)})")
    if a.from_truth:
        line += (f"; truth-> {mean['truth->']:.4f}, projected {above('projected truth->'):.1f}% above "
                 f"(within 10%: {within('projected truth->')})")
    print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())
