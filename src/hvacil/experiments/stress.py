"""The stress suite: every controller on days built from the packaged real data to lie outside the training data.

Each case starts from the default test days (Detroit, January-March 2017, with the
2020 day-ahead prices of the same dates) or the same dates in another city of the
packaged Kaggle file, and changes one thing:

===========================  ==================================================================
case                         what changes
===========================  ==================================================================
``test days``                nothing (the reference)
``colder -10 K``             every outdoor temperature 10 K lower
``colder -20 K``             20 K lower (Detroit's coldest test hour becomes about -38 °C)
``warmer +5 K``              5 K higher
``Chicago``, ``Toronto``     that city's temperatures of the same dates (Kaggle file)
``price spikes``             each day, two consecutive hours at a random start cost 6-12 times the
                             day's mean price (real-time prices reach about 44 cents/kWh)
``negative prices``          each day, three consecutive hours starting between 00:00 and 05:00
                             cost -2 to -20 cents/kWh (real-time prices reach about -21)
``real-time-like``           prices times log-normal noise (sigma 0.35) per hour, with the spikes
                             and the negative hours above on alternate days
``prices x3``                every price three times higher (cost weighs more against comfort)
``real-time-like B``         the day's deviations from its mean price 2.5 times larger, plus noise
                             (sigma 0.3 x the mean, at least 0.2 x the mean); on a quarter of the days
                             one hour at 10-20 x the mean, on another quarter 2-4 negative hours
                             (-15 to -0.5 cents/kWh) starting 10:00-13:00 (solar-like)
``shuffled prices``          each day gets another test day's prices times a slow random walk
                             (log steps sigma 0.12 per hour), a 4-hour evening surge at 2-4 x on a
                             third of the days
``household flat``           a household's flat tariff: 25 cents/kWh every hour
``household time-of-use``    a household's time-of-use tariff: 20 cents/kWh 00-07 h, 27 07-17 h and
                             21-24 h, 35 17-21 h (``HOUSEHOLD_TARIFFS``)
``household dynamic``        a household's dynamic tariff: the day-ahead price plus a 15 cents/kWh
                             network charge, plus 19 % tax (about 20 cents/kWh on average)
``... -10 K``, ``-20 K``     each household tariff on the colder cases' temperatures
===========================  ==================================================================

For a unit that cools (``equipment.cools``) three hot cases run on the packaged summer test days
(Detroit, July-August 2017, with the 2020 prices of the same dates), and the networks train on
every packaged month (``load_split("train", "year")``):

===========================  ==================================================================
``summer test days``         the summer test days, unchanged (the hot cases' reference)
``heat wave +5 K``           every outdoor temperature 5 K higher
``Greensboro NC``            a typical meteorological year of Greensboro, North Carolina (NREL's
                             TMY3, pvlib's sample data) on the same dates and hours
``Miami FL``                 the same for Miami, Florida (TMY2): warm nights, 28 °C on average
===========================  ==================================================================

``real-time-like B`` and ``shuffled prices`` are of no family the augmentation of
training days draws from (:mod:`hvacil.data.augment`); the other price cases share the
generators of ``--augment prices``, and the household cases' levels those of ``--augment
levels``, and are easier for a network trained on them.

The injected values are drawn from ``numpy.random.default_rng(seed)``; a case is
the same every run with the same seed.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .._version import __version__
from ..data import DaySet, load_default_test_days, load_default_train_days
from ..data.augment import augment_days, map_prices, shift_temperatures, with_negative_hours, with_spike
from ..data.days import TMY_SITES, load_kaggle_city_days, load_split, load_tmy_days
from ..data.gains import apply_site
from ..data.tariffs import apply_tariff
from ..errors import ConfigError
from ..files import write_json_atomic, write_text_atomic
from ..learning.labelling import label_days
from ..learning.network import MLPPolicy, TrainingSettings, train_policy
from ..params import Parameters
from ..tariff import Tariff, TariffPeriod
from ..control.imitation import ImitationController
from .controllers import build_controllers, needs_policy
from .reproduce import Evaluation, evaluate_controllers

_LOG = logging.getLogger(__name__)

STRESS_CASES = {
    "test days": "the default test days, unchanged",
    "colder -10 K": "outdoor temperatures 10 K lower",
    "colder -20 K": "outdoor temperatures 20 K lower",
    "warmer +5 K": "outdoor temperatures 5 K higher",
    "Chicago": "Chicago's temperatures of the same dates (Kaggle file)",
    "Toronto": "Toronto's temperatures of the same dates (Kaggle file)",
    "price spikes": "two hours a day at 6-12 x the day's mean price",
    "negative prices": "three night hours a day at -2 to -20 cents/kWh",
    "real-time-like": "hourly log-normal price noise; spikes and negative hours on alternate days",
    "prices x3": "every price x3",
    "real-time-like B": "day-ahead deviations x2.5 plus noise; one-hour 10-20 x spikes or negative afternoon hours",
    "shuffled prices": "another test day's prices, a slow random walk, an evening surge on a third of the days",
}
#: Household tariffs (20-35 cents/kWh, 5-15 x the packaged day-ahead level) for the ``household`` cases.
HOUSEHOLD_TARIFFS = {
    "flat": Tariff(energy="flat", flat_cents_per_kwh=25.0),
    "time-of-use": Tariff(energy="time-of-use", periods=(
        TariffPeriod(start_hour=0, end_hour=7, cents_per_kwh=20.0),
        TariffPeriod(start_hour=7, end_hour=17, cents_per_kwh=27.0),
        TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=35.0),
        TariffPeriod(start_hour=21, end_hour=24, cents_per_kwh=27.0))),
    "dynamic": Tariff(network_cents_per_kwh=15.0, tax_percent=19.0),
}
_HOUSEHOLD_SHIFTS = {"": 0.0, " -10 K": -10.0, " -20 K": -20.0}
STRESS_CASES.update({f"household {kind}{shift}": f"{HOUSEHOLD_TARIFFS[kind].describe()}"
                     + (f", outdoor temperatures {-kelvin:g} K lower" if kelvin else "")
                     for shift, kelvin in _HOUSEHOLD_SHIFTS.items() for kind in HOUSEHOLD_TARIFFS})
#: The cases on the packaged summer test days, for a unit that cools.
HOT_CASES = {"summer test days": "the packaged summer test days (July-August 2017), unchanged",
             "heat wave +5 K": "summer test days, outdoor temperatures 5 K higher",
             **{site: f"{site}'s typical meteorological year ({TMY_SITES[site][1].upper()}, pvlib's sample data) on "
                      "the summer test days' dates and prices" for site in TMY_SITES}}
STRESS_CASES.update(HOT_CASES)
#: The controllers of the stress table (specs of :mod:`hvacil.experiments.controllers`).
STRESS_CONTROLLERS = ("imitation", "imitation-unguarded", "greedy", "thermostat", "mpc:ar1-daily-high",
                      "forecast-milp")
#: The policies ``hvacil stress`` trains when given none: the paper's network, and the variant that holds up.
DEFAULT_VARIANTS = {"paper": ("paper", ()), "physics, augmented": ("physics", ("cold", "prices")),
                    "physics+prices, augmented+noise": ("physics+prices", ("cold", "prices", "noise")),
                    # household price levels too: what a policy for a household tariff is trained on
                    "physics+prices, augmented+noise+levels": ("physics+prices", ("cold", "prices", "noise", "levels"))}


def train_variants(params: Parameters, settings: TrainingSettings, variants: Mapping[str, tuple] = DEFAULT_VARIANTS,
                   seed: int = 0, log: Callable[[str], None] | None = None) -> dict[str, MLPPolicy]:
    """Label the default training days (every packaged month for a unit that cools), with the variant's
    augmentation, and train each variant's network."""
    log = log or _LOG.info
    # every packaged month for a unit that cools (the hot cases are summer days); the household's prices and sun
    raw = load_split("train", "year") if params.equipment.cools else load_default_train_days()
    train = apply_site(raw, params)
    out = {}
    for label, (feature_set, augment) in variants.items():
        start = time.perf_counter()
        days = augment_days(train, augment, seed=seed) if augment else train
        dataset = label_days(days, params, feature_set=feature_set)
        out[label] = train_policy(dataset, settings)
        log(f"[{label}] {feature_set} inputs, {len(days)} training days"
            + (f" ({len(train)} + {len(days) - len(train)} augmented: {', '.join(augment)})" if augment else "")
            + f", trained in {time.perf_counter() - start:.0f} s")
    return out


