"""The day-ahead optimiser: the paper's MILP (MOF_2) and its exact LP, on one reusable HiGHS model."""

from __future__ import annotations

import enum
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Literal, Sequence

import highspy
import numpy as np
import pandas as pd
import scipy.sparse as sp

from .datasets import Day, DaySet
from .errors import SolverError
from .params import Parameters
from .thermal import compute_discomfort_k, simulate_indoor_temp

Formulation = Literal["lp", "milp"]
FORMULATIONS: tuple[str, ...] = ("lp", "milp")
#: The paper's big-M bounds mu and M of eqs. cons_x_1 and cons_x_3 [°C]: values T never reaches.
PAPER_BIG_M = 1000.0


def new_highs() -> highspy.Highs:
    """A silent HiGHS instance.

    HiGHS prints a banner on standard output when an instance is created, before
    ``output_flag`` can be switched off; that would corrupt ``--format json`` output,
    so file descriptor 1 points at the null device while the instance is made.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            highs = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    highs.setOptionValue("output_flag", False)
    return highs


class SolveStatus(enum.Enum):
    """Outcome of one solve, normalised from HiGHS's model status."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    INFEASIBLE_OR_UNBOUNDED = "infeasible_or_unbounded"
    TIME_LIMIT = "time_limit"
    ITERATION_LIMIT = "iteration_limit"
    INTERRUPTED = "interrupted"
    ERROR = "error"
    UNKNOWN = "unknown"


_HIGHS_STATUS = {
    highspy.HighsModelStatus.kOptimal: SolveStatus.OPTIMAL,
    highspy.HighsModelStatus.kInfeasible: SolveStatus.INFEASIBLE,
    highspy.HighsModelStatus.kUnbounded: SolveStatus.UNBOUNDED,
    highspy.HighsModelStatus.kUnboundedOrInfeasible: SolveStatus.INFEASIBLE_OR_UNBOUNDED,
    highspy.HighsModelStatus.kTimeLimit: SolveStatus.TIME_LIMIT,
    highspy.HighsModelStatus.kIterationLimit: SolveStatus.ITERATION_LIMIT,
    highspy.HighsModelStatus.kInterrupt: SolveStatus.INTERRUPTED,
    highspy.HighsModelStatus.kLoadError: SolveStatus.ERROR,
    highspy.HighsModelStatus.kModelError: SolveStatus.ERROR,
    highspy.HighsModelStatus.kPresolveError: SolveStatus.ERROR,
    highspy.HighsModelStatus.kSolveError: SolveStatus.ERROR,
    highspy.HighsModelStatus.kPostsolveError: SolveStatus.ERROR,
    highspy.HighsModelStatus.kMemoryLimit: SolveStatus.ERROR,
}


def map_highs_status(status) -> SolveStatus:
    """The :class:`SolveStatus` of a ``highspy.HighsModelStatus``."""
    return _HIGHS_STATUS.get(status, SolveStatus.UNKNOWN)


@dataclass(frozen=True, slots=True)
class Schedule:
    """An optimal day: power per slot and the indoor temperatures it produces.

    Attributes
    ----------
    power_kw : numpy.ndarray, shape (hours,)
        p[1..hours] [kW].
    indoor_temp_c : numpy.ndarray, shape (hours + 1,)
        T[1..hours+1] [°C]; element 0 is the given initial temperature.
    cost_cents : float
        Energy cost ``sum p*price`` [cents].
    discomfort_kh : float
        ``sum TDC`` over the slots the objective counts [K·h] (paper: 1..hours,
        continuous: 2..hours+1).
    objective_cents : float
        ``cost + alpha*discomfort`` evaluated from the schedule (MOF_2) [cents].
    solver_objective_cents : float
        The objective HiGHS reported [cents].
    status : SolveStatus
    solve_time_s : float
        Wall time of HiGHS's run [s].
    formulation : {"lp", "milp"}
    date : datetime.date or None
    """

    power_kw: np.ndarray
    indoor_temp_c: np.ndarray
    cost_cents: float
    discomfort_kh: float
    objective_cents: float
    solver_objective_cents: float
    status: SolveStatus
    solve_time_s: float
    formulation: str
    date: object = None
    price_cents_per_kwh: np.ndarray = field(default=None, repr=False)
    outdoor_temp_c: np.ndarray = field(default=None, repr=False)

    def to_pandas(self) -> pd.DataFrame:
        """One row per slot: hour, outdoor temperature, price, power, indoor temperature at the start and end."""
        hours = self.power_kw.size
        return pd.DataFrame({
            "hour": np.arange(hours),
            "outdoor_temp_c": self.outdoor_temp_c,
            "price_cents_per_kwh": self.price_cents_per_kwh,
            "power_kw": self.power_kw,
            "indoor_temp_c": self.indoor_temp_c[:-1],
            "next_indoor_temp_c": self.indoor_temp_c[1:],
        })


