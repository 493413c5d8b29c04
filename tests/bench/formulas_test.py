"""bench/formulas.py against the isocorr binary: the Python copies of core's formulas must give
what core gives. Run by ctest with the built binary:

    python3 tests/bench/formulas_test.py --isocorr build/client/isocorr
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'bench'))
import formulas  # noqa: E402

ISOCORR = 'build/client/isocorr'


def run(*args):
    subprocess.run([ISOCORR, *args], check=True, capture_output=True, text=True)


class Formulas(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix='isocorr-formulas-')
        cls.a = os.path.join(cls.dir, 'a.off')
        cls.b = os.path.join(cls.dir, 'b.off')
        run('generate', 'creature', cls.a, '--level', '3')
        run('generate', 'creature', cls.b, '--level', '3', '--pose', '0.6')

    def geodesics(self, mesh, n):
        out = os.path.join(self.dir, os.path.basename(mesh) + '.geodesics.json')
        run('geodesics', mesh, '-n', str(n), '-o', out)
        with open(out) as f:
            g = json.load(f)
        return g['sample_vertices'], np.array(g['distances']) / g['diameter']

    def test_map_d_iso_is_the_one_isocorr_reports(self):
        n = 24
        vs, ds = self.geodesics(self.a, n)
        vt, dt = self.geodesics(self.b, n)
        out = os.path.join(self.dir, 'ga.json')
        # GA only, edge paths, the paper's diameter scale: the final map is onto the target samples.
        run('match', self.a, self.b, '-n', str(n), '--no-adaptive', '--geodesics', 'dijkstra', '--scale',
            'diameter', '--json', out, '--quiet')
        with open(out) as f:
            r = json.load(f)
        index_s = {v: i for i, v in enumerate(vs)}
        index_t = {v: i for i, v in enumerate(vt)}
        order = [index_s[m['source_vertex']] for m in r['matches']]
        image = [index_t[m['target_vertex']] for m in r['matches']]
        dss = ds[np.ix_(order, order)]
        dtt = dt[np.ix_(image, image)]
        uniform = formulas.locality_weights(dss, 0)
        self.assertAlmostEqual(formulas.weighted_map_d_iso(dss, dtt, uniform), r['D_iso'], places=5)

    def test_locality_weights_follow_the_contract(self):
        d = np.array([[0, 0.1, 0.4], [0.1, 0, 0.2], [0.4, 0.2, 0]])
        w = formulas.locality_weights(d, 0.2)
        self.assertTrue(np.allclose(np.diag(w), 0))
        self.assertTrue(np.allclose(w, w.T))
        self.assertAlmostEqual(w[0, 1], np.exp(-0.25))
        self.assertAlmostEqual(w[0, 2], np.exp(-4.0))
        self.assertTrue(np.allclose(formulas.locality_weights(d, 0), 1 - np.eye(3)))

    def test_area_and_scale_ratio(self):
        # A unit right triangle and the same scaled by 2: 4x the area, ratio 1 at equal diameters
        # scaled alike.
        v = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
        self.assertAlmostEqual(formulas.surface_area(v, [[0, 1, 2]]), 0.5)
        self.assertAlmostEqual(formulas.area_scale_ratio(0.5, 1.0, 2.0, 2.0), 1.0)
        self.assertAlmostEqual(formulas.area_scale_ratio(1.0, 1.0, 4.0, 1.0), 2.0)
        self.assertAlmostEqual(formulas.weighted_median(np.array([1.0, 2.0, 10.0]), np.array([1.0, 1.0, 1.0])), 2.0)


if __name__ == '__main__':
    ap = argparse.ArgumentParser()
    ap.add_argument('--isocorr', default=ISOCORR)
    args, rest = ap.parse_known_args()
    ISOCORR = args.isocorr
    unittest.main(argv=[sys.argv[0], *rest])
