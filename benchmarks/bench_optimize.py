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


def run(smoke: bool = False, days_n: int = 90) -> dict:
    """Per-day solve time of each formulation; ratios against the modelling layer (or the fresh MILP)."""
    days = (list(load_default_test_days()) + list(load_default_train_days()))[: 5 if smoke else days_n]
    lp = DayOptimizer(PAPER, formulation="lp")
    milp = DayOptimizer(PAPER, formulation="milp")
    rows = []
    rows.append(("LP, one reused HiGHS model",) + time_per_day(lp.solve_day, days, repeat=1 if smoke else 5))
    rows.append(("MILP, one reused HiGHS model",) + time_per_day(milp.solve_day, days, repeat=1 if smoke else 2))
    rows.append(("MILP, HiGHS model built per day",)
                + time_per_day(lambda d: DayOptimizer(PAPER, formulation="milp").solve_day(d), days))
    notes = []
    try:
        import pulp

        solver = pulp.PULP_CBC_CMD(msg=False, gapRel=0, threads=1)
        rows.append(("MILP in PuLP + CBC (modelling layer)",)
                    + time_per_day(lambda d: solve_with_pulp(d, PAPER, solver), days))
    except ImportError:
        notes.append("PuLP not installed (pip install '.[bench]'): modelling-layer row skipped")
    # PuLP's model sums MOF_2 over slots 1..24 as the paper writes it: compare the paper's sum.
    reference = np.array([s.paper_objective_cents for s in rows[0][2]])
    baseline_name, baseline = rows[-1][0], rows[-1][1]
    out = []
    for name, ms, results in rows:
        objectives = np.array([r if isinstance(r, float) else r.paper_objective_cents for r in results])
        gap = float(np.max(np.abs(objectives - reference) / np.abs(reference)))
        if gap > 1e-6:
            raise SystemExit(f"{name}: objective differs from the LP by {gap:.1e} (relative)")
        out.append({"formulation": name, "ms_per_day": ms, "speedup_vs_baseline": baseline / ms,
                    "max_rel_objective_gap_vs_lp": gap})
    return {"title": f"day optimiser, {len(days)} real days, paper parameters", "baseline": baseline_name,
            "rows": out, "notes": notes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--days", type=int, default=90, help="number of real days (default 90)")
    args = parser.parse_args()
    result = run(days_n=args.days)
    cores = len(os.sched_getaffinity(0))
    print(f"{result['title']}, {cores} core(s) available to this process\n")
    for note in result["notes"]:
        print(note)
    baseline = result["baseline"].split(" (")[0]
    print(f"| formulation | ms per day | speed-up vs {baseline} | max rel. objective gap vs LP |")
    print("|---|---:|---:|---:|")
    for r in result["rows"]:
        print(f"| {r['formulation']} | {r['ms_per_day']:.3f} | {r['speedup_vs_baseline']:.1f}x | "
              f"{r['max_rel_objective_gap_vs_lp']:.1e} |")


if __name__ == "__main__":
    main()
