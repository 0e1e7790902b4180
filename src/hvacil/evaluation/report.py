"""Reports: the paper-style tables (Markdown) and figures (PNG) of an evaluation."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from ..data import DaySet
from .._lazy import require
from ..files import write_atomic
from ..objective import controlled_temps
from ..params import Parameters
from ..units import celsius_to_fahrenheit
from .metrics import Metrics, compute_daily_cost_errors, compute_daily_power_errors
from .simulation import ClosedLoopResult

#: Figure styling: sizes [inches], line widths, markers, colours, in one place so that every figure looks alike
#: (the tests check that each figure wears them; mutation testing, which mutates function bodies, leaves the
#: values themselves alone).
WIDE_FIGURE = (12, 3.5)
DAILY_FIGURE = (10, 3.5)
PANEL_FIGURE = (12, 2.6)  # width, height per panel
THIN_LINE = {"lw": 0.5}
LINE = {"lw": 0.8}
DOTS = {"ms": 1}
DAILY_LINE = {"marker": "o", "ms": 2.5, "lw": 0.8}
COMFORT_BAND = {"color": "tab:green", "alpha": 0.1, "lw": 0}
ROTATED_DATES = {"axis": "x", "labelrotation": 30}
PNG = {"format": "png", "dpi": 110, "bbox_inches": "tight"}

#: The paper's Section V results (Jan-Mar 2016): method -> metric -> value.
PAPER_RESULTS = {
    "imitation learning": {"hourly_power_mae_kw": 0.02, "hourly_power_mape_pct": 1.7, "daily_cost_mae_cents": 0.5,
                           "daily_cost_mape_pct": 0.7, "indoor_temp_min_c": 18.8, "indoor_temp_max_c": 20.6,
                           "indoor_temp_mean_c": 19.1, "indoor_temp_std_c": 0.23},
    "forecast-based MILP": {"hourly_power_mae_kw": 0.3, "hourly_power_mape_pct": 18.9, "daily_cost_mae_cents": 3.8,
                            "daily_cost_mape_pct": 3.9, "indoor_temp_min_c": 10.3, "indoor_temp_max_c": 28.8,
                            "indoor_temp_mean_c": 18.7, "indoor_temp_std_c": 2.91},
}


def _fmt(value: float, digits: int) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def format_paper_table(metrics: Mapping[str, Metrics]) -> str:
    """The paper's comparison (power and cost MAE/MAPE, indoor range and σ) beside the paper's values."""
    lines = ["| method | source | hourly power MAE [kW] / MAPE [%] | daily cost MAE [cents] / MAPE [%] | "
             "indoor °C min-max (mean) | σ [K] |",
             "|---|---|---|---|---|---:|"]
    for name, m in metrics.items():
        lines.append(
            f"| {name} | hvacil | {_fmt(m.hourly_power_mae_kw, 4)} / {_fmt(m.hourly_power_mape_pct, 2)} | "
            f"{_fmt(m.daily_cost_mae_cents, 3)} / {_fmt(m.daily_cost_mape_pct, 3)} | "
            f"{m.indoor_temp_min_c:.1f}-{m.indoor_temp_max_c:.1f} ({m.indoor_temp_mean_c:.2f}) | "
            f"{m.indoor_temp_std_c:.3f} |")
        paper = PAPER_RESULTS.get(name)
        if paper:
            lines.append(
                f"| {name} | paper | {paper['hourly_power_mae_kw']} / {paper['hourly_power_mape_pct']} | "
                f"{paper['daily_cost_mae_cents']} / {paper['daily_cost_mape_pct']} | "
                f"{paper['indoor_temp_min_c']}-{paper['indoor_temp_max_c']} ({paper['indoor_temp_mean_c']}) | "
                f"{paper['indoor_temp_std_c']} |")
    return "\n".join(lines)


def format_extended_table(metrics: Mapping[str, Metrics]) -> str:
    """Totals over the test days: discomfort, energy, cost, objective regret, decision time, clipping; and where the
    controllers saw a state estimate, its RMSE per node."""
    nodes = next((list(m.estimation_rmse_k) for m in metrics.values() if m.estimation_rmse_k), [])
    lines = ["| method | discomfort [K·h] | energy [kWh] | cost [cents] | objective [cents] | regret [%] | "
             "decision [µs/step] | planning [ms/day] | clipped steps |"
             + "".join(f" estimate RMSE {n} [K] |" for n in nodes),
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|" + "---:|" * len(nodes)]
    for name, m in metrics.items():
        rmse = m.estimation_rmse_k or {}
        lines.append(f"| {name} | {m.discomfort_kh:.2f} | {m.energy_kwh:.1f} | {m.cost_cents:.1f} | "
                     f"{m.objective_cents:.1f} | {_fmt(m.objective_regret_pct, 3)} | {m.decision_time_us:.1f} | "
                     f"{m.planning_time_ms_per_day:.2f} | {m.clipped_steps} |"
                     + "".join(f" {_fmt(rmse.get(n, float('nan')), 3)} |" for n in nodes))
    return "\n".join(lines)


def counted_slots_text(params: Parameters | None = None) -> str:
    """Which indoor temperatures count, in words: ``slots 2..24`` for the paper's hourly day."""
    steps = 24 if params is None else params.horizon.steps
    if params is not None and params.horizon.penalises_terminal:
        return f"slots 2..{steps + 1}"
    return f"slots 2..{steps}"


