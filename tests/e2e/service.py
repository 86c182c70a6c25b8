"""`lumiere serve` for the tests: a service on a free loopback port with the
replay source, and a small HTTP client (http.client: the status, headers and
body of each request, no redirects, no cookies unless given)."""
import http.client
import json
import os
import re
import signal
import subprocess
import time

from harness import expect


class Service:
    """Starts `lumiere serve --source replay:BUNDLE --data DATA --listen 127.0.0.1:0`
    (plus `extra`), and waits until it listens."""

    def __init__(self, lumiere, bundle, data, scene=None, extra=(), listen="127.0.0.1:0"):
        args = [lumiere, "serve", "--source", "replay:" + bundle, "--data", data, "--listen", listen, *extra]
        args += ["--scene", scene or bundle]
        self.log_path = os.path.join(data + ".log")
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=self.log, text=True)
        self.lines = []
        deadline = time.time() + 30
        while time.time() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            m = re.search(r"listening on (https?)://([^/]+)/", line)
            if m:
                self.scheme, self.host = m.group(1), m.group(2)
                self.port = int(self.host.rsplit(":", 1)[1])
                return
        self.proc.kill()
        raise AssertionError("lumiere serve did not start: " + "".join(self.lines) + open(self.log_path).read())

    def request(self, method, path, body=None, headers=None, timeout=30):
        """(status, headers dict (lower-case names), body bytes)."""
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        h = {"Host": self.host}
        h.update(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        if h.get("Content-Length", "") is None:  # a request with no Content-Length at all
            del h["Content-Length"]
            conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
            for k, v in h.items():
                conn.putheader(k, v)
            conn.endheaders()
        else:
            conn.request(method, path, body=body, headers=h)
        r = conn.getresponse()
        data = r.read()
        out = (r.status, {k.lower(): v for k, v in r.getheaders()}, data)
        conn.close()
        return out

    def json(self, method, path, body=None, expect_status=200, headers=None):
        status, h, data = self.request(method, path, body, headers)
        expect(status == expect_status, f"{method} {path}: {status}, expected {expect_status}: {data[:300]!r}")
        return json.loads(data) if data else None

    def wait_state(self, capture, states=("done", "failed", "cancelled", "interrupted"), timeout=120):
        deadline = time.time() + timeout
        while time.time() < deadline:
            record = self.json("GET", f"/api/captures/{capture}")
            if record["state"] in states:
                return record
            time.sleep(0.2)
        raise AssertionError(f"capture {capture} did not reach {states}: {record}")

    def stop(self, sig=signal.SIGTERM, timeout=20):
        """Signals the service; its exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            code = self.proc.wait(timeout=timeout)
        finally:
            self.log.close()
        return code

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.log.close()


def worker_pids(service_pid):
    """The service's child processes (the recovery worker while one runs)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                if int(fields[1]) == service_pid:
                    out.append(int(entry))
            except OSError:
                pass
    return out
