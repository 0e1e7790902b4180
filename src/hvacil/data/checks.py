"""What selected days say about themselves before anything runs on them: what the selection left out, the
°F plausibility test against the building, and the warning for negative last prices in the paper's convention.

The command line runs these on every file a user gives; a script calls them the same way.
"""

from __future__ import annotations

import logging

from ..errors import DataError
from ..params import Parameters
from .days import DaySet

_LOG = logging.getLogger("hvacil.data")
#: The level of reports about the data (what a selection left out): above progress, so ``--quiet`` keeps them.
DATA = 25
logging.addLevelName(DATA, "DATA")


def report_days(days: DaySet, packaged: bool = False) -> None:
    """Log what building the days left out or trimmed (nothing is dropped silently), at level :data:`DATA`.

    For the packaged files only the days the month filter left out are news (their
    partial first and last days are the same every time).
    """
    report = days.report
    if packaged:
        if report.month_filtered_days:
            months = ", ".join(str(m) for m in report.excluded_months)
            _LOG.log(DATA, f"days: {len(days)} selected; {len(report.month_filtered_days)} days of months {months} "
                     "left out (--months to choose)")
    elif (report.month_filtered_days or report.incomplete_days_dropped or report.unpaired_days_dropped
            or report.boundary_hours_trimmed or report.price_hours_trimmed):
        _LOG.log(DATA, f"days: {len(days)} selected; {report.describe()}")


def count_negative_last_prices(days: DaySet, params: Parameters) -> int:
    """Days whose last price is negative where the objective does not count the temperature after the day.

    There the optimum heats at full power in the last step (to about 60 °C with the
    paper's house): nothing values the temperature it leads to. Continuous operation
    counts it. Logs a warning naming the count and the remedy; returns the count.
    """
    if params.horizon.penalises_terminal:
        return 0
    last = int((days.price_cents_per_kwh[:, -1] < 0).sum())
    if last:
        _LOG.warning(f"hvacil: warning: {last} day(s) end with a negative price; in the paper's convention the "
                     "temperature after the last hour is not counted, so the optimum heats at full power then (to "
                     "about 60 °C with the paper's house). For real-time or negative prices use continuous "
                     "operation ([horizon] mode = \"continuous\" in --params), which counts it")
    return last


def check_heating_climate(days: DaySet, params: Parameters, source: str) -> None:
    """Refuse days that average warmer outdoors than the comfort band's top: nothing to heat (°F read as °C?);
    warn where they average at or above its bottom: little to heat, which a °F file read as °C also gives.

    Raises :class:`DataError` naming ``source`` (the temperature file), the mean and the band.
    """
    mean = float(days.outdoor_temp_c.mean())
    if params.comfort.lower_c <= mean <= params.comfort.upper_c:
        _LOG.warning(f"hvacil: warning: {source}: the {len(days)} selected days average {mean:.1f} °C outdoors, at "
                     f"or above the comfort band's bottom ({params.comfort.lower_c:g} °C): little heating is needed. "
                     "If the file is in °F (a winter of 20-40 °F reads like this), convert it to °C")
    if mean > params.comfort.upper_c:
        raise DataError(f"{source}: the {len(days)} selected days average {mean:.1f} °C outdoors, "
                        f"above the comfort band's top ({params.comfort.upper_c:g} °C): nothing to heat. Is "
                        "the file in °F? Convert it to °C, or pass --skip-plausibility-checks")
