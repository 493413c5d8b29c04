#!/usr/bin/env python3
"""Fits the probability that a match is right (>= 90% of its matches within 0.1) from what the
matcher knows, and says how well calibrated it is: the model behind `confidence.probability`
(core/src/matching/confidence_model.cpp holds its output).

Reads `bench/accuracy.py --report partial --csv FILE` rows (full matches) and, from the JSON result
each row names, `confidence.features`: the model's inputs as core computes them
(confidence_model.h says what each is and why), so that the fit and core cannot disagree on a
formula. A logistic regression (L2 on standardised features, Newton's method) is fitted on
--train; its calibration is reported by cross-validation grouped by subject (no subject is both
fitted and judged) and on --test, whose rows are never fitted (the lists issue 26 reports on):
Brier score, a 5-bin reliability table, and the counts the issue asks for (wrong maps marked not
reliable at p < 0.5; right maps marked so). The coefficients are printed in raw feature units, as
the lines confidence_model.cpp holds.

    bench/fit_confidence.py --train CAL.csv [CAL2.csv ...] [--test WIDE.csv ...] [--l2 1.0]

Needs numpy.
"""

import argparse
import csv
import json
import os
import re

import numpy as np

# Every feature core computes, in the order of confidence_model.h's kConfidenceFeatureNames.
ALL_FEATURES = ['log_d_iso', 'orientation', 'restart_disagreement', 'log_gap', 'part', 'area', 'runs_disagreement',
                'uncovered', 'rigidity', 'interior_gap', 'surface_fit']
# The ones fitted: backward elimination by the subject-grouped CV Brier score on the training runs,
# from all nine (0.110): dropping log D_iso, orientation, the area share, the restarts'
# disagreement and phi's gap, in turn, each lowered it (to 0.099); dropping the part flag, the two
# runs' disagreement, the uncovered share or the rigidity raised it. Orientation is kept for its
# reason (a mirror flips it, and hardly any training run is a mirror; 0.102 with it). With the
# holes in the map (interior_gap) added, the same elimination dropped the uncovered share, whose
# signal is mostly the holes' (docs/algorithm.md, Confidence, *Holes in the map*, has the scores).
# With the surface fit (surface_fit) added and a third generated set among the training runs, the
# same elimination dropped the two runs' disagreement; dropping any other raised it, orientation
# aside, kept for its reason (docs/algorithm.md, Confidence, *The surface fit*, has the scores).
# The others get weight 0 and stay in the JSON for refits.
FEATURES = ['orientation', 'part', 'rigidity', 'interior_gap', 'surface_fit']


def subject_of(row):
    """The row's subject column, else the template class from the source file's name."""
    if row.get('subject'):
        return row['subject']
    name = os.path.basename(row['source'])
    m = re.match(r'([a-z_]+?)(\d|_)', name)
    return m.group(1) if m else name


# The landmarks from phi alone (a complete pair's): only their distortion among themselves was
# better than the base rate in CV on the few labelled sets there are (23 pairs; with orientation
# 0.200, log D_iso alone 0.189).
PHI_LANDMARK_FEATURES = ['log_d_iso']


def model_of(j, mode):
    """Which of core's models judges this result (ConfidenceModel): landmarks that saw no GA and
    no adaptive sampling are phi's; everything else, a part's landmarks included, a full match."""
    return 'phi-landmarks' if mode == 'landmarks' and not j['adaptive_sampling']['enabled'] else 'full'


def load(paths, mode, model, names):
    """Rows of `mode` judged by `model`: (features in `names` order, right, subject, list, source)."""
    rows = []
    for p in paths:
        with open(p) as f:
            for r in csv.DictReader(f):
                if r['mode'] != mode or r['right'] == '':
                    continue
                with open(r['json']) as g:
                    j = json.load(g)
                if model_of(j, mode) != model:
                    continue
                values = j['confidence']['features']
                rows.append(([float(values[n]) for n in names], float(r['right']), subject_of(r), r['list'],
                             os.path.basename(r['source'])))
    return rows


