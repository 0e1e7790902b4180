"""The day-ahead optimiser: the paper's MILP (MOF_2) and its exact LP, on one reusable HiGHS model."""

from __future__ import annotations

import logging
import os
import sys
import threading
import time
from typing import Literal, Sequence

import highspy
import numpy as np
import scipy.sparse as sp

from ..data import Day, DaySet, episode_air_temps, episode_inputs
from ..equipment import IdealHeater, OnOffStatus, round_on_off
from ..errors import ConfigError, SolverError
from ..objective import compute_objective, compute_start_discomfort_kh, count_starts, counted_indices
from ..params import Parameters
from .schedule import Schedule, SolveStatus, map_highs_status

_LOG = logging.getLogger(__name__)
#: The MILP's relative gap at which HiGHS stops: far below any difference a result shows.
MIP_REL_GAP = 1e-10
#: HiGHS outcomes of an LP that say the simplex lost its way, not that the problem has no optimum.
NUMERICAL_FAILURES = (SolveStatus.UNKNOWN, SolveStatus.ERROR)

Formulation = Literal["lp", "milp"]
FORMULATIONS: tuple[str, ...] = ("lp", "milp")
#: The paper's big-M bounds mu and M of eqs. cons_x_1 and cons_x_3 [°C]: values T never reaches.
PAPER_BIG_M = 1000.0


_FD1_LOCK = threading.Lock()


def new_highs() -> highspy.Highs:
    """A silent HiGHS instance.

    HiGHS prints a banner on standard output when an instance is created, before
    ``output_flag`` can be switched off; that would corrupt ``--format json`` output,
    so file descriptor 1 points at the null device while the instance is made.
    """
    with _FD1_LOCK:  # fd 1 is the process's: two threads swapping it at once would lose the real stdout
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
    # One thread: the MIP solver would otherwise start worker threads that fight labelling
    # processes and Dask workers for the cores (and results depend on the thread count).
    highs.setOptionValue("threads", 1)
    return highs


def check_node_limit(node_limit, name: str = "node_limit") -> int | None:
    """A MILP node limit as given (None: no limit), or a :class:`~hvacil.errors.ConfigError` naming ``name``, the
    value and what is allowed."""
    if node_limit is None:
        return None
    if isinstance(node_limit, bool) or not isinstance(node_limit, int) or node_limit < 1:
        raise ConfigError(f"{name}={node_limit!r} is out of range; allowed: an integer >= 1 (or none)")
    return int(node_limit)


def needs_mip(params: Parameters) -> bool:
    """Whether the day's optimum of ``params`` is a true MILP (an on/off unit's binaries), not an LP.

    Such a day takes seconds instead of a fraction of a millisecond: labelling gives
    each day its own chunk, DAgger (one solve per visited step) is refused, and the
    continuous-operation reference is the chained day-by-day optimum.
    """
    return bool(params.equipment.on_off)



def _share(capacity_kw: float) -> float:
    """A mode's coefficient in the shared-capacity row ``h / Pmax + c / Cmax <= 1``: 1 / capacity, or 0 where the
    capacity is 0 (the column is then held at 0 by its bounds)."""
    return 1.0 / float(capacity_kw) if capacity_kw > 0.0 else 0.0


