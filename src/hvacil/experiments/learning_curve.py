"""How much data a learned controller needs: imitation's test regret against the number of labelled training days
(and, from :mod:`hvacil.rl`, a deep-RL agent's against environment steps), written by ``hvacil learning-curve``.

A point of the imitation curve is ``n`` training days drawn as ``n / 7`` whole weeks (7
consecutive days; the last, short week where ``n`` is not a multiple of 7) at random with
the seed, labelled by the optimiser, augmented and trained as compare's richest variant
(``physics+prices`` inputs, cold spells, noisy prices and measurement noise;
``physics+schedule`` under a comfort schedule) with that seed, and run on the scenario's
test days. ``all`` is every training day. In continuous operation the labels chain from
one drawn week to the next (the state at the end of one is the start of the next), as
they chain over the year when every day is used.

An on/off heat pump's scenario runs its shipped variant instead (:mod:`hvacil.experiments.heat_pumps`): five
networks on the ``on-off`` inputs behind the comfort guard. Its MILP labels are expensive, so every training day is
labelled once (one chain, as compare labels it; cached with ``cache_dir``) and each point takes the drawn days'
rows of that chain.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .._version import __version__
from ..control.planning import reference_controller
from ..data import DaySet
from ..data.augment import augment_days
from ..errors import ConfigError
from ..evaluation.metrics import compute_metrics
from ..evaluation.report import pyplot, save_figure
from ..evaluation.simulation import simulate_controller
from ..files import write_json_atomic, write_text_atomic
from ..learning.labelling import label_days
from ..learning.network import TrainingSettings, train_policy
from .compare import COMPARE_SETTINGS, PHYSICS_PRICES_AUGMENT, richest_features
from ..optimize import needs_mip
from .controllers import build_controller
from .heat_pumps import ON_OFF_MEMBERS
from .scenario import Scenario

#: Training-day counts of the default curve ("all": every training day of the scenario).
DEFAULT_DAY_COUNTS = ("14", "28", "56", "112", "all")
WEEK = 7


def parse_day_counts(text: str) -> tuple[str, ...]:
    """``"14,28,all"``: positive day counts in increasing order, ``all`` last."""
    items = tuple(t.strip() for t in text.split(",") if t.strip())
    numbers = [t for t in items if t != "all"]
    if not items or any(not t.isdigit() or int(t) < 1 for t in numbers) or items.count("all") > 1 or (
            "all" in items and items[-1] != "all") or [int(t) for t in numbers] != sorted({int(t) for t in numbers}):
        raise ConfigError(f"{text!r}; allowed: increasing positive day counts, comma-separated, optionally "
                          "ending with 'all' (such as 14,28,56,112,all)")
    return items


def check_curve_request(scenario: Scenario, train: DaySet, day_counts: Sequence[str]) -> None:
    """Refuse, before any work, a scenario the curve does not run (an equipment study) or a day count beyond the
    scenario's training days (``train`` before :meth:`Scenario.select_training`)."""
    if scenario.equipment_study and not needs_mip(scenario.params):
        raise ConfigError(f"--scenario {scenario.name!r}: the learning curve runs on ideal-heater and on/off "
                          "heat-pump scenarios")
    have = len(scenario.select_training(train))
    too_many = [c for c in day_counts if c != "all" and int(c) > have]
    if too_many:
        raise ConfigError(f"--days {too_many[0]}: the scenario {scenario.name!r} has {have} training days")


def draw_weeks(days: DaySet, n: int, seed: int) -> DaySet:
    """``n`` of ``days`` as whole weeks drawn at random with ``seed`` (in date order; all of them if ``n`` covers
    them)."""
    if n >= len(days):
        return days
    weeks = [list(range(i, min(i + WEEK, len(days)))) for i in range(0, len(days), WEEK)]
    order = np.random.default_rng(seed).permutation(len(weeks))
    chosen: list[int] = []
    for w in order:
        chosen += weeks[w][:n - len(chosen)]
        if len(chosen) == n:
            break
    return DaySet(tuple(days[i] for i in sorted(chosen)), days.report)


