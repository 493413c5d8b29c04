"""A Python client of the isocorr daemon (isocorrd), for scan-registration pipelines.

    from isocorr_client import Client
    client = Client("127.0.0.1:50051")
    result = client.match("scan.ply", "template.off", samples=100, seed=1)
    pairs = result.pairs()            # N x 2 numpy array: source vertex, target vertex
    client.match((vertices, faces), trimesh_mesh)  # meshes as arrays, or objects carrying them
    for event in client.watch(job_id):  # progress as dicts, like `isocorr watch --events`
        ...

The gRPC stubs are generated from proto/isocorr/v1/correspondence.proto at build time (the
`isocorr_python_stubs` target writes BUILD/python/isocorr/v1/); this module finds them through
$ISOCORR_PYTHON_STUBS or, by default, the build/python directory next to it. Debian's
python3-grpcio, python3-protobuf and python3-numpy are all it needs.

Errors are IsocorrError, carrying the gRPC status code name and the server's message.
"""

import hashlib
import os
import sys

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
_STUBS = os.environ.get("ISOCORR_PYTHON_STUBS", os.path.join(_HERE, "..", "build", "python"))
if _STUBS not in sys.path:
    sys.path.insert(0, _STUBS)

import grpc  # noqa: E402
from google.protobuf import json_format  # noqa: E402

try:
    from isocorr.v1 import correspondence_pb2 as pb  # noqa: E402
    from isocorr.v1 import correspondence_pb2_grpc as pb_grpc  # noqa: E402
except ImportError as e:  # pragma: no cover - a setup problem, said plainly
    raise ImportError(
        f"isocorr_client: the generated stubs were not found in {_STUBS} (build the isocorr_python_stubs "
        "target, or set ISOCORR_PYTHON_STUBS to the directory holding isocorr/v1/correspondence_pb2.py)"
    ) from e

_CHUNK = 1 << 20
_FORMATS = {".off": pb.MESH_FORMAT_OFF, ".obj": pb.MESH_FORMAT_OBJ, ".ply": pb.MESH_FORMAT_PLY, ".stl": pb.MESH_FORMAT_STL}
# Keyword arguments of submit/match that are not JobOptions' own field names.
_OPTION_ALIASES = {"adaptive": "adaptive_sampling", "landmarks": "landmarks_only"}


def _enum_names(enum):
    """An enum's values by the CLI's names (GEODESICS_HYBRID: "hybrid"), from the generated
    descriptors; UNSPECIFIED (0) left out."""
    prefix = enum.values_by_number[0].name[: -len("UNSPECIFIED")]
    return {v.name[len(prefix):].lower(): v.number for v in enum.values if v.number != 0}


# The event names of `isocorr watch --events`.
_EVENT_NAMES = {"adaptive_iteration": "adaptive_sweep"}
_STATES = {pb.JOB_STATE_QUEUED: "queued", pb.JOB_STATE_RUNNING: "running", pb.JOB_STATE_SUCCEEDED: "succeeded",
           pb.JOB_STATE_FAILED: "failed", pb.JOB_STATE_CANCELLED: "cancelled"}


_CODE_NAMES = {code.value[0]: code.name for code in grpc.StatusCode}


class IsocorrError(Exception):
    """A call or a job that failed: `code` is the gRPC status name (e.g. "INVALID_ARGUMENT")."""

    def __init__(self, code, message):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message


def _error(e):
    return IsocorrError(e.code().name, e.details())


class Result:
    """A finished job's result with NumPy arrays; `raw` is the JobResult message itself."""

    def __init__(self, job_id, raw):
        self.job_id = job_id
        self.raw = raw
        self.seed = raw.seed
        self.samples = raw.samples
        self.d_iso = raw.d_iso
        self.warnings = list(raw.warnings)
        self.source_vertices = np.array([m.source_vertex for m in raw.matches], dtype=np.uint32)
        self.target_vertices = np.array([m.target_vertex for m in raw.matches], dtype=np.uint32)
        self.match_d_iso = np.array([m.d_iso for m in raw.matches], dtype=np.float64)
        self.outlier = np.array([m.outlier for m in raw.matches], dtype=bool)
        # Whether the map can be relied on, from what the matcher knows (no ground truth).
        self.reliable = raw.confidence.reliable
        self.confidence = raw.confidence.score
        # Calibrated chance that >= 90% of the matches lie within 0.1 of the truth.
        self.probability = raw.confidence.probability
        self.confidence_reasons = list(raw.confidence.reasons)
        # Which shape was found to be a part of the other: "none", "source" or "target".
        self.part = raw.partial.part or "none"

    def pairs(self, drop_outliers=False):
        """N x 2 array of (source vertex, target vertex), 0-based ids of the meshes as given."""
        keep = ~self.outlier if drop_outliers else np.ones(len(self.source_vertices), dtype=bool)
        return np.stack([self.source_vertices[keep], self.target_vertices[keep]], axis=1)

    def __len__(self):
        return len(self.source_vertices)