class DayOptimizer:
    """One HiGHS model of a day, reused for many days: only costs and right-hand sides change.

    Parameters
    ----------
    params : Parameters
        Zone, comfort band, alpha and horizon convention.
    formulation : {"lp", "milp"}
        ``"milp"``: the paper's model, eqs. w_sum-cons_x_3 with objective MOF_2: three
        binaries w1..w3 and three continuous x1..x3 per counted slot besides p and T,
        big-M bounds mu=-``big_m`` and M=``big_m``. ``"lp"``: the exact LP, TDC as
        slacks ``u >= Tmin - T``, ``v >= T - Tmax``, ``u, v >= 0``; same optimum
        because TDC is convex and its weight is non-negative.
    hours : int, optional
        Number of slots; by default ``params.horizon.hours``. Shorter models serve
        re-planning the rest of a day.
    big_m : float
        The paper's big-M value [°C].

    Notes
    -----
    Slot k of the model is the paper's slot k+1. The counted slots are 1..hours in the
    paper's convention, where T[1] is fixed and its TDC is a constant added to the
    objective, and 2..hours+1 in continuous operation.
    """

    def __init__(self, params: Parameters, *, formulation: Formulation = "lp", hours: int | None = None,
                 big_m: float = PAPER_BIG_M) -> None:
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation={formulation!r} is not allowed; allowed: {', '.join(FORMULATIONS)}")
        self.params = params
        self.formulation = formulation
        self.hours = int(params.horizon.hours if hours is None else hours)
        if self.hours < 1:
            raise ValueError(f"hours={hours!r} must be >= 1")
        self.big_m = float(big_m)
        n = self.hours
        # Temperatures whose TDC is a decision-dependent term of the objective (model indices).
        self._counted = np.arange(1, n + 1) if params.horizon.penalises_terminal else np.arange(1, n)
        self._initial_counted = not params.horizon.penalises_terminal
        self._highs = new_highs()
        if formulation == "milp":
            # Default MIP gaps (1e-4 relative) would stop short of the optimum the LP proves.
            for option, value in (("mip_rel_gap", 0.0), ("mip_abs_gap", 1e-9),
                                  ("mip_feasibility_tolerance", 1e-9), ("primal_feasibility_tolerance", 1e-9)):
                self._highs.setOptionValue(option, value)
        self._build()

    # Column layout: p[0..n-1], T[0..n], then per formulation.
    def _build(self) -> None:
        zone, comfort, alpha = self.params.zone, self.params.comfort, self.params.alpha_cents_per_kh
        n = self.hours
        eps = zone.inertia
        self._p = np.arange(n)
        self._t = n + np.arange(n + 1)
        lower = [np.zeros(n), np.full(n + 1, -np.inf)]
        upper = [np.full(n, zone.max_power_kw), np.full(n + 1, np.inf)]
        cost = [np.zeros(n), np.zeros(n + 1)]
        integrality = [np.zeros(2 * n + 1, dtype=int)]
        rows, cols, vals, row_lo, row_hi = [], [], [], [], []

        def add_row(entries, lo, hi):
            r = len(row_lo)
            for c, v in entries:
                rows.append(r)
                cols.append(int(c))
                vals.append(float(v))
            row_lo.append(lo)
            row_hi.append(hi)
            return r

        # formula_input_temperature: T[k+1] - eps*T[k] - (1-eps)*eta/A*p[k] = (1-eps)*Tout[k]
        gain = (1.0 - eps) * zone.heating_gain_k_per_kw
        self._dyn_rows = np.array([
            add_row([(self._t[k + 1], 1.0), (self._t[k], -eps), (self._p[k], -gain)], 0.0, 0.0) for k in range(n)])
        next_col = 2 * n + 1
        if self.formulation == "lp":
            m = self._counted.size
            u = next_col + np.arange(m)
            v = next_col + m + np.arange(m)
            lower.append(np.zeros(2 * m))
            upper.append(np.full(2 * m, np.inf))
            cost.append(np.full(2 * m, alpha))
            integrality.append(np.zeros(2 * m, dtype=int))
            for j, k in enumerate(self._counted):
                add_row([(self._t[k], 1.0), (u[j], 1.0)], comfort.lower_c, np.inf)   # u >= Tmin - T
                add_row([(self._t[k], 1.0), (v[j], -1.0)], -np.inf, comfort.upper_c)  # v >= T - Tmax
        else:
            counted = np.concatenate([[0], self._counted]) if self._initial_counted else self._counted
            m = counted.size
            base = next_col + 6 * np.arange(m)
            w1, w2, w3, x1, x2, x3 = (base + i for i in range(6))
            lower.append(np.tile([0, 0, 0, -np.inf, -np.inf, -np.inf], m).astype(float))
            upper.append(np.tile([1, 1, 1, np.inf, np.inf, np.inf], m).astype(float))
            # MOF_2: alpha*(Tmin*w1 - x1 + x3 - Tmax*w3)
            per = np.tile([alpha * comfort.lower_c, 0.0, -alpha * comfort.upper_c, -alpha, 0.0, alpha], m)
            cost.append(per)
            integrality.append(np.tile([1, 1, 1, 0, 0, 0], m))
            mu, big = -self.big_m, self.big_m
            for j, k in enumerate(counted):
                add_row([(w1[j], 1), (w2[j], 1), (w3[j], 1)], 1.0, 1.0)                            # w_sum
                add_row([(x1[j], 1), (x2[j], 1), (x3[j], 1), (self._t[k], -1)], 0.0, 0.0)           # x_sum
                add_row([(x1[j], 1), (w1[j], -mu)], 0.0, np.inf)                                   # cons_x_1
                add_row([(x1[j], 1), (w1[j], -comfort.lower_c)], -np.inf, 0.0)
                add_row([(x2[j], 1), (w2[j], -comfort.lower_c)], 0.0, np.inf)                      # cons_x_2
                add_row([(x2[j], 1), (w2[j], -comfort.upper_c)], -np.inf, 0.0)
                add_row([(x3[j], 1), (w3[j], -comfort.upper_c)], 0.0, np.inf)                      # cons_x_3
                add_row([(x3[j], 1), (w3[j], -big)], -np.inf, 0.0)
        lp = highspy.HighsLp()
        col_lower = np.concatenate(lower)
        lp.num_col_ = col_lower.size
        lp.num_row_ = len(row_lo)
        lp.col_cost_ = np.concatenate(cost)
        lp.col_lower_ = col_lower
        lp.col_upper_ = np.concatenate(upper)
        lp.row_lower_ = np.array(row_lo, dtype=float)
        lp.row_upper_ = np.array(row_hi, dtype=float)
        matrix = sp.csc_matrix((vals, (rows, cols)), shape=(lp.num_row_, lp.num_col_))
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = matrix.indptr
        lp.a_matrix_.index_ = matrix.indices
        lp.a_matrix_.value_ = matrix.data
        if self.formulation == "milp":
            lp.integrality_ = [highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
                               for i in np.concatenate(integrality)]
        self._highs.passModel(lp)
        self._t0_col = np.array([self._t[0]], dtype=np.int32)
        self._p_cols = self._p.astype(np.int32)
        self._dyn_rows = self._dyn_rows.astype(np.int32)
        self.num_cols = lp.num_col_
        self.num_rows = lp.num_row_
        self.num_integer = int(np.concatenate(integrality).sum())

    def solve(self, outdoor_temp_c: Sequence[float], price_cents_per_kwh: Sequence[float], initial_temp_c: float,
              *, date=None) -> Schedule:
        """Optimal schedule of one day.

        Parameters
        ----------
        outdoor_temp_c : sequence of float, length ``hours``
            Outdoor temperature in each slot [°C] (real or forecast).
        price_cents_per_kwh : sequence of float, length ``hours``
            Price in each slot [cents/kWh].
        initial_temp_c : float
            T[1], the indoor temperature at the start [°C].
        date : optional
            Label carried into the Schedule and into errors.

        Raises
        ------
        SolverError
            If HiGHS does not prove an optimum.
        """
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        price = np.asarray(price_cents_per_kwh, dtype=float)
        n = self.hours
        if outdoor.shape != (n,) or price.shape != (n,):
            raise ValueError(f"expected {n} outdoor temperatures and prices, "
                             f"got shapes {outdoor.shape} and {price.shape}")
        if not (np.isfinite(outdoor).all() and np.isfinite(price).all() and np.isfinite(initial_temp_c)):
            raise ValueError(f"day {date}: non-finite input")
        h = self._highs
        eps = self.params.zone.inertia
        rhs = (1.0 - eps) * outdoor
        h.changeColsCost(n, self._p_cols, price)
        h.changeRowsBounds(n, self._dyn_rows, rhs, rhs)
        t0 = np.array([initial_temp_c], dtype=float)
        h.changeColsBounds(1, self._t0_col, t0, t0)
        start = time.perf_counter()
        h.run()
        elapsed = time.perf_counter() - start
        status = map_highs_status(h.getModelStatus())
        if status is not SolveStatus.OPTIMAL:
            raise SolverError(f"day {date}: HiGHS ended with status {status.value} "
                              f"({h.modelStatusToString(h.getModelStatus())}) for the {self.formulation.upper()}")
        values = np.asarray(h.getSolution().col_value)
        power = values[: n].copy()
        temps = values[n: 2 * n + 1].copy()
        cost = float(power @ price)
        counted = temps[self._counted]
        discomfort = float(compute_discomfort_k(counted, self.params.comfort).sum())
        offset = 0.0
        if self._initial_counted:
            initial_tdc = float(compute_discomfort_k(initial_temp_c, self.params.comfort))
            discomfort += initial_tdc
            if self.formulation == "lp":  # the LP leaves the constant TDC of the fixed T[1] out of its model
                offset = self.params.alpha_cents_per_kh * initial_tdc
        solver_objective = float(h.getInfo().objective_function_value) + offset
        return Schedule(
            power_kw=power, indoor_temp_c=temps, cost_cents=cost, discomfort_kh=discomfort,
            objective_cents=cost + self.params.alpha_cents_per_kh * discomfort,
            solver_objective_cents=solver_objective, status=status, solve_time_s=elapsed,
            formulation=self.formulation, date=date, price_cents_per_kwh=price, outdoor_temp_c=outdoor)

    def solve_day(self, day: Day, initial_temp_c: float | None = None) -> Schedule:
        """Optimal schedule of a Day; the initial temperature defaults to its outdoor temperature at 00:00 [°C]."""
        start = day.outdoor_temp_c[0] if initial_temp_c is None else initial_temp_c
        return self.solve(day.outdoor_temp_c, day.price_cents_per_kwh, float(start), date=day.date)


