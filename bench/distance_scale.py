#!/usr/bin/env python3
"""How far apart are two shapes' distance scales, with each shape normalised by its diameter?

For each pair of ../shared/data/pairs.tsv with a result in PAIRS_DIR (`bench/accuracy.py --out
DIR` pairs files), the source samples of that result and their ground-truth images give the
ratio of normalised target to source distances the true map has: the locality-weighted median
(sigma 0.2, pairs above 0.02) of D_t / D_s on the evaluator's edge-path geodesics. Under the
paper's normalisation (each shape by its own maximum geodesic distance) the ratio should be 1;
the columns say what it is
  - "diameter": with each shape normalised by its own diameter,
  - "area":     with the target's distances rescaled so that both surfaces have the same area
                (core/include/isocorr/matching/distance_scale.h, isocorr's default),
  - "map":      the same ratio over the result's own map (diameter normalisation): a map whose
                ratio is nearer 1 than the truth's has made up for the scale by shifting regions.
This is the measurement behind distance_scale.h (docs/algorithm.md).

    bench/distance_scale.py PAIRS_DIR [--only SUBSTRING ...] [--data ../shared/data]

Needs Debian's python3-numpy and python3-scipy (/usr/bin/python3) and ../shared/evaluator.
"""

import os
import sys

import numpy as np

from bench_pairs import evaluator, keep_only, pair_files, pairs_dir_parser, result_pairs
from formulas import area_scale_ratio, surface_area, weighted_median


def mesh_area(mesh):
    """Area of the mesh's faces (all components; the benchmark meshes have one)."""
    return surface_area(mesh.vertices, mesh.faces)


def main():
    a = pairs_dir_parser(__doc__).parse_args()
    M = evaluator(a.data)

    files = pair_files(a.data)
    keep = keep_only(a.only)
    cols = {'diameter': [], 'area': [], 'map': []}
    print(f'{"pair":55s} diameter   area    map')
    for stem, gs, gt, s, t, g in result_pairs(M, a.data, a.pairs_dir, keep):
        known = g >= 0
        s, t, g = s[known], t[known], g[known]
        ds = gs.normalized(gs.rows(s))[:, s]
        w = np.exp(-(ds / 0.2) ** 2)
        np.fill_diagonal(w, 0)
        use = ds > 0.02

        def ratio(x):
            dt = gt.normalized(gt.rows(x))[:, x]
            dt = 0.5 * (dt + dt.T)
            return weighted_median(dt[use] / ds[use], w[use])

        src, tgt = files[stem]
        area_s = mesh_area(M.load_off(os.path.join(a.data, src)))
        area_t = mesh_area(M.load_off(os.path.join(a.data, tgt)))
        by_area = area_scale_ratio(area_s, gs.diameter(), area_t, gt.diameter())
        truth = ratio(g)
        row = {'diameter': truth, 'area': truth / by_area, 'map': ratio(t)}
        for k, v in row.items():
            cols[k].append(v)
        print(f'{stem[:55]:55s} ' + '  '.join(f'{v:.4f}' for v in row.values()), flush=True)
    if cols['diameter']:
        for k, v in cols.items():
            v = np.array(v)
            print(f'{k}: {v.min():.4f} to {v.max():.4f}, mean |1 - ratio| {np.mean(np.abs(1 - v)):.4f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