def fit(x, y, l2):
    """Logistic regression with an intercept, L2 on the weights (not the intercept)."""
    mu, sd = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = np.hstack([np.ones((len(x), 1)), (x - mu) / sd])
    w = np.zeros(z.shape[1])
    reg = np.full(z.shape[1], l2)
    reg[0] = 0
    for _ in range(100):
        p = 1 / (1 + np.exp(-z @ w))
        g = z.T @ (p - y) + reg * w
        h = (z * (p * (1 - p))[:, None]).T @ z + np.diag(reg) + 1e-9 * np.eye(len(w))
        step = np.linalg.solve(h, g)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    # Back to raw features: p = sigmoid(b + sum_k a_k x_k).
    a = w[1:] / sd
    b = w[0] - (w[1:] * mu / sd).sum()
    return b, a


def predict(model, x):
    b, a = model
    return 1 / (1 + np.exp(-(b + x @ a)))


def report(name, p, y):
    brier = float(np.mean((p - y) ** 2))
    wrong, right = y == 0, y == 1
    print(f'{name}: {len(y)} runs, {int(right.sum())} right; Brier {brier:.3f} '
          f'(always the base rate: {float(np.mean((y.mean() - y) ** 2)):.3f}); '
          f'wrong marked not reliable {int((p[wrong] < 0.5).sum())} of {int(wrong.sum())}, '
          f'right marked not reliable {int((p[right] < 0.5).sum())} of {int(right.sum())}')
    edges = np.linspace(0, 1, 6)
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (p >= lo) & ((p < hi) | (hi == 1))
        if sel.any():
            print(f'    p in [{lo:.1f}, {hi:.1f}): {int(sel.sum()):3d} runs, mean p {p[sel].mean():.2f}, '
                  f'right {y[sel].mean():.2f}')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--train', nargs='+', required=True)
    ap.add_argument('--test', nargs='*', default=[])
    ap.add_argument('--l2', type=float, default=1.0)
    ap.add_argument('--model', choices=['full', 'phi-landmarks'], default='full',
                    help='full: full-match rows; phi-landmarks: landmark rows that saw no GA')
    ap.add_argument('--features', help='comma-separated features to fit instead of the chosen ones (for a '
                    'backward elimination by the cross-validated Brier score)')
    a = ap.parse_args()
    names = FEATURES if a.model == 'full' else PHI_LANDMARK_FEATURES
    if a.features:
        names = a.features.split(',')
        unknown = [n for n in names if n not in ALL_FEATURES]
        if unknown:
            ap.error('unknown features: ' + ', '.join(unknown))
    mode = 'full' if a.model == 'full' else 'landmarks'
    train = load(a.train, mode, a.model, names)
    x = np.array([r[0] for r in train])
    y = np.array([r[1] for r in train])
    subjects = sorted({r[2] for r in train})
    cv = np.zeros(len(y))
    for s in subjects:
        held = np.array([r[2] == s for r in train])
        cv[held] = predict(fit(x[~held], y[~held], a.l2), x[held])
    report(f'cross-validated by subject ({len(subjects)} subjects)', cv, y)
    model = fit(x, y, a.l2)
    print('coefficients: intercept {:.4f}; '.format(model[0]) +
          ', '.join(f'{f} {c:.4f}' for f, c in zip(names, model[1])))
    weights = dict(zip(names, model[1]))
    print('for confidence_model.cpp ({}):'.format('kFullMatchModel' if a.model == 'full' else 'kPhiLandmarksModel'))
    print('{{{:.4f}, {{{}}}}}'.format(model[0], ', '.join(f'{weights.get(n, 0.0):.4f}' for n in ALL_FEATURES)))
    # Held-out rows this model judges: full matches, or (phi-landmarks) landmark sets from phi; a
    # part's landmarks are its full match's and are judged by the full model with --model full.
    for test_mode in ((['full', 'landmarks'] if a.model == 'full' else ['landmarks'])):
        test = load(a.test, test_mode, a.model, names) if a.test else []
        if not test:
            continue
        xt = np.array([r[0] for r in test])
        yt = np.array([r[1] for r in test])
        pt = predict(model, xt)
        report(f'held-out lists, {test_mode}', pt, yt)
        for lst in sorted({r[3] for r in test}):
            sel = np.array([r[3] == lst for r in test])
            report(f'  {lst}', pt[sel], yt[sel])


if __name__ == '__main__':
    main()
