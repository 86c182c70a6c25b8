"""`lumiere serve` end to end over HTTP (docs/api.md, docs/appliance.md): every
endpoint on the replay source, each bad request refused with a JSON error
and nothing changed, tokens off loopback, cancel, a crashed worker, restarts
after SIGKILL, scene versions, and the systemd unit."""
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import zipfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, validate_gltf  # noqa: E402
from service import Service, worker_pids  # noqa: E402

FIXTURE = "fixtures/room_diffuse/bundle"


def bundle_of(source):
    return os.path.join(source, FIXTURE)


def state_of(data):
    """What the data folder holds: every file's path and size (to show a refused request changed nothing)."""
    out = []
    for root, _, files in os.walk(data):
        for f in files:
            path = os.path.join(root, f)
            out.append((os.path.relpath(path, data), os.path.getsize(path)))
    return sorted(out)


def capture(s, body=None):
    return s.json("POST", "/api/captures", body or {}, expect_status=202)["id"]


def scene_zip(bundle, names=("scene.obj", "scene.mtl", "tags.json", "camera.json"), folder="room"):
    data = io.BytesIO()
    with zipfile.ZipFile(data, "w") as z:
        for n in names:
            z.write(os.path.join(bundle, n), f"{folder}/{n}" if folder else n)
    return data.getvalue()


