#!/usr/bin/env python3
"""How close is the GA's map to the best bijection onto the same target samples, by its objective?

For each pair of ../shared/data/pairs.tsv with a GA-alone result in PAIRS_DIR (`bench/accuracy.py
--no-adaptive --out DIR`), the bijection between the source samples and the GA's target samples is
improved by 2-swap local search (best swap per sample, until none lowers the energy) from the
GA's map, from the best map by ground truth, and from four random permutations. The energy is
the mean |D_s - D_t| over sample pairs, uniform (the paper's Eq. 1) or locality-weighted (sigma
0.2, what the GA's polishing minimises), on the evaluator's edge-path geodesics. Printed per
pair: the GA's energy, the lowest reached from each start, GA / best, and D_grd of the GA's map
and of its local optimum — what a better optimiser of the same objective would give.

    bench/ga_optimality.py PAIRS_DIR [--only SUBSTRING ...] [--data ../shared/data]

Needs Debian's python3-numpy and python3-scipy (/usr/bin/python3) and ../shared/evaluator.
"""

import sys

import numpy as np

from bench_pairs import evaluator, keep_only, pairs_dir_parser, result_pairs
from formulas import locality_weights as weights_of, weighted_map_d_iso


def energy(ds, dt, w, p):
    return weighted_map_d_iso(ds, dt[np.ix_(p, p)], w)


def swap_descent(ds, dt, w, p):
    """Best-improvement 2-swaps, one sample at a time, until no swap lowers the energy."""
    p = p.copy()
    n = len(p)
    while True:
        improved = False
        for i in range(n):
            err = w * np.abs(ds - dt[np.ix_(p, p)])                      # err[j, l]
            take = w[i][None, :] * np.abs(ds[i][None, :] - dt[p][:, p])  # i takes p[j]
            give = w * np.abs(ds - dt[p[i]][p][None, :])                 # j takes p[i]
            delta = take + give - err[i][None, :] - err
            mask = np.ones((n, n))
            mask[:, i] = 0
            np.fill_diagonal(mask, 0)
            gain = (delta * mask).sum(1)
            gain[i] = 0
            j = int(np.argmin(gain))
            if gain[j] < -1e-12:
                p[i], p[j] = p[j], p[i]
                improved = True
        if not improved:
            return p


def main():
    a = pairs_dir_parser(__doc__).parse_args()
    M = evaluator(a.data)
    from scipy.optimize import linear_sum_assignment

    rng = np.random.default_rng(3)
    ratios = {0.0: [], 0.2: []}
    keep = keep_only(a.only)
    for stem, gs, gt, s, t, g in result_pairs(M, a.data, a.pairs_dir, keep):
        known = g >= 0
        s, t, g = s[known], t[known], g[known]
        n = len(s)
        ds = gs.normalized(gs.rows(s))[:, s]
        ds = 0.5 * (ds + ds.T)
        dt = gt.normalized(gt.rows(t))[:, t]
        dt = 0.5 * (dt + dt.T)
        truth = gt.normalized(gt.rows(g))
        _, oracle = linear_sum_assignment(truth[:, t])
        ident = np.arange(n)
        grd = lambda p: float(np.mean(truth[ident, t[p]]))
        line = f'{stem[:52]:52s}'
        for sigma in ratios:
            w = weights_of(ds, sigma)
            ga = energy(ds, dt, w, ident)
            ends = [swap_descent(ds, dt, w, p) for p in [ident, oracle] + [rng.permutation(n) for _ in range(4)]]
            es = [energy(ds, dt, w, p) for p in ends]
            best = min(es + [ga])
            ratios[sigma].append(ga / best)
            line += (f' | sigma {sigma}: GA {ga:.4f} from GA {es[0]:.4f} from best-by-truth {es[1]:.4f}'
                     f' from random {min(es[2:]):.4f} GA/best {ga / best:.3f}; D_grd GA {grd(ident):.4f}'
                     f' its optimum {grd(ends[0]):.4f}')
        print(line, flush=True)
    for sigma, v in ratios.items():
        if v:
            print(f'sigma {sigma}: GA / best energy mean {np.mean(v):.3f}, worst {np.max(v):.3f} over {len(v)} pairs')
    return 0


if __name__ == '__main__':
    sys.exit(main())
