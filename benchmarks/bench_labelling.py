"""Labelling on Dask: throughput of the on/off heat pump's MILP labelling with one and two workers.

Run: ``python -m benchmarks --only bench_labelling`` (a few minutes). The house and unit
of the ``heat-pump-on-off`` scenario in the paper's convention (independent days, one
MILP each, one day per task). Baseline: the same days labelled in this process without
Dask. Each run includes starting and closing its LocalCluster. The data sets must be
identical. A last row labels the same days in process with each MILP stopped after the
packaged on/off scenarios' node limit (a different data set: the incumbents).
"""

from __future__ import annotations

import time

from hvacil import load_default_train_days
from hvacil.experiments.scenario import packaged_scenarios
from hvacil.learning.labelling import label_days
from hvacil.params import Horizon


def run(smoke: bool = False) -> dict:
    scenario = packaged_scenarios()["heat-pump-on-off"]
    params = scenario.params.replace(horizon=Horizon(mode="paper", step_h=1.0 if smoke else 0.25))
    days = list(load_default_train_days())[::12][: 3 if smoke else 24]
    timings, tables = {}, {}
    for label, workers, engine in (("in process", 1, "dask"), ("dask, 1 worker", 1, "dask-forced"),
                                   ("dask, 2 workers", 2, "dask")):
        if smoke and label == "dask, 1 worker":
            continue
        start = time.perf_counter()
        if engine == "dask-forced":  # a one-worker LocalCluster: what Dask itself costs
            from dask.distributed import LocalCluster

            with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
                data = label_days(days, params, feature_set="on-off", progress=False,
                                  scheduler=cluster.scheduler_address)
        else:
            data = label_days(days, params, feature_set="on-off", progress=False, workers=workers, engine=engine)
        timings[label] = time.perf_counter() - start
        tables[label] = data.table
    identical = all(t.equals(tables["in process"]) for t in tables.values())
    if not identical:
        raise AssertionError("labelled data sets differ between worker counts")
    # Node-limited labels (another data set: each day's incumbent after that many branch-and-bound nodes)
    start = time.perf_counter()
    label_days(days, params, feature_set="on-off", progress=False, node_limit=scenario.label_node_limit)
    timings[f"in process, node limit {scenario.label_node_limit}"] = time.perf_counter() - start
    base = timings["in process"]
    return {"title": f"labelling {len(days)} on/off heat-pump days (MILP, {params.horizon.step_h:g} h steps)",
            "baseline": "in process, no Dask", "identical": identical,
            "rows": [{"run": k, "s": v, "days_per_s": len(days) / v, "throughput_vs_baseline": base / v}
                     for k, v in timings.items()]}


def main() -> None:
    result = run()
    print(result["title"])
    for r in result["rows"]:
        print(f"  {r['run']}: {r['s']:.1f} s, {r['days_per_s']:.2f} days/s, {r['throughput_vs_baseline']:.2f}x")


if __name__ == "__main__":
    main()