class DayOptimizer:
    """One HiGHS model of a day, reused for many days: only costs and right-hand sides change.

    Parameters
    ----------
    params : Parameters
        Zone model, comfort band, alpha, horizon convention and step.
    formulation : {"lp", "milp"}
        ``"milp"``: the paper's model, eqs. w_sum-cons_x_3 with objective MOF_2: three
        binaries w1..w3 and three continuous x1..x3 per counted slot besides p and x,
        big-M bounds mu=-``big_m`` and M=``big_m``. ``"lp"``: the exact LP, TDC as
        slacks ``u >= Tmin - T``, ``v >= T - Tmax``, ``u, v >= 0``; same optimum
        because TDC is convex and its weight is non-negative.
    steps : int, optional
        Number of steps; by default ``params.horizon.steps``. Shorter models serve
        re-planning the rest of a day, longer ones whole periods.
    big_m : float
        The paper's big-M value [°C].
    relax_on_off : bool
        For an :class:`~hvacil.equipment.OnOffHeatPump`: the on/off variables continuous
        in [0, 1] (the LP relaxation, a lower bound of the MILP).
    time_limit_s : float, optional
        HiGHS's time limit per solve [s]; default none. A MIP gap of 0 is asked for.
    accept_time_limit : bool
        Return the incumbent of a time-limit stop (``status`` TIME_LIMIT, ``mip_gap`` set)
        instead of raising :class:`~hvacil.errors.SolverError`.
    node_limit : int, optional
        A MILP only: HiGHS stops after this many branch-and-bound nodes and the incumbent
        is returned (``status`` NODE_LIMIT, ``mip_gap`` set); a day proven optimal sooner
        is OPTIMAL. Unlike a time limit the result does not depend on the machine or its
        load (one thread). Labelling's option (:func:`hvacil.learning.labelling.label_days`):
        the reference optimum of an evaluation is always proven.
    warm_start : bool
        An on/off unit's MILP only: before each solve, its LP relaxation (on a second,
        relaxed model of the same shape) with the on/off values rounded within the unit's
        minimum run times (:func:`hvacil.equipment.round_on_off`) goes to HiGHS as a
        partial solution, which HiGHS completes (the LP with those values fixed) into a
        first incumbent. The optimum is the same (a MIP gap of 0); where a day has several
        optimal schedules the one returned may differ.

    Notes
    -----
    Step k of the model is the paper's slot k+1. The dynamics rows are
    ``x[k+1] - A x[k] - B_p p[k] = E d[k]`` of the zone's :class:`~hvacil.model.ZoneModel`,
    the comfort terms act on ``T = C x``. The counted slots are those of
    :func:`hvacil.objective.counted_indices`; in the paper's convention the MILP keeps
    slot 1's binaries, as the paper writes it, and its constant TDC is taken out of
    the reported objective.

    Equipment other than the ideal heater changes, per solve, each step's power
    coefficient in the dynamics rows (``-B COP(T_out[k])``) and its bound
    ``Pmax[k] = Qmax(T_out[k]) / COP(T_out[k])``. An on/off unit adds per step a
    binary ``on[k]``, start and stop indicators ``v[k], w[k]`` in [0, 1] with
    ``on[k] - on[k-1] = v[k] - w[k]``, ``Pmin[k] on[k] <= p[k] <= Pmax[k] on[k]``, and the
    standard minimum up/down-time rows ``sum(v[k-U+1..k]) <= on[k]``,
    ``sum(w[k-D+1..k]) <= 1 - on[k]``; the unit's state before the horizon fixes the
    first steps it cannot change. Starts cost ``start_cost_cents`` each.
    """

    def __init__(self, params: Parameters, *, formulation: Formulation = "lp", steps: int | None = None,
                 big_m: float = PAPER_BIG_M, hours: int | None = None, relax_on_off: bool = False,
                 time_limit_s: float | None = None, accept_time_limit: bool = False,
                 warm_start: bool = False, node_limit: int | None = None) -> None:
        if formulation not in FORMULATIONS:
            raise ConfigError(f"formulation={formulation!r} is not allowed; allowed: {', '.join(FORMULATIONS)}")
        self.params = params
        self.model = params.model
        self.formulation = formulation
        self.equipment = params.equipment
        self._ideal = isinstance(self.equipment, IdealHeater)
        self._on_off = bool(self.equipment.on_off)
        self.relax_on_off = bool(relax_on_off)
        self.accept_time_limit = bool(accept_time_limit)
        self.is_mip = formulation == "milp" or (self._on_off and not self.relax_on_off)
        self.warm_start = bool(warm_start) and self._on_off and not self.relax_on_off
        self._relaxed: DayOptimizer | None = None
        if self._on_off:
            self._min_on, self._min_off = self.equipment.min_steps(params.horizon.step_h)
        if hours is not None:  # earlier versions counted hourly slots
            steps = int(round(hours / params.horizon.step_h))
        self.steps = int(params.horizon.steps if steps is None else steps)
        if self.steps < 1:
            raise ConfigError(f"steps={steps!r} must be >= 1")
        self.big_m = float(big_m)
        # Temperatures whose TDC is a decision-dependent term of the objective (model indices).
        self._counted = counted_indices(self.steps, params)
        self._initial_counted = not params.horizon.penalises_terminal
        self._highs = new_highs()
        #: LPs solved again by interior point after the simplex failed numerically (:meth:`_rerun_interior_point`).
        self.numerical_reruns = 0
        self._band_custom = False
        if time_limit_s is not None:
            if isinstance(time_limit_s, bool) or not isinstance(time_limit_s, (int, float)) or not time_limit_s > 0:
                raise ConfigError(f"time_limit_s={time_limit_s!r} is out of range; allowed: a number > 0")
            self._highs.setOptionValue("time_limit", float(time_limit_s))
        self.time_limit_s = time_limit_s
        self.node_limit = check_node_limit(node_limit)
        if self.is_mip and self.node_limit is not None:
            self._highs.setOptionValue("mip_max_nodes", self.node_limit)
        if self.is_mip:
            # Default MIP gaps (1e-4 relative) would stop short of the optimum the LP proves; a relative gap of 0
            # can keep HiGHS proving the last 1e-12 for minutes (a comfort schedule's day), so 1e-10.
            for option, value in (("mip_rel_gap", MIP_REL_GAP), ("mip_abs_gap", 1e-9),
                                  ("mip_feasibility_tolerance", 1e-9), ("primal_feasibility_tolerance", 1e-9)):
                self._highs.setOptionValue(option, value)
        self._build()

    @property
    def hours(self) -> float:
        """Length of the model's horizon [h]."""
        return self.steps * self.params.horizon.step_h

    # Column layout: p[0..N-1], then x[k, s] at N + k*n + s for k = 0..N, then per formulation.
    def _build(self) -> None:
        comfort, alpha = self.params.comfort, self.params.alpha_cents_per_kh
        model = self.model
        n, ns, dt = self.steps, model.n_states, model.step_h
        self._p = np.arange(n)
        self._x = n + np.arange((n + 1) * ns).reshape(n + 1, ns)
        lower = [np.zeros(n), np.full((n + 1) * ns, -np.inf)]
        upper = [np.full(n, model.max_power_kw), np.full((n + 1) * ns, np.inf)]
        cost = [np.zeros(n), np.zeros((n + 1) * ns)]
        integrality = [np.zeros(n + (n + 1) * ns, dtype=int)]
        rows, cols, vals, row_lo, row_hi = [], [], [], [], []

        def add_row(entries, lo, hi):
            r = len(row_lo)
            for c, v in entries:
                if v != 0.0:
                    rows.append(r)
                    cols.append(int(c))
                    vals.append(float(v))
            row_lo.append(lo)
            row_hi.append(hi)
            return r

        def indoor(k):
            # T[k] = C x[k] (the zone's air temperature)
            return [(self._x[k, s], model.c[s]) for s in range(ns)]

        # formula_input_temperature, generalised: x[k+1] - A x[k] - B_p p[k] = E d[k]
        self._dyn_rows = np.array([
            add_row([(self._x[k + 1, s], 1.0)] + [(self._x[k, j], -model.a[s, j]) for j in range(ns)]
                    + [(self._p[k], -model.b_power[s])], 0.0, 0.0)
            for k in range(n) for s in range(ns)])
        next_col = n + (n + 1) * ns
        if self.formulation == "lp":
            m = self._counted.size
            u = next_col + np.arange(m)
            v = next_col + m + np.arange(m)
            lower.append(np.zeros(2 * m))
            upper.append(np.full(2 * m, np.inf))
            cost.append(np.full(2 * m, alpha * dt))
            integrality.append(np.zeros(2 * m, dtype=int))
            band_rows = []
            for j, k in enumerate(self._counted):
                band_rows.append((add_row(indoor(k) + [(u[j], 1.0)], comfort.lower_c, np.inf),    # u >= Tmin - T
                                  add_row(indoor(k) + [(v[j], -1.0)], -np.inf, comfort.upper_c)))  # v >= T - Tmax
            self._band_rows = np.array(band_rows, dtype=np.int32).reshape(-1, 2)
            self._band_slots = self._counted
        else:
            counted = np.concatenate([[0], self._counted]) if self._initial_counted else self._counted
            m = counted.size
            base = next_col + 6 * np.arange(m)
            w1, w2, w3, x1, x2, x3 = (base + i for i in range(6))
            lower.append(np.tile([0, 0, 0, -np.inf, -np.inf, -np.inf], m).astype(float))
            upper.append(np.tile([1, 1, 1, np.inf, np.inf, np.inf], m).astype(float))
            # MOF_2: alpha*(Tmin*w1 - x1 + x3 - Tmax*w3), times the step length
            per = np.tile([alpha * comfort.lower_c, 0.0, -alpha * comfort.upper_c, -alpha, 0.0, alpha], m) * dt
            cost.append(per)
            integrality.append(np.tile([1, 1, 1, 0, 0, 0], m))
            mu, big = -self.big_m, self.big_m
            band_rows = []
            for j, k in enumerate(counted):
                add_row([(w1[j], 1), (w2[j], 1), (w3[j], 1)], 1.0, 1.0)                            # w_sum
                add_row([(x1[j], 1), (x2[j], 1), (x3[j], 1)] + [(c, -v) for c, v in indoor(k)], 0.0, 0.0)  # x_sum
                add_row([(x1[j], 1), (w1[j], -mu)], 0.0, np.inf)                                   # cons_x_1
                band_rows.append((add_row([(x1[j], 1), (w1[j], -comfort.lower_c)], -np.inf, 0.0),
                                  add_row([(x2[j], 1), (w2[j], -comfort.lower_c)], 0.0, np.inf),   # cons_x_2
                                  add_row([(x2[j], 1), (w2[j], -comfort.upper_c)], -np.inf, 0.0),
                                  add_row([(x3[j], 1), (w3[j], -comfort.upper_c)], 0.0, np.inf)))  # cons_x_3
                add_row([(x3[j], 1), (w3[j], -big)], -np.inf, 0.0)
            self._band_rows = np.array(band_rows, dtype=np.int32).reshape(-1, 4)
            self._band_slots = counted
            self._band_cols = (w1, w2, w3)
        if self._on_off:
            next_col = sum(len(c) for c in cost)
            on, start, stop = (next_col + i * n + np.arange(n) for i in range(3))
            self._on, self._start, self._stop = on, start, stop
            lower.append(np.zeros(3 * n))
            upper.append(np.ones(3 * n))
            cost.append(np.concatenate([np.zeros(n), np.full(n, float(self.equipment.start_cost_cents)),
                                        np.zeros(n)]))
            integrality.append(np.concatenate([np.full(n, 0 if self.relax_on_off else 1), np.zeros(2 * n, dtype=int)]))
            pmax0 = model.max_power_kw  # placeholders: the day's limits are set in solve()
            self._cap_rows = np.array([add_row([(self._p[k], 1.0), (on[k], -pmax0)], -np.inf, 0.0) for k in range(n)])
            self._floor_rows = np.array([add_row([(self._p[k], 1.0), (on[k], -1e-3)], 0.0, np.inf)
                                         for k in range(n)])
            # on[k] - on[k-1] - v[k] + w[k] = 0; for k = 0 the state before the horizon is the right-hand side
            self._switch_row0 = add_row([(on[0], 1.0), (start[0], -1.0), (stop[0], 1.0)], 0.0, 0.0)
            for k in range(1, n):
                add_row([(on[k], 1.0), (on[k - 1], -1.0), (start[k], -1.0), (stop[k], 1.0)], 0.0, 0.0)
            for k in range(n):
                if self._min_on > 1:
                    add_row([(start[j], 1.0) for j in range(max(0, k - self._min_on + 1), k + 1)] + [(on[k], -1.0)],
                            -np.inf, 0.0)
                if self._min_off > 1:
                    add_row([(stop[j], 1.0) for j in range(max(0, k - self._min_off + 1), k + 1)] + [(on[k], 1.0)],
                            -np.inf, 1.0)
        self._cools = bool(self.equipment.cools)
        if self._cools:
            # Cooling: c[k] >= 0 removes B eer c[k] of heat; heating and cooling share the unit's capacity,
            # p[k] / Pmax + c[k] / Cmax <= 1 (a reversible unit runs one mode at a time; paying for both, the
            # optimum never runs both in a step at a positive price).
            next_col = sum(len(c) for c in cost)
            cool = next_col + np.arange(n)
            self._c = cool
            eer, cmax = self.equipment.cooling_limits(model, np.zeros(n))
            lower.append(np.zeros(n))
            upper.append(cmax.astype(float))
            cost.append(np.zeros(n))
            integrality.append(np.zeros(n, dtype=int))
            self._cool_entries = []  # (row, column, B[s], k): the entries a unit's per-step EER scales
            for k in range(n):
                for s in range(ns):
                    if model.b[s] != 0.0:
                        rows.append(int(self._dyn_rows[k * ns + s]))
                        cols.append(int(cool[k]))
                        vals.append(float(model.b[s] * eer[k]))
                        self._cool_entries.append((rows[-1], cols[-1], float(model.b[s]), k))
            self._share_rows = np.array([add_row([(self._p[k], _share(model.max_power_kw)), (cool[k], _share(cmax[k]))],
                                                 -np.inf, 1.0) for k in range(n)])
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
        if self.is_mip:
            lp.integrality_ = [highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
                               for i in np.concatenate(integrality)]
        self._highs.passModel(lp)
        self._x0_cols = self._x[0].astype(np.int32)
        self._p_cols = self._p.astype(np.int32)
        self._dyn_rows = self._dyn_rows.astype(np.int32)
        # Dynamics entries of p[k] that the equipment's COP scales: (row, column, B[s]) for every B[s] != 0.
        nonzero = [s for s in range(ns) if model.b[s] != 0.0]
        self._heat_entries = [(int(self._dyn_rows[k * ns + s]), int(self._p[k]), float(model.b[s]), k)
                              for k in range(n) for s in nonzero]
        if self._on_off:
            self._on_cols = self._on.astype(np.int32)
        if self._cools:
            self._c_cols = self._c.astype(np.int32)
        self.num_cols = lp.num_col_
        self.num_rows = lp.num_row_
        self.num_integer = int(np.concatenate(integrality).sum())

    def solve(self, outdoor_temp_c: Sequence[float], price_cents_per_kwh: Sequence[float], initial_state,
              *, date=None, initial_status: OnOffStatus | None = None, fixed_on=None, start_step: int = 0,
              band=None, air_temp_c: Sequence[float] | None = None) -> Schedule:
        """Optimal schedule of one horizon.

        Parameters
        ----------
        outdoor_temp_c : sequence of float, length ``steps``
            Outdoor temperature in each step [°C] (real or forecast).
        price_cents_per_kwh : sequence of float, length ``steps``
            Price in each step [cents/kWh].
        initial_state : float or array_like of shape (n,)
            x[1], the node temperatures at the start [°C]; a single number puts every
            node at that temperature.
        date : datetime.date, optional
            The day the horizon starts on: a comfort schedule's band depends on it (needed
            then); also the label carried into the Schedule and into errors.
        initial_status : OnOffStatus, optional
            An on/off unit's state before the horizon and how many steps it has been in
            it; default: off long enough to start at once.
        fixed_on : sequence of {0, 1}, optional
            An on/off unit's state per step, fixed (the LP for given switching, as in
            the feasibility repair of a relaxation).
        start_step : int
            The step of ``date`` the horizon starts at (MPC's re-plans start mid-day): where the comfort band follows
            a schedule, the band of each temperature is that of its time of day.
        band : pair of array_like, shape (steps + 1,), optional
            The band at ``T[1..N+1]`` [°C], instead of the one ``date`` and ``start_step`` give (a period of days
            that are not consecutive).
        air_temp_c : sequence of float, length ``steps``, optional
            The outdoor air temperature in each step [°C], where ``outdoor_temp_c`` is a sol-air temperature (sun and
            people folded in, :attr:`hvacil.data.Day.air_temp_c`): a heat pump's COP, EER and limits follow the air.
            By default ``outdoor_temp_c``.

        Raises
        ------
        SolverError
            If HiGHS does not prove an optimum.
        """
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        price = np.asarray(price_cents_per_kwh, dtype=float)
        n, model = self.steps, self.model
        if outdoor.shape != (n,) or price.shape != (n,):
            raise ConfigError(f"day {date}: expected {n} outdoor temperatures and prices (one per step), "
                              f"got shapes {outdoor.shape} and {price.shape}")
        x0 = np.asarray(initial_state, dtype=float)
        x0 = model.uniform_state(x0) if x0.ndim == 0 else x0
        if x0.shape != (model.n_states,):
            raise ConfigError(f"day {date}: initial state has shape {x0.shape}; the zone model has "
                              f"{model.n_states} states ({', '.join(model.state_names)})")
        air = outdoor if air_temp_c is None else np.asarray(air_temp_c, dtype=float)
        if air.shape != (n,):
            raise ConfigError(f"day {date}: expected {n} outdoor air temperatures (one per step), got shape "
                              f"{air.shape}")
        if not (np.isfinite(outdoor).all() and np.isfinite(price).all() and np.isfinite(x0).all()
                and np.isfinite(air).all()):
            raise ConfigError(f"day {date}: non-finite input")
        h = self._highs
        rhs = (outdoor[:, None] * model.e[:, 0][None, :]).ravel()
        h.changeColsCost(n, self._p_cols, price * model.step_h)
        if self._cools:
            h.changeColsCost(n, self._c_cols, price * model.step_h)
        h.changeRowsBounds(self._dyn_rows.size, self._dyn_rows, rhs, rhs)
        h.changeColsBounds(model.n_states, self._x0_cols, x0, x0)
        heat_per_kw = np.full(n, model.efficiency)
        if not self._ideal:
            limits = self.equipment.limits(model, air)
            heat_per_kw = limits.heat_per_kw
            for row, col, b_s, k in self._heat_entries:
                h.changeCoeff(row, col, -b_s * heat_per_kw[k])
            h.changeColsBounds(n, self._p_cols, np.zeros(n), limits.max_power_kw)
        if self._cools and not self._ideal:  # a heat pump's EER and cooling capacity follow the outdoor air too
            eer, cmax = self.equipment.cooling_limits(model, air)
            for row, col, b_s, k in self._cool_entries:
                h.changeCoeff(row, col, b_s * eer[k])
            h.changeColsBounds(n, self._c_cols, np.zeros(n), cmax)
            for k, row in enumerate(self._share_rows):
                h.changeCoeff(int(row), int(self._p[k]), _share(limits.max_power_kw[k]))
                h.changeCoeff(int(row), int(self._c[k]), _share(cmax[k]))
        if self._on_off:
            status0 = OnOffStatus() if initial_status is None else initial_status
            self._set_on_off(limits, status0, fixed_on, date)
        comfort = self.params.comfort
        given = band is not None
        band = tuple(np.asarray(b, dtype=float) for b in (band if given else
                                                         comfort.bounds(date, n, model.step_h, start_step)))
        if band[0].shape != (n + 1,) or band[1].shape != (n + 1,):
            raise ConfigError(f"day {date}: the comfort band needs {n + 1} values per bound (T[1..N+1]), got "
                              f"shapes {band[0].shape} and {band[1].shape}")
        # The model holds the parameters' own band from its build: it changes where a schedule or a caller says so,
        # and goes back after a caller's band.
        if given or comfort.scheduled or self._band_custom:
            self._set_band(*band)
        self._band_custom = given and not comfort.scheduled
        start = time.perf_counter()
        if self.warm_start and fixed_on is None:
            h.setSolution(n, self._on_cols, self._incumbent_on(outdoor, price, x0, date, status0, start_step,
                                                                band if given else None, air))
        h.run()
        status = map_highs_status(h.getModelStatus())
        if status in NUMERICAL_FAILURES and not self.is_mip:
            status = self._rerun_interior_point()
        elapsed = time.perf_counter() - start
        gap = 0.0
        if ((status is SolveStatus.TIME_LIMIT and self.accept_time_limit or status is SolveStatus.NODE_LIMIT)
                and h.getInfo().primal_solution_status == 2):
            gap = float(h.getInfo().mip_gap)
        elif status is not SolveStatus.OPTIMAL:
            what = "the MILP" if self.is_mip else "the LP"
            limit = "" if self.time_limit_s is None else f" after {self.time_limit_s:g} s"
            if status is SolveStatus.NODE_LIMIT:
                hint = f" after {self.node_limit} nodes before any feasible schedule was found; raise the node limit"
            elif status is not SolveStatus.TIME_LIMIT:
                hint = ""
            elif self.accept_time_limit:  # stopped before any feasible schedule was found
                hint = f"{limit} before any feasible schedule was found; raise the time limit"
            else:
                hint = f"{limit} (gap {h.getInfo().mip_gap:.3g}); raise time_limit_s or accept time-limit stops"
            raise SolverError(f"day {date}: HiGHS ended with status {status.value} "
                              f"({h.modelStatusToString(h.getModelStatus())}) for {what}{hint}")
        values = np.asarray(h.getSolution().col_value)
        power = values[:n].copy()
        heat = power * heat_per_kw
        if self._cools:  # signed: a negative power cools
            cooling = values[self._c]
            eer = self.equipment.cooling_limits(model, air)[0]
            power = power - cooling
            heat = heat - cooling * eer
        state = values[self._x].copy()
        temps = model.indoor_temp_c(state)
        on, starts = None, 0.0
        if self._on_off:
            on = values[self._on].copy()
            if not self.relax_on_off:
                on = np.round(on)
            starts = float(count_starts(on, status0.on))
        parts = compute_objective(power, price, temps, self.params, starts, bounds=band)
        start_kh = float(compute_start_discomfort_kh(temps[0], self.params, band[0][0], band[1][0]))
        solver_objective = float(h.getInfo().objective_function_value)
        if self.formulation == "milp" and self._initial_counted:  # the paper's MILP holds slot 1's constant TDC
            solver_objective -= self.params.alpha_cents_per_kh * start_kh
        return Schedule(
            power_kw=power, state=state, indoor_temp_c=temps, cost_cents=float(parts.cost_cents),
            discomfort_kh=float(parts.discomfort_kh), objective_cents=float(parts.objective_cents),
            start_discomfort_kh=start_kh, solver_objective_cents=solver_objective, status=status,
            solve_time_s=elapsed, formulation=self.formulation, step_h=model.step_h,
            alpha_cents_per_kh=self.params.alpha_cents_per_kh, date=date, price_cents_per_kwh=price,
            outdoor_temp_c=outdoor, state_names=model.state_names, on=on, starts=starts,
            start_cents=float(parts.start_cents), heat_kw=heat, mip_gap=gap)

    def _set_band(self, lower: np.ndarray, upper: np.ndarray) -> None:
        """The comfort band of each counted temperature into the model: the LP's row bounds, or the MILP's
        coefficients and costs of the band's ends."""
        h = self._highs
        slots = self._band_slots
        lo, hi = lower[slots], upper[slots]
        rows = self._band_rows
        if self.formulation == "lp":
            h.changeRowsBounds(len(slots), rows[:, 0], lo, np.full(len(slots), np.inf))
            h.changeRowsBounds(len(slots), rows[:, 1], np.full(len(slots), -np.inf), hi)
            return
        w1, w2, w3 = self._band_cols
        for j in range(len(slots)):
            h.changeCoeff(int(rows[j, 0]), int(w1[j]), -float(lo[j]))
            h.changeCoeff(int(rows[j, 1]), int(w2[j]), -float(lo[j]))
            h.changeCoeff(int(rows[j, 2]), int(w2[j]), -float(hi[j]))
            h.changeCoeff(int(rows[j, 3]), int(w3[j]), -float(hi[j]))
        alpha, dt = self.params.alpha_cents_per_kh, self.model.step_h
        h.changeColsCost(len(slots), np.asarray(w1, dtype=np.int32), alpha * lo * dt)
        h.changeColsCost(len(slots), np.asarray(w3, dtype=np.int32), -alpha * hi * dt)

    def _set_on_off(self, limits, status0: OnOffStatus, fixed_on, date) -> None:
        """The day's on/off coefficients and the steps the state before the horizon fixes."""
        h, n = self._highs, self.steps
        for k in range(n):
            h.changeCoeff(int(self._cap_rows[k]), int(self._on[k]), -float(limits.max_power_kw[k]))
            h.changeCoeff(int(self._floor_rows[k]), int(self._on[k]), -float(limits.min_power_kw[k]))
        before = 1.0 if status0.on else 0.0
        h.changeRowBounds(int(self._switch_row0), before, before)
        low, high = np.zeros(n), np.ones(n)
        held = (self._min_on if status0.on else self._min_off) - int(status0.steps_in_state)
        if held > 0:
            low[:held], high[:held] = before, before
        if fixed_on is not None:
            fixed = np.asarray(fixed_on, dtype=float)
            if fixed.shape != (n,) or not np.isin(fixed, (0.0, 1.0)).all():
                raise ConfigError(f"day {date}: fixed_on needs {n} values of 0 or 1, got shape {fixed.shape}")
            if ((fixed < low) | (fixed > high)).any():
                raise ConfigError(f"day {date}: fixed_on switches within the minimum run time of the unit's "
                                  f"state before the horizon ({'on' if status0.on else 'off'} for "
                                  f"{status0.steps_in_state} steps)")
            low, high = fixed, fixed
        h.changeColsBounds(n, self._on_cols, low, high)

    def _incumbent_on(self, outdoor, price, x0, date, status0: OnOffStatus, start_step: int, band, air
                      ) -> np.ndarray:
        """The warm start's on/off values: the LP relaxation's, rounded within the minimum run times."""
        if self._relaxed is None:
            self._relaxed = DayOptimizer(self.params, formulation=self.formulation, steps=self.steps,
                                         big_m=self.big_m, relax_on_off=True)
        relaxed = self._relaxed.solve(outdoor, price, x0, date=date, initial_status=status0, start_step=start_step,
                                      band=band, air_temp_c=air)
        return round_on_off(relaxed.on, status0, self._min_on, self._min_off)

    def _rerun_interior_point(self) -> SolveStatus:
        """The LP again by HiGHS's interior-point method without presolve, after the dual simplex failed numerically.

        Long chains of days under household price levels (weeks of a two-node house at
        20 cents/kWh) can end HiGHS's simplex in a loss of feasibility after postsolve,
        status "Not Set"; its interior-point method solves the same LP to the optimum a
        simulation of the schedule confirms. Counted in ``self.numerical_reruns``.
        """
        h = self._highs
        self.numerical_reruns += 1
        _LOG.info("HiGHS's simplex failed numerically on a %d-step LP; solved again by interior point", self.steps)
        h.setOptionValue("solver", "ipm")
        h.setOptionValue("presolve", "off")
        try:
            h.clearSolver()
            h.run()
            return map_highs_status(h.getModelStatus())
        finally:
            h.setOptionValue("solver", "choose")
            h.setOptionValue("presolve", "choose")
            h.clearSolver()

    def solve_day(self, day: Day, initial_state=None, *, initial_status: OnOffStatus | None = None) -> Schedule:
        """Optimal schedule of the first ``hours`` of a Day, inputs held over each hour's steps.

        The start defaults to every node at the day's outdoor temperature at 00:00 [°C].
        """
        outdoor, price = episode_inputs(day, int(round(self.hours)), self.model.step_h)
        start = day.outdoor_temp_c[0] if initial_state is None else initial_state
        return self.solve(outdoor, price, start, date=day.date, initial_status=initial_status,
                          air_temp_c=episode_air_temps(day, int(round(self.hours)), self.model.step_h))


