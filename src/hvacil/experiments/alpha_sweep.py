"""The paper's Table "effects of alpha": indoor temperature range and energy cost over historical days."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from ..data import DaySet
from ..objective import compute_objective, controlled_temps
from ..optimize import Formulation, solve_days
from ..params import PAPER, Parameters
from ..units import per_fahrenheit_to_per_kelvin

#: The paper's alpha values [cents/(°F·h)].
PAPER_ALPHAS_CENTS_PER_F_H = (1.0, 2.0, 3.0, 4.0, 5.0)
#: The paper's Table "effects of alpha": alpha [cents/(°F·h)] -> (min °C, max °C, total cost [cents]).
PAPER_ALPHA_TABLE = {1.0: (9.7, 27.7, 30341.9), 2.0: (18.7, 27.7, 30353.6), 3.0: (18.9, 27.7, 30353.7),
                     4.0: (19.0, 27.7, 30353.8), 5.0: (19.0, 27.7, 30353.8)}


@dataclass(frozen=True, slots=True)
class AlphaSweepResult:
    """One row per alpha: range of the controlled hours' indoor temperature and total cost."""

    table: pd.DataFrame
    n_days: int

    def to_pandas(self) -> pd.DataFrame:
        return self.table.copy()


def run_alpha_sweep(days: DaySet, params: Parameters,
                    alphas_cents_per_f_h: Sequence[float] = PAPER_ALPHAS_CENTS_PER_F_H,
                    formulation: Formulation = "lp") -> AlphaSweepResult:
    """Solve every day for each alpha and summarise as the paper's Table "effects of alpha".

    Parameters
    ----------
    days : DaySet
        The historical days.
    params : Parameters
        Everything but alpha, which each row replaces.
    alphas_cents_per_f_h : sequence of float
        Discomfort weights in the paper's unit [cents/(°F·h)]; each is converted to
        [cents/(K·h)] by multiplying by 1.8.
    formulation : {"lp", "milp"}

    Returns
    -------
    AlphaSweepResult
        Columns ``alpha_cents_per_f_h``, ``alpha_cents_per_kh``, ``indoor_temp_min_c``,
        ``indoor_temp_max_c`` (slots 2..24, the hours the controller acts on),
        ``energy_cost_cents``, ``discomfort_kh`` (slots 2..24), and the paper's values.
    """
    rows = []
    # The paper's values belong to the paper's house, day and step: beside anything else they would mislead.
    comparable = params.replace(alpha_cents_per_kh=PAPER.alpha_cents_per_kh) == PAPER
    for alpha_f in alphas_cents_per_f_h:
        alpha_k = per_fahrenheit_to_per_kelvin(alpha_f)
        # solve_days chains the days in continuous operation, as that convention means.
        schedules = solve_days(days, params.replace(alpha_cents_per_kh=alpha_k), formulation=formulation)
        temps = np.stack([s.indoor_temp_c for s in schedules])
        controlled = controlled_temps(temps, params)
        parts = compute_objective(np.stack([s.power_kw for s in schedules]),
                                  np.stack([s.price_cents_per_kwh for s in schedules]), temps, params,
                                  dates=[s.date for s in schedules])
        paper = PAPER_ALPHA_TABLE.get(float(alpha_f), (np.nan, np.nan, np.nan)) if comparable else (np.nan,) * 3
        rows.append({
            "alpha_cents_per_f_h": float(alpha_f),
            "alpha_cents_per_kh": alpha_k,
            "indoor_temp_min_c": float(controlled.min()),
            "indoor_temp_max_c": float(controlled.max()),
            "energy_cost_cents": float(parts.cost_cents.sum()),
            "discomfort_kh": float(parts.discomfort_kh.sum()),
            "paper_indoor_temp_min_c": paper[0],
            "paper_indoor_temp_max_c": paper[1],
            "paper_energy_cost_cents": paper[2],
        })
    return AlphaSweepResult(pd.DataFrame(rows), len(days))
