"""Sphinx directive ``hvacil-results``: render the ``results.json`` files hvacil's commands write as tables.

Usage (reST): ``.. hvacil-results:: reproduce`` with the argument one of ``reproduce``, ``compare``,
``site`` (a compare run of the real-site scenarios), ``summer``, ``on_off`` (a compare run of the on/off heat
pump's scenarios), ``learning_curve``, ``learning_curve_on_off``,
``stress``,
``stress_cooling`` (a stress run of a unit that cools) or ``benchmarks``; the file is
``docs/results/<name>.json`` (``benchmarks/results.json`` for the benchmarks). Every figure on a generated
page is read from the file: no table is typed by hand.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from docutils.parsers.rst import Directive
from docutils.statemachine import StringList
from docutils import nodes

HERE = Path(__file__).resolve().parent.parent
FILES = {"reproduce": HERE / "results" / "reproduce.json", "compare": HERE / "results" / "compare.json",
         "site": HERE / "results" / "site.json", "learning_curve": HERE / "results" / "learning_curve.json",
         "learning_curve_on_off": HERE / "results" / "learning_curve_on_off.json",
         "summer": HERE / "results" / "summer.json", "on_off": HERE / "results" / "on_off.json",
         "stress": HERE / "results" / "stress.json", "stress_cooling": HERE / "results" / "stress_cooling.json",
         "benchmarks": HERE.parent / "benchmarks" / "results.json"}


def _cell(value) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        return f"{value:.4g}" if abs(value) < 1e4 else f"{value:,.0f}"
    if isinstance(value, (dict, list)):
        return json.dumps(value)
    return str(value).replace("|", "/")


def _table(header: list[str], rows: list[list]) -> list[str]:
    lines = [".. list-table::", "   :header-rows: 1", ""]
    for row in [header, *rows]:
        lines.append("   * - " + _cell(row[0]))
        lines.extend(f"     - {_cell(v)}" for v in row[1:])
    return lines + [""]


def _provenance(data: dict) -> list[str]:
    """Where a results.json came from: machine, platform, versions, seed and threads (as far as it records them)."""
    inputs = data.get("inputs") or {}
    threads = inputs.get("threads") or {}
    m = inputs.get("machine")
    where = (f"{m['platform']} ({m['cores_available']} cores), Python {m['python']}; "
             + ", ".join(f"{k} {v}" for k, v in m["versions"].items()) + f"; run {m['when']}") if m else (
        f"hvacil {data.get('hvacil_version', '?')} (this file records no machine)")
    return [f"Measured on {where}. Seed {inputs.get('seed', data.get('seed', '?'))}; training on "
            f"{threads.get('training_torch', '?')} torch thread(s) of {threads.get('cpu_affinity', '?')} available "
            "cores.", ""]


def _reproduce(data: dict) -> list[str]:
    out = _provenance(data) + [f"Test days {data['test_days']['first']} to {data['test_days']['last']} "
                               f"({data['test_days']['n']}).", ""]
    keys = [("hourly power MAE [kW]", "hourly_power_mae_kw"), ("hourly power MAPE [%]", "hourly_power_mape_pct"),
            ("daily cost MAE [cents]", "daily_cost_mae_cents"), ("indoor min [°C]", "indoor_temp_min_c"),
            ("indoor max [°C]", "indoor_temp_max_c"), ("σ [K]", "indoor_temp_std_c"),
            ("discomfort [K·h]", "discomfort_kh"), ("cost [cents]", "cost_cents"),
            ("regret [%]", "objective_regret_pct"), ("decision [µs/step]", "decision_time_us")]
    rows = [[name, *[m.get(k, float("nan")) for _, k in keys]] for name, m in data["methods"].items()]
    return out + _table(["method", *[h for h, _ in keys]], rows)


def _matrix(blocks: dict, what: str) -> list[str]:
    """Objective regret [%] of every controller (rows) in every block (columns); — where a controller did not run."""
    names = list(dict.fromkeys(m for block in blocks.values() for m in block.get("methods", {})))
    rows = [[m, *[block.get("methods", {}).get(m, {}).get("objective_regret_pct", float("nan"))
                  for block in blocks.values()]] for m in names]
    return [f"Objective regret [%] against the perfect-information optimum, one column per {what}.", "",
            *_table(["controller", *blocks], rows)]


def _compare(data: dict) -> list[str]:
    out = _provenance(data) + _matrix(data["scenarios"], "scenario")
    for name, scenario in data["scenarios"].items():
        methods = scenario.get("methods", {})
        out += [f".. rubric:: {name}", "", str(scenario.get("description", "")), ""]
        keys = [("discomfort [K·h]", "discomfort_kh"), ("cost [cents]", "cost_cents"),
                ("regret [%]", "objective_regret_pct"), ("decision [µs/step]", "decision_time_us")]
        rows = [[m, *[v.get(k, float("nan")) for _, k in keys]] for m, v in methods.items()]
        out += _table(["controller", *[h for h, _ in keys]], rows)
        seasons = scenario.get("run", {}).get("seasons")
        if seasons:  # a whole-year scenario: the regret of each season's test days
            names = list(next(iter(seasons.values())))
            out += ["Regret [%] per season of the test days:", "",
                    *_table(["controller", *seasons], [[n, *[seasons[s][n] for s in seasons]] for n in names])]
    return out


def _stress(data: dict) -> list[str]:
    cases = data["cases"]
    out = _provenance(data) + _matrix(cases, "case")
    guarded = list(dict.fromkeys(n for block in cases.values() for n in block.get("ood_steps", {})))
    if guarded:
        rows = [[n, *[block["ood_steps"].get(n, "—") for block in cases.values()]] for n in guarded]
        out += ["Steps with an input outside the trained range or on a day outside the training days' price regime "
                "(where the guarded rows' greedy rule decided), per case of the days in its header:", "",
                *_table(["controller", *[f"{c} ({block.get('days', '?')} days)" for c, block in cases.items()]],
                        rows)]
    definitions = data.get("case_definitions", {})
    if definitions:
        out += _table(["case", "definition"], [[k, v] for k, v in definitions.items()])
    return out


def _benchmarks(data: dict) -> list[str]:
    m = data["machine"]
    versions = ", ".join(f"{k} {v}" for k, v in m["versions"].items())
    out = [f"Measured {m['when']} on {m['platform']} ({m['cores_available']} cores), Python {m['python']}; "
           f"{versions}. Ratios are against a baseline run in the same process.", ""]
    for name, bench in data["benchmarks"].items():
        title = f"{name}: {bench.get('title', '')}"
        out += [f".. rubric:: {title}", "", f"Baseline: {bench.get('baseline', '')}.", ""]
        rows = bench.get("rows", [])
        if rows:
            header = list(dict.fromkeys(k for r in rows for k in r))
            out += _table(header, [[r.get(k, "") for k in header] for r in rows])
    return out


def _learning_curve(data: dict) -> list[str]:
    """Imitation's test regret per training-day count (over the seeds) and each agent's, chosen and per checkpoint."""
    steps = ", ".join(f"{a.upper()} {n:,}" for a, n in data.get("environment_steps", {}).items())
    out = _provenance(data) + [f"Seeds {', '.join(map(str, data['seeds']))}; agents' budgets: {steps or 'none'} "
                               f"environment steps, {data.get('evaluations', '?')} checkpoints each; "
                               f"{data.get('wall_time_s', float('nan')):.0f} s in all.", ""]
    for name, block in data["scenarios"].items():
        out += [f".. rubric:: {name}", "", str(block.get("description", "")), ""]
        by_days: dict = {}
        for row in block["imitation"]:
            by_days.setdefault(row["days"], []).append(row)
        rows = [[days, len(rs), sum(r["test_regret_pct"] for r in rs) / len(rs),
                 min(r["test_regret_pct"] for r in rs), max(r["test_regret_pct"] for r in rs),
                 sum(r["labelling_s"] + r["train_wall_time_s"] for r in rs) / len(rs)] for days, rs in by_days.items()]
        out += ["Imitation (the richest variant's inputs), test regret [%] by labelled training days:", "",
                *_table(["training days", "seeds", "mean", "min", "max", "labelling + training [s], mean"], rows)]
        agents = block.get("agents", [])
        if agents:
            rows = []
            for a in agents:
                chosen = next(c for c in a["curve"] if c["steps"] == a["chosen_checkpoint_steps"])
                rows.append([a["algorithm"].upper(), a["seed"], a["environment_steps"], a["train_wall_time_s"],
                             a["chosen_checkpoint_steps"], chosen["test_regret_pct"],
                             min(c["test_regret_pct"] for c in a["curve"])])
            out += ["Deep RL (stable-baselines3; the checkpoint chosen on the validation days):", "",
                    *_table(["agent", "seed", "environment steps", "training [s]", "chosen checkpoint [steps]",
                             "its test regret [%]", "best checkpoint's test regret [%]"], rows)]
            for algorithm in dict.fromkeys(a["algorithm"] for a in agents):
                runs = [a for a in agents if a["algorithm"] == algorithm]
                marks = sorted({c["steps"] for a in runs for c in a["curve"]})
                table = [[m, *[next((c["test_regret_pct"] for c in a["curve"] if c["steps"] == m), float("nan"))
                               for a in runs]] for m in marks]
                out += [f"{algorithm.upper()}: test regret [%] of every checkpoint (the learning curve; not used to "
                        "choose):", "", *_table(["steps", *[f"seed {a['seed']}" for a in runs]], table)]
    return out


RENDER = {"reproduce": _reproduce, "compare": _compare, "site": _compare, "summer": _compare, "on_off": _compare,
          "stress": _stress,
          "stress_cooling": _stress, "benchmarks": _benchmarks, "learning_curve": _learning_curve,
          "learning_curve_on_off": _learning_curve}


class ResultsDirective(Directive):
    required_arguments = 1

    def run(self):
        name = self.arguments[0]
        if name not in RENDER:
            raise self.error(f"hvacil-results: unknown results {name!r}; allowed: {', '.join(RENDER)}")
        path = FILES[name]
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise self.error(f"hvacil-results: cannot read {path}: {exc}") from None
        lines = RENDER[name](data) + [f"*Rendered from* ``{path.relative_to(HERE.parent)}``.", ""]
        container = nodes.container()
        self.state.nested_parse(StringList(lines, source=str(path)), self.content_offset, container)
        return container.children


def setup(app):
    app.add_directive("hvacil-results", ResultsDirective)
    return {"parallel_read_safe": True}