def _case(name: str, base: DaySet, rng: np.random.Generator) -> DaySet:
    if name in ("test days", "summer test days"):
        return base
    if name == "heat wave +5 K":
        return shift_temperatures(base, 5.0)
    if name in TMY_SITES:
        return load_tmy_days(name, base)
    if name.startswith("household "):
        for shift, kelvin in _HOUSEHOLD_SHIFTS.items():
            for kind, tariff in HOUSEHOLD_TARIFFS.items():
                if name == f"household {kind}{shift}":
                    return apply_tariff(shift_temperatures(base, kelvin) if kelvin else base, tariff)
    shifts = {"colder -10 K": -10.0, "colder -20 K": -20.0, "warmer +5 K": 5.0}
    if name in shifts:
        return shift_temperatures(base, shifts[name])
    if name in ("Chicago", "Toronto"):
        return load_kaggle_city_days(name, base.dates[0], base.dates[-1])
    if name == "price spikes":
        return map_prices(base, lambda i, p: with_spike(p, rng))
    if name == "negative prices":
        return map_prices(base, lambda i, p: with_negative_hours(p, rng))
    if name == "real-time-like":
        def real_time(i, p):
            noisy = p * rng.lognormal(0.0, 0.35, size=p.size)
            return with_spike(noisy, rng) if i % 2 == 0 else with_negative_hours(noisy, rng)
        return map_prices(base, real_time)
    if name == "real-time-like B":
        def amplified(i, p):
            mean = p.mean()
            out = np.maximum(mean + 2.5 * (p - mean) + rng.normal(0.0, 0.3 * mean, p.size), 0.2 * mean)
            u = rng.random()
            if u < 0.25:
                out[int(rng.integers(6, 22))] = mean * rng.uniform(10.0, 20.0)
            elif u < 0.5:
                start, hours = int(rng.integers(10, 14)), int(rng.integers(2, 5))
                out[start:start + hours] = rng.uniform(-15.0, -0.5, hours)
            return out
        return map_prices(base, amplified)
    if name == "shuffled prices":
        every = np.stack([d.price_cents_per_kwh for d in base])

        def shuffled(i, p):
            out = every[int(rng.integers(0, len(every)))] * np.exp(np.cumsum(rng.normal(0.0, 0.12, p.size)))
            if rng.random() < 1.0 / 3.0:
                start = int(rng.integers(15, 19))
                out[start:start + 4] *= rng.uniform(2.0, 4.0)
            return out
        return map_prices(base, shuffled)
    return map_prices(base, lambda i, p: 3.0 * p)  # prices x3