def evaluate_objective(power_kw, outdoor_temp_c, price_cents_per_kwh, initial_temp_c, params: Parameters
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cost, discomfort and objective (MOF_2) of given power, as the optimiser counts them.

    Parameters
    ----------
    power_kw, outdoor_temp_c, price_cents_per_kwh : array_like, shape (days, hours) or (hours,)
        Power [kW], outdoor temperature [°C] and price [cents/kWh] per slot.
    initial_temp_c : array_like, shape (days,) or scalar
        T[1] [°C].
    params : Parameters

    Returns
    -------
    cost_cents, discomfort_kh, objective_cents : numpy.ndarray, shape (days,) or scalar
        Discomfort counts slots 1..hours (paper) or 2..hours+1 (continuous).
    """
    temps = simulate_indoor_temp(initial_temp_c, outdoor_temp_c, power_kw, params.zone)
    counted = temps[..., 1:] if params.horizon.penalises_terminal else temps[..., :-1]
    discomfort = compute_discomfort_k(counted, params.comfort).sum(axis=-1)
    cost = (np.asarray(power_kw, dtype=float) * np.asarray(price_cents_per_kwh, dtype=float)).sum(axis=-1)
    return cost, discomfort, cost + params.alpha_cents_per_kh * discomfort


def solve_day(day: Day, params: Parameters, *, initial_temp_c: float | None = None,
              formulation: Formulation = "lp") -> Schedule:
    """Optimal schedule of one Day (builds a model; use :class:`DayOptimizer` for many days).

    Parameters
    ----------
    day : Day
    params : Parameters
    initial_temp_c : float, optional
        T[1] [°C]; by default the day's outdoor temperature at 00:00, as in the paper.
    formulation : {"lp", "milp"}
    """
    return DayOptimizer(params, formulation=formulation, hours=day.hours).solve_day(day, initial_temp_c)


def solve_days(days: DaySet | Sequence[Day], params: Parameters, *, formulation: Formulation = "lp",
               initial_temp_c: float | None = None) -> list[Schedule]:
    """Optimal schedules of many days on one reused model.

    The first day starts from ``initial_temp_c`` (default: its outdoor temperature at
    00:00). In the paper's convention every later day starts from its own outdoor
    temperature at 00:00; in continuous operation from the previous day's T[25].
    """
    days = list(days)
    if not days:
        return []
    optimizer = DayOptimizer(params, formulation=formulation, hours=days[0].hours)
    schedules: list[Schedule] = []
    carry = params.horizon.mode == "continuous"
    start = initial_temp_c
    for day in days:
        schedule = optimizer.solve_day(day, start)
        start = None
        schedules.append(schedule)
        if carry:
            start = float(schedule.indoor_temp_c[-1])
    return schedules
