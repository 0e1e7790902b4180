"""The printed tables put every number in its own column: the mutants the audit found surviving die here."""

import numpy as np
import pandas as pd
import pytest

from hvacil.evaluation.metrics import Metrics
from hvacil.evaluation.report import format_alpha_table, format_extended_table, format_paper_table
from hvacil.learning.dagger import DaggerResult


def _metrics(**values) -> Metrics:
    fields = dict.fromkeys(Metrics.__dataclass_fields__, 0.0)
    fields.update(n_days=3, clipped_steps=0, hourly_power_mape_skipped_hours=0, daily_cost_mape_skipped_days=0)
    fields.update(values)
    return Metrics(**fields)


def test_the_paper_table_keeps_mae_before_mape_and_each_metric_in_place():
    m = _metrics(hourly_power_mae_kw=0.0123, hourly_power_mape_pct=4.56, daily_cost_mae_cents=0.789,
                 daily_cost_mape_pct=1.234, indoor_temp_min_c=18.5, indoor_temp_max_c=21.25, indoor_temp_mean_c=19.125,
                 indoor_temp_std_c=0.321)
    line = format_paper_table({"imitation learning": m}).splitlines()[2]
    assert line == "| imitation learning | hvacil | 0.0123 / 4.56 | 0.789 / 1.234 | 18.5-21.2 (19.12) | 0.321 |"
    paper = format_paper_table({"imitation learning": m}).splitlines()[3]
    assert paper == "| imitation learning | paper | 0.02 / 1.7 | 0.5 / 0.7 | 18.8-20.6 (19.1) | 0.23 |"


def test_the_extended_table_columns():
    m = _metrics(discomfort_kh=7.25, energy_kwh=99.0, cost_cents=812.0, objective_cents=864.2,
                 objective_regret_pct=2.5, decision_time_us=3.5, planning_time_ms_per_day=1.25, clipped_steps=4)
    row = format_extended_table({"x": m}).splitlines()[2]
    assert row == "| x | 7.25 | 99.0 | 812.0 | 864.2 | 2.500 | 3.5 | 1.25 | 4 |"


def test_the_alpha_table_puts_fahrenheit_in_brackets_after_celsius():
    table = pd.DataFrame([{"alpha_cents_per_f_h": 4.0, "alpha_cents_per_kh": 7.2, "indoor_temp_min_c": 19.0,
                           "indoor_temp_max_c": 24.0, "energy_cost_cents": 1234.5, "discomfort_kh": 0.5,
                           "paper_indoor_temp_min_c": 18.8, "paper_indoor_temp_max_c": 23.5,
                           "paper_energy_cost_cents": 1300.0}])
    line = format_alpha_table(table, 10).splitlines()[-1]
    assert line == "| 4 | 7.2 | 19.0-24.0 (66.2-75.2) | 1234.5 | 0.50 | 18.8-23.5 | 1300 |"


def test_dagger_keeps_its_best_validation_round_not_its_worst_or_last():
    policies = ["round 0", "round 1", "round 2"]
    history = [{"objective_regret_pct": 3.0}, {"objective_regret_pct": 1.0}, {"objective_regret_pct": 2.0}]
    result = DaggerResult(policy=policies[-1], dataset=None, history=history, policies=policies)
    assert result.best_iteration == 1 and result.best_policy == "round 1"
    no_validation = DaggerResult(policy=policies[-1], dataset=None, history=[{}, {}, {}], policies=policies)
    assert no_validation.best_iteration == 2
    assert np.argmin([h["objective_regret_pct"] for h in history]) == 1


