#!/usr/bin/python3
"""Three daemons on one PostgreSQL database (issue 27): 9 jobs submitted to the first; the first
killed with SIGKILL while it holds a running job's lease (leases name the daemon's server id); the
jobs it held when it died are read from the database right after the kill (a dead daemon's leases
stay until they lapse); all 9 succeed, each job it held ran again, `get` through the second and
the third returns the same pairs as a local `isocorr match` with the same seed, a watcher on the
third (from before the kill) sees every job's final event, and no job has two final events (none
finished twice).

    shared_queue_test.py --isocorrd BUILD/server/isocorrd --isocorr BUILD/client/isocorr
    shared_queue_test.py --engine "podman --runtime runc" --image isocorr:test   # the daemons as
        # containers of the image and every client call in one more (`exec` into it), on the
        # host's network (scripts/container_test.sh)

The first daemon is the only one up while the jobs are submitted, so they queue behind its one
worker; the other two start once all nine are in, and the first is killed as soon as it is seen
running one, with work still queued behind it. That needs nine jobs to outlast the nine
submissions and two daemons' start-up: 300 samples (~2 s a job here, ~4 s in a container on the
busy 2-core machine) against ~0.25 s a submission (~1 s through a container exec).

The database server is $ISOCORR_TEST_DATABASE (scripts/test.sh starts one with
scripts/postgres.sh); without it the test says so and passes as skipped (ctest SKIP_RETURN_CODE 77).
"""

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

JOBS = 9