def make_stress_cases(names: Sequence[str] | None = None, seed: int = 0, cools: bool = False) -> dict[str, DaySet]:
    """The stress cases by name, built from the packaged data: all of :data:`STRESS_CASES` by default, the hot ones
    (:data:`HOT_CASES`, on the summer test days) only for a unit that ``cools``."""
    names = [n for n in STRESS_CASES if cools or n not in HOT_CASES] if names is None else list(names)
    unknown = [n for n in names if n not in STRESS_CASES]
    if unknown:
        raise ConfigError(f"unknown stress case(s) {', '.join(map(repr, unknown))}; allowed: "
                          f"{', '.join(STRESS_CASES)}")
    hot = [n for n in names if n in HOT_CASES]
    if hot and not cools:
        raise ConfigError(f"stress case(s) {', '.join(map(repr, hot))} need a unit that cools (the equipment of "
                          "--params heats only: on summer days it has nothing to do)")
    base, summer = load_default_test_days(), load_split("test", "summer") if hot else None
    return {name: _case(name, summer if name in HOT_CASES else base, np.random.default_rng([seed, index]))
            for index, name in enumerate(STRESS_CASES) if name in names}


@dataclass(frozen=True, slots=True)
class StressResult:
    """Every controller on every stress case, and how often each network met inputs it was not trained on."""

    evaluations: dict[str, Evaluation]
    ood_steps: dict[str, dict[str, int]]
    seed: int
    wall_time_s: dict[str, float] = field(default_factory=dict)

    def regret_table(self):
        """Objective regret [%] against the optimum: one row per controller, one column per case."""
        import pandas as pd

        return pd.DataFrame({case: {n: m.objective_regret_pct for n, m in e.metrics.items() if n != "optimum"}
                             for case, e in self.evaluations.items()})