def test_the_figures_hold_the_numbers_and_labels_they_claim(tmp_path, monkeypatch, test_days):
    """The figures' content, read from the matplotlib objects before saving: data, titles, axis labels, legends."""
    from hvacil import PAPER
    from hvacil.control.planning import reference_controller
    from hvacil.control.rules import GreedyController
    from hvacil.evaluation import report
    from hvacil.evaluation.metrics import compute_daily_costs, compute_daily_power_errors
    from hvacil.evaluation.simulation import simulate_controller
    from hvacil.objective import controlled_temps

    saved = {}
    monkeypatch.setattr(report, "save_figure", lambda fig, path: saved.setdefault(path.name, fig) and path)
    days = test_days[:5]
    optimum = simulate_controller(reference_controller(PAPER, days), days, PAPER)
    greedy = simulate_controller(GreedyController(PAPER), days, PAPER)
    paths = report.plot_daily_errors({"greedy": greedy, "optimum": optimum}, optimum, tmp_path)
    assert [p.name for p in paths] == ["daily_power_mae.png", "daily_power_mape.png", "daily_cost_mae.png",
                                       "daily_cost_mape.png"]
    mae, mape, _ = compute_daily_power_errors(greedy.power_kw, optimum.power_kw)
    cost_error = np.abs(compute_daily_costs(greedy) - compute_daily_costs(optimum))
    expected = {"daily_power_mae.png": (mae, "kW", "MAE of hourly power"),
                "daily_power_mape.png": (mape, "%", "MAPE of hourly power"),
                "daily_cost_mae.png": (cost_error, "cents", "MAE of daily energy cost"),
                "daily_cost_mape.png": (100 * cost_error / compute_daily_costs(optimum), "%", "MAPE of daily energy")}
    for name, (values, unit, title) in expected.items():
        ax = saved[name].axes[0]
        assert ax.get_ylabel() == unit and ax.get_title().startswith(title)
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["greedy", "optimum"]
        np.testing.assert_allclose(ax.lines[0].get_ydata(), values)
        assert list(ax.lines[0].get_xdata()) == days.dates
        np.testing.assert_allclose(np.nan_to_num(ax.lines[1].get_ydata()), 0.0, atol=1e-9)
    report.plot_indoor_temperatures({"greedy": greedy, "optimum": optimum}, PAPER, tmp_path / "t.png")
    axes = saved["t.png"].axes
    assert len(axes) == 2 and axes[-1].get_xlabel() == "test day" and axes[0].get_ylabel() == "°C"
    temps = controlled_temps(greedy.indoor_temp_c, PAPER)
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), temps.ravel())
    np.testing.assert_allclose(axes[0].lines[0].get_xdata(), np.arange(temps.size) / temps.shape[1])
    assert axes[0].get_title() == (f"greedy: {temps.min():.1f}-{temps.max():.1f} °C, mean {temps.mean():.2f}, "
                                   f"σ {temps.std():.2f}")
    band = axes[0].patches[0].get_path().get_extents(axes[0].patches[0].get_patch_transform()
                                                     + axes[0].patches[0].get_data_transform()
                                                     - axes[0].transData)
    assert (band.y0, band.y1) == pytest.approx((PAPER.comfort.lower_c, PAPER.comfort.upper_c))
    three = {"greedy": greedy, "optimum": optimum, "again": greedy}
    report.plot_indoor_temperatures(three, PAPER, tmp_path / "t3.png")
    axes3 = saved["t3.png"].axes
    assert [a.get_xlabel() for a in axes3] == ["", "", "test day"]  # on the bottom panel only
    assert all(axes3[0].get_shared_x_axes().joined(axes3[0], a) and axes3[0].get_shared_y_axes().joined(axes3[0], a)
               for a in axes3[1:])  # one time axis and one temperature scale for every method
    assert saved["t3.png"].get_size_inches()[1] == pytest.approx(1.5 * saved["t.png"].get_size_inches()[1])
    forecast = days.outdoor_temp_c + 1.0
    report.plot_forecast(days, forecast, tmp_path / "f.png")
    ax = saved["f.png"].axes[0]
    hours = [pd.Timestamp(d) + pd.Timedelta(hours=h) for d in days.dates for h in range(24)]
    for line in ax.lines:  # both against the hour of each value
        assert list(pd.to_datetime(line.get_xdata())) == hours
    np.testing.assert_allclose(ax.lines[0].get_ydata(), forecast.ravel())
    np.testing.assert_allclose(ax.lines[1].get_ydata(), days.outdoor_temp_c.ravel())
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["forecast (real + N(0.5 °F, 6 °F))", "real"]
    assert ax.get_ylabel() == "°C"
    train = days[:3]
    report.plot_outdoor_temperatures(train, days, tmp_path / "o.png")
    left, right = saved["o.png"].axes
    assert left.get_title() == "Outdoor temperature, training days (3)"
    assert right.get_title() == "Outdoor temperature, test days (5)"
    assert left.get_ylabel() == right.get_ylabel() == "°C"
    for side, part in ((left, train), (right, days)):
        np.testing.assert_array_equal(side.lines[0].get_ydata(), part.outdoor_temp_c.ravel())
        assert list(pd.to_datetime(side.lines[0].get_xdata())) == [pd.Timestamp(d) + pd.Timedelta(hours=h)
                                                                  for d in part.dates for h in range(24)]
    report.plot_prices(train, days, tmp_path / "p.png")
    prices = saved["p.png"].axes[0]
    assert prices.get_ylabel() == "cents/kWh" and prices.get_title() == "Michigan day-ahead price (MISO, MICHIGAN.HUB)"
    assert [t.get_text() for t in prices.get_legend().get_texts()] == ["training (2019 prices)", "test (2020 prices)"]
    for line, part in zip(prices.lines, (train, days)):  # in time order of the price dates
        times = [pd.Timestamp(d.price_date) + pd.Timedelta(hours=h) for d in part for h in range(24)]
        order = np.argsort(np.array(times, dtype="datetime64[ns]"), kind="stable")
        np.testing.assert_array_equal(line.get_ydata(), part.price_cents_per_kwh.ravel()[order])
        assert list(pd.to_datetime(line.get_xdata())) == [times[i] for i in order]


