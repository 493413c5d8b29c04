#!/usr/bin/python3
"""Three daemons on one PostgreSQL database (issue 27): 9 jobs submitted to the first; the first
or the second, whichever is first seen holding a running job's lease in the database (each daemon
logs the name its leases carry), is killed with SIGKILL at once;
all 9 succeed, `get` through the two others returns the same pairs as a local `isocorr match`
with the same seed, a watcher on the third sees every job's final event, and no job has two
final events (none finished twice).

    shared_queue_test.py --isocorrd BUILD/server/isocorrd --isocorr BUILD/client/isocorr
    shared_queue_test.py --engine "podman --runtime runc" --image isocorr:test   # the daemons and every
        # client call as containers of the image, on the host's network (scripts/container_test.sh)

The database server is $ISOCORR_TEST_DATABASE (scripts/test.sh starts one with
scripts/postgres.sh); without it the test says so and passes as skipped (ctest SKIP_RETURN_CODE 77).
"""

import argparse
import os
import re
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
    names = [f"isocorr-kill{os.getpid()}-{i}" for i in range(3)]
    if engine:
        os.chmod(scratch, 0o777)  # the image's user (uid 10001) writes its port file and results here
        # The client's calls, in a container of the image that sees the scratch directory at the same path.
        isocorr = engine + ["run", "--rm", "--network", "host", "-v", f"{scratch}:{scratch}", "--entrypoint",
                            "isocorr", args.image]
    else:
        isocorr = [args.isocorr]
    try:
        env = dict(os.environ, ISOCORR_DATABASE=uri)
        for i in range(3):
            port_file = os.path.join(scratch, f"port{i}")
            log = open(os.path.join(scratch, f"daemon{i}.log"), "w")
            flags = ["--listen", "127.0.0.1:0", "--port-file", port_file, "--workers", "1", "--lease-seconds", "2"]
            if engine:  # the URI from the environment (-e NAME passes the variable, not its value on a command line)
                command = engine + ["run", "--rm", "--name", names[i], "--network", "host", "-e", "ISOCORR_DATABASE",
                                    "-v", f"{scratch}:{scratch}", args.image, *flags, "--data-dir", "/var/lib/isocorr"]
            else:
                command = [args.isocorrd, *flags, "--data-dir", os.path.join(scratch, f"data{i}")]
            daemons.append((subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env), port_file,
                            log.name))
        addresses = []
        for proc, port_file, log in daemons:
            for _ in range(1200 if engine else 400):
                if os.path.exists(port_file) and open(port_file).read().strip():
                    break
                if proc.poll() is not None:
                    sys.exit(f"a daemon did not start:\n{open(log).read()}")
                time.sleep(0.05)
            addresses.append("127.0.0.1:" + open(port_file).read().strip())
        password = uri.split("://", 1)[1].split("@", 1)[0].split(":", 1)[1]
        meshes = []
        for pose in (0.0, 0.5):
            path = os.path.join(scratch, f"creature{pose}.off")
            subprocess.run(isocorr + ["generate", "creature", path, "--level", "4", "--pose", str(pose)],
                           check=True, capture_output=True)
            meshes.append(path)
        options = ["--samples", "100"]
        cli = lambda address, *rest: subprocess.run(  # noqa: E731
            isocorr + ["--server", address, *rest], capture_output=True, text=True, timeout=300)
        ids = []
        for seed in range(1, JOBS + 1):
            r = cli(addresses[0], "submit", *meshes, *options, "--seed", str(seed))
            assert r.returncode == 0, r.stderr
            ids.append(r.stdout.strip())
        watchers = [subprocess.Popen(isocorr + ["--server", addresses[2], "watch", job], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True) for job in ids]
        # Kill a daemon while it runs a job: the first of the two without watchers (0, then 1)
        # that holds a running job's lease in the database (each daemon logs the name its leases
        # carry; a log read through a container engine comes too late to tell what runs now).
        def lease_name(k):
            for _ in range(400):
                m = re.search(r"leases of this daemon name it (\S+)", open(daemons[k][2]).read())
                if m:
                    return m.group(1)
                time.sleep(0.05)
            sys.exit(f"daemon {k} did not log its lease name:\n{open(daemons[k][2]).read()}")

        names_of = {k: lease_name(k) for k in (0, 1)}

        def running():  # {daemon: [job ids it holds a running lease on]}, daemons 0 and 1, one query
            held = {}
            for row in psql(uri, "SELECT lease_owner, id FROM jobs WHERE state = 2").split():
                owner, job = row.split("|", 1)
                for k, name in names_of.items():
                    if owner == name and job in ids:
                        held.setdefault(k, []).append(job)
            return held

        victim, killed_while = None, []
        for _ in range(600):
            held = running()
            if held:
                victim = min(held)
                killed_while = held[victim]
                break
            time.sleep(0.01)
        assert victim is not None, "neither daemon 0 nor 1 ever held a running job"
        if engine:  # SIGKILL to the container's isocorrd (its PID 1), not to the engine's client
            subprocess.run(engine + ["kill", "--signal", "KILL", names[victim]], check=True, capture_output=True)
        else:
            daemons[victim][0].send_signal(signal.SIGKILL)
        daemons[victim][0].wait()
        survivors = [a for k, a in enumerate(addresses) if k != victim]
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
        rerun = [a for a in attempts if a.split("|")[1] != "1"]
        assert killed_while and rerun, f"no job was interrupted and run again: {attempts}"
        # None finished twice: every job's end is logged once over all three daemons.
        logs = "".join(open(log).read() for _, _, log in daemons)
        for job in ids:
            assert logs.count(f"job {job} JOB_STATE_") == 1, f"job {job} ended {logs.count(f'job {job} JOB_STATE_')} times"
        for proc, _, log in daemons[1:]:
            assert password not in open(log).read(), "the database password appears in a daemon's log"
        print(f"ok: {JOBS} jobs succeeded after daemon {victim} was killed running {killed_while}; "
              f"run again: {[a.split('|')[0] for a in rerun]}; gets through both others equal the local match")
        return 0
    finally:
        if engine:
            for n in names:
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
