"""Deep reinforcement learning as a baseline: stable-baselines3 agents trained on hvacil's gym environments and
judged in hvacil's closed loop beside the imitation variants (``hvacil compare --drl``, ``hvacil learning-curve``).

The recipe (the tutorial "Train an RL agent on hvacil" runs it by hand):

- the environment is :class:`hvacil.envs.HvacilEnv` on the scenario's training days with
  ``normalize=True`` (a ``[-1, 1]`` action, scaled observations), the inputs of the
  richest imitation variant (:func:`agent_features`), one-day episodes, and in
  continuous operation ``carry_state=True`` (each episode starts where the last one
  ended, as a building in operation does; the episode ends truncated, so values
  bootstrap);
- rewards are scaled by stable-baselines3's ``VecNormalize`` (rewards only: the
  observation scaling is the environment's own, so the trained policy needs nothing
  else to run);
- the algorithm's own defaults otherwise (SAC, PPO), on the CPU with one torch thread;
- ``evaluations`` checkpoints, evenly spaced; each is run in hvacil's closed loop on
  the validation days through :class:`hvacil.control.agents.PolicyController` and the
  one with the lowest validation regret is the agent (the test days are never used to
  choose; where they are given, each checkpoint's test regret is recorded for the
  learning curve only).

stable-baselines3 (Raffin et al., JMLR 22(268), 2021; MIT licence) is the ``[rl]`` extra.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ._lazy import require
from .control.agents import PolicyController
from .control.planning import reference_controller
from .data import DaySet
from .errors import ConfigError
from .evaluation.metrics import compute_metrics
from .evaluation.simulation import simulate_controller
from .experiments.compare import COMPARE_SETTINGS, richest_features
from .experiments.scenario import Scenario
from .policy.features import feature_names

#: The algorithms offered, by the name ``--drl`` takes, and their stable-baselines3 class.
ALGORITHMS = {"sac": "SAC", "ppo": "PPO"}
#: Default budgets [environment steps]: what reached a plateau on the paper's house in the measurements of the
#: results page (SAC learns from every step it stores; PPO needs several times more steps, each far cheaper).
DEFAULT_STEPS = {"sac": 40_000, "ppo": 200_000}
#: Checkpoints per run, evenly spaced over the budget.
DEFAULT_EVALUATIONS = 10


def agent_budgets(algorithms: Sequence[str], steps: int | None = None) -> dict[str, int]:
    """Environment steps per algorithm: ``steps`` for each, or each one's :data:`DEFAULT_STEPS`."""
    return {a: steps or DEFAULT_STEPS[a] for a in algorithms}


