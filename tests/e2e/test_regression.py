"""Regression guard: the building-model redesign left the paper's numbers where they were.

The golden files were written by hvacil 4b724d5, the last commit before the
redesign (tests/golden/): every default day's optimum, and the tables of
``hvacil reproduce`` and ``hvacil compare`` (seed 0, torch's default of 2 threads
on the 2-core machine they were made on). The slow tests ask for that training
explicitly; on a machine with another thread count or BLAS the digits may differ.
"""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from hvacil.optimize import DayOptimizer, solve_days
from hvacil.params import PAPER, Horizon

GOLDEN = Path(__file__).resolve().parents[1] / "golden"


def test_every_default_days_optimum_is_unchanged(train_days, test_days):
    golden = json.loads((GOLDEN / "optimum_before_redesign.json").read_text())
    optimizer = DayOptimizer(PAPER)
    days = list(train_days) + list(test_days)
    assert len(days) == len(golden["paper"]) == 396
    for day in days:
        before = golden["paper"][str(day.date)]
        schedule = optimizer.solve_day(day)
        assert schedule.cost_cents == pytest.approx(before["cost_cents"], rel=1e-9, abs=1e-9), day.date
        assert schedule.objective_cents == pytest.approx(before["counted_objective_cents"], rel=1e-9), day.date
        np.testing.assert_allclose(schedule.power_kw, before["power_kw"], atol=1e-6, err_msg=str(day.date))
    chained = solve_days(test_days, PAPER.replace(horizon=Horizon(mode="continuous")))
    for schedule in chained:
        before = golden["continuous_first_day_chain"][str(schedule.date)]["objective_cents"]
        assert schedule.objective_cents == pytest.approx(before, rel=1e-9), schedule.date


def _quality_rows(text: str) -> list[str]:
    """Table rows without the columns that are wall times (decision µs, planning ms) and without phase times."""
    rows = []
    for line in text.splitlines():
        if not line.startswith("|") or line.startswith("|---") or re.match(r"\| (phase|alpha sweep|labelling|training|"
                                                                          r"evaluation|total) \|", line):
            continue
        cells = line.strip("|").split("|")
        if len(cells) == 9 and "discomfort" not in line:  # totals table: drop the two timing columns
            cells = cells[:6] + cells[8:]
        rows.append("|".join(c.strip() for c in cells))
    return rows


@pytest.mark.slow
def test_reproduce_tables_are_unchanged(tmp_path):
    from hvacil.cli import main

    # The training of 4b724d5: plateau schedule, batch 128, 1e-3, up to 1000 epochs, torch's default 2 threads here.
    assert main(["reproduce", "--out", str(tmp_path), "--quiet", "--schedule", "plateau", "--batch-size", "128",
                 "--learning-rate", "0.001", "--epochs", "1000", "--patience", "100", "--threads", "2"]) == 0
    now = _quality_rows((tmp_path / "tables.md").read_text())
    before = _quality_rows((GOLDEN / "reproduce_tables_before_redesign.md").read_text())
    assert now == before


@pytest.mark.slow
def test_compare_tables_are_unchanged(tmp_path):
    from hvacil.cli import main

    before_text = (GOLDEN / "compare_tables_before_redesign.md").read_text()
    scenarios = re.findall(r"^### (.+)$", before_text, flags=re.M)
    # The comparison's training of 4b724d5 (plateau, batch 256, 2e-3, 400 epochs, patience 60, DAgger from scratch).
    argv = ["compare", "--out", str(tmp_path), "--quiet", "--schedule", "plateau", "--batch-size", "256",
            "--learning-rate", "0.002", "--epochs", "400", "--patience", "60", "--threads", "2",
            "--dagger-warm-epochs", "0", "--workers", "1"]  # one process: 2 threads each would oversubscribe
    for name in scenarios:
        argv += ["--scenario", name]
    assert main(argv) == 0
    # hvacil 0.3 renamed 4b724d5's "ar1-*" forecasts "ar1-daily-*" (the same draws) and added rows (BOPTEST's own
    # convention, heat pumps): the rows 4b724d5 wrote must come out the same, in the same order.
    before = [line.replace("(ar1-", "(ar1-daily-") for line in before_text.splitlines() if line.startswith("|")]
    names = {line.split("|")[1] for line in before}
    rows = [line for line in (tmp_path / "tables.md").read_text().splitlines()
            if line.startswith("|") and line.split("|")[1] in names]
    assert rows == before
