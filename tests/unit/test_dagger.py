import numpy as np
import pandas as pd

from hvacil.learning.dagger import label_visited_states, run_dagger
from hvacil.learning.labelling import label_days
from hvacil.params import PAPER
from hvacil.learning.network import TrainingSettings

FAST = TrainingSettings(max_epochs=3, patience=3)


def test_labels_of_the_optimal_trajectory_are_the_expert_labels(train_days):
    days = train_days[:6]
    expert = label_days(days, PAPER, progress=False)
    visited = expert.table["indoor_temp_c"].to_numpy().reshape(len(days), 24)
    relabelled = label_visited_states(days, visited, PAPER)
    # Bellman: from a state on the optimal path, the rest-of-day optimum starts as the full-day optimum.
    np.testing.assert_allclose(relabelled.labels, expert.labels, atol=1e-7)


def test_dagger_keeps_every_expert_label(train_days, test_days):
    days = train_days[:8]
    expert = label_days(days, PAPER, progress=False)
    result = run_dagger(days, PAPER, iterations=2, settings=FAST, validation=test_days[:3])
    assert [h["iteration"] for h in result.history] == [0, 1, 2]
    assert [h["rows"] for h in result.history] == [192, 384, 576]
    assert "objective_regret_pct" in result.history[0]
    pd.testing.assert_frame_equal(result.dataset.table.iloc[:192].reset_index(drop=True), expert.table)
    assert len(result.policies) == 3


def test_dagger_with_later_prices(train_days):
    result = run_dagger(train_days[:4], PAPER, feature_set="prices", iterations=1, settings=FAST)
    assert result.dataset.feature_set == "prices"
    assert result.policy.feature_names[-1] == "price_ahead_23h_cents_per_kwh"
