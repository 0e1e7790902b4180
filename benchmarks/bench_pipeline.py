"""Speed of the imitation pipeline: one policy decision against solving the day, and `hvacil reproduce` wall time.

Run: ``python benchmarks/bench_pipeline.py [--model policy.npz] [--skip-reproduce]``.
Without --model a policy is trained first (default settings). Times are wall clock in this process.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from hvacil import PAPER, DayOptimizer, load_default_test_days, load_default_train_days
from hvacil.control.base import Observation, day_context
from hvacil.control.imitation import ImitationController
from hvacil.learning.labelling import label_days
from hvacil.learning.network import MLPPolicy, TrainingSettings, combine_members, load_policy


def per_call_us(function, calls: int) -> float:
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6


def run(smoke: bool = False, model: str | None = None, reproduce: bool = True) -> dict:
    test = load_default_test_days()
    if model:
        policy = load_policy(model, PAPER)
    else:
        data = label_days(load_default_train_days()[: 20 if smoke else 306], PAPER, progress=False)
        settings = TrainingSettings(max_epochs=2) if smoke else TrainingSettings()
        start = time.perf_counter()
        policy = MLPPolicy(settings=settings).fit(data.features(), data.labels, groups=data.groups, params=PAPER)
        fit_s = time.perf_counter() - start
    x = np.array([-5.0, 19.0, 2.5, 7.0])
    numpy_us = per_call_us(lambda: policy.decide(x), 200 if smoke else 20000)
    ensemble = combine_members([policy] * 5)  # five members' work whatever their weights
    ensemble_us = per_call_us(lambda: ensemble.decide(x), 200 if smoke else 20000)
    row = x[None, :].copy()
    dense_us = per_call_us(lambda: ensemble.forward(row), 200 if smoke else 20000)

    # The in-process controller: its inputs from an observation, then the network. The physics+prices inputs
    # need the zone model's power to Tmin and the day's price rows (computed at reset).
    pp_data = label_days(load_default_train_days()[:5], PAPER, progress=False, feature_set="physics+prices")
    physics = MLPPolicy(settings=TrainingSettings(max_epochs=2), feature_names=pp_data.feature_names).fit(
        pp_data.features(), pp_data.labels, params=PAPER)
    context = day_context(test[0], PAPER.model.uniform_state(19.0), None, np.random.default_rng(0), PAPER)
    observation = Observation(hour=7, step=7, indoor_temp_c=19.0, outdoor_temp_c=-5.0, price_cents_per_kwh=2.5,
                              state=np.array([19.0]))
    closed_us = {}
    for label, p in (("paper", policy), ("physics+prices", physics)):
        controller = ImitationController(p, params=PAPER, fallback="none")
        controller.reset(context)
        closed_us[label] = per_call_us(lambda c=controller: c.decide(observation), 200 if smoke else 20000)

    import torch

    torch.set_num_threads(1)
    net_in = torch.tensor(((x - policy.input_mean_) / policy.input_scale_)[None, :], dtype=torch.float32)
    layers = []
    for i, (w, b) in enumerate(zip(policy.weights_, policy.biases_)):
        linear = torch.nn.Linear(*w.shape)
        linear.weight.data = torch.tensor(w.T, dtype=torch.float32)
        linear.bias.data = torch.tensor(b, dtype=torch.float32)
        layers.append(linear)
        if i < len(policy.weights_) - 1:
            layers.append(torch.nn.ReLU())
    net = torch.nn.Sequential(*layers).eval()

    def torch_decision():
        with torch.no_grad():
            return float(net(net_in)) * policy.output_scale_ + policy.output_mean_

    torch_us = per_call_us(torch_decision, 100 if smoke else 5000)
    days = test[:3] if smoke else test
    lp, milp = DayOptimizer(PAPER), DayOptimizer(PAPER, formulation="milp")
    lp_us = per_call_us(lambda: [lp.solve_day(d) for d in days], 1 if smoke else 3) / len(days)
    milp_us = per_call_us(lambda: [milp.solve_day(d) for d in days], 1) / len(days)
    rows = [{"step": name, "us_per_call": us, "vs_numpy_decision": us / numpy_us}
            for name, us in (("policy decision, numpy", numpy_us),
                             ("policy decision, torch (1 thread, no grad)", torch_us),
                             ("closed-loop decision, paper inputs (ImitationController)", closed_us["paper"]),
                             ("closed-loop decision, physics+prices inputs", closed_us["physics+prices"]),
                             ("5-network ensemble decision, numpy (members' blocks)", ensemble_us),
                             ("5-network ensemble, its dense matrices (batch predict, fleet, ONNX)", dense_us),
                             ("solve the day's LP (reused HiGHS model)", lp_us),
                             ("solve the day's MILP (reused HiGHS model)", milp_us))]
    result = {"title": "one decision against solving the day", "baseline": "policy decision, numpy", "rows": rows}
    if not model:
        result["training_s"] = fit_s
    if reproduce and not smoke:
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "hvacil.cli", "reproduce", "--quiet", "--out", out],
                           check=True, stdout=subprocess.DEVNULL)
            result["reproduce_wall_s"] = time.perf_counter() - start
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", help="a trained policy (.npz); default: train one now")
    parser.add_argument("--skip-reproduce", action="store_true", help="do not time `hvacil reproduce`")
    args = parser.parse_args()
    result = run(model=args.model, reproduce=not args.skip_reproduce)
    print(f"{len(os.sched_getaffinity(0))} core(s) available\n")
    print("| step | µs per call | numpy decision is faster by |")
    print("|---|---:|---:|")
    for r in result["rows"]:
        print(f"| {r['step']} | {r['us_per_call']:.1f} | {r['vs_numpy_decision']:.0f}x |")
    if "training_s" in result:
        print(f"\ntraining the paper network (default settings, 1 thread): {result['training_s']:.1f} s")
    if "reproduce_wall_s" in result:
        print(f"`hvacil reproduce` wall time: {result['reproduce_wall_s']:.1f} s")


if __name__ == "__main__":
    main()