def case_capture_end_to_end(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        with Service(lumiere, bundle_of(source), data) as s:
            status = s.json("GET", "/api/status")
            expect(status["busy"] is False and status["scene_version"] == 1, status)
            expect(status["source"].startswith("replay:") and status["version"], status)
            tags = s.json("GET", "/api/tags")
            expect(len(tags["tags"]) == 4 and all(t["known"] for t in tags["tags"]), tags)
            expect(tags["verdict"]["ok"] and "4 tags" in tags["verdict"]["line"], tags["verdict"])
            # Each known tag also where tags.json puts it: within a pixel or two of where it was found
            # (the replay shifts frames by up to 2 px).
            for t in tags["tags"]:
                gap = max(abs(a - b) for p, q in zip(t["corners"], t["projected"]) for a, b in zip(p, q))
                expect(gap < 3, f"tag {t['id']}: detected and projected corners {gap:.2f} px apart")
            # Snapshots: JPEGs of frames that change (noise and a shift: no cache stands in).
            a = s.request("GET", "/api/snapshot.jpg")
            time.sleep(0.3)
            b = s.request("GET", "/api/snapshot.jpg")
            for st, h, body in (a, b):
                expect(st == 200 and h["content-type"] == "image/jpeg" and body[:2] == b"\xff\xd8", (st, h))
            expect(int(b[1]["x-frame-sequence"]) > int(a[1]["x-frame-sequence"]) and a[2] != b[2], "snapshots equal")
            frames = mjpeg_frames(s, 3)
            expect(len(set(frames)) == 3 and all(f[:2] == b"\xff\xd8" for f in frames), "MJPEG frames")

            first = capture(s)
            record = s.wait_state(first)
            expect(record["state"] == "done", record)
            expect(record["scene_version"] == 1 and record["capture"]["frames"] >= 1, record)
            names = {o["name"] for o in record["result"]["objects"]}
            expect("floor" in names and len(names) >= 5, names)
            events = sse_events(s, first)
            expect(events and events[-1]["state"] == "done", events[-1:])

            served = s.json("GET", f"/api/captures/{first}/files/materials.json")
            direct = os.path.join(tmp, "direct")
            p = subprocess.run([lumiere, "recover", os.path.join(data, "captures", first, "bundle"), "--out", direct,
                                "--quiet"], capture_output=True, text=True)
            expect(p.returncode == 0, p.stderr)
            with open(os.path.join(direct, "materials.json")) as f:
                cli = json.load(f)
            for name, o in cli["objects"].items():
                expect(served["objects"][name].get("rd") == o.get("rd"), f"{name}: the service and the CLI differ")
            for name, kind in (("report.html", "text/html"), ("registration.json", "application/json"),
                               ("synthetic.exr", "image/x-exr"), ("photo.png", "image/png")):
                st, h, body = s.request("GET", f"/api/captures/{first}/files/{name}")
                expect(st == 200 and h["content-type"].startswith(kind) and len(body) > 100, (name, st, h))

            st, h, body = s.request("GET", f"/api/captures/{first}/export?format=gltf")
            expect(st == 200 and json.loads(body)["asset"]["version"] == "2.0", (st, body[:200]))
            expect("attachment" in h.get("content-disposition", ""), h)
            expect("cameras" in json.loads(body), "the glTF has no camera")
            exported = [os.path.join(tmp, "served.gltf"), os.path.join(tmp, "served.glb")]
            open(exported[0], "wb").write(body)
            st, h, body = s.request("GET", f"/api/captures/{first}/export?format=glb")
            expect(st == 200 and h["content-type"] == "model/gltf-binary" and body[:4] == b"glTF", (st, h, body[:8]))
            open(exported[1], "wb").write(body)
            validate_gltf(*exported)
            for fmt, must in (("obj", (".obj", ".mtl")), ("maps", ("maps/maps.json",))):
                st, h, body = s.request("GET", f"/api/captures/{first}/export?format={fmt}")
                expect(st == 200 and h["content-type"] == "application/zip", (fmt, st))
                listed = zipfile.ZipFile(io.BytesIO(body)).namelist()
                expect(all(any(n.endswith(m) for n in listed) for m in must), (fmt, listed))

            # A second capture from the same place: the warm worker reuses the scene's form factors
            # and the view's pixel geometry, and recovers the same materials.
            second = capture(s)
            again = s.wait_state(second)
            expect(again["state"] == "done", again)
            expect(record["result"]["reused"] == {"forward_geometry": False, "pixel_geometry": False}, record)
            expect(again["result"]["reused"] == {"forward_geometry": True, "pixel_geometry": True}, again)
            warm = s.json("GET", f"/api/captures/{second}/files/materials.json")
            for name, o in served["objects"].items():
                expect(warm["objects"][name].get("rd") == o.get("rd"), f"{name}: the warm recovery differs")
            s.request("DELETE", f"/api/captures/{second}")

            listing = s.json("GET", "/api/captures")["captures"]
            expect([c["id"] for c in listing] == [first] and listing[0]["state"] == "done", listing)
            st, _, _ = s.request("DELETE", f"/api/captures/{first}")
            expect(st == 204, st)
            s.json("GET", f"/api/captures/{first}", expect_status=404)
            expect(not os.path.exists(os.path.join(data, "captures", first)), "the capture's folder is still there")
            expect(s.stop() == 0, "serve did not exit 0 on SIGTERM")


def mjpeg_frames(s, count):
    import http.client
    conn = http.client.HTTPConnection("127.0.0.1", s.port, timeout=10)
    conn.request("GET", "/api/preview.mjpg", headers={"Host": s.host})
    r = conn.getresponse()
    expect(r.status == 200 and "multipart/x-mixed-replace" in r.getheader("Content-Type"), r.status)
    frames = []
    while len(frames) < count:
        line = r.readline()
        if line.lower().startswith(b"content-length:"):
            length = int(line.split(b":")[1])
            r.readline()
            frames.append(r.read(length))
    conn.close()
    return frames


def sse_events(s, capture_id):
    import http.client
    conn = http.client.HTTPConnection("127.0.0.1", s.port, timeout=30)
    conn.request("GET", f"/api/captures/{capture_id}/events", headers={"Host": s.host})
    r = conn.getresponse()
    expect(r.status == 200 and r.getheader("Content-Type").startswith("text/event-stream"), r.status)
    events = [json.loads(line[6:]) for line in r.read().decode().splitlines() if line.startswith("data: ")]
    conn.close()
    return events


def case_bad_requests_change_nothing(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        bundle = bundle_of(source)
        with Service(lumiere, bundle, data) as s:
            done = capture(s)
            s.wait_state(done)
            # A link inside the recovery folder, which the files route must not follow.
            os.symlink("/etc/passwd", os.path.join(data, "captures", done, "out", "leak.json"))
            before = state_of(data)
            big = b"{" + b" " * (70 * 1024) + b"}"
            bad = [
                ("GET", "/api/captures/nope", None, {}, 404),
                ("GET", "/api/captures/..", None, {}, 404),
                ("GET", "/api/captures/%2e%2e", None, {}, 404),
                ("GET", "/api/captures/%2fetc%2fpasswd", None, {}, 404),
                ("GET", f"/api/captures/{done}/files/../job.json", None, {}, 404),
                ("GET", f"/api/captures/{done}/files/%2e%2e/job.json", None, {}, 404),
                ("GET", f"/api/captures/{done}/files/%2e%2e%2fjob.json", None, {}, 404),
                ("GET", f"/api/captures/{done}/files//etc/passwd", None, {}, 404),
                ("GET", f"/api/captures/{done}/files/leak.json", None, {}, 404),
                ("GET", f"/api/captures/{done}/files/nothing.json", None, {}, 404),
                ("GET", f"/api/captures/{done}/export?format=pdf", None, {}, 400),
                ("GET", f"/api/captures/{done}/export", None, {}, 400),
                ("POST", "/api/captures", b"{not json", {"Content-Type": "application/json"}, 400),
                ("POST", "/api/captures", {"frame": 1}, {}, 400),
                ("POST", "/api/captures", {"frames": -3}, {}, 400),
                ("POST", "/api/captures", {"bracket": [0, 1]}, {}, 400),
                ("POST", "/api/captures", big, {"Content-Type": "application/json"}, 413),
                ("POST", "/api/captures", {}, {"Origin": "http://evil.example"}, 403),
                ("POST", "/api/captures", {}, {"Host": "evil.example:80"}, 403),
                ("GET", "/api/status", None, {"Host": "rebound.example"}, 403),
                ("POST", f"/api/captures/{done}/cancel", None, {}, 409),
                ("POST", "/api/captures/nope/cancel", None, {}, 404),
                ("DELETE", "/api/captures/nope", None, {}, 404),
                ("PUT", "/api/scene", b"not a zip", {"Content-Type": "application/zip"}, 400),
                ("PUT", "/api/scene", zip_of({"../escape.obj": b"v 0 0 0\n"}), {}, 400),
                ("PUT", "/api/scene", zip_of({"/tmp/abs.obj": b"v 0 0 0\n"}), {}, 400),
                ("PUT", "/api/scene", zip_with_link(), {}, 400),
                ("PUT", "/api/scene", scene_zip(bundle, names=("scene.obj", "scene.mtl")), {}, 400),
                ("PUT", "/api/scene", b"", {"Content-Length": str(300 << 20)}, 413),
                ("POST", "/api/session", b"[]", {}, 400),
                ("PATCH", "/api/captures", b"{}", {}, 404),
                # A chunked body would slip past the length check (the chunks win).
                ("POST", "/api/captures", b"5\r\n{\"a\":\r\n0\r\n\r\n",
                 {"Transfer-Encoding": "chunked", "Content-Length": "5"}, 411),
                ("POST", "/api/captures", b"{}", {"Content-Length": "+2"}, 400),
                ("PUT", "/api/scene", zip_of({"room/a": b"x", "room/a/b": b"y"}), {}, 400),
                # A bodiless POST, as `curl -X POST` sends it: no Content-Length at all.
                ("POST", f"/api/captures/{done}/cancel", None, {"Content-Length": None}, 409),
                ("POST", "/api/calibration", None, {"Content-Length": None}, 400),
            ]
            for method, path, body, headers, want in bad:
                status, h, reply = s.request(method, path, body, headers)
                expect(status == want, f"{method} {path}: {status}, expected {want}: {reply[:200]!r}")
                if want != 404 or reply:
                    err = json.loads(reply)
                    expect(err["status"] == want and err["error"], (path, err))
            expect(not os.path.exists(os.path.join(tmp, "escape.obj")) and not os.path.exists("/tmp/abs.obj"), "escaped")
            # A scene whose groups.json names no object of it: checked as a bundle's is.
            status, _, reply = s.request("PUT", "/api/scene", zip_of(
                {**{f"room/{n}": open(os.path.join(bundle, n), "rb").read()
                    for n in ("scene.obj", "scene.mtl", "tags.json", "camera.json")},
                 "room/groups.json": b'{"groups": {"walls": ["no_such_object"]}}'}))
            expect(status == 400 and "no_such_object" in json.loads(reply)["error"], (status, reply))
            # Several ranges: the file once, whole (not each range as often as it is named).
            status, h, body = s.request("GET", f"/api/captures/{done}/files/materials.json",
                                        headers={"Range": ",".join(["bytes=0-999"] + ["0-999"] * 50)})
            whole = os.path.getsize(os.path.join(data, "captures", done, "out", "materials.json"))
            expect(status == 200 and len(body) == whole, (status, len(body), whole))
            # Calibration on views without a target: a clear 400, naming the shortfall.
            for _ in range(3):
                s.json("POST", "/api/calibration/views", expect_status=201)
            err = s.json("POST", "/api/calibration", {"chessboard": "9x6", "square": 0.025}, expect_status=400)
            expect("usable views" in err["error"], err)
            s.request("DELETE", "/api/calibration/views")
            shutil.rmtree(os.path.join(data, "calibration"))
            # A capture while one runs.
            running = capture(s)
            status, _, reply = s.request("POST", "/api/captures", {})
            expect(status == 409 and b"running" in reply, (status, reply))
            status, _, reply = s.request("DELETE", f"/api/captures/{running}")
            expect(status in (204, 409), status)  # 409 while it runs; it may have finished already
            s.wait_state(running)
            st, _, _ = s.request("DELETE", f"/api/captures/{running}")
            expect(st in (204, 404), st)
            expect(state_of(data) == before, "a refused request changed the data folder")
            expect(s.json("GET", "/api/status")["scene_version"] == 1, "a refused upload made a scene version")


def zip_of(entries):
    data = io.BytesIO()
    with zipfile.ZipFile(data, "w") as z:
        for name, content in entries.items():
            info = zipfile.ZipInfo("x")
            info.filename = name  # as written, unnormalised (zipfile would strip a leading '/')
            z.writestr(info, content)
    return data.getvalue()


def zip_with_link():
    data = io.BytesIO()
    with zipfile.ZipFile(data, "w") as z:
        info = zipfile.ZipInfo("room/scene.obj")
        info.create_system = 3
        info.external_attr = (0o120777 << 16)  # a symbolic link
        z.writestr(info, "/etc/passwd")
    return data.getvalue()


def case_token_off_loopback(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        with Service(lumiere, bundle_of(source), data, listen="0.0.0.0:0") as s:
            said = "".join(s.lines)
            token_file = os.path.join(data, "token")
            expect(os.path.exists(token_file) and oct(os.stat(token_file).st_mode & 0o777) == "0o600", said)
            token = open(token_file).read().strip()
            expect(token in said, "the new token was not printed")
            s.host = f"127.0.0.1:{s.port}"
            st, _, page = s.request("GET", "/")
            expect(st == 200 and b"<title>lumiere</title>" in page, st)
            for path in ("/api/status", "/api/snapshot.jpg", "/api/captures", "/api/preview.mjpg"):
                st, _, reply = s.request("GET", path)
                expect(st == 401 and json.loads(reply)["login"], (path, st))
            st, _, _ = s.request("POST", "/api/captures", {})
            expect(st == 401, st)
            s.json("GET", "/api/status", headers={"Authorization": "Bearer " + token})
            s.json("GET", "/api/status", headers={"Authorization": "bearer " + token})  # any case (RFC 7235)
            st, _, _ = s.request("POST", "/api/session", {"token": "wrong" * 8})
            expect(st == 401, st)
            st, h, _ = s.request("POST", "/api/session", {"token": token})
            cookie = h.get("set-cookie", "")
            expect(st == 200 and "HttpOnly" in cookie and "SameSite=Strict" in cookie, (st, cookie))
            s.json("GET", "/api/status", headers={"Cookie": cookie.split(";")[0]})
            s.stop()
        with Service(lumiere, bundle_of(source), data, listen="0.0.0.0:0") as again:
            expect(token not in "".join(again.lines), "the token was printed a second time")


def case_cancel_crash_and_restart(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        bundle = bundle_of(source)
        with Service(lumiere, bundle, data) as s:
            # Cancel during the recovery: the bundle is kept, no recovery written.
            cancelled = capture(s)
            wait_for_worker(s, cancelled)
            s.json("POST", f"/api/captures/{cancelled}/cancel", expect_status=202)
            record = s.wait_state(cancelled)
            expect(record["state"] == "cancelled", record)
            expect(not os.path.exists(os.path.join(data, "captures", cancelled, "out")), "a cancelled recovery wrote")
            # A worker that crashes fails its job; the service goes on.
            crashed = capture(s)
            for pid in wait_for_worker(s, crashed):
                os.kill(pid, signal.SIGSEGV)
            record = s.wait_state(crashed)
            expect(record["state"] == "failed" and "signal 11" in record["error"], record)
            expect(s.json("GET", "/api/status")["busy"] is False, "busy after a crash")
            # SIGKILL of the service mid-recovery: after a restart the job reads as interrupted.
            killed = capture(s)
            workers = wait_for_worker(s, killed)
            s.stop(signal.SIGKILL)
            # Its worker stops with it (its parent's death signals it), committing nothing.
            deadline = time.time() + 10
            while time.time() < deadline and any(os.path.exists(f"/proc/{pid}") for pid in workers):
                time.sleep(0.05)
            expect(not any(os.path.exists(f"/proc/{pid}") for pid in workers), "the worker outlived the service")
        with Service(lumiere, bundle, data) as s:
            listing = {c["id"]: c for c in s.json("GET", "/api/captures")["captures"]}
            expect(set(listing) == {cancelled, crashed, killed}, listing)
            expect(listing[killed]["state"] == "interrupted" and "stopped" in listing[killed]["error"], listing[killed])
            expect(not os.path.exists(os.path.join(data, "captures", killed, "out")), "an interrupted job has outputs")
            expect(s.json("GET", "/api/status")["scene_version"] == 1, "the same --scene made a new version")
            # SIGTERM during a job: the job is cancelled and the service exits 0, promptly.
            last = capture(s)
            wait_for_worker(s, last)
            t0 = time.time()
            expect(s.stop(signal.SIGTERM) == 0, "serve did not exit 0 on SIGTERM")
            expect(time.time() - t0 < 10, f"SIGTERM took {time.time() - t0:.1f} s")
        with open(os.path.join(data, "captures", last, "job.json")) as f:
            expect(json.load(f)["state"] == "cancelled", "the job stopped by SIGTERM is not cancelled")


def case_sigterm_with_a_slow_client(lumiere, source):
    """A client that trickles its request (a byte now and then) cannot hold the service up when it
    is told to stop: it exits 0 within a few seconds, the running job cancelled."""
    import socket
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        with Service(lumiere, bundle_of(source), data) as s:
            slow = socket.create_connection(("127.0.0.1", s.port))
            slow.sendall(b"GET /api/status HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            job = capture(s)
            wait_for_worker(s, job)
            t0 = time.time()
            code = s.stop(signal.SIGTERM)
            took = time.time() - t0
            slow.close()
            expect(code == 0 and took < 8, f"exit {code} after {took:.1f} s")
        with open(os.path.join(data, "captures", job, "job.json")) as f:
            expect(json.load(f)["state"] == "cancelled", "the job was not cancelled")


def wait_for_worker(s, capture_id, timeout=30):
    """The worker's pids once the capture is recovering (the worker is started ahead of the job)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if s.json("GET", f"/api/captures/{capture_id}")["state"] == "recovering":
            pids = worker_pids(s.proc.pid)
            if pids:
                return pids
        time.sleep(0.01)
    raise AssertionError("the capture did not start recovering")


def case_scene_versions(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        bundle = bundle_of(source)
        with Service(lumiere, bundle, data) as s:
            first = capture(s)
            s.wait_state(first)
            reply = s.json("PUT", "/api/scene", scene_zip(bundle), expect_status=201,
                           headers={"Content-Type": "application/zip"})
            expect(reply["version"] == 2, reply)
            scene = s.json("GET", "/api/scene")
            expect(scene["version"] == 2 and "scene.obj" in scene["files"], scene)
            second = capture(s)
            record = s.wait_state(second)
            expect(record["state"] == "done" and record["scene_version"] == 2, record)
            expect(s.json("GET", f"/api/captures/{first}")["scene_version"] == 1, "the first capture's version moved")
            expect(os.path.exists(os.path.join(data, "captures", first, "bundle", "scene.obj")), "no scene in the bundle")


def chessboard_bundle(source, tmp):
    """A bundle whose frames are the rendered chessboard views (fixtures/calibration/chessboard, 640 x 480,
    fx 560), for a replay source to show."""
    views = os.path.join(source, "fixtures/calibration/chessboard")
    bundle = os.path.join(tmp, "chessboard")
    os.makedirs(os.path.join(bundle, "frames"))
    frames = []
    for name in sorted(f for f in os.listdir(views) if f.endswith(".png")):
        shutil.copy(os.path.join(views, name), os.path.join(bundle, "frames", name))
        frames.append({"file": "frames/" + name, "response": "srgb", "exposure_scale": None, "shot": len(frames)})
    with open(os.path.join(bundle, "frames.json"), "w") as f:
        json.dump({"bundle_version": 1, "frames": frames}, f)
    for name in ("scene.obj", "scene.mtl"):  # a bundle has a model; this one's is the room's
        shutil.copy(os.path.join(bundle_of(source), name), os.path.join(bundle, name))
    return bundle, len(frames)


def case_calibration_from_the_preview(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        board, count = chessboard_bundle(source, tmp)
        room = bundle_of(source)
        with Service(lumiere, board, os.path.join(tmp, "data"), scene=room) as s:
            target = {"chessboard": "9x6", "square": 0.025}
            s.json("POST", "/api/calibration", target, expect_status=400)  # no views yet
            s.json("POST", "/api/calibration/apply", expect_status=409)   # nothing calibrated
            s.json("POST", "/api/calibration", {"chessboard": "9x6"}, expect_status=400)  # no square
            s.json("POST", "/api/calibration", {"board": "9x6", "square": 0.025}, expect_status=400)
            taken = set()
            deadline = time.time() + 30
            while len(taken) < count and time.time() < deadline:
                tags = s.json("GET", "/api/tags")
                if tags["source_frame"] not in taken:
                    view = s.json("POST", "/api/calibration/views", expect_status=201)
                    taken.add(view["source_frame"])
                time.sleep(0.02)
            expect(len(taken) == count, f"views of {len(taken)} frames")
            listed = s.json("GET", "/api/calibration")
            expect(len(listed["views"]) >= count, listed)
            result = s.json("POST", "/api/calibration", target)
            camera = result["camera"]
            # The preview's frames are the renders shifted by 0-2 px (the replay's camera motion):
            # the principal point moves by about a pixel.
            expect(abs(camera["fx"] / 560 - 1) < 0.01 and abs(camera["fy"] / 560 - 1) < 0.01, camera)
            expect(abs(camera["cx"] - 319.5) < 3 and abs(camera["cy"] - 239.5) < 3, camera)
            expect(result["summary"]["rms_px"] < 0.5, result["summary"])
            applied = s.json("POST", "/api/calibration/apply", expect_status=201)
            expect(applied == {"version": 2, "from_version": 1}, applied)
            with open(os.path.join(tmp, "data", "scenes", "2", "camera.json")) as f:
                expect(json.load(f)["fx"] == camera["fx"], "the new version's camera.json is not the calibration's")
            expect(os.path.exists(os.path.join(tmp, "data", "scenes", "2", "scene.obj")), "the scene was not kept")
            st, _, _ = s.request("DELETE", "/api/calibration/views")
            expect(st == 204 and s.json("GET", "/api/calibration")["views"] == [], st)


def case_tls_serves_https(lumiere, source):
    """--tls-cert/--tls-key: HTTPS with that certificate (a self-signed one made by openssl here);
    off loopback the session cookie is Secure."""
    import http.client
    import ssl
    openssl = shutil.which("openssl")
    if not openssl:
        print("skipped: openssl is not installed")
        sys.exit(77)
    with tempfile.TemporaryDirectory() as tmp:
        cert, key = os.path.join(tmp, "cert.pem"), os.path.join(tmp, "key.pem")
        p = subprocess.run([openssl, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out", cert,
                            "-days", "2", "-subj", "/CN=localhost"], capture_output=True, text=True, timeout=60)
        expect(p.returncode == 0, p.stderr)
        data = os.path.join(tmp, "data")
        with Service(lumiere, bundle_of(source), data, listen="0.0.0.0:0",
                     extra=("--tls-cert", cert, "--tls-key", key)) as s:
            expect(s.scheme == "https", s.lines)
            context = ssl.create_default_context(cafile=cert)
            context.check_hostname = False
            conn = http.client.HTTPSConnection("127.0.0.1", s.port, context=context, timeout=10)
            token = open(os.path.join(data, "token")).read().strip()
            conn.request("POST", "/api/session", body=json.dumps({"token": token}),
                         headers={"Host": f"127.0.0.1:{s.port}", "Content-Type": "application/json"})
            r = conn.getresponse()
            r.read()
            cookie = r.getheader("Set-Cookie", "")
            expect(r.status == 200 and "Secure" in cookie and "HttpOnly" in cookie, (r.status, cookie))
            conn.request("GET", "/api/status", headers={"Host": f"127.0.0.1:{s.port}", "Cookie": cookie.split(";")[0]})
            r = conn.getresponse()
            expect(r.status == 200 and json.loads(r.read())["service"] == "lumiere", r.status)
            conn.close()
            # Plain HTTP on that port gets no answer of the service's.
            plain = http.client.HTTPConnection("127.0.0.1", s.port, timeout=5)
            try:
                plain.request("GET", "/api/status", headers={"Host": f"127.0.0.1:{s.port}"})
                status = plain.getresponse().status
            except (http.client.HTTPException, OSError):
                status = None
            expect(status is None, f"plain HTTP answered {status}")


def case_keep_free_refuses_what_cannot_fit(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        with Service(lumiere, bundle_of(source), data, extra=("--keep-free", "100000000G")) as s:
            status, _, reply = s.request("POST", "/api/captures", {})
            err = json.loads(reply)
            expect(status == 507 and "--keep-free" in err["error"], (status, err))
            expect(s.json("GET", "/api/captures")["captures"] == [], "a refused capture was listed")
            expect(os.listdir(os.path.join(data, "captures")) == [], "a refused capture left a folder")
        for flag, args in (("--keep-free", ["--keep-free", "lots"]), ("--source", ["--source", "bogus:1"]),
                           ("--listen", ["--listen", "127.0.0.1:99999"]), ("--tls-cert", ["--tls-cert", "x.pem"])):
            replay = [] if flag == "--source" else ["--source", "replay:" + bundle_of(source)]
            argv = [lumiere, "serve", *replay, "--data", data, *args]
            p = subprocess.run(argv, capture_output=True, text=True, timeout=30)
            expect(p.returncode == 2 and flag in p.stderr and "At Most" not in p.stderr, (args, p.returncode, p.stderr))


def case_full_disk_is_a_clear_error(lumiere, source):
    """The data folder on a file system too small for a recovery's outputs (a 3 MiB tmpfs), then for
    the capture itself (800 KiB): the job fails saying so, nothing half-written stays, the service
    answers on. Needs root (mount); skipped otherwise."""
    with tempfile.TemporaryDirectory() as tmp:
        for size, failing in (("3M", "recovering"), ("800k", "capturing")):
            mnt = os.path.join(tmp, "fs" + size)
            os.makedirs(mnt)
            if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=" + size, "tmpfs", mnt],
                              capture_output=True).returncode != 0:
                print("skipped: cannot mount a tmpfs here (needs root)")
                sys.exit(77)
            try:
                data = os.path.join(mnt, "data")
                with Service(lumiere, bundle_of(source), data) as s:
                    record = s.wait_state(capture(s))
                    expect(record["state"] == "failed", record)
                    expect("space" in record["error"].lower(), record["error"])
                    folder = os.path.join(data, "captures", record["id"])
                    left = sorted(os.listdir(folder))
                    expect("out" not in left and not any("partial" in f for f in left), left)
                    if failing == "capturing":
                        expect("bundle" not in left, left)
                    expect(s.json("GET", "/api/status")["busy"] is False, "busy after a full disk")
                    st, _, _ = s.request("DELETE", f"/api/captures/{record['id']}")
                    expect(st == 204, st)
                    expect(s.stop() == 0, "serve did not stop cleanly")
            finally:
                subprocess.run(["umount", "-l", mnt])


def peak_mib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return 0


def case_load_bounded(lumiere, source):
    """20 preview clients and 5 API pollers for 10 s, then a capture under that load: no request
    fails, the streams keep coming, and the service's memory stays bounded (its rates are
    `lumiere bench`'s, not asserted here)."""
    import http.client
    import threading
    with tempfile.TemporaryDirectory() as tmp:
        with Service(lumiere, bundle_of(source), os.path.join(tmp, "data")) as s:
            stop = threading.Event()
            failures, frames, polls = [], [0] * 20, [0] * 5

            def viewer(i):
                try:
                    conn = http.client.HTTPConnection("127.0.0.1", s.port, timeout=10)
                    conn.request("GET", "/api/preview.mjpg", headers={"Host": s.host})
                    r = conn.getresponse()
                    if r.status != 200:
                        failures.append(f"viewer {i}: {r.status}")
                        return
                    while not stop.is_set():
                        line = r.readline()
                        if not line:
                            failures.append(f"viewer {i}: the stream ended")
                            return
                        if line.lower().startswith(b"content-length:"):
                            r.readline()
                            r.read(int(line.split(b":")[1]))
                            frames[i] += 1
                    conn.close()
                except Exception as e:  # noqa: BLE001 (any failure counts)
                    failures.append(f"viewer {i}: {e!r}")

            def poller(i):
                paths = ["/api/status", "/api/tags", "/api/captures", "/api/snapshot.jpg"]
                while not stop.is_set():
                    try:
                        st, _, _ = s.request("GET", paths[polls[i] % len(paths)], timeout=10)
                        if st != 200:
                            failures.append(f"poller {i}: {st}")
                    except Exception as e:  # noqa: BLE001
                        failures.append(f"poller {i}: {e!r}")
                    polls[i] += 1
                    time.sleep(0.1)

            threads = [threading.Thread(target=viewer, args=(i,)) for i in range(20)]
            threads += [threading.Thread(target=poller, args=(i,)) for i in range(5)]
            for t in threads:
                t.start()
            time.sleep(10)
            idle_frames = sum(frames)
            record = s.wait_state(capture(s))
            time.sleep(1)
            stop.set()
            for t in threads:
                t.join(timeout=20)
            expect(not failures, failures[:10])
            expect(record["state"] == "done", record)
            expect(min(frames) > 10, f"a viewer got only {min(frames)} frames")
            mib = peak_mib(s.proc.pid)
            print(f"frames: {idle_frames} to 20 viewers in 10 s, {sum(frames)} in all; {sum(polls)} polls; "
                  f"the service's peak resident set {mib:.0f} MiB")
            expect(mib < 400, f"the service's peak resident set is {mib:.0f} MiB")


def case_systemd_unit_verifies(lumiere, source):
    analyze = shutil.which("systemd-analyze")
    if not analyze:
        print("skipped: systemd-analyze is not installed (apt-get install systemd)")
        sys.exit(77)
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(source, "service", "lumiere.service")) as f:
            unit = f.read()
        expect("ProtectSystem=strict" in unit and "DeviceAllow=" in unit and "User=lumiere" in unit, "hardening")
        # The unit as installed, with ExecStart pointing at this build's binary.
        unit = unit.replace("/usr/local/bin/lumiere", os.path.abspath(lumiere))
        path = os.path.join(tmp, "lumiere.service")
        with open(path, "w") as f:
            f.write(unit)
        p = subprocess.run([analyze, "verify", path], capture_output=True, text=True, timeout=60)
        # An unknown or misspelt directive is a warning naming the unit, with exit code 0.
        complaints = [line for line in (p.stdout + p.stderr).splitlines() if path in line]
        expect(p.returncode == 0, p.stdout + p.stderr)
        expect(not complaints, complaints)


if __name__ == "__main__":
    sys.exit(main(globals()))