def run_stress(policies: Mapping[str, MLPPolicy] | MLPPolicy | None, params: Parameters, cases: dict[str, DaySet],
               *, controllers: Sequence[str] = STRESS_CONTROLLERS, seed: int = 0,
               log: Callable[[str], None] | None = None) -> StressResult:
    """Evaluate ``controllers`` on each case against its perfect-information optimum.

    ``policies`` maps a label to a trained policy (one policy alone needs no label);
    the imitation specs run once per policy, the other controllers once.
    """
    log = log or _LOG.info
    if policies is None or isinstance(policies, MLPPolicy):
        policies = {None: policies}
    imitation = [s for s in controllers if needs_policy([s])]
    others = [s for s in controllers if not needs_policy([s])]
    evaluations, ood, times = {}, {}, {}
    for name, days in cases.items():
        start = time.perf_counter()
        built: dict = {}
        for label, policy in policies.items():  # fresh controllers: each counts its own out-of-range steps
            if imitation:
                built.update(build_controllers(imitation, params, policy, policy_label=label))
        built.update(build_controllers(others, params))
        evaluations[name] = evaluate_controllers(built, days, params, seed=seed)
        guarded = {n: getattr(c, "inner", c) for n, c in built.items()}
        ood[name] = {n: c.ood_steps for n, c in guarded.items() if isinstance(c, ImitationController)}
        times[name] = time.perf_counter() - start
        log(f"[{name}] {len(days)} days, {times[name]:.1f} s: " + ", ".join(
            f"{n} {m.objective_regret_pct:.2f} %" for n, m in evaluations[name].metrics.items() if n != "optimum"))
    return StressResult(evaluations, ood, seed, times)


def format_stress_table(result: StressResult) -> str:
    """The regret table as Markdown (a row per controller, a column per case), then each network's
    out-of-range steps per case."""
    table = result.regret_table()
    cases = list(table.columns)
    lines = ["| controller | " + " | ".join(cases) + " |", "|---|" + "---:|" * len(cases)]
    for controller, row in table.iterrows():
        lines.append(f"| {controller} | " + " | ".join(f"{v:.2f}" for v in row) + " |")
    first = next(iter(result.ood_steps.values()))
    guarded = [n for n in first if "(unguarded)" not in n]
    if guarded:
        steps = {case: e.results["optimum"].power_kw.size for case, e in result.evaluations.items()}
        lines += ["", "Steps with an input outside the trained range or on a day outside the training days' price "
                  "regime (the greedy rule decided there):", "",
                  "| network | " + " | ".join(cases) + " |", "|---|" + "---:|" * len(cases)]
        for n in guarded:
            lines.append(f"| {n} | " + " | ".join(f"{result.ood_steps[c][n]} of {steps[c]}" for c in cases) + " |")
    return "\n".join(lines)


def write_stress(out: Path, result: StressResult, inputs: dict | None = None) -> list[Path]:
    """results.json and tables.md of a stress run into ``out``."""
    out = Path(out)
    payload = {"hvacil_version": __version__, "seed": result.seed, "case_definitions": STRESS_CASES,
               "cases": {case: {"methods": {n: m.to_dict() for n, m in e.metrics.items()},
                                "ood_steps": result.ood_steps[case], "days": len(e.results["optimum"].dates),
                                "wall_time_s": result.wall_time_s.get(case)}
                         for case, e in result.evaluations.items()}}
    if inputs is not None:
        payload["inputs"] = inputs
    text = "\n".join(["# hvacil stress suite", "", f"Objective regret [%] against the perfect-information optimum "
                      f"of each case; seed {result.seed}.", "", format_stress_table(result), "",
                      "| case | what changes |", "|---|---|",
                      *[f"| {k} | {v} |" for k, v in STRESS_CASES.items() if k in result.evaluations], ""])
    return [write_json_atomic(out / "results.json", payload), write_text_atomic(out / "tables.md", text)]