def format_mape_notes(metrics: Mapping[str, Metrics], params: Parameters | None = None) -> str:
    """How many steps/days MAPE had to skip because the optimum was zero there."""
    first = next(iter(metrics.values()))
    where = (f"the counted {counted_slots_text(params)}" if params is not None
             else "the controlled slots 2..24 (2..25 in continuous operation)")
    return (f"MAPE of hourly power skips the {first.hourly_power_mape_skipped_hours} hours whose optimal power "
            f"is 0; MAPE of daily cost skips {first.daily_cost_mape_skipped_days} days whose optimal cost is 0 or "
            f"less. Indoor temperatures are those of {where}.")


def format_alpha_table(table, n_days: int, params: Parameters | None = None) -> str:
    """The alpha sweep as a Markdown table beside the paper's values."""
    lines = [f"Effects of alpha over {n_days} days (indoor temperature of {counted_slots_text(params)})", "",
             "| alpha [c/(°F·h)] | alpha [c/(K·h)] | indoor °C (°F) min-max | energy cost [cents] | "
             "discomfort [K·h] | paper °C min-max | paper cost [cents] |",
             "|---:|---:|---|---:|---:|---|---:|"]
    for row in table.itertuples():
        lo_f, hi_f = celsius_to_fahrenheit([row.indoor_temp_min_c, row.indoor_temp_max_c])
        # The paper's values exist for its alphas on its house and day only; elsewhere a dash, not "nan".
        paper_range = ("—" if np.isnan(row.paper_indoor_temp_min_c)
                       else f"{row.paper_indoor_temp_min_c:g}-{row.paper_indoor_temp_max_c:g}")
        paper_cost = "—" if np.isnan(row.paper_energy_cost_cents) else f"{row.paper_energy_cost_cents:g}"
        lines.append(
            f"| {row.alpha_cents_per_f_h:g} | {row.alpha_cents_per_kh:g} | {row.indoor_temp_min_c:.1f}-"
            f"{row.indoor_temp_max_c:.1f} ({lo_f:.1f}-{hi_f:.1f}) | {row.energy_cost_cents:.1f} | "
            f"{row.discomfort_kh:.2f} | {paper_range} | {paper_cost} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- figures

def save_figure(fig, path: Path) -> Path:
    """Write a figure as PNG atomically."""
    return write_atomic(path, lambda tmp: fig.savefig(tmp, **PNG))


class _Figures:
    """``subplots`` like pyplot's, on a bare ``matplotlib.figure.Figure``.

    The figures hvacil writes never touch pyplot's global state: a notebook's
    backend and its inline plots stay as the user set them (no ``matplotlib.use``).
    """

    @staticmethod
    def subplots(*args, figsize=None, **kwargs):
        Figure = require("matplotlib.figure", "drawing figures").Figure

        fig = Figure(figsize=figsize)
        return fig, fig.subplots(*args, **kwargs)


def pyplot() -> _Figures:
    """What the plotting functions draw with: figures outside pyplot, saved with :func:`save_figure`."""
    return _Figures()


def _hourly_times(days: DaySet) -> pd.DatetimeIndex:
    return pd.DatetimeIndex([pd.Timestamp(d) + pd.Timedelta(hours=h) for d in days.dates for h in range(24)])


def plot_outdoor_temperatures(train: DaySet, test: DaySet, path: Path) -> Path:
    """Outdoor temperatures of the training and test days (paper Fig. outdoor_temperature)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=WIDE_FIGURE, gridspec_kw={"width_ratios": [3, 1]})
    for ax, days, title in ((axes[0], train, "training days"), (axes[1], test, "test days")):
        ax.plot(_hourly_times(days), days.outdoor_temp_c.ravel(), ".", **DOTS)
        ax.set_title(f"Outdoor temperature, {title} ({len(days)})")
        ax.set_ylabel("°C")
        ax.tick_params(**ROTATED_DATES)
    return save_figure(fig, path)


def plot_prices(train: DaySet, test: DaySet, path: Path) -> Path:
    """Day-ahead prices paired with the training and test days (paper Fig. DAP)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=WIDE_FIGURE)
    for days, label in ((train, "training (2019 prices)"), (test, "test (2020 prices)")):
        times = pd.DatetimeIndex([pd.Timestamp(d.price_date) + pd.Timedelta(hours=h) for d in days for h in range(24)])
        order = np.argsort(times.values)
        ax.plot(times[order], days.price_cents_per_kwh.ravel()[order], label=label, **THIN_LINE)
    ax.set_ylabel("cents/kWh")
    ax.set_title("Michigan day-ahead price (MISO, MICHIGAN.HUB)")
    ax.legend()
    return save_figure(fig, path)


