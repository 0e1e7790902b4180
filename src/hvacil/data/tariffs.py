"""Days with the prices the household pays (:class:`hvacil.tariff.Tariff`), and the check that a tariff's price
file is at the level the tariff assumes.

Every command applies the parameters' tariff to the days it loads, once, before
anything runs on them: the optimiser, the controllers and the metrics see only the
household's prices [cents/kWh].
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from ..errors import DataError
from ..tariff import Tariff
from .days import DaySet

_LOG = logging.getLogger("hvacil.data")

#: A price file whose median is above this is at a household's (retail) level already, not a wholesale market's
#: (the packaged MISO day-ahead prices: median about 2.3 cents/kWh; households pay 20-35) [cents/kWh].
RETAIL_LEVEL_CENTS_PER_KWH = 10.0
#: No household pays a day's mean above this [cents/kWh]: a price file in $/MWh read as cents/kWh, or a charge
#: given in the wrong unit.
HOUSEHOLD_MEAN_CEILING_CENTS_PER_KWH = 150.0


def apply_tariff(days: DaySet, tariff: Tariff) -> DaySet:
    """The days with the prices ``tariff`` makes of their price-file prices [cents/kWh] (the same days for the
    default tariff)."""
    if tariff.is_file_prices:
        return days
    changed = tuple(dataclasses.replace(d, price_cents_per_kwh=tariff.hourly(d.price_cents_per_kwh,
                                                                             d.date.weekday() >= 5))
                    for d in days)
    return DaySet(changed, days.report)


def check_price_level(days: DaySet, tariff: Tariff, source: str, paid: DaySet | None = None) -> None:
    """Check the level of a tariff's prices: before and after the tariff (``days`` hold the price file's prices).

    Warns where a tariff adds a network charge or taxes to a price file already at a
    retail level (median above :data:`RETAIL_LEVEL_CENTS_PER_KWH`: counted twice?);
    raises :class:`DataError` naming ``source`` where a day's mean household price
    exceeds :data:`HOUSEHOLD_MEAN_CEILING_CENTS_PER_KWH`. ``paid``: the days with the tariff
    applied already (:func:`apply_tariff`), where the caller has them.
    """
    if not len(days):
        return
    if tariff.uses_file and (tariff.network_cents_per_kwh or tariff.tax_percent):
        median = float(np.median(days.price_cents_per_kwh))
        if median > RETAIL_LEVEL_CENTS_PER_KWH:
            _LOG.warning(f"hvacil: warning: {source}: the prices have a median of {median:.1f} cents/kWh, a "
                         f"household's level already (wholesale markets: a few cents/kWh); the tariff adds a network "
                         f"charge of {tariff.network_cents_per_kwh:g} cents/kWh and {tariff.tax_percent:g} % tax on "
                         "top: are they counted twice?")
    paid = (apply_tariff(days, tariff) if paid is None else paid).price_cents_per_kwh.mean(axis=1)
    worst = int(np.argmax(paid))
    if paid[worst] > HOUSEHOLD_MEAN_CEILING_CENTS_PER_KWH:
        raise DataError(f"{source}: on {days.dates[worst]} the household would pay {paid[worst]:.1f} cents/kWh on "
                        f"average ({tariff.describe()}); allowed: a day's mean of at most "
                        f"{HOUSEHOLD_MEAN_CEILING_CENTS_PER_KWH:g} cents/kWh. Is a price or charge in $/MWh? "
                        "(divide by 10 for cents/kWh); or skip this check with --skip-plausibility-checks")
