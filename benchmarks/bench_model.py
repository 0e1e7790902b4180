"""Cost of the building-model seam: solving and simulating other houses and steps, against the paper's house.

Run: ``python benchmarks/bench_model.py`` (about a minute). Every figure is a ratio to a
baseline run in the same process: the paper's one-node zone, hourly, on the same days.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pandas as pd

from hvacil import PAPER, DayOptimizer, load_default_test_days
from hvacil.control import GreedyController
from hvacil.evaluation.simulation import simulate_controller
from hvacil.fitting import fit_zone, simulate_zone_log
from hvacil.data import ZoneLog, hold_hourly
from hvacil.model import TwoNode
from hvacil.params import Horizon

HOUSE = TwoNode(air_capacity_kwh_per_k=0.6, mass_capacity_kwh_per_k=8.0, air_mass_resistance_k_per_kw=0.3,
                air_outdoor_resistance_k_per_kw=4.0, efficiency=2.5, max_power_kw=15.0)


def best_of(function, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def run(smoke: bool = False) -> dict:
    days = list(load_default_test_days())[: 3 if smoke else 30]
    cases = {
        "single zone, 1 h (the paper)": PAPER,
        "two-node, 1 h": PAPER.replace(zone=HOUSE),
        "single zone, 15 min": PAPER.replace(horizon=Horizon(step_h=0.25)),
        "two-node, 15 min": PAPER.replace(zone=HOUSE, horizon=Horizon(step_h=0.25)),
    }
    repeats = 1 if smoke else 3
    rows = []
    for name, params in cases.items():
        lp = DayOptimizer(params)
        milp = DayOptimizer(params, formulation="milp")
        milp_days = days[:2] if smoke else days[:10]
        lp_s = best_of(lambda lp=lp: [lp.solve_day(d) for d in days], repeats) / len(days)
        milp_s = best_of(lambda milp=milp, few=milp_days: [milp.solve_day(d) for d in few], 1) / len(milp_days)
        steps = params.horizon.steps * len(days)
        sim_s = best_of(lambda p=params: simulate_controller(GreedyController(p), days, p), repeats) / steps
        rows.append({"case": name, "lp_ms_per_day": lp_s * 1e3, "milp_ms_per_day": milp_s * 1e3,
                     "closed_loop_us_per_step": sim_s * 1e6})
    base = rows[0]
    for r in rows:
        for key in ("lp_ms_per_day", "milp_ms_per_day", "closed_loop_us_per_step"):
            r[key + "_ratio"] = r[key] / base[key]
    outdoor = hold_hourly(np.concatenate([d.outdoor_temp_c for d in load_default_test_days()[: 5 if smoke else 21]]),
                          0.25)
    rng = np.random.default_rng(0)
    heat = np.repeat(rng.choice([0.0, 6.0], size=outdoor.size // 8), 8)
    frame = simulate_zone_log(HOUSE, outdoor, heat, step_h=0.25, start=pd.Timestamp("2017-01-01", tz="EST"),
                              noise_k=0.1, rng=rng)
    log = ZoneLog(pd.DatetimeIndex(pd.to_datetime(frame.timestamp)), 0.25, frame.indoor_temp_c.to_numpy(),
                  frame.outdoor_temp_c.to_numpy(), frame.heat_kw.to_numpy(), "benchmark")
    single_s = best_of(lambda: fit_zone(log, "single"), 1)
    double_s = best_of(lambda: fit_zone(log, "two-node"), 1)
    return {"title": f"zone models and steps, {len(days)} test days", "baseline": rows[0]["case"], "rows": rows,
            "fit_zone": {"days": outdoor.size / 96, "single_s": single_s, "two_node_s": double_s,
                         "ratio": double_s / single_s}}


def main() -> None:
    result = run()
    print(f"{len(os.sched_getaffinity(0))} core(s) available; {result['title']}; ratios to the first row\n")
    print("| case | LP [ms/day] | x | MILP [ms/day] | x | closed loop, greedy [µs/step] | x |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in result["rows"]:
        print(f"| {r['case']} | {r['lp_ms_per_day']:.3f} | {r['lp_ms_per_day_ratio']:.1f} | "
              f"{r['milp_ms_per_day']:.2f} | {r['milp_ms_per_day_ratio']:.1f} | "
              f"{r['closed_loop_us_per_step']:.1f} | {r['closed_loop_us_per_step_ratio']:.2f} |")
    f = result["fit_zone"]
    print(f"\nfit-zone on {f['days']:.0f} days at 15 min: single zone {f['single_s']:.2f} s, two-node "
          f"{f['two_node_s']:.2f} s ({f['ratio']:.1f}x)")


if __name__ == "__main__":
    main()