def plot_forecast(test: DaySet, forecast_c: np.ndarray, path: Path) -> Path:
    """Real and forecast outdoor temperatures of the test days (paper Fig. real)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=WIDE_FIGURE)
    times = _hourly_times(test)
    ax.plot(times, forecast_c.ravel(), label="forecast (real + N(0.5 °F, 6 °F))", **THIN_LINE)
    ax.plot(times, test.outdoor_temp_c.ravel(), label="real", **LINE)
    ax.set_ylabel("°C")
    ax.legend()
    return save_figure(fig, path)


def plot_daily_errors(results: Mapping[str, ClosedLoopResult], optimum: ClosedLoopResult, out_dir: Path
                      ) -> list[Path]:
    """Per-day MAE and MAPE of hourly power and of daily cost, one line per method (paper Figs. MAE/MAPE)."""
    plt = pyplot()
    series = {}
    for name, result in results.items():
        mae, mape, _ = compute_daily_power_errors(result.power_kw, optimum.power_kw)
        cost_error, cost_mape, _ = compute_daily_cost_errors(result, optimum)
        series[name] = {"power_mae": mae, "power_mape": mape, "cost_mae": cost_error, "cost_mape": cost_mape}
    paths = []
    for key, ylabel, title in (("power_mae", "kW", "MAE of hourly power against the optimum"),
                               ("power_mape", "%", "MAPE of hourly power against the optimum"),
                               ("cost_mae", "cents", "MAE of daily energy cost against the optimum"),
                               ("cost_mape", "%", "MAPE of daily energy cost against the optimum")):
        fig, ax = plt.subplots(figsize=DAILY_FIGURE)
        for name, values in series.items():
            ax.plot(optimum.dates, values[key], label=name, **DAILY_LINE)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.tick_params(**ROTATED_DATES)
        ax.legend()
        paths.append(save_figure(fig, out_dir / f"daily_{key}.png"))
    return paths


def plot_indoor_temperatures(results: Mapping[str, ClosedLoopResult], params: Parameters, path: Path) -> Path:
    """Hourly indoor temperature of the controlled slots per method (paper Figs. temperature_il/_fc)."""
    plt = pyplot()
    width, height = PANEL_FIGURE
    fig, axes = plt.subplots(len(results), 1, figsize=(width, height * len(results)), sharex=True, sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (name, result) in zip(axes, results.items()):
        temps = controlled_temps(result.indoor_temp_c, params)
        x = np.arange(temps.size) / temps.shape[1]
        ax.plot(x, temps.ravel(), **THIN_LINE)
        ax.axhspan(params.comfort.lower_c, params.comfort.upper_c, **COMFORT_BAND)
        ax.set_title(f"{name}: {temps.min():.1f}-{temps.max():.1f} °C, mean {temps.mean():.2f}, σ {temps.std():.2f}")
        ax.set_ylabel("°C")
    axes[-1].set_xlabel("test day")
    return save_figure(fig, path)