def parse_algorithms(text: str) -> tuple[str, ...]:
    """``"sac,ppo"`` -> ("sac", "ppo"); an unknown or repeated name is a ConfigError."""
    names = tuple(n.strip().lower() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in ALGORITHMS]
    if not names or unknown:
        raise ConfigError(f"{text!r}: unknown algorithm {', '.join(map(repr, unknown)) or '(none)'}; allowed: "
                          f"a comma-separated list of {', '.join(ALGORITHMS)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"{text!r}: an algorithm named twice")
    return names


def agent_features(params) -> str:
    """The inputs an agent sees: an on/off unit's (its status and time in state), else the richest imitation
    variant's (``physics+schedule`` under a comfort schedule, ``physics+prices`` otherwise)."""
    if params.equipment.new_status() is not None:
        return "on-off"
    return richest_features(params)


def row_name(algorithm: str, steps: int) -> str:
    """The name of an agent's row in the tables: ``SAC (40k steps)``, ``PPO (2,048 steps)``."""
    budget = f"{steps // 1000}k" if steps % 1000 == 0 else f"{steps:,}"
    return f"{ALGORITHMS[algorithm]} ({budget} steps)"


@dataclass
class AgentRun:
    """One trained agent: its checkpoints' regrets and the one chosen on the validation days."""

    algorithm: str
    seed: int
    steps: int
    chosen_steps: int
    train_wall_s: float
    curve: list[dict] = field(default_factory=list)
    controller: PolicyController | None = None

    def summary(self) -> dict[str, Any]:
        """What results.json keeps of the run (everything but the agent)."""
        return {"algorithm": self.algorithm, "seed": self.seed, "environment_steps": self.steps,
                "chosen_checkpoint_steps": self.chosen_steps, "train_wall_time_s": self.train_wall_s,
                "features": self.controller.features if self.controller else None, "curve": self.curve}


def _regret(controller, days: DaySet, params, reference, seed: int) -> float:
    run = simulate_controller(controller, days, params, seed=seed)
    return float(compute_metrics(run, reference, params).objective_regret_pct)


def train_agent(algorithm: str, scenario: Scenario, train: DaySet, validation: DaySet, *, steps: int, seed: int = 0,
                evaluations: int = DEFAULT_EVALUATIONS, test: DaySet | None = None,
                log: Callable[[str], None] | None = None) -> AgentRun:
    """Train one stable-baselines3 agent by the recipe of the module docstring.

    ``train`` are the packaged (or your) days before the scenario's tariff and gains (the
    environment applies them); ``validation`` and ``test`` are the scenario's own days
    (:meth:`Scenario.select`), as the closed loop runs them.
    """
    from .envs import HvacilEnv

    sb3 = require("stable_baselines3", f"--drl {algorithm}")
    vec_env = require("stable_baselines3.common.vec_env", f"--drl {algorithm}")
    torch = require("torch", f"--drl {algorithm}")
    if algorithm not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {algorithm!r}; allowed: {', '.join(ALGORITHMS)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < evaluations or evaluations < 1:
        raise ConfigError(f"{steps!r} steps for {evaluations} checkpoints; allowed: an integer >= {evaluations}")
    params = scenario.params
    features = agent_features(params)
    continuous = params.horizon.mode == "continuous"
    env = HvacilEnv(scenario, days=train, features=features, normalize=True, carry_state=continuous)
    log = log or (lambda message: None)
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        vec = vec_env.VecNormalize(vec_env.DummyVecEnv([lambda: env]), norm_obs=False, norm_reward=True)
        agent = getattr(sb3, ALGORITHMS[algorithm])("MlpPolicy", vec, seed=seed, device="cpu", verbose=0)
        # SB3's own logger makes an empty directory in the temporary folder per run; hvacil logs through `log`.
        agent.set_logger(require("stable_baselines3.common.logger", f"--drl {algorithm}").Logger(None, []))
        validation_reference = simulate_controller(reference_controller(params, validation), validation, params,
                                                   seed=seed)
        test_reference = (simulate_controller(reference_controller(params, test), test, params, seed=seed)
                          if test is not None else None)
        controller = PolicyController(agent, params, features, name=row_name(algorithm, steps), normalize=True)
        run = AgentRun(algorithm, seed, steps, 0, 0.0, controller=controller)
        best, best_state = np.inf, None
        for i in range(evaluations):
            # PPO collects whole rollouts (2048 steps by default): the steps counted are the agent's own count.
            target = (steps * (i + 1)) // evaluations
            if i == 0 or agent.num_timesteps < target:
                start = time.perf_counter()
                agent.learn(total_timesteps=target - agent.num_timesteps, reset_num_timesteps=i == 0)
                run.train_wall_s += time.perf_counter() - start
            done = int(agent.num_timesteps)
            if run.curve and run.curve[-1]["steps"] == done:
                continue  # a rollout past this checkpoint's target: nothing new to evaluate
            regret = _regret(controller, validation, params, validation_reference, seed)
            entry = {"steps": done, "train_wall_time_s": run.train_wall_s, "validation_regret_pct": regret}
            if test_reference is not None:
                entry["test_regret_pct"] = _regret(controller, test, params, test_reference, seed)
            run.curve.append(entry)
            log(f"{ALGORITHMS[algorithm]} seed {seed}: {done} steps, {run.train_wall_s:.0f} s, validation regret "
                f"{regret:.2f} %")
            if regret < best:
                best, best_state, run.chosen_steps = regret, copy.deepcopy(agent.policy.state_dict()), done
        agent.policy.load_state_dict(best_state)
        run.steps = int(agent.num_timesteps)
    finally:
        torch.set_num_threads(previous_threads)
    return run


def compare_agents(algorithms: Sequence[str], steps: dict[str, int], seed: int, evaluations: int, scenario: Scenario,
                   train: DaySet, validation: DaySet, log: Callable[[str], None]
                   ) -> dict[str, tuple[PolicyController, dict]]:
    """The agents ``hvacil compare --drl`` adds to a scenario's table: name -> (controller, summary)."""
    out = {}
    for algorithm in algorithms:
        run = train_agent(algorithm, scenario, train, validation, steps=steps[algorithm], seed=seed,
                          evaluations=evaluations, log=log)
        out[run.controller.name] = (run.controller, run.summary())
    return out


def sb3_controller(params, model: str, algorithm: str | None = None, features: str | None = None,
                   name: str | None = None) -> PolicyController:
    """A saved stable-baselines3 agent (trained on ``HvacilEnv(normalize=True)``) as a controller: the plug-in
    ``sb3`` of ``hvacil evaluate``/``compare`` (``--controllers greedy,sb3 --controller-option model=agent.zip``).

    ``algorithm`` (sac, ppo) is found by trying each where not given; ``features`` are the
    environment's (default :func:`agent_features`, the recipe's); ``name`` defaults to the
    algorithm and the file's name.
    """
    from pathlib import Path

    sb3 = require("stable_baselines3", "the sb3 controller")
    path = Path(model)
    if not path.is_file():
        raise ConfigError(f"model={model!r}: no such file (a stable-baselines3 agent saved with agent.save)")
    tried = [algorithm] if algorithm is not None else list(ALGORITHMS)
    for a in tried:
        if a not in ALGORITHMS:
            raise ConfigError(f"algorithm={a!r}; allowed: {', '.join(ALGORITHMS)}")
    agent, errors = None, []
    for a in tried:
        try:
            agent = getattr(sb3, ALGORITHMS[a]).load(path, device="cpu")
            algorithm = a
            break
        except Exception as exc:  # the file of another algorithm, or not an agent's file at all
            errors.append(f"{ALGORITHMS[a]}: {type(exc).__name__}: {exc}")
    if agent is None:
        raise ConfigError(f"{path}: not a stable-baselines3 agent of {', '.join(ALGORITHMS[a] for a in tried)} "
                          f"({'; '.join(errors)})")
    features = features or agent_features(params)
    width = len(feature_names(features))
    shape = tuple(getattr(agent.observation_space, "shape", ()) or ())
    if shape != (width,):
        raise ConfigError(f"{path}: the agent observes {shape}, the {features!r} inputs are ({width},): give the "
                          "features it was trained on (features=...)")
    return PolicyController(agent, params, features, name=name or f"{ALGORITHMS[algorithm]} ({path.stem})",
                            normalize=True)


def _agent_task(algorithm: str, scenario: Scenario, train: DaySet, validation: DaySet, test: DaySet, steps: int,
                seed: int, evaluations: int) -> tuple[str, dict]:
    """One agent of a learning curve, in a worker process: its summary (the agent stays there)."""
    run = train_agent(algorithm, scenario, train, scenario.select(validation), steps=steps, seed=seed,
                      evaluations=evaluations, test=scenario.select(test))
    return scenario.name, run.summary()


def _imitation_task(scenario: Scenario, train: DaySet, test: DaySet, day_counts, seeds, settings, cache_dir
                    ) -> tuple[str, list[dict]]:
    from .experiments.learning_curve import imitation_curve

    return scenario.name, imitation_curve(scenario, train, test, day_counts=day_counts, seeds=seeds,
                                          settings=settings, cache_dir=cache_dir)


def run_learning_curves(scenarios: Sequence[Scenario], train: DaySet, validation: DaySet, test: DaySet, *,
                        day_counts: Sequence[str], seeds: Sequence[int], algorithms: Sequence[str] = (),
                        steps: dict[str, int] | None = None, evaluations: int = DEFAULT_EVALUATIONS, settings=None,
                        cache_dir=None, workers: int = 1, log: Callable[[str], None] | None = None) -> dict:
    """Imitation's regret against labelled days and each agent's against environment steps, for every scenario
    and seed; the jobs (one imitation curve per scenario, one agent per scenario x algorithm x seed) run on
    ``workers`` processes, the longest first; each is computed the same way in any process (one torch thread,
    its own seeds), so the results do not depend on ``workers``."""
    from concurrent.futures import ProcessPoolExecutor

    log = log or (lambda message: None)
    steps = {**agent_budgets(algorithms), **(steps or {})}
    settings = settings or COMPARE_SETTINGS
    days = {s.name: s.season_days(train, test, validation) for s in scenarios}  # (train, test, validation)
    jobs = [(_agent_task, (a, s, days[s.name][0], days[s.name][2], days[s.name][1], steps[a], seed, evaluations),
             steps[a] / 80.0) for s in scenarios for a in algorithms for seed in seeds]  # SAC ~80 steps/s
    jobs = [(f, args, cost if args[0] == "sac" else cost / 15.0) for f, args, cost in jobs]  # PPO far more
    jobs += [(_imitation_task, (s, days[s.name][0], days[s.name][1], tuple(day_counts), tuple(seeds), settings,
                                cache_dir), 60.0 * len(day_counts) * len(seeds)) for s in scenarios]
    jobs.sort(key=lambda job: -job[2])
    results = {"scenarios": {s.name: {"description": s.description, "imitation": [], "agents": []}
                             for s in scenarios},
               "day_counts": list(day_counts), "seeds": list(seeds), "algorithms": list(algorithms),
               "environment_steps": steps, "evaluations": evaluations}

    def collect(job, outcome) -> None:
        name, value = outcome
        if job[0] is _imitation_task:
            results["scenarios"][name]["imitation"] = value
            log(f"[{name}] imitation curve done")
        else:
            results["scenarios"][name]["agents"].append(value)
            log(f"[{name}] {value['algorithm'].upper()} seed {value['seed']} done in "
                f"{value['train_wall_time_s']:.0f} s of training")

    if workers <= 1:
        for job in jobs:
            collect(job, job[0](*job[1]))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [(job, pool.submit(job[0], *job[1])) for job in jobs]
            for job, future in futures:
                collect(job, future.result())
    for block in results["scenarios"].values():  # a stable order whatever finished first
        block["agents"].sort(key=lambda a: (list(ALGORITHMS).index(a["algorithm"]), a["seed"]))
    return results
