"""Decisions for many buildings at once, and the batched closed loop against the one-at-a-time loop.

Run: ``python benchmarks/bench_fleet.py`` (from the repository root). Baselines run in the same process: one
``ImitationController.decide`` call per building, and ``simulate_controller`` day by day.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hvacil import PAPER, load_default_test_days, load_default_train_days
from hvacil.control import ImitationController
from hvacil.control.fleet import FleetObservation, ImitationFleet
from hvacil.evaluation.fleet import simulate_fleet
from hvacil.evaluation.simulation import simulate_controller
from hvacil.learning.labelling import label_days
from hvacil.learning.network import MLPPolicy, TrainingSettings


def median_time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


ONE_CORE_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                "HVACIL_BENCH_ONE_CORE": "1"}


def run(smoke: bool = False) -> dict:
    """Measured on one core: in a child process pinned to one CPU with single-threaded BLAS."""
    if os.environ.get("HVACIL_BENCH_ONE_CORE") != "1":
        core = min(os.sched_getaffinity(0))
        code = f"import json; from benchmarks.bench_fleet import run; print(json.dumps(run(smoke={smoke!r})))"
        done = subprocess.run([sys.executable, "-c", code], env={**os.environ, **ONE_CORE_ENV},
                              preexec_fn=lambda: os.sched_setaffinity(0, {core}), capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parent.parent, check=True)
        return {**json.loads(done.stdout.strip().splitlines()[-1]), "pinned_to_core": core}
    return _run(smoke)


def _run(smoke: bool) -> dict:
    data = label_days(load_default_train_days()[: 20 if smoke else 306], PAPER, progress=False)
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=2 if smoke else 30)).fit(
        data.features(), data.labels, groups=data.groups, params=PAPER)
    rng = np.random.default_rng(0)
    single = ImitationController(policy, fallback="none")  # the network alone, as the fleet runs it
    x = np.array([-5.0, 19.0, 2.5, 7.0])
    calls = 200 if smoke else 20000
    one_s = median_time(lambda: [policy.decide(x) for _ in range(calls)], 3) / calls
    rows = [{"buildings": 1, "decisions_per_s": 1.0 / one_s, "vs_one_at_a_time": 1.0}]
    fleets = {"float64": ImitationFleet(policy), "float32": ImitationFleet(policy, dtype=np.float32)}
    for n in ((1000,) if smoke else (1000, 100_000)):
        obs = FleetObservation(step=7, hour=7.0, indoor_temp_c=rng.normal(19, 1, n),
                               outdoor_temp_c=rng.normal(-5, 5, n), price_cents_per_kwh=rng.uniform(1, 5, n),
                               state=np.zeros((n, 1)))
        for kind, fleet in fleets.items():
            batch_s = median_time(lambda obs=obs, fleet=fleet: fleet.decide(obs), 3 if smoke else 7)
            rows.append({"buildings": n, "dtype": kind, "decisions_per_s": n / batch_s,
                         "vs_one_at_a_time": one_s * n / batch_s})
    rows[0]["dtype"] = "float64"
    days = load_default_test_days()[: 5 if smoke else 90]
    loop_s = median_time(lambda: simulate_controller(single, days, PAPER), 1 if smoke else 3)
    batched_s = median_time(lambda: simulate_fleet(fleets["float64"], days, [PAPER]), 1 if smoke else 5)
    batched32_s = median_time(lambda: simulate_fleet(fleets["float32"], days, [PAPER]), 1 if smoke else 5)
    # The physics+prices inputs: each row's power to Tmin from its zone model, the day's price rows built at reset.
    pp_data = label_days(load_default_train_days()[: 5 if smoke else 60], PAPER, progress=False,
                         feature_set="physics+prices")
    pp = MLPPolicy(settings=TrainingSettings(max_epochs=2), feature_names=pp_data.feature_names).fit(
        pp_data.features(), pp_data.labels, groups=pp_data.groups, params=PAPER)
    pp_single = ImitationController(pp, fallback="none", params=PAPER)
    pp_fleet = ImitationFleet(pp, buildings=[PAPER])
    pp_loop_s = median_time(lambda: simulate_controller(pp_single, days, PAPER), 1 if smoke else 3)
    pp_batched_s = median_time(lambda: simulate_fleet(pp_fleet, days, [PAPER]), 1 if smoke else 5)
    return {"title": f"imitation decisions (numpy, {len(days)} test days in the closed loop)",
            "baseline": "one ImitationController.decide per building; simulate_controller day by day",
            "rows": rows,
            "closed_loop": {"days": len(days), "one_at_a_time_s": loop_s, "batched_s": batched_s,
                            "speedup": loop_s / batched_s, "batched_float32_s": batched32_s,
                            "speedup_float32": loop_s / batched32_s},
            "closed_loop_physics_prices": {"one_at_a_time_s": pp_loop_s, "batched_s": pp_batched_s,
                                           "speedup": pp_loop_s / pp_batched_s}}


def main() -> None:
    result = run()
    print(f"{result['title']}\n")
    print("| buildings | dtype | decisions per second | x one-at-a-time |\n|---:|---|---:|---:|")
    for r in result["rows"]:
        print(f"| {r['buildings']:,} | {r['dtype']} | {r['decisions_per_s']:,.0f} | {r['vs_one_at_a_time']:.0f} |")
    c = result["closed_loop"]
    print(f"\nclosed loop over {c['days']} days: one at a time {c['one_at_a_time_s'] * 1e3:.1f} ms, batched "
          f"{c['batched_s'] * 1e3:.1f} ms ({c['speedup']:.0f}x), batched float32 {c['batched_float32_s'] * 1e3:.1f} ms "
          f"({c['speedup_float32']:.0f}x)")
    c = result["closed_loop_physics_prices"]
    print(f"physics+prices inputs: one at a time {c['one_at_a_time_s'] * 1e3:.1f} ms, batched "
          f"{c['batched_s'] * 1e3:.1f} ms ({c['speedup']:.0f}x)")


if __name__ == "__main__":
    main()
