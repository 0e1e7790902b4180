"""`hvacil serve` under faults, on a real uvicorn on loopback: slow and unauthenticated clients, signals, kill -9
during writes, a full disk, bad state files, out-of-range values. Each checks what was acknowledged is what
survives, and that nothing unacknowledged is served."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

httpx = pytest.importorskip("httpx")
pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")

from serving import DAY, TOKEN, Server, _free_port  # noqa: E402  (tests/e2e/serving.py: a real server)

PRICES = [2.0 + 0.1 * h for h in range(24)]
GOOD = {"time": "2017-01-15T07:00:00-05:00", "indoor_temp_c": 19.0, "outdoor_temp_c": -3.0}


def _serve_cmd(model, state_dir, port):
    return [sys.executable, "-m", "hvacil", "serve", "--model", str(model), "--state-dir", str(state_dir),
            "--port", str(port)]


def _answer(sock: socket.socket) -> str:
    """Everything the server sends until it closes or pauses for a second."""
    sock.settimeout(1.0)
    data = b""
    try:
        while chunk := sock.recv(4096):
            data += chunk
    except TimeoutError:
        pass
    return data.decode()


def _slow_body(port: int, token: str | None) -> socket.socket:
    """A client that announces a 1,000-byte body and sends its first byte only."""
    sock = socket.create_connection(("127.0.0.1", port))
    auth = f"Authorization: Bearer {token}\r\n" if token else ""
    sock.sendall(f"POST /decision HTTP/1.1\r\nHost: x\r\n{auth}Content-Type: application/json\r\n"
                 f"Content-Length: 1000\r\n\r\n{{".encode())
    return sock


def test_a_slow_client_without_a_token_is_refused_at_once_and_cannot_hold_the_service(paper_policy_file, tmp_path):
    srv = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    sock = _slow_body(srv.port, None)
    answer = _answer(sock)
    assert answer.startswith("HTTP/1.1 401") and "missing bearer token" in answer  # before the body arrived
    sock.close()
    authorised = _slow_body(srv.port, TOKEN)  # holds a request open with the right token
    time.sleep(0.5)
    start = time.monotonic()
    srv.process.send_signal(signal.SIGTERM)
    assert srv.process.wait(timeout=20) == 0
    assert time.monotonic() - start < 8  # the grace period (5 s), not the client's pace
    authorised.close()


def test_a_second_signal_stops_the_service_at_once(paper_policy_file, tmp_path):
    srv = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    held = _slow_body(srv.port, TOKEN)
    time.sleep(0.3)
    start = time.monotonic()
    srv.process.send_signal(signal.SIGTERM)
    time.sleep(0.3)
    srv.process.send_signal(signal.SIGTERM)
    srv.process.wait(timeout=20)
    assert time.monotonic() - start < 3
    held.close()


def test_bodies_are_bounded_in_size_and_time(paper_policy_file, tmp_path, monkeypatch):
    srv = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    try:
        with srv.client() as client:
            big = client.put(f"/prices/{DAY}", content=b"[" + b"1," * 40000 + b"1]",
                             headers={"Content-Type": "application/json"})
            assert big.status_code == 413 and "request body over 65536 bytes" in big.json()["error"]
            huge = client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": ["x" * 2000] * 24})
            assert huge.status_code == 422 and len(huge.text) < 2000  # the error does not echo the input back
        sock = _slow_body(srv.port, TOKEN)
        sock.settimeout(20)
        answer = sock.recv(4096).decode()  # nothing more is sent: the body times out
        answer += _answer(sock)
        assert answer.startswith("HTTP/1.1 408") and "did not arrive within 10 s" in answer
        sock.close()
    finally:
        srv.stop()


def test_values_outside_physical_ranges_are_refused(server):
    with server.client() as client:
        for body, field in (({"prices_cents_per_kwh": [1e308] * 24}, "prices_cents_per_kwh.0"),
                            ({"prices_cents_per_kwh": [True] * 24}, "prices_cents_per_kwh.0"),
                            ({"prices_cents_per_kwh": PRICES, "outdoor_forecast_c": [1e6] * 24},
                             "outdoor_forecast_c.0")):
            answer = client.put(f"/prices/{DAY}", json=body)
            assert answer.status_code == 422 and answer.json()["error"].startswith(field), answer.text
        assert client.get(f"/prices/{DAY}").status_code == 404  # nothing was stored
        client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": PRICES})
        answer = client.post("/decision", json={**GOOD, "state": [1e300]})
        assert answer.status_code == 422 and answer.json()["error"].startswith("state.0"), answer.text
        assert client.get("/docs").status_code == 404
        assert httpx.get(server.url + "/openapi.json").status_code == 401
        assert client.get("/openapi.json").status_code == 200


def test_a_kill_during_writes_keeps_every_acknowledged_change(paper_policy_file, tmp_path):
    srv = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    acknowledged = []
    with srv.client() as client:
        for d in range(1, 29):
            day = f"2017-02-{d:02d}"
            if client.put(f"/prices/{day}", json={"prices_cents_per_kwh": PRICES}).status_code == 200:
                acknowledged.append(day)
            if d == 20:
                srv.process.send_signal(signal.SIGKILL)
                break
    srv.process.wait(timeout=10)
    state = json.loads((tmp_path / "state" / "state.json").read_text())
    assert set(acknowledged) <= set(state["prices"])  # the file is whole, and holds every acknowledged day
    again = Server(paper_policy_file, tmp_path / "state", tmp_path / "log2.jsonl")
    try:
        with again.client() as client:
            assert all(client.get(f"/prices/{day}").status_code == 200 for day in acknowledged)
    finally:
        again.stop()


def _small_tmpfs(tmp_path):
    """A 64 KB tmpfs under ``tmp_path`` (the test is skipped where none can be mounted); unmount it after."""
    mount = tmp_path / "small"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                      capture_output=True).returncode != 0:
        pytest.skip("no tmpfs can be mounted here")
    return mount


def _fill(mount):
    """Fill the file system of ``mount`` to the last byte; the file that did it."""
    filler = mount / "filler"
    descriptor = os.open(filler, os.O_WRONLY | os.O_CREAT)
    try:
        while os.write(descriptor, b"\0" * 4096):
            pass
    except OSError:
        pass
    finally:
        os.close(descriptor)
    return filler


def test_a_full_disk_serves_nothing_unacknowledged(paper_policy_file, tmp_path):
    """With the state folder on a 64 KB tmpfs filled up, a decision is refused (500, logged) and /decision/last
    still answers the last acknowledged one, before and after a restart."""
    mount = _small_tmpfs(tmp_path)
    try:
        srv = Server(paper_policy_file, mount / "state", tmp_path / "log.jsonl")
        with srv.client() as client:
            assert client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": PRICES}).status_code == 200
            first = client.post("/decision", json=GOOD).json()
            filler = _fill(mount)  # the disk is full now
            failed = client.post("/decision", json={**GOOD, "indoor_temp_c": 21.5})
            assert failed.status_code == 500 and "the service logged it" in failed.json()["error"]
            assert client.get("/decision/last").json() == first
        srv.stop()
        log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines() if line.startswith("{")]
        assert any(e.get("status") == 500 and "exception" in e for e in log)
        filler.unlink()
        again = Server(paper_policy_file, mount / "state", tmp_path / "log.jsonl")
        with again.client() as client:
            assert client.get("/decision/last").json() == first
        again.stop()
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


def test_a_failed_write_leaves_the_state_estimate_as_acknowledged(tmp_path, air_only_policy, air_only_policy_file):
    """An air-temperature-only service on a full disk: the refused decision's reading does not move the estimate, in
    memory or on disk; the retry after the disk is freed continues from the acknowledged one."""
    from hvacil.estimation import KalmanFilter

    params, model = air_only_policy.params, air_only_policy_file
    mount = _small_tmpfs(tmp_path)
    try:
        srv = Server(model, mount / "state", tmp_path / "log.jsonl")
        with srv.client() as client:
            assert client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": PRICES}).status_code == 200
            first = client.post("/decision", json=GOOD).json()
            filler = _fill(mount)  # the disk is full now
            later = {**GOOD, "time": "2017-01-15T08:00:00-05:00"}
            assert client.post("/decision", json={**later, "indoor_temp_c": 23.0}).status_code == 500
            filler.unlink()
            retry = client.post("/decision", json={**later, "indoor_temp_c": 18.8}).json()
        srv.stop()
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)
    kalman = KalmanFilter(params.model, params.measurement)
    kalman.start(GOOD["indoor_temp_c"])
    kalman.predict(GOOD["outdoor_temp_c"], first["power_kw"])
    kalman.correct(18.8)  # the refused 23.0 never counted
    assert retry["estimate_restarted"] is False
    assert retry["estimated_state"] == pytest.approx(kalman.estimate.tolist(), abs=1e-9)


@pytest.mark.parametrize("content, message", [
    ('{"format": "hvacil-serve-state-1", "prices": [1, 2]}', "prices is list; allowed: an object of days"),
    ('{"format": "hvacil-serve-state-1", "prices": {"2017-01-15": {"prices_cents_per_kwh": "cheap"}}}',
     "prices['2017-01-15'].prices_cents_per_kwh is not 24 numbers"),
    ('{"format": "hvacil-serve-state-1", "prices": {"soon": {}}}', "prices holds the day 'soon'"),
    ('{"format": "hvacil-serve-state-1", "prices": {}, "last_decision": 3}', "last_decision is int"),
])
def test_a_state_file_of_the_wrong_types_stops_the_start(paper_policy_file, tmp_path, content, message):
    (tmp_path / "state").mkdir()
    (tmp_path / "state" / "state.json").write_text(content)
    out = subprocess.run(_serve_cmd(paper_policy_file, tmp_path / "state", _free_port()),
                         env={**os.environ, "HVACIL_TOKEN": TOKEN}, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_the_start_is_refused_in_one_line_for_a_bad_state_folder_port_or_token(paper_policy_file, tmp_path):
    env = {**os.environ, "HVACIL_TOKEN": TOKEN}
    (tmp_path / "file").write_text("x")
    cases = [(_serve_cmd(paper_policy_file, tmp_path / "file", _free_port()), env, "is a file; give a folder")]
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    cases.append((_serve_cmd(paper_policy_file, tmp_path / "s", busy.getsockname()[1]), env, "cannot listen there"))
    cases.append((_serve_cmd(paper_policy_file, tmp_path / "s", 99999), env, "--port"))
    (tmp_path / "token").write_text(f"{TOKEN}\nsecond line\n")
    two_lines = _serve_cmd(paper_policy_file, tmp_path / "s", _free_port()) + ["--token-file", str(tmp_path / "token")]
    (tmp_path / "accents").write_text("tökentökentökentöken\n", encoding="utf-8")
    accents = _serve_cmd(paper_policy_file, tmp_path / "s", _free_port()) + ["--token-file", str(tmp_path / "accents")]
    cases.append((accents, env, "the token must be printable ASCII"))
    for argv, environment, message in cases:
        out = subprocess.run(argv, env=environment, capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and message in out.stderr, (argv, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    busy.close()
    started = subprocess.Popen(two_lines, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:  # the first line of a token file is the token
        port = int(two_lines[two_lines.index("--port") + 1])
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                answer = httpx.get(f"http://127.0.0.1:{port}/model", headers={"Authorization": f"Bearer {TOKEN}"})
                break
            except httpx.TransportError:
                time.sleep(0.1)
        assert answer.status_code == 200
    finally:
        started.send_signal(signal.SIGTERM)
        started.wait(timeout=20)


def test_old_days_are_pruned(server):
    from hvacil.serve import MAX_STORED_DAYS

    with server.client() as client:
        for d in range(MAX_STORED_DAYS + 5):
            day = f"2018-{1 + d // 28:02d}-{1 + d % 28:02d}"
            assert client.put(f"/prices/{day}", json={"prices_cents_per_kwh": PRICES}).status_code == 200
        assert client.get("/prices/2018-01-01").status_code == 404  # the oldest went
        assert client.get(f"/prices/{day}").status_code == 200
