"""Helpers for the scripts that drive the real countershade-server over loopback HTTP
(tests/faults/crash_loop.py, tests/faults/disk_full.py, tests/server/load_mixed.py).

Standard library only (Debian's python3). The server is started as a process, spoken to with
http.client, and its result files are checked against the numbers its own report gives, by
parsing them (PLY byte layout, VRML point/colour/index counts), not by comparing with a stored
copy.
"""

import http.client
import json
import os
import random
import signal
import struct
import subprocess
import time
import urllib.parse

# ---------------------------------------------------------------------------------------------
# Meshes


def write_grid_ply(path, n, seed=0):
    """A bumpy n x n height-field grid as binary PLY: n*n vertices, 2 (n-1)^2 triangles.

    The bumps (a few pits per row) give the ambient occlusion something to find; `seed` shifts
    them so that uploads of the same size are not byte-identical."""
    phase = random.Random(seed).randrange(1000) if seed else 0
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
                 "property float x\nproperty float y\nproperty float z\n"
                 "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
                 % (n * n, 2 * (n - 1) ** 2)).encode())
        for j in range(n):
            f.write(b"".join(
                struct.pack("<fff", i * 0.1, j * 0.1, 0.05 * ((i * 7 + j * 13 + phase) % 5))
                for i in range(n)))
        for j in range(n - 1):
            row = []
            for i in range(n - 1):
                a = j * n + i
                row.append(struct.pack("<Biii", 3, a, a + 1, a + n + 1))
                row.append(struct.pack("<Biii", 3, a, a + n + 1, a + n))
            f.write(b"".join(row))
    return n * n, 2 * (n - 1) ** 2


# ---------------------------------------------------------------------------------------------
# The server process