def imitation_curve(scenario: Scenario, train: DaySet, test: DaySet, *, day_counts: Sequence[str] = DEFAULT_DAY_COUNTS,
                    seeds: Sequence[int] = (0,), settings: TrainingSettings = COMPARE_SETTINGS, cache_dir=None,
                    log: Callable[[str], None] | None = None) -> list[dict]:
    """One row per (day count, seed): days, seed, rows, labelling and training time [s], test regret [%]."""
    log = log or (lambda message: None)
    params = scenario.params
    check_curve_request(scenario, train, day_counts)
    train, test = scenario.select_training(train), scenario.select(test)
    on_off = needs_mip(params)
    features = "on-off" if on_off else richest_features(params)
    reference = simulate_controller(reference_controller(params, test), test, params, seed=0)
    year = None
    if on_off:  # every training day labelled once, one chain; the points take their days' rows
        start = time.perf_counter()
        year = label_days(train, params, feature_set=features, progress=False, cache_dir=cache_dir,
                          **scenario.labelling)
        log(f"[{scenario.name}] {len(train)} training days labelled in {time.perf_counter() - start:.0f} s")
    rows = []
    for count in day_counts:
        n = len(train) if count == "all" else int(count)
        for seed in seeds:
            subset = draw_weeks(train, n, seed)
            start = time.perf_counter()
            if year is not None:
                dataset = year.of_dates(subset.dates)
            else:
                dataset = label_days(augment_days(subset, PHYSICS_PRICES_AUGMENT, seed=seed), params,
                                     progress=False, feature_set=features, cache_dir=cache_dir)
            labelled = time.perf_counter()
            members = ON_OFF_MEMBERS if on_off else 1
            policy = train_policy(dataset, dataclasses.replace(settings, seed=seed, members=members))
            trained = time.perf_counter()
            controller = build_controller("imitation+safety" if on_off else "imitation", params, policy,
                                          name="imitation")
            run = simulate_controller(controller, test, params, seed=0)
            regret = float(compute_metrics(run, reference, params).objective_regret_pct)
            rows.append({"days": n, "seed": seed, "rows": len(dataset.table), "features": features,
                         "variant": (f"{ON_OFF_MEMBERS} networks + comfort guard, the year chain's labels" if on_off
                                     else "one network, augmented+noise"),
                         "label_node_limit": year.node_limit if year is not None else None,
                         "labelling_s": labelled - start, "train_wall_time_s": trained - labelled,
                         "test_regret_pct": regret})
            log(f"[{scenario.name}] imitation, {n} days, seed {seed}: regret {regret:.3f} % "
                f"({trained - start:.0f} s)")
    return rows


def _stats(values: list[float]) -> str:
    return f"{np.mean(values):.2f} ({np.min(values):.2f}-{np.max(values):.2f})"


def format_curve_tables(results: dict) -> str:
    """Markdown: per scenario, imitation's regret per day count and each agent's per checkpoint and chosen one."""
    blocks = []
    for name, block in results["scenarios"].items():
        lines = [f"### {name}", "", "| training days | seeds | imitation test regret [%], mean (min-max) | "
                                    "labelling + training [s], mean |", "|---:|---:|---:|---:|"]
        by_days: dict[int, list[dict]] = {}
        for row in block["imitation"]:
            by_days.setdefault(row["days"], []).append(row)
        for days, rows in by_days.items():
            lines.append(f"| {days} | {len(rows)} | {_stats([r['test_regret_pct'] for r in rows])} | "
                         f"{np.mean([r['labelling_s'] + r['train_wall_time_s'] for r in rows]):.0f} |")
        if block.get("agents"):
            lines += ["", "| agent | seed | environment steps | training [s] | checkpoint chosen on validation "
                          "[steps] | its test regret [%] | best test regret of any checkpoint [%] |",
                      "|---|---:|---:|---:|---:|---:|---:|"]
            for a in block["agents"]:
                chosen = next(c for c in a["curve"] if c["steps"] == a["chosen_checkpoint_steps"])
                best = min(c["test_regret_pct"] for c in a["curve"])
                lines.append(f"| {a['algorithm'].upper()} | {a['seed']} | {a['environment_steps']:,} | "
                             f"{a['train_wall_time_s']:.0f} | {a['chosen_checkpoint_steps']:,} | "
                             f"{chosen['test_regret_pct']:.2f} | {best:.2f} |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def plot_curves(results: dict, path: Path) -> Path:
    """Test regret (log) against labelled days (imitation) and against environment steps (agents), per scenario."""
    plt = pyplot()
    names = list(results["scenarios"])
    agents = any(results["scenarios"][n].get("agents") for n in names)  # a second column only where agents ran
    fig, axes = plt.subplots(len(names), 2 if agents else 1, figsize=(9.0 if agents else 4.8, 3.4 * len(names)),
                             squeeze=False)
    for row_axes, name in zip(axes, names):
        left = row_axes[0]
        block = results["scenarios"][name]
        by_seed: dict[int, list[dict]] = {}
        for row in block["imitation"]:
            by_seed.setdefault(row["seed"], []).append(row)
        for seed, rows in by_seed.items():
            left.plot([r["days"] for r in rows], [max(r["test_regret_pct"], 1e-3) for r in rows], "o-",
                      label=f"seed {seed}")
        left.set_xscale("log")
        counts = sorted({r["days"] for r in block["imitation"]})
        left.set_xticks(counts, [str(c) for c in counts])
        left.minorticks_off()
        left.set_yscale("log")
        left.set_xlabel("labelled training days")
        left.set_ylabel("test regret [%]")
        left.set_title(f"{name}: imitation", fontsize=9)
        left.legend(fontsize=7)
        if not agents:
            continue
        right = row_axes[1]
        for a in block.get("agents", []):
            right.plot([c["steps"] for c in a["curve"]], [max(c["test_regret_pct"], 1e-3) for c in a["curve"]],
                       label=f"{a['algorithm'].upper()} seed {a['seed']}")
        right.set_yscale("log")
        right.set_xlabel("environment steps (1 step = 1 h)")
        right.set_title(f"{name}: deep RL", fontsize=9)
        if block.get("agents"):
            right.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def write_curves(out: Path, results: dict) -> list[Path]:
    """results.json, tables.md and figures/learning_curve.png."""
    out = Path(out)
    payload = {"hvacil_version": __version__, **results}
    written = [write_json_atomic(out / "results.json", payload)]
    written.append(write_text_atomic(out / "tables.md", "# hvacil learning-curve\n\n" + format_curve_tables(results)
                                     + "\n"))
    written.append(plot_curves(results, out / "figures" / "learning_curve.png"))
    return written
