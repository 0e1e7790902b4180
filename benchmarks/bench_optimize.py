"""Speed of the day optimiser: reused LP, reused MILP, MILP built afresh, and the MILP in PuLP + CBC.

Run: ``python benchmarks/bench_optimize.py [--days N]`` (needs the ``bench`` extra for PuLP).
All times are wall-clock per day in this one process; ratios are against the PuLP model.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from hvacil import PAPER, DayOptimizer, load_default_test_days, load_default_train_days


def solve_with_pulp(day, params, solver):
    """The paper's MILP (MOF_2 with w_sum..cons_x_3) written independently in PuLP."""
    import pulp

    zone, comfort, alpha = params.zone, params.comfort, params.alpha_cents_per_kh
    n = day.hours
    model = pulp.LpProblem("day", pulp.LpMinimize)
    p = [pulp.LpVariable(f"p{t}", 0, zone.max_power_kw) for t in range(n)]
    temp = [pulp.LpVariable(f"T{t}") for t in range(n + 1)]
    w = [[pulp.LpVariable(f"w{i}_{t}", cat="Binary") for t in range(n)] for i in range(3)]
    x = [[pulp.LpVariable(f"x{i}_{t}") for t in range(n)] for i in range(3)]
    model += (pulp.lpSum(p[t] * float(day.price_cents_per_kwh[t]) for t in range(n))
              + alpha * pulp.lpSum(comfort.lower_c * w[0][t] - x[0][t] + x[2][t] - comfort.upper_c * w[2][t]
                                   for t in range(n)))
    model += temp[0] == float(day.outdoor_temp_c[0])
    for t in range(n):
        model += temp[t + 1] == zone.inertia * temp[t] + (1 - zone.inertia) * (
            float(day.outdoor_temp_c[t]) + zone.efficiency * p[t] / zone.conductance_kw_per_k)
        model += w[0][t] + w[1][t] + w[2][t] == 1
        model += x[0][t] + x[1][t] + x[2][t] == temp[t]
        model += x[0][t] >= -1000 * w[0][t]
        model += x[0][t] <= comfort.lower_c * w[0][t]
        model += x[1][t] >= comfort.lower_c * w[1][t]
        model += x[1][t] <= comfort.upper_c * w[1][t]
        model += x[2][t] >= comfort.upper_c * w[2][t]
        model += x[2][t] <= 1000 * w[2][t]
    status = model.solve(solver)
    if pulp.LpStatus[status] != "Optimal":
        raise RuntimeError(f"PuLP/CBC status {pulp.LpStatus[status]} on {day.date}")
    return pulp.value(model.objective)


def time_per_day(function, days, repeat=1):
    best = np.inf
    results = None
    for _ in range(repeat):
        start = time.perf_counter()
        results = [function(day) for day in days]
        best = min(best, time.perf_counter() - start)
    return best / len(days) * 1e3, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--days", type=int, default=90, help="number of real days (default 90)")
    args = parser.parse_args()
    days = (list(load_default_test_days()) + list(load_default_train_days()))[: args.days]
    lp = DayOptimizer(PAPER, formulation="lp")
    milp = DayOptimizer(PAPER, formulation="milp")
    rows = []
    rows.append(("LP, one reused HiGHS model",) + time_per_day(lp.solve_day, days, repeat=5))
    rows.append(("MILP, one reused HiGHS model",) + time_per_day(milp.solve_day, days, repeat=2))
    rows.append(("MILP, HiGHS model built per day",)
                + time_per_day(lambda d: DayOptimizer(PAPER, formulation="milp").solve_day(d), days))
    try:
        import pulp

        solver = pulp.PULP_CBC_CMD(msg=False, gapRel=0, threads=1)
        rows.append(("MILP in PuLP + CBC (modelling layer)",)
                    + time_per_day(lambda d: solve_with_pulp(d, PAPER, solver), days))
    except ImportError:
        print("PuLP not installed (pip install '.[bench]'): modelling-layer row skipped")
    reference = np.array([s.objective_cents for s in rows[0][2]])
    baseline = rows[-1][1]
    cores = len(os.sched_getaffinity(0))
    print(f"{len(days)} real days, paper parameters, {cores} core(s) available to this process\n")
    print(f"| formulation | ms per day | speed-up vs {rows[-1][0].split(' (')[0]} | max rel. objective gap vs LP |")
    print("|---|---:|---:|---:|")
    for name, ms, results in rows:
        objectives = np.array([r if isinstance(r, float) else r.objective_cents for r in results])
        gap = np.max(np.abs(objectives - reference) / np.abs(reference))
        print(f"| {name} | {ms:.3f} | {baseline / ms:.1f}x | {gap:.1e} |")
        if gap > 1e-6:
            raise SystemExit(f"{name}: objective differs from the LP by {gap:.1e} (relative)")


if __name__ == "__main__":
    main()
