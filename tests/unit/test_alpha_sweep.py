import pytest

from hvacil.params import PAPER
from hvacil.experiments.alpha_sweep import run_alpha_sweep


def test_alpha_sweep_monotone_in_comfort(test_days):
    table = run_alpha_sweep(test_days[:30], PAPER, [0.0, 1.0, 4.0]).to_pandas()
    assert list(table.alpha_cents_per_kh) == pytest.approx([0.0, 1.8, 7.2])
    # A larger weight on discomfort never buys less comfort nor costs less energy.
    assert table.discomfort_kh.is_monotonic_decreasing
    assert table.energy_cost_cents.is_monotonic_increasing
    assert table.energy_cost_cents.iloc[0] == 0.0  # alpha 0: heating is never worth it
