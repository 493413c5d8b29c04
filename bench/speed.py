#!/usr/bin/env python3
"""Speed of `isocorr match` on the pairs of issue 16: whole-process wall time (median of --runs),
the per-phase times of the median run, and peak RSS.

    bench/speed.py [--binary build/client/isocorr[,OTHER,...]] [--data ../shared/data] [--runs 3]
                   [--only SUBSTRING] [--extra "ARGS"] [--pairs LIST.tsv]

--pairs runs the pairs of a list in pairs.tsv's form (a header line, then source and target
paths relative to --data in the first two tab-separated columns) instead of the five cases, e.g.
bench/part_time_pairs.tsv: parts of issue 26 beside their complete counterparts (a part's time
against its complete pair's).

With several binaries (a comma-separated list, e.g. an older build and this one), each case's
runs alternate between them (A B A B ...), so that both see the same machine state: compare
their lines with each other, not with another invocation's.

Each case runs `isocorr match SRC TGT --seed 1 --quiet --json FILE` (plus its own arguments) as a
child process; wall time is measured around the process (parsing and start-up included), peak RSS
is that child's maximum resident set size (wait4). Figures vary with the machine's load: run
it on an idle machine and compare ratios, not single numbers.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# (name, source, target, extra arguments), paths relative to --data.
CASES = [
    ('scape 000->001', 'scape/mesh000.off', 'scape/mesh001.off', []),
    ('david0->1 (52K)', 'tosca_hires/david0.off', 'tosca_hires/david1.off', []),
    ('scan 200K -> scape 007', 'partial/scape002_scan.off', 'scape/mesh007.off', []),
    ('faust 000->001', 'faust/tr_reg_000.off', 'faust/tr_reg_001.off', []),
    ('david0->1 landmarks', 'tosca_hires/david0.off', 'tosca_hires/david1.off', ['--landmarks']),
]


def run_once(binary, src, tgt, extra, out):
    t = time.perf_counter()
    p = subprocess.Popen([binary, 'match', src, tgt, '--seed', '1', '--quiet', '--json', out] + extra,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    # wait4 gives this child's own resource usage (ru_maxrss in KiB on Linux).
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    err = p.stderr.read()
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise RuntimeError(err.strip())
    with open(out) as f:
        times = json.load(f)['times']
    return wall, times, usage.ru_maxrss


def build_label(binary):
    """The tree a binary was built in (/tmp/old/build/client/isocorr: 'old'), else its path."""
    suffix = os.path.join('build', 'client', 'isocorr')
    path = os.path.abspath(binary)
    if path.endswith(os.sep + suffix):
        return os.path.basename(path[:-len(suffix) - 1])
    return binary


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--binary', default=os.path.join(ROOT, 'build', 'client', 'isocorr'),
                    help='an isocorr binary, or several separated by commas (runs interleaved)')
    ap.add_argument('--data', default=os.path.join(ROOT, '..', 'shared', 'data'))
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--only', default='')
    ap.add_argument('--extra', default='', help='extra arguments for every case (one string)')
    ap.add_argument('--pairs', help="a pairs list (pairs.tsv's form) to run instead of the five cases")
    a = ap.parse_args()
    if not os.path.isdir(a.data):
        print(f'speed.py: {a.data} not found (the benchmark data lives in ../shared/data)', file=sys.stderr)
        return 2
    out = os.path.join(tempfile.mkdtemp(prefix='isocorr-speed-'), 'r.json')
    binaries = a.binary.split(',')
    label_width = max(len(build_label(b)) for b in binaries)
    header = (f"{'case':26s} {'build':{label_width}s} {'wall':>6s} {'min':>6s} {'max':>6s} | {'load':>5s} {'geod':>5s} {'phi':>5s} {'GA':>5s} "
              f"{'AS':>5s} {'total':>6s} | {'peak RSS':>9s}")
    print(header)
    print('-' * len(header))
    cases = CASES
    if a.pairs:
        with open(a.pairs) as f:
            lines = [line.rstrip('\n').split('\t') for line in f.readlines()[1:] if line.strip()]
        cases = [(os.path.basename(c[0]).rsplit('.', 1)[0] + ' -> ' + os.path.basename(c[1]).rsplit('.', 1)[0],
                  c[0], c[1], []) for c in lines]
    for name, src, tgt, extra in cases:
        if a.only and a.only not in name:
            continue
        runs = {b: [] for b in binaries}
        for _ in range(a.runs):
            for b in binaries:
                runs[b].append(run_once(b, os.path.join(a.data, src), os.path.join(a.data, tgt),
                                        extra + a.extra.split(), out))
        for b in binaries:
            walls = [r[0] for r in runs[b]]
            median = statistics.median(walls)
            wall, tm, rss = min(runs[b], key=lambda r: abs(r[0] - median))
            print(f"{name:26s} {build_label(b):{label_width}s} {median:6.2f} {min(walls):6.2f} {max(walls):6.2f} | "
                  f"{tm['loading']:5.2f} "
                  f"{tm['geodesics']:5.2f} {tm['initial_bijection']:5.2f} {tm['genetic_algorithm']:5.2f} "
                  f"{tm['adaptive_sampling']:5.2f} {tm['total']:6.2f} | {rss / 1024:6.0f} MiB", flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
