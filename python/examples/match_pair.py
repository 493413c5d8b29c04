#!/usr/bin/env python3
"""Match two meshes on an isocorr daemon and print the correspondence, as a pipeline would.

    python3 python/examples/match_pair.py 127.0.0.1:50051 SOURCE TARGET [--landmarks] [--samples N]
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from isocorr_client import Client, IsocorrError  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("server")
    ap.add_argument("source")
    ap.add_argument("target")
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--landmarks", action="store_true", help="only the extremity matches, fast")
    a = ap.parse_args()
    with Client(a.server) as client:
        def progress(e):
            if e["event"] == "generation" and e["phase"] == "genetic_algorithm":
                print(f"\rGA generation {e['generation']}  D_iso {e['best_d_iso']:.4f}", end="", file=sys.stderr)
            elif e["event"] == "finished":
                print(file=sys.stderr)
        try:
            if a.landmarks:
                result = client.landmarks(a.source, a.target, samples=a.samples, seed=a.seed)
            else:
                result = client.match(a.source, a.target, samples=a.samples, seed=a.seed, on_event=progress)
        except IsocorrError as e:
            print(f"match_pair: {e}", file=sys.stderr)
            return 1
    print(f"job {result.job_id}: {len(result)} matches, D_iso {result.d_iso:.4f}, seed {result.seed}")
    for s, t in result.pairs()[:10]:
        print(s, t)
    return 0


if __name__ == "__main__":
    sys.exit(main())