class ServerProcess:
    """countershade-server on 127.0.0.1 with an ephemeral port; stdout/stderr go to log files
    in `log_dir` (appended, so a crash loop keeps every run's log)."""

    def __init__(self, binary, data_dir, log_dir, extra_args=()):
        self.binary = binary
        self.data_dir = data_dir
        self.log_dir = log_dir
        self.extra_args = list(extra_args)
        self.process = None
        self.url = None
        self.host = None
        self.port = None

    def start(self, timeout_s=30):
        os.makedirs(self.log_dir, exist_ok=True)
        stdout_path = os.path.join(self.log_dir, "server.stdout")
        stderr_path = os.path.join(self.log_dir, "server.log")
        offset = os.path.getsize(stdout_path) if os.path.exists(stdout_path) else 0
        args = [self.binary, "--listen", "127.0.0.1:0", "--data-dir", self.data_dir] + self.extra_args
        with open(stdout_path, "ab") as out, open(stderr_path, "ab") as err:
            self.process = subprocess.Popen(args, stdout=out, stderr=err)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError("countershade-server exited with %d at start; see %s"
                                   % (self.process.returncode, stderr_path))
            with open(stdout_path, "rb") as f:
                f.seek(offset)
                text = f.read().decode(errors="replace")
            marker = "listening on "
            if marker in text:
                self.url = text.split(marker, 1)[1].split()[0]
                parsed = urllib.parse.urlparse(self.url)
                self.host, self.port = parsed.hostname, parsed.port
                return self
            time.sleep(0.02)
        self.kill9()
        raise RuntimeError("countershade-server did not say 'listening' within %d s" % timeout_s)

    @property
    def pid(self):
        return self.process.pid

    def alive(self):
        return self.process is not None and self.process.poll() is None

    def kill9(self):
        if self.process is None:
            return
        try:
            self.process.send_signal(signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.process.wait()

    def stop(self, timeout_s=30):
        if self.process is None or self.process.poll() is not None:
            return
        self.process.send_signal(signal.SIGTERM)
        try:
            self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.kill9()
            raise RuntimeError("countershade-server did not stop within %d s of SIGTERM" % timeout_s)

    def status_kb(self, field):
        """A /proc/PID/status figure in kB (VmHWM = peak RSS, VmRSS = now)."""
        with open("/proc/%d/status" % self.pid) as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
        return 0


# ---------------------------------------------------------------------------------------------
# HTTP


class Response:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers
        self.body = body

    def json(self):
        return json.loads(self.body)


def request(server, method, path, body=None, headers=None, timeout_s=30):
    """One request on a new connection. Raises OSError / http.client errors when the server is
    gone (a crash loop expects that)."""
    connection = http.client.HTTPConnection(server.host, server.port, timeout=timeout_s)
    try:
        connection.request(method, path, body=body, headers=headers or {})
        response = connection.getresponse()
        data = response.read()
        return Response(response.status, {k.lower(): v for k, v in response.getheaders()}, data)
    finally:
        connection.close()


def upload_path(filename, params=None):
    query = {"filename": filename}
    if params is not None:
        query["params"] = json.dumps(params)
    return "/api/v1/jobs?" + urllib.parse.urlencode(query)


def upload(server, mesh_path, filename, params=None, timeout_s=60):
    with open(mesh_path, "rb") as f:
        data = f.read()
    return request(server, "POST", upload_path(filename, params), body=data,
                   headers={"Content-Type": "application/octet-stream"}, timeout_s=timeout_s)


def job(server, job_id, timeout_s=10):
    response = request(server, "GET", "/api/v1/jobs/" + job_id, timeout_s=timeout_s)
    if response.status != 200:
        raise RuntimeError("GET job %s: HTTP %d %s" % (job_id, response.status, response.body[:200]))
    return response.json()


TERMINAL = ("succeeded", "failed", "canceled")


def wait_terminal(server, job_ids, timeout_s):
    """Polls until every job is terminal; returns {id: job document} (the last seen)."""
    deadline = time.monotonic() + timeout_s
    last = {}
    pending = set(job_ids)
    while pending and time.monotonic() < deadline:
        for job_id in sorted(pending):
            last[job_id] = job(server, job_id)
            if last[job_id]["state"] in TERMINAL:
                pending.discard(job_id)
        if pending:
            time.sleep(0.1)
    return last


# ---------------------------------------------------------------------------------------------
# Result checks: each returns None when the file is whole and right, else what is wrong.


def check_ply(data, vertices, triangles):
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        return "not a PLY header"
    header = data[:end].decode("ascii", errors="replace").splitlines()
    if "format binary_little_endian 1.0" not in header:
        return "not binary little-endian PLY"
    counts, vertex_bytes, element = {}, 0, None
    sizes = {"float": 4, "uchar": 1, "int": 4, "uint": 4, "double": 8}
    for line in header:
        words = line.split()
        if words[:1] == ["element"]:
            element = words[1]
            counts[element] = int(words[2])
        elif words[:1] == ["property"] and element == "vertex":
            vertex_bytes += sizes[words[1]]
    if counts.get("vertex") != vertices or counts.get("face") != triangles:
        return "PLY declares %s vertices/faces, the report %d/%d" % (counts, vertices, triangles)
    body = len(data) - (end + len(b"end_header\n"))
    expected = vertices * vertex_bytes + triangles * 13
    if body != expected:
        return "PLY body is %d bytes, %d expected (half a file?)" % (body, expected)
    faces = data[end + len(b"end_header\n") + vertices * vertex_bytes:]
    if faces[::13].count(3) != triangles:
        return "PLY face records are not all triangles"
    last = struct.unpack_from("<iii", faces, len(faces) - 12) if triangles else (0, 0, 0)
    if any(i < 0 or i >= vertices for i in last):
        return "PLY's last face indexes past the vertices"
    return None


def check_wrl(data, vertices, triangles):
    if not data.startswith(b"#VRML V2.0 utf8\n"):
        return "no VRML 2.0 header"
    if not data.rstrip().endswith(b"}"):
        return "VRML does not end with the closing brace (half a file?)"
    try:
        points = data.split(b"point [\n", 1)[1].split(b"]", 1)[0]
        colors = data.split(b"color [\n", 1)[1].split(b"]", 1)[0]
        indices = data.split(b"coordIndex [\n", 1)[1].split(b"]", 1)[0]
    except IndexError:
        return "VRML lacks point, color or coordIndex"
    counts = (points.count(b","), colors.count(b","), indices.count(b"-1"))
    if counts != (vertices, vertices, triangles):
        return "VRML has %d points, %d colours, %d faces; the report %d, %d, %d" % (
            counts + (vertices, vertices, triangles))
    return None


def check_results(server, job_id):
    """Downloads a succeeded job's report, PLY and VRML over HTTP and checks them whole."""
    report = request(server, "GET", "/api/v1/jobs/%s/report.json" % job_id)
    if report.status != 200:
        return "report.json: HTTP %d" % report.status
    mesh = report.json()["mesh"]
    vertices, triangles = mesh["vertices"], mesh["triangles"]
    for name, check in (("result.ply", check_ply), ("result.wrl", check_wrl)):
        response = request(server, "GET", "/api/v1/jobs/%s/%s" % (job_id, name))
        if response.status != 200:
            return "%s: HTTP %d" % (name, response.status)
        if int(response.headers.get("content-length", -1)) != len(response.body):
            return "%s: %d bytes received, Content-Length %s" % (
                name, len(response.body), response.headers.get("content-length"))
        problem = check(response.body, vertices, triangles)
        if problem:
            return name + ": " + problem
    return None


def leftover_temporaries(data_dir):
    """Files a crash or an error may leave: AtomicFile's `.NAME.tmp-XXXXXX` and upload parts."""
    found = []
    for root, _, files in os.walk(data_dir):
        for name in files:
            if ".tmp-" in name or name.endswith(".part"):
                found.append(os.path.join(root, name))
    return found
