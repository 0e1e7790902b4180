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


def main() -> None:
    days = list(load_default_test_days())[:30]
    cases = {
        "single zone, 1 h (the paper)": PAPER,
        "two-node, 1 h": PAPER.replace(zone=HOUSE),
        "single zone, 15 min": PAPER.replace(horizon=Horizon(step_h=0.25)),
        "two-node, 15 min": PAPER.replace(zone=HOUSE, horizon=Horizon(step_h=0.25)),
    }
    rows = []
    for name, params in cases.items():
        lp = DayOptimizer(params)
        milp = DayOptimizer(params, formulation="milp")
        lp_s = best_of(lambda lp=lp: [lp.solve_day(d) for d in days]) / len(days)
        milp_s = best_of(lambda milp=milp: [milp.solve_day(d) for d in days[:10]], 1) / 10
        steps = params.horizon.steps * len(days)
        sim_s = best_of(lambda p=params: simulate_controller(GreedyController(p), days, p)) / steps
        rows.append({"case": name, "LP ms/day": lp_s * 1e3, "MILP ms/day": milp_s * 1e3,
                     "closed loop µs/step": sim_s * 1e6})
    table = pd.DataFrame(rows).set_index("case")
    base = table.iloc[0]
    print(f"{len(os.sched_getaffinity(0))} core(s) available; 30 test days; ratios to the first row\n")
    print("| case | LP [ms/day] | x | MILP [ms/day] | x | closed loop, greedy [µs/step] | x |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, r in table.iterrows():
        print(f"| {name} | {r['LP ms/day']:.3f} | {r['LP ms/day'] / base['LP ms/day']:.1f} | "
              f"{r['MILP ms/day']:.2f} | {r['MILP ms/day'] / base['MILP ms/day']:.1f} | "
              f"{r['closed loop µs/step']:.1f} | {r['closed loop µs/step'] / base['closed loop µs/step']:.2f} |")
    outdoor = hold_hourly(np.concatenate([d.outdoor_temp_c for d in load_default_test_days()[:21]]), 0.25)
    rng = np.random.default_rng(0)
    heat = np.repeat(rng.choice([0.0, 6.0], size=outdoor.size // 8), 8)
    frame = simulate_zone_log(HOUSE, outdoor, heat, step_h=0.25, start=pd.Timestamp("2017-01-01", tz="EST"),
                              noise_k=0.1, rng=rng)
    log = ZoneLog(pd.DatetimeIndex(pd.to_datetime(frame.timestamp)), 0.25, frame.indoor_temp_c.to_numpy(),
                  frame.outdoor_temp_c.to_numpy(), frame.heat_kw.to_numpy(), "benchmark")
    single_s = best_of(lambda: fit_zone(log, "single"), 1)
    double_s = best_of(lambda: fit_zone(log, "two-node"), 1)
    print(f"\nfit-zone on 21 days at 15 min: single zone {single_s:.2f} s, two-node {double_s:.2f} s "
          f"({double_s / single_s:.1f}x)")


if __name__ == "__main__":
    main()
