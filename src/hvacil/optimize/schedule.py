"""The optimiser's results: the normalised solver outcome and the optimal day's schedule."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import highspy
import numpy as np
import pandas as pd



class SolveStatus(enum.Enum):
    """Outcome of one solve, normalised from HiGHS's model status."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    INFEASIBLE_OR_UNBOUNDED = "infeasible_or_unbounded"
    TIME_LIMIT = "time_limit"
    NODE_LIMIT = "node_limit"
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
    # HiGHS's status for its MIP work limits; hvacil sets only ``mip_max_nodes`` (DayOptimizer's node_limit)
    highspy.HighsModelStatus.kSolutionLimit: SolveStatus.NODE_LIMIT,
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
    """An optimal day: power per step and the states and indoor temperatures it produces.

    Attributes
    ----------
    power_kw : numpy.ndarray, shape (steps,)
        p[1..N] [kW], each held over one step.
    state : numpy.ndarray, shape (steps + 1, n)
        x[1..N+1], the zone model's node temperatures [°C]; row 0 is the given start.
    indoor_temp_c : numpy.ndarray, shape (steps + 1,)
        T[1..N+1] = C x [°C].
    cost_cents, discomfort_kh, objective_cents : float
        The objective over the counted slots (:mod:`hvacil.objective`) [cents, K·h, cents].
    start_discomfort_kh : float
        TDC of the given start times one step, the constant the paper's MOF_2 adds in
        the paper's convention [K·h]; ``paper_objective_cents`` includes it.
    solver_objective_cents : float
        The objective HiGHS reported, less that constant where the model held it [cents];
        equals ``objective_cents`` to solver tolerance.
    status : SolveStatus
    solve_time_s : float
        Wall time of HiGHS's run [s].
    formulation : {"lp", "milp"}
    step_h : float
        Step length [h].
    date : datetime.date or None
    on : numpy.ndarray, shape (steps,), or None
        An on/off unit's state per step (1 on, 0 off; fractional in a relaxation).
    starts : float
        Starts of an on/off unit over the horizon (0 for other equipment).
    start_cents : float
        Start-up penalty included in ``objective_cents`` [cents].
    heat_kw : numpy.ndarray, shape (steps,)
        Heat delivered per step, power x COP (or the heater's efficiency) [kW].
    mip_gap : float
        Relative MIP gap HiGHS reported (0 for an LP; > 0 only when a time-limit or
        node-limit stop was accepted, ``status`` then says so). Against the MILP's bound,
        which is weak for an on/off unit: the incumbent is usually much closer to the
        optimum than this.
    """

    power_kw: np.ndarray
    state: np.ndarray
    indoor_temp_c: np.ndarray
    cost_cents: float
    discomfort_kh: float
    objective_cents: float
    start_discomfort_kh: float
    solver_objective_cents: float
    status: SolveStatus
    solve_time_s: float
    formulation: str
    step_h: float = 1.0
    alpha_cents_per_kh: float = 0.0
    date: object = None
    price_cents_per_kwh: np.ndarray = field(default=None, repr=False)
    outdoor_temp_c: np.ndarray = field(default=None, repr=False)
    state_names: tuple[str, ...] = ("indoor_temp_c",)
    on: np.ndarray | None = field(default=None, repr=False)
    starts: float = 0.0
    start_cents: float = 0.0
    heat_kw: np.ndarray | None = field(default=None, repr=False)
    mip_gap: float = 0.0

    @property
    def paper_objective_cents(self) -> float:
        """MOF_2 as the paper sums it, slot 1 included [cents]."""
        return self.objective_cents + self.alpha_cents_per_kh * self.start_discomfort_kh

    def to_pandas(self) -> pd.DataFrame:
        """One row per step: time, outdoor temperature, price, power, states, indoor temperature at start and end."""
        steps = self.power_kw.size
        frame = pd.DataFrame({
            "step": np.arange(steps),
            "hour": np.arange(steps) * self.step_h,
            "outdoor_temp_c": self.outdoor_temp_c,
            "price_cents_per_kwh": self.price_cents_per_kwh,
            "power_kw": self.power_kw,
            **({} if self.heat_kw is None else {"heat_kw": self.heat_kw}),
            **({} if self.on is None else {"on": self.on}),
            "indoor_temp_c": self.indoor_temp_c[:-1],
            "next_indoor_temp_c": self.indoor_temp_c[1:],
        })
        for i, name in enumerate(self.state_names):
            if name != "indoor_temp_c":
                frame[name] = self.state[:-1, i]
        return frame
