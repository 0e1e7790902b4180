"""A real ``hvacil serve`` on loopback for the end-to-end tests: started in a subprocess, stopped by a signal."""

import os
import signal
import socket
import subprocess
import sys
import time

import httpx

TOKEN = "test-token-0123456789abcdef"
DAY = "2017-01-15"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, model, state_dir, log_path, env_token=TOKEN):
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log_path = log_path
        env = {**os.environ, "HVACIL_TOKEN": env_token}
        self.process = subprocess.Popen(
            [sys.executable, "-m", "hvacil", "serve", "--model", str(model), "--state-dir", str(state_dir),
             "--port", str(self.port)], env=env, stdout=subprocess.DEVNULL, stderr=open(log_path, "ab"))
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(self.url + "/healthz", timeout=1).status_code == 200:
                    return
            except httpx.TransportError:
                if self.process.poll() is not None:
                    raise AssertionError(f"server exited: {log_path.read_text()}") from None
                time.sleep(0.1)
        raise AssertionError("server did not start")

    def client(self, token=TOKEN):
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        return httpx.Client(base_url=self.url, headers=headers, timeout=10)

    def stop(self) -> int:
        self.process.send_signal(signal.SIGTERM)
        return self.process.wait(timeout=30)
