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


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--isocorrd", required=True)
    ap.add_argument("--isocorr", required=True)
    ap.add_argument("--stubs", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0], *rest])