def event_dict(event):
    """A JobEvent as a dict like a line of `isocorr watch --events`: "event" names its kind."""
    kind = event.WhichOneof("event")
    body = getattr(event, kind)
    d = json_format.MessageToDict(body, preserving_proto_field_name=True, including_default_value_fields=True)
    if kind in ("snapshot", "finished"):
        d = {"state": _STATES.get(body.state, "unspecified"), "job": body}
    if "phase" in d:  # "PHASE_GENETIC_ALGORITHM" -> "genetic_algorithm", as the CLI's lines
        d["phase"] = d["phase"].replace("PHASE_", "").lower()
    if kind == "adaptive_iteration":
        d["phase"] = "adaptive_sampling"
        d["sweep"] = d.pop("iteration")
    d.update({"event": _EVENT_NAMES.get(kind, kind), "job_id": event.job_id, "sequence": event.sequence,
              "time_unix": event.time_unix})
    return d


def _mesh_bytes(path):
    ext = os.path.splitext(path)[1].lower()
    if ext not in _FORMATS:
        raise IsocorrError("INVALID_ARGUMENT", f"{path}: not a mesh file (.off, .obj, .ply or .stl)")
    with open(path, "rb") as f:
        return _FORMATS[ext], f.read()


def mesh_to_ply_bytes(vertices, faces, name="mesh"):
    """A triangle mesh given as arrays, as the bytes of a binary little-endian PLY (what submit and
    upload send for arrays). `vertices`: V x 3 real numbers (any float or integer dtype; sent as
    float32, the precision the daemon's readers keep for every format); `faces`: F x 3 integer
    vertex ids, 0-based. Same arrays, same bytes, so the same mesh id. Checked here, before anything
    is sent, with the daemon's rules: IsocorrError("INVALID_ARGUMENT", ...) naming `name` and the
    problem (a shape or dtype, the first non-finite vertex, the first face out of range or repeating
    a vertex). O(V + F)."""
    def bad(what):
        return IsocorrError("INVALID_ARGUMENT", f"{name}: {what}")

    try:
        v = np.asarray(vertices)
        f = np.asarray(faces)
    except (ValueError, TypeError) as e:  # ragged nested lists
        raise bad(f"vertices and faces must be arrays ({e})") from None
    if v.dtype.kind not in "fiu":
        raise bad(f"vertices must be real numbers, got dtype {v.dtype}")
    if v.ndim != 2 or v.shape[1] != 3:
        raise bad(f"vertices must be a V x 3 array, got shape {v.shape}")
    if f.dtype.kind not in "iu":
        raise bad(f"faces must be integer vertex ids, got dtype {f.dtype}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise bad(f"faces must be an F x 3 array of triangles, got shape {f.shape}")
    if len(v) == 0:
        raise bad("no vertices")
    if len(f) == 0:
        raise bad("no faces (a point cloud cannot be matched)")
    with np.errstate(over="ignore", invalid="ignore"):
        v32 = v.astype("<f4")
    finite = np.isfinite(v32).all(axis=1)
    if not finite.all():
        at = int(np.argmin(finite))
        why = "is beyond float32's range" if np.isfinite(v[at]).all() else "has a non-finite coordinate"
        raise bad(f"vertex {at} {why} ({', '.join(repr(float(x)) for x in v[at])})")
    out = (f < 0) | (f >= len(v))
    if out.any():
        at = int(np.argmax(out.any(axis=1)))
        raise bad(f"face {at} refers to vertex {int(f[at][out[at]][0])}, but the mesh has {len(v)} vertices")
    repeats = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    if repeats.any():
        at = int(np.argmax(repeats))
        raise bad(f"face {at} repeats a vertex ({', '.join(str(int(x)) for x in f[at])})")
    if len(v) > 0x7FFFFFFF or len(f) > 0x7FFFFFFF:
        raise bad("more than 2^31 - 1 vertices or faces")
    header = (f"ply\nformat binary_little_endian 1.0\ncomment isocorr_client arrays\nelement vertex {len(v)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n").encode()
    rows = np.empty(len(f), dtype=[("n", "u1"), ("ids", "<i4", (3,))])
    rows["n"] = 3
    rows["ids"] = f
    return header + v32.tobytes() + rows.tobytes()


def _mesh_arrays(given):
    """(vertices, faces) of a mesh given as a pair of arrays or as an object carrying them (trimesh:
    .vertices and .faces; Open3D: .vertices and .triangles); None for anything else."""
    if isinstance(given, (tuple, list)) and len(given) == 2:
        return given[0], given[1]
    vertices = getattr(given, "vertices", None)
    if vertices is None:
        return None
    faces = getattr(given, "faces", None)
    if faces is None:
        faces = getattr(given, "triangles", None)
    return None if faces is None else (vertices, faces)


def _mesh_input(given, name):
    """(format, bytes, file name) of a mesh file path or of arrays; IsocorrError for anything else."""
    if isinstance(given, (str, os.PathLike)):
        fmt, data = _mesh_bytes(os.fspath(given))
        return fmt, data, os.path.basename(os.fspath(given))
    arrays = _mesh_arrays(given)
    if arrays is None:
        raise IsocorrError("INVALID_ARGUMENT", f"{name}: expected a mesh file, a mesh id, (vertices, faces) arrays "
                                               f"or an object with .vertices and .faces or .triangles, "
                                               f"got {type(given).__name__}")
    return pb.MESH_FORMAT_PLY, mesh_to_ply_bytes(*arrays, name=name), name + ".ply"


class Client:
    """A connection to one isocorrd (HOST:PORT or any gRPC target). With the shared queue (daemons
    given one PostgreSQL database), one address is all it needs, any daemon's or a Service's in front
    of them all: every daemon answers for every job (get, watch, cancel, uploads)."""

    def __init__(self, address, token=None, tls_ca=None, tls_cert=None, tls_key=None):
        if tls_ca:
            read = lambda p: open(p, "rb").read() if p else None  # noqa: E731
            creds = grpc.ssl_channel_credentials(read(tls_ca), read(tls_key), read(tls_cert))
            self._channel = grpc.secure_channel(address, creds)
        else:
            self._channel = grpc.insecure_channel(address)
        self._stub = pb_grpc.CorrespondenceStub(self._channel)
        self._metadata = [("authorization", f"Bearer {token}")] if token else []

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def health(self, service="", timeout=5.0):
        """True when grpc.health.v1 says SERVING (for `service`, "" the server as a whole)."""
        check = self._channel.unary_unary("/grpc.health.v1.Health/Check", request_serializer=lambda b: b,
                                          response_deserializer=lambda b: b)
        request = b"" if not service else b"\x0a" + bytes([len(service)]) + service.encode()
        try:
            reply = check(request, timeout=timeout)
        except grpc.RpcError as e:
            raise _error(e)
        return len(reply) >= 2 and reply[0] == 0x08 and reply[1] == 0x01

    def server_info(self):
        try:
            return self._stub.GetServerInfo(pb.GetServerInfoRequest(), metadata=self._metadata)
        except grpc.RpcError as e:
            raise _error(e)

    def upload(self, mesh, name="mesh"):
        """Uploads a mesh in chunks with its SHA-256; returns its mesh id ("sha256:..."). `mesh`: a
        file path, (vertices, faces) arrays or an object with .vertices and .faces/.triangles (sent as
        mesh_to_ply_bytes makes them; `name` is then the name the server and errors show)."""
        fmt, data, file_name = _mesh_input(mesh, name)

        def parts():
            header = pb.MeshHeader(format=fmt, size_bytes=len(data), name=file_name,
                                   sha256=hashlib.sha256(data).hexdigest())
            yield pb.UploadMeshRequest(header=header)
            for at in range(0, len(data), _CHUNK):
                yield pb.UploadMeshRequest(chunk=data[at:at + _CHUNK])

        try:
            return self._stub.UploadMesh(parts(), metadata=self._metadata).mesh_id
        except grpc.RpcError as e:
            raise _error(e)

    def _request(self, source, target, **options):
        """A SubmitJobRequest; `options` by JobOptions' field names (or adaptive, landmarks), enums by
        the CLI's names ("dijkstra", "diameter", "on"). What is not given stays unset, so that the
        server's defaults (MatchOptions{}'s) apply."""
        request = pb.SubmitJobRequest()
        for side, given, name in ((request.source, source, "source"), (request.target, target, "target")):
            if isinstance(given, str) and given.startswith("sha256:"):
                side.mesh_id = given
            else:
                fmt, data, _ = _mesh_input(given, name)
                side.inline_mesh.format = fmt
                side.inline_mesh.data = data
        o = request.options
        fields = o.DESCRIPTOR.fields_by_name
        for name, value in options.items():
            field = fields.get(_OPTION_ALIASES.get(name, name))
            if field is None:
                raise TypeError(f"submit() got an unexpected keyword argument '{name}'")
            if field.enum_type is not None:
                names = _enum_names(field.enum_type)
                if value not in names:
                    raise IsocorrError("INVALID_ARGUMENT", f"{name} must be one of {sorted(names)}")
                value = names[value]
            setattr(o, field.name, value)
        return request

    def submit(self, source, target, **options):
        """Queues a job; `source`/`target` are mesh files or arrays (sent with the job: (vertices, faces),
        or an object with .vertices and .faces (trimesh) or .triangles (Open3D)) or mesh ids. Options:
        JobOptions' fields (samples, seed, max_generations, priority, deadline_seconds,
        outlier_factor, geodesics, distance_scale, partial, restarts, dense, ...) and adaptive,
        landmarks; those not given take the server's defaults. Returns the job id."""
        try:
            return self._stub.SubmitJob(self._request(source, target, **options), metadata=self._metadata).job_id
        except grpc.RpcError as e:
            raise _error(e)

    def watch(self, job_id):
        """The job's events as dicts (event_dict), from a snapshot to the final "finished"."""
        try:
            for event in self._stub.WatchJob(pb.WatchJobRequest(job_id=job_id), metadata=self._metadata):
                yield event_dict(event)
        except grpc.RpcError as e:
            raise _error(e)

    def job(self, job_id):
        """The Job message (state, options, timestamps, result or error)."""
        try:
            return self._stub.GetJob(pb.GetJobRequest(job_id=job_id), metadata=self._metadata)
        except grpc.RpcError as e:
            raise _error(e)

    def result(self, job_id):
        """The finished job's Result; IsocorrError when it failed, was cancelled or has not ended."""
        return self._result_of(self.job(job_id))

    def cancel(self, job_id):
        try:
            return self._stub.CancelJob(pb.CancelJobRequest(job_id=job_id), metadata=self._metadata)
        except grpc.RpcError as e:
            raise _error(e)

    def match(self, source, target, on_event=None, **options):
        """Submits and follows a job in one call (SubmitAndWatch); `on_event(dict)` sees every event.
        Returns its Result."""
        final = None
        try:
            for event in self._stub.SubmitAndWatch(self._request(source, target, **options), metadata=self._metadata):
                if on_event:
                    on_event(event_dict(event))
                if event.WhichOneof("event") == "finished":
                    final = event.finished
        except grpc.RpcError as e:
            raise _error(e)
        if final is None:
            raise IsocorrError("UNAVAILABLE", "the stream ended before the job did")
        return self._result_of(final)

    def landmarks(self, source, target, **options):
        """A handful of flip-resolved extremity matches (limb tips, head, tail), fast."""
        return self.match(source, target, landmarks=True, **options)

    @staticmethod
    def _result_of(job):
        if job.state == pb.JOB_STATE_SUCCEEDED:
            return Result(job.job_id, job.result)
        if job.state in (pb.JOB_STATE_FAILED, pb.JOB_STATE_CANCELLED):
            raise IsocorrError(_CODE_NAMES.get(job.error.code, str(job.error.code)), f"job {job.job_id}: {job.error.message}")
        raise IsocorrError("FAILED_PRECONDITION", f"job {job.job_id} is {_STATES.get(job.state, 'unspecified')}")

