"""The benchmark pairs that have a result, loaded for the Python measurements in bench/.

Shared by anchor_floor.py and descent_floor.py; needs ../shared/evaluator on sys.path (its
`metrics` module is passed in) and Debian's python3-numpy.
"""

import csv
import os

import numpy as np


def pair_stem(row):
    """File stem bench/accuracy.py --out gives a pair's results."""
    return (row['source'] + '__' + row['target']).replace('/', '-').replace('.off', '')


def result_pairs(metrics, data, pairs_dir, keep=lambda row, stem: True):
    """For each pair of DATA/pairs.tsv with a pairs file in PAIRS_DIR that `keep` accepts, yields
    (stem, source geodesics, target geodesics, source samples S, their targets T, ground-truth
    images G of S), with -1 in G where the ground truth is unknown. Meshes are loaded lazily,
    one pair at a time."""
    for row in csv.DictReader(open(os.path.join(data, 'pairs.tsv')), delimiter='\t'):
        stem = pair_stem(row)
        path = os.path.join(pairs_dir, stem + '.pairs')
        if not keep(row, stem) or not os.path.exists(path):
            continue
        ms = metrics.load_off(os.path.join(data, row['source']))
        mt = metrics.load_off(os.path.join(data, row['target']))
        s, t = [np.array(v) for v in metrics.read_corr(path)[:2]]
        if row['gt_kind'] == 'identity':
            gamma = np.arange(ms.n_vertices)
        else:
            gamma = np.array([int(v) for v in open(os.path.join(data, row['gt_file'])).read().split()])
        yield stem, metrics.MeshGeodesics(ms), metrics.MeshGeodesics(mt), s, t, gamma[s]
