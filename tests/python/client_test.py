"""python/isocorr_client.py against a real isocorrd: the protocol checked from outside the C++
client on every run. Run by ctest:

    python3 tests/python/client_test.py --isocorrd build/server/isocorrd --isocorr build/client/isocorr \\
        --stubs build/python
"""

import argparse
import hashlib
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

ARGS = None


def read_text(path):
    with open(path) as f:
        return f.read()


class ClientAgainstDaemon(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.environ["ISOCORR_PYTHON_STUBS"] = ARGS.stubs
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
        global isocorr_client
        import isocorr_client  # noqa: F401
        cls.dir = tempfile.mkdtemp(prefix="isocorr-python-")
        cls.a = os.path.join(cls.dir, "a.off")
        cls.b = os.path.join(cls.dir, "b.off")
        subprocess.run([ARGS.isocorr, "generate", "creature", cls.a, "--level", "3"], check=True, capture_output=True)
        subprocess.run([ARGS.isocorr, "generate", "creature", cls.b, "--level", "3", "--pose", "0.6"], check=True,
                       capture_output=True)
        port_file = os.path.join(cls.dir, "port")
        cls.log = open(os.path.join(cls.dir, "daemon.log"), "w")
        cls.daemon = subprocess.Popen([ARGS.isocorrd, "--listen", "127.0.0.1:0", "--port-file", port_file,
                                       "--data-dir", os.path.join(cls.dir, "data"), "--workers", "1"],
                                      stdout=subprocess.DEVNULL, stderr=cls.log)
        for _ in range(400):
            if os.path.exists(port_file) and read_text(port_file).strip():
                break
            time.sleep(0.025)
        cls.address = "127.0.0.1:" + read_text(port_file).strip()
        cls.client = isocorr_client.Client(cls.address)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.daemon.terminate()
        cls.daemon.wait(timeout=30)
        cls.log.close()
        shutil.rmtree(cls.dir, ignore_errors=True)

    def test_health_and_server_info(self):
        self.assertTrue(self.client.health())
        self.assertTrue(self.client.health("isocorr.v1.Correspondence"))
        info = self.client.server_info()
        self.assertTrue(info.server_id)

    def test_upload_names_the_mesh_by_its_hash(self):
        mesh_id = self.client.upload(self.a)
        with open(self.a, "rb") as f:
            self.assertEqual(mesh_id, "sha256:" + hashlib.sha256(f.read()).hexdigest())

    def test_submit_watch_and_result_agree_with_the_local_cli(self):
        source = self.client.upload(self.a)
        job_id = self.client.submit(source, self.b, samples=30, seed=4)
        events = list(self.client.watch(job_id))
        self.assertEqual(events[0]["event"], "snapshot")
        self.assertEqual(events[-1]["event"], "finished")
        self.assertEqual(events[-1]["state"], "succeeded")
        kinds = {e["event"] for e in events}
        self.assertTrue({"generation", "adaptive_sweep", "bijection_chosen", "phase_started"} <= kinds, kinds)
        sequences = [e["sequence"] for e in events[1:]]
        self.assertEqual(sequences, sorted(sequences))
        result = self.client.result(job_id)
        self.assertEqual(len(result), 30)
        self.assertEqual(result.seed, 4)
        self.assertEqual(result.pairs().shape, (30, 2))
        self.assertEqual(str(result.source_vertices.dtype), "uint32")
        local_json = os.path.join(self.dir, "local.json")
        subprocess.run([ARGS.isocorr, "match", self.a, self.b, "--samples", "30", "--seed", "4", "--json", local_json,
                        "--quiet"], check=True, capture_output=True)
        with open(local_json) as f:
            local = json.load(f)
        self.assertEqual([[m["source_vertex"], m["target_vertex"]] for m in local["matches"]], result.pairs().tolist())
        self.assertAlmostEqual(local["D_iso"], result.d_iso, places=12)
        self.assertEqual(local["confidence"]["reliable"], result.reliable)
        self.assertAlmostEqual(local["confidence"]["score"], result.confidence, places=12)
        self.assertEqual(local["confidence"]["reasons"], result.confidence_reasons)
        self.assertEqual(local["partial"]["part"], result.part)

    def test_match_streams_events_and_landmarks_are_few(self):
        seen = []
        result = self.client.match(self.a, self.b, samples=30, seed=2, on_event=seen.append)
        self.assertEqual(len(result), 30)
        self.assertEqual(seen[-1]["event"], "finished")
        marks = self.client.landmarks(self.a, self.b, samples=30)
        self.assertGreaterEqual(len(marks), 3)
        self.assertLess(len(marks), 30)

    def test_errors_carry_the_status_and_the_servers_message(self):
        with self.assertRaises(isocorr_client.IsocorrError) as bad:
            self.client.submit(self.a, self.b, samples=2)
        self.assertEqual(bad.exception.code, "INVALID_ARGUMENT")
        self.assertIn("samples", bad.exception.message)
        with self.assertRaises(isocorr_client.IsocorrError) as unknown:
            self.client.result("no-such-job")
        self.assertEqual(unknown.exception.code, "NOT_FOUND")
        job_id = self.client.submit(self.a, self.b, samples=30, max_generations=1000, priority=-1)
        self.client.cancel(job_id)
        for _ in range(200):
            if self.client.job(job_id).state in (3, 4, 5):
                break
            time.sleep(0.02)
        with self.assertRaises(isocorr_client.IsocorrError) as cancelled:
            self.client.result(job_id)
        self.assertEqual(cancelled.exception.code, "CANCELLED")


def read_off(path):
    """An OFF file's (vertices, faces) as NumPy arrays: the test's own reader, so that the arrays
    the client sends come from somewhere other than the client."""
    import numpy as np
    words = read_text(path).split()
    assert words[0] == "OFF"
    nv, nf = int(words[1]), int(words[2])
    at = 4
    vertices = np.array(words[at:at + 3 * nv], dtype=np.float64).reshape(nv, 3)
    at += 3 * nv
    rows = np.array(words[at:at + 4 * nf], dtype=np.int64).reshape(nf, 4)
    assert (rows[:, 0] == 3).all()
    return vertices, rows[:, 1:]


class TrimeshLike:
    """What trimesh.Trimesh carries: .vertices (float64 V x 3) and .faces (int64 F x 3)."""

    def __init__(self, vertices, faces):
        self.vertices, self.faces = vertices, faces


class Open3dVector:
    """What Open3D's Vector3dVector / Vector3iVector are to NumPy: not arrays, but convertible."""

    def __init__(self, rows):
        self.rows = [tuple(r) for r in rows.tolist()]

    def __array__(self, dtype=None, copy=None):
        import numpy as np
        return np.array(self.rows, dtype=dtype)


class Open3dLike:
    """What open3d.geometry.TriangleMesh carries: .vertices and .triangles."""

    def __init__(self, vertices, faces):
        self.vertices, self.triangles = Open3dVector(vertices), Open3dVector(faces.astype("int32"))


class MeshesAsArrays(unittest.TestCase):
    """Meshes given as (vertices, faces) arrays or objects with such attributes: the same map as
    the files they came from, inline or uploaded, and bad arrays refused before anything is sent."""

    @classmethod
    def setUpClass(cls):
        ClientAgainstDaemon.setUpClass.__func__(cls)
        import numpy as np
        cls.np = np
        cls.va, cls.fa = read_off(cls.a)
        cls.vb, cls.fb = read_off(cls.b)

    @classmethod
    def tearDownClass(cls):
        ClientAgainstDaemon.tearDownClass.__func__(cls)

    def test_arrays_give_the_files_map(self):
        from_files = self.client.match(self.a, self.b, samples=30, seed=3).pairs().tolist()
        for source, target in (((self.va, self.fa), (self.vb, self.fb)),
                               (TrimeshLike(self.va, self.fa), Open3dLike(self.vb, self.fb)),
                               (Open3dLike(self.va, self.fa), [self.vb.tolist(), self.fb.tolist()])):
            got = self.client.match(source, target, samples=30, seed=3)
            self.assertEqual(got.pairs().tolist(), from_files, (type(source).__name__, type(target).__name__))

    def test_uploaded_arrays_are_named_by_the_hash_of_what_was_sent(self):
        sent = isocorr_client.mesh_to_ply_bytes(self.va, self.fa)
        mesh_id = self.client.upload((self.va, self.fa))
        self.assertEqual(mesh_id, "sha256:" + hashlib.sha256(sent).hexdigest())
        # The same mesh in another dtype and container is the same bytes, so the same id.
        self.assertEqual(self.client.upload(TrimeshLike(self.va.astype("float32"), self.fa.astype("uint32"))), mesh_id)
        job_id = self.client.submit(mesh_id, Open3dLike(self.vb, self.fb), samples=30, seed=3)
        list(self.client.watch(job_id))
        from_files = self.client.match(self.a, self.b, samples=30, seed=3).pairs().tolist()
        self.assertEqual(self.client.result(job_id).pairs().tolist(), from_files)

    def test_bad_arrays_are_refused_before_anything_is_sent(self):
        np = self.np
        # Nothing listens at this address: an error that names the arrays came before any call.
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            dead = isocorr_client.Client(f"127.0.0.1:{s.getsockname()[1]}")
        nan = self.va.copy()
        nan[7, 1] = np.nan
        out = self.fa.copy()
        out[5, 2] = len(self.va)
        negative = self.fa.copy()
        negative[2, 0] = -1
        cases = [
            ((self.va[:, :2], self.fa), "source: vertices must be a V x 3 array, got shape"),
            ((self.va.astype(complex), self.fa), "source: vertices must be real numbers, got dtype complex128"),
            ((self.va, self.fa.astype(float)), "source: faces must be integer vertex ids, got dtype float64"),
            ((self.va, self.fa.reshape(-1)), "source: faces must be an F x 3 array of triangles"),
            ((nan, self.fa), "source: vertex 7 has a non-finite coordinate"),
            ((self.va * 1e300, self.fa), "beyond float32's range"),
            ((self.va, out), f"source: face 5 refers to vertex {len(self.va)}, but the mesh has {len(self.va)} vertices"),
            ((self.va, negative), "source: face 2 refers to vertex -1"),
            ((self.va, self.fa[:0]), "source: no faces"),
            (object(), "source: expected a mesh file, a mesh id, (vertices, faces) arrays"),
        ]
        for given, message in cases:
            for call in (lambda: dead.submit(given, self.b), lambda: dead.match(given, self.b)):
                with self.assertRaises(isocorr_client.IsocorrError) as e:
                    call()
                self.assertEqual(e.exception.code, "INVALID_ARGUMENT")
                self.assertIn(message, e.exception.message)
        with self.assertRaises(isocorr_client.IsocorrError) as e:
            dead.upload((nan, self.fa), name="scan7")
        self.assertIn("scan7: vertex 7 has a non-finite coordinate", e.exception.message)
        dead.close()


class SharedQueueOneAddress(unittest.TestCase):
    """With the shared queue, one address is enough: a job submitted (as arrays) through one daemon
    is watched, fetched and its mesh reused through another. Needs $ISOCORR_TEST_DATABASE."""

    def test_any_daemon_answers_for_any_job(self):
        base = os.environ.get("ISOCORR_TEST_DATABASE", "")
        if not base or not shutil.which("psql"):
            self.skipTest("needs $ISOCORR_TEST_DATABASE (scripts/test.sh sets it) and psql")
        name = f"isocorr_pyclient{os.getpid()}"
        psql = lambda sql: subprocess.run(["psql", base, "-At", "-c", sql], check=True, capture_output=True)  # noqa
        psql(f"DROP DATABASE IF EXISTS {name}")
        psql(f"CREATE DATABASE {name}")
        scratch = tempfile.mkdtemp(prefix="isocorr-python-shared-")
        daemons, clients, logs = [], [], []
        try:
            env = dict(os.environ, ISOCORR_DATABASE=base[: base.rfind("/") + 1] + name)
            for i in range(2):
                port_file = os.path.join(scratch, f"port{i}")
                log = open(os.path.join(scratch, f"daemon{i}.log"), "w")
                logs.append(log)
                daemons.append(subprocess.Popen([ARGS.isocorrd, "--listen", "127.0.0.1:0", "--port-file", port_file,
                                                 "--data-dir", os.path.join(scratch, f"data{i}"), "--workers", "1"],
                                                stdout=subprocess.DEVNULL, stderr=log, env=env))
                for _ in range(400):
                    if os.path.exists(port_file) and read_text(port_file).strip():
                        break
                    time.sleep(0.025)
                clients.append(isocorr_client.Client("127.0.0.1:" + read_text(port_file).strip()))
            a = os.path.join(scratch, "a.off")
            b = os.path.join(scratch, "b.off")
            subprocess.run([ARGS.isocorr, "generate", "creature", a, "--level", "3"], check=True, capture_output=True)
            subprocess.run([ARGS.isocorr, "generate", "creature", b, "--level", "3", "--pose", "0.6"], check=True,
                           capture_output=True)
            mesh_id = clients[0].upload(read_off(a))
            job_id = clients[0].submit(mesh_id, read_off(b), samples=30, seed=5)
            events = list(clients[1].watch(job_id))
            self.assertEqual(events[-1]["event"], "finished")
            self.assertEqual(events[-1]["state"], "succeeded")
            on_second = clients[1].result(job_id).pairs().tolist()
            self.assertEqual(clients[0].result(job_id).pairs().tolist(), on_second)
            # The mesh uploaded through the first daemon is known to the second.
            again = clients[1].match(mesh_id, b, samples=30, seed=5).pairs().tolist()
            self.assertEqual(again, on_second)
        finally:
            for c in clients:
                c.close()
            for d in daemons:
                d.terminate()
                d.wait(timeout=60)
            for log in logs:
                log.close()
            shutil.rmtree(scratch, ignore_errors=True)
            psql(f"DROP DATABASE IF EXISTS {name}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--isocorrd", required=True)
    ap.add_argument("--isocorr", required=True)
    ap.add_argument("--stubs", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0], *rest])
