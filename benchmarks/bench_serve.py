"""`hvacil serve` under load on loopback: requests/s and p50/p99 latency of POST /decision.

Run: ``python -m benchmarks --only bench_serve`` (about a minute). A real ``hvacil serve``
process (uvicorn) on 127.0.0.1 with a briefly trained paper policy; a real HTTP client
(httpx, keep-alive) asks for decisions of real test-day measurements, first one at a
time, then from 4 client threads. Each answered decision is written to the state
file (atomic write with fsync) before the answer leaves. Baseline: the same decision
made by ``hvacil.runtime.Runtime.decide`` in this process.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from hvacil import PAPER, load_default_test_days, load_default_train_days
from hvacil.learning.labelling import label_days
from hvacil.learning.network import MLPPolicy, TrainingSettings
from hvacil.runtime import Runtime

TOKEN = "bench-token-0123456789abcdef"


def _policy(folder: Path) -> Path:
    data = label_days(list(load_default_train_days())[:20], PAPER)
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=20, seed=0)).fit(
        data.features(), data.labels, groups=data.groups, params=PAPER)
    return policy.save(folder / "policy.npz")


def _percentiles(latencies_s) -> dict:
    ms = 1e3 * np.asarray(latencies_s)
    return {"p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99)),
            "mean_ms": float(ms.mean())}


def run(smoke: bool = False) -> dict:
    import httpx

    n = 40 if smoke else 2000
    day = list(load_default_test_days())[14]
    prices = [float(p) for p in day.price_cents_per_kwh]
    rng = np.random.default_rng(0)
    requests = [{"time": f"2017-01-15T{k % 24:02d}:00:00-05:00", "indoor_temp_c": float(rng.uniform(18.5, 21)),
                 "outdoor_temp_c": float(day.outdoor_temp_c[k % 24])} for k in range(n)]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        model = _policy(folder)
        runtime = Runtime.load(model)
        start = time.perf_counter()
        for r in requests:
            runtime.decide(step=int(r["time"][11:13]), outdoor_temp_c=r["outdoor_temp_c"],
                           indoor_temp_c=r["indoor_temp_c"], prices_cents_per_kwh=prices)
        in_process_s = (time.perf_counter() - start) / n
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        url = f"http://127.0.0.1:{port}"
        server = subprocess.Popen([sys.executable, "-m", "hvacil", "serve", "--model", str(model), "--state-dir",
                                   str(folder / "state"), "--port", str(port), "--log-level", "warning"],
                                  env={**os.environ, "HVACIL_TOKEN": TOKEN}, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        try:
            headers = {"Authorization": f"Bearer {TOKEN}"}
            for _ in range(600):
                try:
                    httpx.get(url + "/healthz", timeout=1)
                    break
                except httpx.TransportError:
                    time.sleep(0.1)
            with httpx.Client(base_url=url, headers=headers, timeout=10) as client:
                client.put("/prices/2017-01-15", json={"prices_cents_per_kwh": prices}).raise_for_status()
                for r in requests[:20]:  # warm-up
                    client.post("/decision", json=r).raise_for_status()
                latencies = []
                start = time.perf_counter()
                for r in requests:
                    t0 = time.perf_counter()
                    client.post("/decision", json=r).raise_for_status()
                    latencies.append(time.perf_counter() - t0)
                sequential_s = time.perf_counter() - start
            threads, parallel_latencies = 4, []
            lock = threading.Lock()

            def work(chunk):
                mine = []
                with httpx.Client(base_url=url, headers=headers, timeout=10) as c:
                    for r in chunk:
                        t0 = time.perf_counter()
                        c.post("/decision", json=r).raise_for_status()
                        mine.append(time.perf_counter() - t0)
                with lock:
                    parallel_latencies.extend(mine)

            workers = [threading.Thread(target=work, args=(requests[i::threads],)) for i in range(threads)]
            start = time.perf_counter()
            for w in workers:
                w.start()
            for w in workers:
                w.join()
            parallel_s = time.perf_counter() - start
        finally:
            server.terminate()
            server.wait(timeout=30)
    seq = _percentiles(latencies)
    rows = [{"run": "in process (Runtime.decide)", "requests_per_s": 1.0 / in_process_s,
             "mean_ms": 1e3 * in_process_s, "latency_vs_baseline": 1.0},
            {"run": "HTTP, 1 client", "requests_per_s": n / sequential_s, **seq,
             "latency_vs_baseline": seq["mean_ms"] / (1e3 * in_process_s)},
            {"run": f"HTTP, {threads} client threads", "requests_per_s": n / parallel_s,
             **_percentiles(parallel_latencies),
             "latency_vs_baseline": _percentiles(parallel_latencies)["mean_ms"] / (1e3 * in_process_s)}]
    return {"title": f"hvacil serve on loopback: {n} POST /decision", "baseline": "Runtime.decide in this process",
            "rows": rows}


def main() -> None:
    result = run()
    print(result["title"])
    for row in result["rows"]:
        print(row)


if __name__ == "__main__":
    main()
