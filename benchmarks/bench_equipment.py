"""What real equipment costs the optimiser: ms per solve for the ideal heater, the heat pump and the on/off MILP.

Run: ``python -m benchmarks --only bench_equipment`` (several minutes). Every figure is
also a ratio to the paper's LP (ideal heater, one-node zone, hourly, 24 h) solved on the
same days in the same process. HiGHS runs single-threaded, with a MIP gap of 0 and a time
limit per solve (``TIME_LIMIT_S``); solves stopped by it are counted, and their time is
the limit (so the mean is then a lower bound).
"""

from __future__ import annotations

import time

import numpy as np

from hvacil import PAPER, load_default_test_days
from hvacil.data import hold_hourly
from hvacil.equipment import HeatPump, OnOffHeatPump, OnOffStatus
from hvacil.model import TwoNode
from hvacil.optimize import DayOptimizer, SolveStatus
from hvacil.params import Horizon

HOUSE = TwoNode(air_capacity_kwh_per_k=0.6, mass_capacity_kwh_per_k=8.0, air_mass_resistance_k_per_kw=0.3,
                air_outdoor_resistance_k_per_kw=4.0, efficiency=2.5, max_power_kw=15.0)
EQUIPMENT = {"ideal heater, LP": None, "heat pump, LP": HeatPump(capacity_scale=2.0),
             "on/off heat pump, MILP": OnOffHeatPump(capacity_scale=2.0)}
TIME_LIMIT_S = 30.0


def _inputs(days, hours: int, step_h: float, start: int):
    """Outdoor temperatures and prices of ``hours`` from 00:00 of consecutive days, held over the steps."""
    outdoor = np.concatenate([d.outdoor_temp_c for d in days])[start * 24:start * 24 + hours]
    price = np.concatenate([d.price_cents_per_kwh for d in days])[start * 24:start * 24 + hours]
    return hold_hourly(outdoor, step_h), hold_hourly(price, step_h)


def _solve_times(params, days, hours: int, cases: int) -> dict:
    optimizer = DayOptimizer(params, steps=int(round(hours / params.horizon.step_h)), time_limit_s=TIME_LIMIT_S,
                             accept_time_limit=True)
    times, stops, gaps = [], 0, []
    for i in range(cases):
        outdoor, price = _inputs(days, hours, params.horizon.step_h, 3 * i)
        start = time.perf_counter()
        schedule = optimizer.solve(outdoor, price, 20.0, initial_status=OnOffStatus())
        times.append(time.perf_counter() - start)
        stops += schedule.status is SolveStatus.TIME_LIMIT
        gaps.append(schedule.mip_gap)
    return {"ms_per_solve": 1e3 * float(np.mean(times)), "ms_max": 1e3 * float(np.max(times)),
            "time_limit_stops": int(stops), "solves": cases, "max_gap": float(np.max(gaps)),
            "binaries": optimizer.num_integer, "rows": optimizer.num_rows, "cols": optimizer.num_cols}


def _mpc_decision_ms(params, days, cases: int) -> float:
    """Mean time of one MPC re-plan from a measured state: the rest of the day from steps spread over it."""
    steps = params.horizon.steps
    at = np.linspace(0, steps - 1, 6).astype(int)
    optimizers = {k: DayOptimizer(params, steps=steps - k, time_limit_s=TIME_LIMIT_S, accept_time_limit=True)
                  for k in at}
    times = []
    for i in range(cases):
        outdoor, price = _inputs(days, 24, params.horizon.step_h, 3 * i)
        for k in at:
            start = time.perf_counter()
            optimizers[k].solve(outdoor[k:], price[k:], 20.0, initial_status=OnOffStatus(True, 1))
            times.append(time.perf_counter() - start)
    return 1e3 * float(np.mean(times))


def run(smoke: bool = False) -> dict:
    days = list(load_default_test_days())[:40]
    rows = []
    grid = [(z, s, h) for z in ("single zone", "two-node") for s in (1.0, 0.25) for h in (24, 48)]
    if smoke:
        grid = [("single zone", 1.0, 24)]
    baseline = None
    for zone_name, step_h, hours in grid:
        for name, equipment in EQUIPMENT.items():
            if smoke and equipment is not None and not equipment.on_off:
                continue
            zone = PAPER.zone if zone_name == "single zone" else HOUSE
            params = PAPER.replace(zone=zone, horizon=Horizon(mode="continuous", step_h=step_h))
            if equipment is not None:
                params = params.replace(equipment=equipment)
            mip = equipment is not None and equipment.on_off
            cases = (2 if smoke else (3 if step_h < 1 else 8)) if mip else (3 if smoke else 10)
            row = {"zone": zone_name, "step_h": step_h, "horizon_h": hours, "equipment": name,
                   **_solve_times(params, days, hours, cases)}
            if hours == 24:
                row["mpc_decision_ms"] = _mpc_decision_ms(params, days, 1 if smoke else (2 if mip else 4))
            if baseline is None:
                baseline = row["ms_per_solve"]
            row["vs_paper_lp"] = row["ms_per_solve"] / baseline
            rows.append(row)
    return {"title": "ms per solve by equipment, zone, step and horizon (HiGHS, one thread, MIP gap 0)",
            "baseline": "the paper's LP: ideal heater, single zone, 1 h, 24 h", "time_limit_s": TIME_LIMIT_S,
            "rows": rows}


def main() -> None:
    result = run()
    print(f"{result['title']}\n")
    print("| zone | step | horizon | equipment | binaries | ms per solve (max) | x paper LP | MPC decision [ms] |")
    print("|---|---:|---:|---|---:|---:|---:|---:|")
    for r in result["rows"]:
        stops = f", {r['time_limit_stops']} of {r['solves']} at the limit" if r["time_limit_stops"] else ""
        mpc = f"{r['mpc_decision_ms']:.1f}" if "mpc_decision_ms" in r else "—"
        print(f"| {r['zone']} | {r['step_h']:g} h | {r['horizon_h']} h | {r['equipment']} | {r['binaries']} | "
              f"{r['ms_per_solve']:.2f} ({r['ms_max']:.1f}{stops}) | {r['vs_paper_lp']:.0f} | {mpc} |")


if __name__ == "__main__":
    main()