def solve_day(day: Day, params: Parameters, *, initial_state=None, formulation: Formulation = "lp",
              initial_temp_c: float | None = None) -> Schedule:
    """Optimal schedule of one Day (builds a model; use :class:`DayOptimizer` for many days).

    Parameters
    ----------
    day : Day
    params : Parameters
    initial_state : float or array_like, optional
        x[1] [°C]; by default every node at the day's outdoor temperature at 00:00, as in the paper.
    formulation : {"lp", "milp"}
    initial_temp_c : float, optional
        The same as a uniform ``initial_state`` (the name of earlier versions).
    """
    start = initial_temp_c if initial_state is None else initial_state
    return DayOptimizer(params, formulation=formulation).solve_day(day, start)


def solve_days(days: DaySet | Sequence[Day], params: Parameters, *, formulation: Formulation = "lp",
               initial_state=None, initial_temp_c: float | None = None) -> list[Schedule]:
    """Optimal schedules of many days on one reused model.

    The first day starts from ``initial_state`` (default: every node at its outdoor
    temperature at 00:00). In the paper's convention every later day starts from its
    own outdoor temperature at 00:00; in continuous operation from the previous day's
    final state.
    """
    days = list(days)
    if not days:
        return []
    optimizer = DayOptimizer(params, formulation=formulation)
    schedules: list[Schedule] = []
    carry = params.horizon.mode == "continuous"
    start = initial_temp_c if initial_state is None else initial_state
    for day in days:
        schedule = optimizer.solve_day(day, start)
        start = None
        schedules.append(schedule)
        if carry:
            start = schedule.state[-1]
    return schedules