def test_table_headers_notes_and_missing_values_word_for_word():
    from hvacil import PAPER
    from hvacil.evaluation.report import format_mape_notes
    from hvacil.params import Horizon

    m = _metrics(hourly_power_mape_pct=float("nan"), daily_cost_mape_pct=float("nan"), objective_regret_pct=np.nan,
                 hourly_power_mape_skipped_hours=97, daily_cost_mape_skipped_days=2)
    paper = format_paper_table({"x": m}).splitlines()
    assert paper[:2] == ["| method | source | hourly power MAE [kW] / MAPE [%] | daily cost MAE [cents] / MAPE [%] | "
                         "indoor °C min-max (mean) | σ [K] |", "|---|---|---|---|---|---:|"]
    assert "| 0.0000 / n/a | 0.000 / n/a |" in paper[2]
    extended = format_extended_table({"x": m}).splitlines()
    assert extended[:2] == ["| method | discomfort [K·h] | energy [kWh] | cost [cents] | objective [cents] | "
                            "regret [%] | decision [µs/step] | planning [ms/day] | clipped steps |",
                            "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    assert "| n/a |" in extended[2]
    notes = ("MAPE of hourly power skips the 97 hours whose optimal power is 0; MAPE of daily cost skips 2 days whose "
             "optimal cost is 0 or less. Indoor temperatures are those of ")
    assert format_mape_notes({"x": m}) == notes + "the controlled slots 2..24 (2..25 in continuous operation)."
    assert format_mape_notes({"x": m}, PAPER) == notes + "the counted slots 2..24."
    continuous = PAPER.replace(horizon=Horizon(mode="continuous"))
    assert format_mape_notes({"x": m}, continuous) == notes + "the counted slots 2..25."
    table = pd.DataFrame([{"alpha_cents_per_f_h": 4.0, "alpha_cents_per_kh": 7.2, "indoor_temp_min_c": 19.0,
                           "indoor_temp_max_c": 24.0, "energy_cost_cents": 1234.5, "discomfort_kh": 0.5,
                           "paper_indoor_temp_min_c": np.nan, "paper_indoor_temp_max_c": np.nan,
                           "paper_energy_cost_cents": np.nan}])
    alpha = format_alpha_table(table, 10).splitlines()
    assert alpha[:4] == ["Effects of alpha over 10 days (indoor temperature of slots 2..24)", "",
                         "| alpha [c/(°F·h)] | alpha [c/(K·h)] | indoor °C (°F) min-max | energy cost [cents] | "
                         "discomfort [K·h] | paper °C min-max | paper cost [cents] |",
                         "|---:|---:|---|---:|---:|---|---:|"]
    assert alpha[-1].endswith("| — | — |")


def test_a_figure_is_written_as_a_png_in_one_step(tmp_path):
    from hvacil.evaluation import report

    fig, ax = report.pyplot().subplots(figsize=report.WIDE_FIGURE)
    ax.plot([0, 1], [2, 3])
    path = report.save_figure(fig, tmp_path / "figures" / "line.png")
    assert path == tmp_path / "figures" / "line.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and [p.name for p in path.parent.iterdir()] == ["line.png"]


def test_every_figure_wears_the_house_style(tmp_path, monkeypatch, test_days):
    """Sizes, line widths, markers and the comfort band's colour come from the module's style constants."""
    from hvacil import PAPER
    from hvacil.control.planning import reference_controller
    from hvacil.evaluation import report
    from hvacil.evaluation.simulation import simulate_controller

    saved = {}
    monkeypatch.setattr(report, "save_figure", lambda fig, path: saved.setdefault(path.name, fig) and path)
    days = test_days[:3]
    optimum = simulate_controller(reference_controller(PAPER, days), days, PAPER)
    report.plot_daily_errors({"optimum": optimum}, optimum, tmp_path)
    report.plot_indoor_temperatures({"optimum": optimum}, PAPER, tmp_path / "t.png")
    report.plot_forecast(days, days.outdoor_temp_c, tmp_path / "f.png")
    report.plot_outdoor_temperatures(days, days, tmp_path / "o.png")
    report.plot_prices(days, days, tmp_path / "p.png")
    size = {name: tuple(fig.get_size_inches()) for name, fig in saved.items()}
    assert size["daily_power_mae.png"] == report.DAILY_FIGURE
    assert size["f.png"] == size["o.png"] == size["p.png"] == report.WIDE_FIGURE
    assert size["t.png"] == report.PANEL_FIGURE
    daily = saved["daily_power_mae.png"].axes[0].lines[0]
    assert (daily.get_marker(), daily.get_markersize(), daily.get_linewidth()) == ("o", 2.5, 0.8)
    assert saved["t.png"].axes[0].lines[0].get_linewidth() == report.THIN_LINE["lw"]
    band = saved["t.png"].axes[0].patches[0]
    assert band.get_alpha() == 0.1 and band.get_linewidth() == 0
    assert band.get_facecolor()[:3] == pytest.approx((0.172549, 0.627451, 0.172549), abs=1e-6)  # tab:green
    assert [line.get_linewidth() for line in saved["f.png"].axes[0].lines] == [0.5, 0.8]
    assert saved["p.png"].axes[0].lines[0].get_linewidth() == 0.5
    dots = saved["o.png"].axes[0].lines[0]
    assert (dots.get_marker(), dots.get_linestyle(), dots.get_markersize()) == (".", "None", 1)
    left, right = saved["o.png"].axes
    assert left.get_position().width == pytest.approx(3 * right.get_position().width, rel=0.05)
    labels = saved["daily_power_mae.png"].axes[0].get_xticklabels()
    assert labels and all(t.get_rotation() == 30 for t in labels)


def test_figures_name_what_they_need_when_matplotlib_is_missing(monkeypatch):
    from hvacil.errors import MissingDependencyError
    from hvacil.evaluation import report

    def missing(module, purpose):
        raise MissingDependencyError(f"{purpose} needs matplotlib")
    monkeypatch.setattr(report, "require", missing)
    with pytest.raises(MissingDependencyError, match="^drawing figures needs matplotlib$"):
        report.pyplot().subplots()


def test_the_extended_table_gives_each_estimated_node_its_rmse_column():
    seen = _metrics(estimation_rmse_k={"indoor_temp_c": 0.0812, "mass_temp_c": 0.23456})
    true_state = _metrics(estimation_rmse_k=None)
    lines = format_extended_table({"estimated": seen, "true": true_state}).splitlines()
    assert lines[0].endswith("| clipped steps | estimate RMSE indoor_temp_c [K] | estimate RMSE mass_temp_c [K] |")
    assert lines[1] == "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    assert lines[2].endswith("| 0 | 0.081 | 0.235 |")
    assert lines[3].endswith("| 0 | n/a | n/a |")