def psql(uri, sql):
    return subprocess.run(["psql", uri, "-At", "-c", sql], check=True, capture_output=True, text=True).stdout


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--isocorrd")
    p.add_argument("--isocorr")
    p.add_argument("--engine", help="run the daemons and the client as containers with this engine command")
    p.add_argument("--image", help="with --engine: the isocorr image")
    p.add_argument("--samples", type=int, default=300, help="samples per job")
    args = p.parse_args()
    if not args.engine and not (args.isocorrd and args.isocorr):
        p.error("give --isocorrd and --isocorr, or --engine and --image")
    base = os.environ.get("ISOCORR_TEST_DATABASE", "")
    if not base or not shutil.which("psql"):
        print("skipped: PostgreSQL tests need $ISOCORR_TEST_DATABASE (scripts/test.sh sets it) and psql")
        return 77
    name = f"isocorr_kill{os.getpid()}"  # digits only after the prefix: CREATE DATABASE takes no parameters
    psql(base, f"DROP DATABASE IF EXISTS {name}")
    psql(base, f"CREATE DATABASE {name}")
    uri = base[: base.rfind("/") + 1] + name
    scratch = tempfile.mkdtemp(prefix="isocorr_shared_")
    daemons = []
    engine = args.engine.split() if args.engine else []
    # The daemons' server ids (DNS labels) and, through an engine, their containers' names; the
    # client's container is the fourth.
    names = [f"isocorr-kill{os.getpid()}-{i}" for i in range(3)]
    client = f"isocorr-kill{os.getpid()}-client"
    samples = args.samples
    try:
        if engine:
            os.chmod(scratch, 0o777)  # the image's user (uid 10001) writes its port file and results here
            # Every client call runs in one long-lived container of the image that sees the scratch
            # directory at the same path: an exec, not a new container, per call.
            subprocess.run(engine + ["run", "-d", "--rm", "--name", client, "--network", "host", "-v",
                                     f"{scratch}:{scratch}", "--entrypoint", "sleep", args.image, "infinity"],
                           check=True, capture_output=True)
            isocorr = engine + ["exec", client, "isocorr"]
        else:
            isocorr = [args.isocorr]
        env = dict(os.environ, ISOCORR_DATABASE=uri)

        def start_daemon(i):
            port_file = os.path.join(scratch, f"port{i}")
            log = open(os.path.join(scratch, f"daemon{i}.log"), "w")
            flags = ["--listen", "127.0.0.1:0", "--port-file", port_file, "--workers", "1", "--lease-seconds", "4",
                     "--server-id", names[i]]
            if engine:  # the URI from the environment (-e NAME passes the variable, not its value on a command line)
                command = engine + ["run", "--rm", "--name", names[i], "--network", "host", "-e", "ISOCORR_DATABASE",
                                    "-v", f"{scratch}:{scratch}", args.image, *flags, "--data-dir", "/var/lib/isocorr"]
            else:
                command = [args.isocorrd, *flags, "--data-dir", os.path.join(scratch, f"data{i}")]
            daemons.append((subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env), port_file,
                            log.name))

        def address_of(i):  # once daemon i is up
            proc, port_file, log = daemons[i]
            for _ in range(1200 if engine else 400):
                if os.path.exists(port_file) and open(port_file).read().strip():
                    return "127.0.0.1:" + open(port_file).read().strip()
                if proc.poll() is not None:
                    sys.exit(f"daemon {i} did not start:\n{open(log).read()}")
                time.sleep(0.05)
            sys.exit(f"daemon {i} wrote no port file:\n{open(log).read()}")

        start_daemon(0)
        addresses = [address_of(0)]
        password = uri.split("://", 1)[1].split("@", 1)[0].split(":", 1)[1]
        meshes = []
        for pose in (0.0, 0.5):
            path = os.path.join(scratch, f"creature{pose}.off")
            subprocess.run(isocorr + ["generate", "creature", path, "--level", "4", "--pose", str(pose)],
                           check=True, capture_output=True)
            meshes.append(path)
        options = ["--samples", str(samples)]
        cli = lambda address, *rest: subprocess.run(  # noqa: E731
            isocorr + ["--server", address, *rest], capture_output=True, text=True, timeout=300)
        ids = []
        for seed in range(1, JOBS + 1):
            r = cli(addresses[0], "submit", *meshes, *options, "--seed", str(seed))
            assert r.returncode == 0, r.stderr
            ids.append(r.stdout.strip())
        # The two others, now that all nine are queued behind the first's one worker.
        start_daemon(1)
        start_daemon(2)
        addresses += [address_of(1), address_of(2)]

        def held_by_first():  # the jobs daemon 0 holds a running lease on (a lease reads SERVER_ID/RANDOM)
            rows = psql(uri, "SELECT lease_owner, id FROM jobs WHERE state = 2").split()
            return [job for owner, job in (row.split("|", 1) for row in rows)
                    if owner.startswith(names[0] + "/") and job in ids]

        def states():
            return psql(uri, "SELECT id, state, attempts FROM jobs ORDER BY ord").split()

        # Watchers on the third daemon, from before the kill to every job's end.
        watchers = [subprocess.Popen(isocorr + ["--server", addresses[2], "watch", job], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True) for job in ids]
        # Kill the first as soon as it is seen running a job.
        deadline = time.monotonic() + 120
        while not held_by_first():
            assert time.monotonic() < deadline, f"daemon 0 was never seen running a job: {states()}"
            time.sleep(0.01)
        if engine:  # SIGKILL to the container's isocorrd (its PID 1), not to the engine's client
            subprocess.run(engine + ["kill", "--signal", "KILL", names[0]], check=True, capture_output=True)
        else:
            daemons[0][0].send_signal(signal.SIGKILL)
        # What it held when it died: a dead daemon's leases stay in the table until they lapse
        # (--lease-seconds 4, renewed every third of it: at least 2.7 s after the kill) and another
        # daemon takes the job.
        killed_while, at_death = held_by_first(), states()
        daemons[0][0].wait()
        assert killed_while, f"daemon 0 held no running job when it died (it had finished them all?): {at_death}"
        survivors = addresses[1:]
        for job, w in zip(ids, watchers):
            out, err = w.communicate(timeout=300)
            assert w.returncode == 0, f"watch of {job} on the third daemon: exit {w.returncode}: {err}"
        for seed, job in enumerate(ids, start=1):
            local = os.path.join(scratch, f"local{seed}.pairs")
            r = subprocess.run(isocorr + ["match", *meshes, *options, "--seed", str(seed), "--pairs", local,
                                "--quiet"], capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
            expected = [l for l in open(local) if not l.startswith("#")]
            for address in survivors:
                remote = os.path.join(scratch, f"remote{seed}.pairs")
                r = cli(address, "get", job, "--pairs", remote)
                assert r.returncode == 0, f"get {job} through {address}: {r.stdout} {r.stderr}"
                got = [l for l in open(remote) if not l.startswith("#")]
                assert got == expected, f"job {job} (seed {seed}) through {address} differs from the local match"
        attempts = psql(uri, "SELECT id, attempts, state FROM jobs ORDER BY ord").split()
        assert len(attempts) == JOBS, attempts
        assert all(a.endswith("|3") for a in attempts), attempts
        rerun = [a.split("|")[0] for a in attempts if a.split("|")[1] != "1"]
        assert set(killed_while) <= set(rerun), f"a job held by the killed daemon was not run again: {attempts}"
        # None finished twice: every job's end is logged once over all three daemons.
        logs = "".join(open(log).read() for _, _, log in daemons)
        for job in ids:
            assert logs.count(f"job {job} JOB_STATE_") == 1, f"job {job} ended {logs.count(f'job {job} JOB_STATE_')} times"
        for proc, _, log in daemons:
            assert password not in open(log).read(), "the database password appears in a daemon's log"
        print(f"ok: {JOBS} jobs succeeded after daemon 0 was killed running {killed_while}; "
              f"run again: {rerun}; gets through both others equal the local match ({samples} samples)")
        return 0
    finally:
        if engine:
            for n in names + [client]:
                subprocess.run(engine + ["rm", "--force", n], capture_output=True)
        for proc, _, _ in daemons:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
        shutil.rmtree(scratch, ignore_errors=True)
        try:
            psql(base, f"DROP DATABASE IF EXISTS {name}")
        except subprocess.CalledProcessError:
            pass


if __name__ == "__main__":
    sys.exit(main())
