"""The comparison on real equipment: heat pumps, where the optimum may be a MILP that takes seconds per day."""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numpy as np

from ..control.base import Controller
from ..data import DaySet
from ..data.augment import ROBUST_AUGMENT, augment_days
from ..forecasts import AR1_LEVELS
from ..learning.dagger import run_dagger
from ..learning.labelling import label_days
from ..learning.network import TrainingSettings, train_policy
from ..optimize import needs_mip
from .controllers import build_controller, build_controllers
from .reproduce import ScenarioOutcome, evaluate_controllers
from .scenario import Scenario

#: The forecast every forecast-based controller of these scenarios gets (BOPTEST-like AR(1), medium).
EQUIPMENT_FORECAST = AR1_LEVELS["medium"]
IMITATION_ON_OFF = "imitation (+prices, on/off state) + feasibility"
IMITATION_ON_OFF_GUARD = "imitation (+prices, on/off state) + comfort guard"
#: Networks in the ensemble row of an on/off scenario (seeds seed .. seed + 4).
ON_OFF_MEMBERS = 5
IMITATION_ON_OFF_ENSEMBLE = f"imitation, {ON_OFF_MEMBERS} networks (+prices, on/off state) + comfort guard"
IMITATION_PRICES = "imitation (+prices, DAgger) + feasibility"
IMITATION_PAPER_FEASIBLE = "imitation (paper inputs) + feasibility"
#: Where a modulating unit also cools: the DAgger network behind the comfort projection, and a network that also
#: sees the day's later outdoor temperatures (the forecast the forecast-based controllers get) behind it; a summer
#: plan depends on the afternoon's heat, which the measurements of the night do not tell.
IMITATION_PRICES_SAFE = "imitation (+prices, DAgger) + safety"
IMITATION_FORECAST_SAFE = f"imitation (+prices+forecast {EQUIPMENT_FORECAST.name}, augmented+noise) + safety"


def equipment_baselines(scenario: Scenario) -> dict[str, Controller]:
    """MPC (MILP, and for an on/off unit its LP relaxation with repair) and the rules, each with a feasibility layer;
    for an on/off unit also the rules behind the comfort guard."""
    params = scenario.params
    f = EQUIPMENT_FORECAST.name
    if needs_mip(params):  # an on/off unit: MILP-MPC, its LP relaxation with repair, the guarded rules
        specs = {f"mpc:{f}+feasibility": f"MILP-MPC ({f})", f"mpc-relaxed:{f}+feasibility":
                 f"LP-relaxation MPC + repair ({f})"}
    else:
        specs = {"mpc:perfect": "MPC (perfect forecast)", f"mpc:{f}": f"MPC ({f})"}
    specs.update({"thermostat+feasibility": "thermostat (hysteresis)", "greedy+feasibility": "greedy one-step"})
    if needs_mip(params):
        specs.update({"thermostat+safety": "thermostat (hysteresis) + comfort guard",
                      "greedy+safety": "greedy one-step + comfort guard"})
    return build_controllers(list(specs), params, names=specs, mpc_time_limit_s=scenario.mpc_time_limit_s)


def run_equipment_scenario(scenario: Scenario, train: DaySet, test: DaySet, validation: DaySet, *,
                           settings: TrainingSettings, dagger_iterations: int, seed: int, progress: bool,
                           log: Callable[[str], None], dagger_warm_epochs: int = 50, cache_dir=None,
                           labelling_workers: int = 1):
    """Train imitation for a heat-pump scenario and evaluate every controller against the optimum.

    A modulating heat pump keeps the problem an LP: the imitation variants are those of
    the ideal heater (paper inputs; prices with DAgger). An on/off unit makes each day a
    MILP: the network gets the ``on-off`` inputs (the prices, the zone's mass node, the
    unit's state and time since it switched), is trained on the MILP optimum's
    trajectories (DAgger would need one MILP per visited step: not run), and acts through
    the feasibility layer, alone and with the comfort guard. The reference is the
    perfect-information optimum of each day.
    """
    start = time.perf_counter()
    params = scenario.params
    train, test, validation = scenario.select_training(train), scenario.select(test), scenario.select(validation)
    log(f"[{scenario.name}] {len(train)} training, {len(test)} test days")
    on_off = needs_mip(params)  # the on/off unit's variants: its state as inputs, MILP labels
    t0 = time.perf_counter()
    history: list[dict] = []
    best = 0
    if on_off:
        data = label_days(train, params, feature_set="on-off", progress=progress, cache_dir=cache_dir,
                          workers=labelling_workers, **scenario.labelling)
        label_s = time.perf_counter() - t0
        policy = train_policy(data, settings)
        ensemble = train_policy(data, dataclasses.replace(settings, members=ON_OFF_MEMBERS))
        variants = (("imitation+feasibility", policy, IMITATION_ON_OFF),
                    ("imitation+safety", policy, IMITATION_ON_OFF_GUARD),
                    ("imitation+safety", ensemble, IMITATION_ON_OFF_ENSEMBLE))
    else:
        data = label_days(train, params, progress=False, cache_dir=cache_dir)
        label_s = time.perf_counter() - t0
        paper_policy = train_policy(data, settings)
        dagger = run_dagger(train, params, feature_set="prices", iterations=dagger_iterations, settings=settings,
                            validation=validation, seed=seed, progress=progress, log=log,
                            warm_epochs=dagger_warm_epochs or None, cache_dir=cache_dir)
        history = dagger.history
        best = dagger.best_iteration
        variants = (("imitation+feasibility", paper_policy, IMITATION_PAPER_FEASIBLE),
                    ("imitation+feasibility", dagger.policies[best], IMITATION_PRICES))
        if params.equipment.cools:
            forecast_policy = train_policy(label_days(augment_days(train, ROBUST_AUGMENT), params,
                                                      progress=False, feature_set="prices+forecast",
                                                      forecast=EQUIPMENT_FORECAST, cache_dir=cache_dir), settings)
            variants += (("imitation+safety", dagger.policies[best], IMITATION_PRICES_SAFE),
                         ("imitation+safety", forecast_policy, IMITATION_FORECAST_SAFE))
    log(f"[{scenario.name}] labelled {len(train)} days in {label_s:.0f} s")
    forecasts = {IMITATION_FORECAST_SAFE: EQUIPMENT_FORECAST}
    learned = {name: build_controller(spec, params, p, forecasts.get(name), name=name) for spec, p, name in variants}
    controllers = {**learned, **equipment_baselines(scenario)}
    evaluation = evaluate_controllers(controllers, test, params, seed=seed, progress=progress)
    results = evaluation.results
    share = float(np.mean(np.abs(results["greedy one-step"].power_kw - results["optimum"].power_kw) < 1e-6))
    wall = time.perf_counter() - start
    log(f"[{scenario.name}] done in {wall:.0f} s")
    return ScenarioOutcome(scenario, evaluation, history, best, 0, 0, share, wall,
                           extra={"labelling_s": label_s, "train_days": len(train), "test_days": len(test)})
