#!/usr/bin/python3
"""Fair shares between clients, measured from outside (issue 27): alice queues a batch of jobs,
bob submits one job a moment later; how long does bob wait?

    /usr/bin/python3 bench/fair_share.py --server HOST:PORT --alice-token T1 --bob-token T2
    /usr/bin/python3 bench/fair_share.py --isocorrd build/server/isocorrd [--database postgresql://...]

With --isocorrd it starts its own daemon (--workers 2, a token file for alice and bob, port 0) and
stops it at the end; otherwise it talks to the daemon given, whose --tokens file must hold both
tokens. Every mesh is uploaded by both clients and each pair is warmed once (cached geodesics), so
the figures are queueing, not preparation. It prints:

  - bob alone: submit to final event, nothing else queued (median of --repeats);
  - alice's job time: the mean run time of her batch's jobs (started to finished);
  - bob behind the batch: submitted --delay seconds after alice's --jobs jobs were queued;
  - how many of alice's jobs started before bob's, and bob's wait in units of alice's job time.

Meshes: ../shared/data (alice SCAPE mesh000 -> mesh001, bob FAUST tr_reg_000 -> tr_reg_001) when
present, else generated creatures (`isocorr generate`, two sizes). Measured, never asserted.
Needs the Python stubs (build/python, the isocorr_python_stubs target) and python3-grpcio.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "python"))
from isocorr_client import Client, pb  # noqa: E402

ALICE_TOKEN = "alice-token-0123456789abcdef"
BOB_TOKEN = "bob-token-0123456789abcdef"


def meshes(data, isocorr, scratch):
    """(alice's source, target), (bob's source, target): files."""
    scape = [os.path.join(data, "scape", f"mesh00{i}.off") for i in (0, 1)]
    faust = [os.path.join(data, "faust", f"tr_reg_00{i}.off") for i in (0, 1)]
    if all(os.path.exists(p) for p in scape + faust):
        return scape, faust
    print(f"fair_share: {data} has no SCAPE/FAUST meshes; using generated creatures", file=sys.stderr)
    out = []
    for level, name in ((5, "big"), (4, "small")):
        pair = []
        for pose in (0.0, 0.6):
            path = os.path.join(scratch, f"{name}_{pose}.off")
            subprocess.run([isocorr, "generate", "creature", path, "--level", str(level), "--pose", str(pose)],
                           check=True, stdout=subprocess.DEVNULL)
            pair.append(path)
        out.append(pair)
    return out[0], out[1]


def start_daemon(args, scratch):
    tokens = os.path.join(scratch, "tokens")
    with open(tokens, "w") as f:
        f.write(f"alice {ALICE_TOKEN}\nbob {BOB_TOKEN}\n")
    port_file = os.path.join(scratch, "port")
    cmd = [args.isocorrd, "--listen", "127.0.0.1:0", "--port-file", port_file, "--data-dir",
           os.path.join(scratch, "data"), "--workers", str(args.workers), "--tokens", tokens]
    if args.database:
        cmd += ["--database", args.database]
    log = open(os.path.join(scratch, "isocorrd.log"), "w")
    daemon = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    for _ in range(600):
        if os.path.exists(port_file):
            with open(port_file) as f:
                return daemon, f"127.0.0.1:{f.read().strip()}"
        if daemon.poll() is not None:
            break
        time.sleep(0.05)
    daemon.kill()
    sys.exit(f"fair_share: the daemon did not start (see {scratch}/isocorrd.log)")


def run_and_time(client, source, target, options):
    """Seconds from submission to the final event, and the job's own run time."""
    t0 = time.monotonic()
    job = client.submit(source, target, **options)
    for event in client.watch(job):
        if event.get("event") == "finished":
            break
    wall = time.monotonic() - t0
    j = client.job(job)
    if j.state != pb.JOB_STATE_SUCCEEDED:
        sys.exit(f"fair_share: job {job} ended {j.state}: {j.error.message}")
    return wall, j


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--server", help="HOST:PORT of a daemon whose --tokens has both tokens")
    p.add_argument("--alice-token", default=ALICE_TOKEN)
    p.add_argument("--bob-token", default=BOB_TOKEN)
    p.add_argument("--isocorrd", help="start this daemon instead of --server")
    p.add_argument("--isocorr", default=os.path.join(ROOT, "build", "client", "isocorr"),
                   help="for generated meshes when ../shared/data is absent")
    p.add_argument("--database", help="with --isocorrd: its --database (PostgreSQL URI)")
    p.add_argument("--workers", type=int, default=2, help="with --isocorrd")
    p.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    p.add_argument("--jobs", type=int, default=40, help="alice's batch")
    p.add_argument("--delay", type=float, default=0.2, help="seconds between alice's batch and bob's job")
    p.add_argument("--samples", type=int, default=100)
    p.add_argument("--repeats", type=int, default=3, help="of bob alone")
    args = p.parse_args()
    if not args.server and not args.isocorrd:
        p.error("give --server HOST:PORT or --isocorrd BINARY")

    scratch = tempfile.mkdtemp(prefix="isocorr_fair_")
    daemon = None
    try:
        if args.isocorrd:
            daemon, args.server = start_daemon(args, scratch)
        (a_src, a_tgt), (b_src, b_tgt) = meshes(args.data, args.isocorr, scratch)
        alice = Client(args.server, token=args.alice_token)
        bob = Client(args.server, token=args.bob_token)
        a_ids = [alice.upload(a_src), alice.upload(a_tgt)]
        b_ids = [bob.upload(b_src), bob.upload(b_tgt)]
        options = {"samples": args.samples, "seed": 1}
        # Warm: each pair prepared once (cached geodesics) on every worker's behalf.
        run_and_time(alice, *a_ids, options)
        run_and_time(bob, *b_ids, options)
        alone = sorted(run_and_time(bob, *b_ids, options)[0] for _ in range(args.repeats))
        bob_alone = statistics.median(alone)

        batch = [alice.submit(*a_ids, **options) for _ in range(args.jobs)]
        queued_at = time.monotonic()
        time.sleep(max(0.0, args.delay - (time.monotonic() - queued_at)))
        bob_wall, bob_job = run_and_time(bob, *b_ids, options)

        done = []
        for job in batch:
            for event in alice.watch(job):
                if event.get("event") == "finished":
                    break
            done.append(alice.job(job))
        batch_wall = time.monotonic() - queued_at
        runs = [j.finished_unix - j.started_unix for j in done if j.state == pb.JOB_STATE_SUCCEEDED]
        alice_job = statistics.mean(runs) if runs else float("nan")
        ahead = sum(1 for j in done if 0 < j.started_unix < bob_job.started_unix)
        info = alice.server_info()
        print(f"daemon {args.server} ({info.server_id}, {info.workers} workers); alice {os.path.basename(a_src)} -> "
              f"{os.path.basename(a_tgt)}, bob {os.path.basename(b_src)} -> {os.path.basename(b_tgt)}, N = {args.samples}")
        print(f"bob alone:             {bob_alone:.2f} s (median of {args.repeats}: "
              f"{', '.join(f'{t:.2f}' for t in alone)})")
        print(f"alice's job time:      {alice_job:.2f} s (mean run of {len(runs)}; the batch took {batch_wall:.1f} s)")
        print(f"bob behind the batch:  {bob_wall:.2f} s, submitted {args.delay:.1f} s after {args.jobs} of alice's jobs; "
              f"{ahead} of them started before bob's")
        waited = bob_wall - bob_alone
        print(f"bob's wait:            {waited:.2f} s = {waited / alice_job:.2f} x alice's job time")
    finally:
        if daemon:
            daemon.terminate()
            try:
                daemon.wait(timeout=60)
            except subprocess.TimeoutExpired:
                daemon.kill()
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
