"""The building: zone models as linear state-space systems x[k+1] = A x[k] + B q[k] + E d[k], T = C x.

Every part of hvacil that needs the zone's dynamics (optimiser, closed-loop
simulator, rules, safety layer, thermostat, DAgger) reads them from one
:class:`ZoneModel`. Three descriptions of a building produce one:

- :class:`SingleZone`, the paper's one-state zone (the paper's zone equation, its eq. formula_input_temperature);
- :class:`TwoNode`, the 2R2C grey-box model of building MPC (air node + thermal mass);
- :class:`LinearZone`, any discrete-time linear model a user brings as matrices.

States are node temperatures [°C]; the heat input ``q`` [kW of heat] enters through
``B``; the disturbances ``d = (T_out, I_sol, Q_int)`` enter through the columns of
``E``: the outdoor temperature [°C], the solar irradiance on the windows [W/m²]
(times the zone's effective aperture [m²]: kW of heat) and the internal gains of
people and appliances [kW]. The heater is the paper's ideal one: heat =
``efficiency`` x electric power, power in [0, ``max_power_kw``].

Sun and people enter the zone the way the outdoor temperature does (the columns of
``E`` are parallel; :class:`ZoneModel` checks it), so their effect is exactly that of
an outdoor temperature raised by ``w_sol I_sol + w_int Q_int``: the *sol-air
temperature* of building physics (:meth:`ZoneModel.sol_air_c`). Every controller, the
optimiser and the simulator take that one temperature as "the outdoor temperature"
(``hvacil.data.gains.apply_gains`` makes the days' series of it); without sun and
people it is the outdoor temperature itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ConfigError

#: Names of the disturbance inputs d, in order (columns of E): [°C], [W/m²], [kW].
DISTURBANCES: tuple[str, ...] = ("outdoor_temp_c", "solar_w_m2", "internal_gains_kw")
#: Irradiance on one m² of aperture [W/m²] in kW.
KW_PER_W = 1e-3
#: The largest effective solar aperture a zone may have [m²] (beyond: a unit error, e.g. cm²).
MAX_APERTURE_M2 = 1000.0
ZONE_MODELS: tuple[str, ...] = ("single", "two-node", "linear")


def _check_number(owner: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{owner}.{name}={value!r} must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{owner}.{name}={value!r} must be a finite number")
    return float(value)


def check_range(owner: str, name: str, value: Any, low: float, high: float | None = None, low_open: bool = False,
                unit: str = "") -> float:
    """``value`` as a float if it is a finite number within ``[low, high]`` (``(low, ...`` with ``low_open``), else a
    :class:`ConfigError` naming ``owner.name``, the value and what is allowed (with ``unit``, e.g. ``" [K]"``)."""
    number = _check_number(owner, name, value)
    bad = number <= low if low_open else number < low
    if bad or (high is not None and number > high):
        lo = f"> {low:g}" if low_open else f">= {low:g}"
        raise ConfigError(f"{owner}.{name}={value!r} is out of range; allowed: {lo}"
                          + (f" and <= {high:g}" if high is not None else "") + unit)
    return number


def _check_positive(owner: str, names: tuple[str, ...], obj: Any) -> None:
    for name in names:
        value = _check_number(owner, name, getattr(obj, name))
        if value <= 0.0:
            raise ConfigError(f"{owner}.{name}={value!r} is out of range; allowed: > 0")


def check_step_h(step_h: Any, owner: str = "horizon") -> float:
    """A time step [h] that divides an hour: 1, 0.5, 0.25, 1/6, ... (1/step_h an integer)."""
    step = _check_number(owner, "step_h", step_h)
    per_hour = 1.0 / step if step > 0 else 0.0
    if not (0.0 < step <= 1.0 and abs(per_hour - round(per_hour)) < 1e-9):
        raise ConfigError(f"{owner}.step_h={step_h!r} is out of range; allowed: a step that divides an hour "
                          "(1, 0.5, 0.25, ...: 1/step_h an integer)")
    return step


@dataclass(frozen=True, eq=False, slots=True)
class ZoneModel:
    """A zone's discrete-time dynamics with an ideal heater.

    ``x[k+1] = A x[k] + B q[k] + E d[k]``, indoor air temperature ``T = C x``,
    heat ``q = efficiency * p`` for electric power ``p`` in [0, ``max_power_kw``].

    Attributes
    ----------
    a : numpy.ndarray, shape (n, n)
        State transition over one step [-].
    b : numpy.ndarray, shape (n,)
        Temperature change of each node per kW of heat held over one step [K/kW].
    e : numpy.ndarray, shape (n, 3) or (n, 1)
        Effect of the disturbances over one step: outdoor temperature [K/K], solar irradiance [K/(W/m²)],
        internal gains [K/kW]; one column means no sun or gains (zeros). The second and third columns must be
        multiples of the first (see :meth:`sol_air_c`).
    c : numpy.ndarray, shape (n,)
        Indoor air temperature as a combination of the states [-].
    step_h : float
        Length of one step [h].
    efficiency : float
        Heat per unit of electric power [-].
    max_power_kw : float
        Largest electric power [kW].
    state_names : tuple of str
    name : str
    """

    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    c: np.ndarray
    step_h: float
    efficiency: float
    max_power_kw: float
    state_names: tuple[str, ...] = ("indoor_temp_c",)
    name: str = "zone"
    b_power: np.ndarray = field(init=False, repr=False)
    _cb: float = field(init=False, repr=False)
    _ca: np.ndarray = field(init=False, repr=False)
    _ce: float = field(init=False, repr=False)
    _e0: np.ndarray = field(init=False, repr=False)
    _lists: tuple = field(init=False, repr=False)
    gain_weights: tuple[float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        a = np.array(self.a, dtype=float, ndmin=2)
        n = a.shape[0]
        b = np.array(self.b, dtype=float).reshape(-1)
        e = np.array(self.e, dtype=float)
        e = e.reshape(n, -1) if e.size else e
        if e.ndim == 2 and e.shape == (n, 1):  # the outdoor temperature alone: no sun, no internal gains
            e = np.column_stack([e, np.zeros((n, len(DISTURBANCES) - 1))])
        c = np.array(self.c, dtype=float).reshape(-1)
        where = f"zone model {self.name!r}"
        if a.shape != (n, n) or n < 1:
            raise ConfigError(f"{where}: A must be a square matrix, got shape {a.shape}")
        if b.shape != (n,) or c.shape != (n,) or e.shape != (n, len(DISTURBANCES)):
            raise ConfigError(f"{where}: with {n} states B and C need {n} entries and E shape ({n}, "
                              f"{len(DISTURBANCES)}) or ({n}, 1) (disturbances: {', '.join(DISTURBANCES)}); got B "
                              f"{b.shape}, C {c.shape}, E {e.shape}")
        for label, arr in (("A", a), ("B", b), ("E", e), ("C", c)):
            if not np.isfinite(arr).all():
                raise ConfigError(f"{where}: {label} has non-finite entries")
        radius = float(np.max(np.abs(np.linalg.eigvals(a))))
        if radius >= 1.0:
            raise ConfigError(f"{where}: A has spectral radius {radius:.6g}; allowed: < 1 (a building that "
                              "settles to the outdoor temperature when unheated)")
        check_step_h(self.step_h, where)
        _check_positive(where, ("efficiency", "max_power_kw"), self)
        if len(self.state_names) != n:
            raise ConfigError(f"{where}: {len(self.state_names)} state names for {n} states")
        object.__setattr__(self, "gain_weights", _gain_weights(e, where))
        cb = float(c @ b)
        if cb <= 0.0:
            raise ConfigError(f"{where}: C·B = {cb:.6g}; allowed: > 0 (heat must raise the indoor temperature "
                              "within one step, or no rule can act on the model)")
        for name, arr in (("a", a), ("b", b), ("e", e), ("c", c)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        b_power = b * float(self.efficiency)
        b_power.setflags(write=False)
        object.__setattr__(self, "b_power", b_power)
        object.__setattr__(self, "_cb", float(c @ b_power))
        # Rows of C A and C E: the indoor temperature one step ahead without forming the next state.
        object.__setattr__(self, "_ca", c @ a)
        object.__setattr__(self, "_ce", float(c @ e[:, 0]))
        object.__setattr__(self, "_e0", e[:, 0].copy())
        # The same numbers as Python floats: one state at a time, float arithmetic beats numpy's per-call cost.
        object.__setattr__(self, "_lists", (a.tolist(), e[:, 0].tolist(), b_power.tolist(), (c @ a).tolist(),
                                            c.tolist()))
        object.__setattr__(self, "step_h", float(self.step_h))

    @property
    def n_states(self) -> int:
        return int(self.a.shape[0])

    def sol_air_c(self, outdoor_temp_c, solar_w_m2=0.0, internal_gains_kw=0.0) -> np.ndarray:
        """The outdoor temperature that has the effect of the outdoor temperature, the sun and the internal gains
        together: ``T_out + w_sol I_sol + w_int Q_int`` [°C], element-wise (``E d = E[:, 0] T_sol-air``).

        Parameters
        ----------
        outdoor_temp_c : array_like [°C]
        solar_w_m2 : array_like
            Irradiance on the aperture's plane [W/m²].
        internal_gains_kw : array_like
            Heat from people and appliances [kW].
        """
        w_sol, w_int = self.gain_weights
        return (np.asarray(outdoor_temp_c, dtype=float) + w_sol * np.asarray(solar_w_m2, dtype=float)
                + w_int * np.asarray(internal_gains_kw, dtype=float))

    def uniform_state(self, temp_c) -> np.ndarray:
        """The state with every node at ``temp_c`` [°C]; shape ``temp_c.shape + (n,)``."""
        temp = np.asarray(temp_c, dtype=float)
        return np.repeat(temp[..., None], self.n_states, axis=-1)

    def indoor_temp_c(self, state) -> np.ndarray:
        """Indoor air temperature ``C x`` of states of shape (..., n) [°C]."""
        return np.asarray(state, dtype=float) @ self.c

    def step(self, state, outdoor_temp_c, power_kw) -> np.ndarray:
        """The state one step later, element-wise over leading axes.

        Parameters
        ----------
        state : array_like, shape (..., n)
            Node temperatures now [°C].
        outdoor_temp_c : array_like, shape (...)
            Outdoor temperature during the step [°C].
        power_kw : array_like, shape (...)
            Electric power during the step [kW] (not clipped here).
        """
        state = np.asarray(state, dtype=float)
        outdoor = np.asarray(outdoor_temp_c, dtype=float)[..., None]
        power = np.asarray(power_kw, dtype=float)[..., None]
        return state @ self.a.T + outdoor * self.e[:, 0] + power * self.b_power

    def step_one(self, state: np.ndarray, outdoor_temp_c: float, power_kw: float) -> np.ndarray:
        """:meth:`step` for one state (n,) and two numbers: the closed loop's hot path."""
        rows, e0, bp, _, _ = self._lists
        x = state.tolist()
        return np.array([sum(a_ij * x_j for a_ij, x_j in zip(row, x)) + outdoor_temp_c * e_i + power_kw * b_i
                         for row, e_i, b_i in zip(rows, e0, bp)])

    def indoor_one(self, state: np.ndarray) -> float:
        """:meth:`indoor_temp_c` of one state (n,), as a float [°C]."""
        return sum(c_i * x_i for c_i, x_i in zip(self._lists[4], state.tolist()))

    def power_to_reach_one(self, target_c: float, state: np.ndarray, outdoor_temp_c: float) -> float:
        """:meth:`power_to_reach` for one state (n,) and numbers, as a float [kW]."""
        free = sum(r_i * x_i for r_i, x_i in zip(self._lists[3], state.tolist())) + outdoor_temp_c * self._ce
        return (target_c - free) / self._cb

    def free_indoor_temp_c(self, state, outdoor_temp_c) -> np.ndarray:
        """Indoor temperature one step later with the heater off [°C]."""
        return np.asarray(state, dtype=float) @ self._ca + np.asarray(outdoor_temp_c, dtype=float) * self._ce

    def power_to_reach(self, target_c, state, outdoor_temp_c) -> np.ndarray:
        """Electric power that brings the indoor temperature to ``target_c`` after one step [kW].

        Solved from the model, ``C (A x + E d + B_p p) = target``; unclipped: negative
        when the zone would overshoot without heat, above Pmax when out of reach.
        """
        return (target_c - self.free_indoor_temp_c(state, outdoor_temp_c)) / self._cb

    def simulate(self, initial_state, outdoor_temp_c, power_kw) -> np.ndarray:
        """States over many days at once under given power.

        Parameters
        ----------
        initial_state : array_like, shape (days, n) or (n,)
            Node temperatures at the start [°C] (see :meth:`uniform_state` for a start from one temperature).
        outdoor_temp_c, power_kw : array_like, shape (days, steps) or (steps,)
            Outdoor temperature [°C] and electric power [kW] per step.

        Returns
        -------
        numpy.ndarray, shape (days, steps + 1, n) or (steps + 1, n)
        """
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        power = np.asarray(power_kw, dtype=float)
        if outdoor.shape != power.shape:
            raise ValueError(f"outdoor_temp_c has shape {outdoor.shape} but power_kw has shape {power.shape}")
        squeeze = outdoor.ndim == 1
        outdoor2, power2 = np.atleast_2d(outdoor), np.atleast_2d(power)
        days, steps = outdoor2.shape
        states = np.empty((days, steps + 1, self.n_states))
        initial = np.asarray(initial_state, dtype=float)
        if initial.shape[-1:] != (self.n_states,):
            raise ValueError(f"initial_state has shape {initial.shape}; the model has {self.n_states} states")
        states[:, 0] = np.broadcast_to(initial, (days, self.n_states))
        # The input terms E d[k] + B_p p[k] of every step at once; the recursion is one product per step
        # (on 1-D states for one day, where numpy's per-call cost dominates).
        drive = outdoor2[..., None] * self._e0 + power2[..., None] * self.b_power
        out, drive = (states[0], drive[0]) if squeeze else (states.swapaxes(0, 1), drive.swapaxes(0, 1))
        x = out[0]
        a_t = self.a.T
        for k in range(steps):
            x = x @ a_t + drive[k]
            out[k + 1] = x
        return states[0] if squeeze else states

    def resample(self, step_h: float) -> "ZoneModel":
        """The same building on another time step, through its continuous-time equivalent.

        ``A_c = log(A)/dt``; ``[B_c E_c] = (A - I)^{-1} A_c [B E]``; then the exact
        zero-order-hold discretisation for ``step_h``. For :class:`SingleZone` and
        :class:`TwoNode` this equals discretising the physical model at ``step_h``. It
        is ill-conditioned when a time constant is far below the model's own step
        (an eigenvalue of A near 0): discretise the physical model directly then.
        """
        from scipy.linalg import logm

        step_h = check_step_h(step_h, f"zone model {self.name!r}")
        if step_h == self.step_h:
            return self
        ac = logm(self.a) / self.step_h
        if np.iscomplexobj(ac):
            if np.abs(ac.imag).max() > 1e-9:
                raise ConfigError(f"zone model {self.name!r}: A has no real continuous-time equivalent "
                                  "(negative or complex eigenvalues); it cannot be resampled")
            ac = ac.real
        inputs = np.column_stack([self.b, self.e])
        inputs_c = np.linalg.solve(self.a - np.eye(self.n_states), ac @ inputs)
        a, bd = zero_order_hold(ac, inputs_c, step_h)
        return ZoneModel(a=a, b=bd[:, 0], e=bd[:, 1:], c=self.c, step_h=step_h, efficiency=self.efficiency,
                         max_power_kw=self.max_power_kw, state_names=self.state_names, name=self.name)


def _gain_weights(e: np.ndarray, where: str) -> tuple[float, float]:
    """``(w_sol, w_int)`` with ``E[:, j] = w_j E[:, 0]``, or a :class:`ConfigError` when a gain column is not a
    multiple of the outdoor temperature's."""
    outdoor = e[:, 0]
    norm = float(outdoor @ outdoor)
    weights = []
    for j, name in ((1, "solar_w_m2"), (2, "internal_gains_kw")):
        column = e[:, j]
        w = float(column @ outdoor) / norm if norm > 0.0 else 0.0
        scale = max(float(np.abs(column).max()), 1e-300)
        if float(np.abs(column - w * outdoor).max()) > 1e-9 * scale:
            raise ConfigError(f"{where}: column {j + 1} of E ({name}) is not a multiple of column 1 "
                              "(outdoor_temp_c); allowed: gains that enter the zone the way the outdoor temperature "
                              "does (into the same nodes in the same proportion), which hvacil folds into one "
                              "sol-air temperature")
        weights.append(w)
    return weights[0], weights[1]


def zero_order_hold(a_c: np.ndarray, inputs_c: np.ndarray, step_h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``dx/dt = A_c x + B_c u`` with ``u`` held over ``step_h`` [h].

    ``expm([[A_c, B_c], [0, 0]] dt) = [[A, B], [0, I]]``.
    """
    from scipy.linalg import expm

    n, m = inputs_c.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a_c
    block[:n, n:] = inputs_c
    full = expm(block * step_h)
    return full[:n, :n], full[:n, n:]


@dataclass(frozen=True, kw_only=True, slots=True)
class SingleZone:
    """The paper's zone (its zone equation): ``T[t+1] = eps*T[t] + (1-eps)*(Tout[t] + eta*p[t]/A)``.

    Parameters
    ----------
    inertia : float
        eps, the share of the indoor temperature kept over one hour [-], in (0, 1).
    efficiency : float
        eta, heat delivered per unit of electric power [-], > 0.
    conductance_kw_per_k : float
        A, overall thermal conductance of the envelope [kW/K], > 0.
    max_power_kw : float
        Pmax, rated electric power of the heater [kW], > 0.
    solar_aperture_m2 : float
        Effective aperture for the sun [m²], >= 0: the heat the zone gains per W/m² of irradiance on the
        aperture's plane is ``solar_aperture_m2 / 1000`` kW (window area times transmittance and shading).
        Internal gains [kW] are heat, as the heater's.

    Notes
    -----
    On a step ``dt`` [h] the exact discretisation of the same physics
    (``C dT/dt = A (Tout - T) + q`` with time constant ``-1/ln(eps)`` hours) keeps
    ``eps**dt``: ``T[k+1] = eps**dt T[k] + (1 - eps**dt)(Tout[k] + q[k]/A)``.
    """

    inertia: float = 0.7
    efficiency: float = 2.5
    conductance_kw_per_k: float = 0.252
    max_power_kw: float = 15.0
    solar_aperture_m2: float = 0.0

    model = "single"

    def __post_init__(self) -> None:
        eps = _check_number("zone", "inertia", self.inertia)
        if not 0.0 < eps < 1.0:
            raise ConfigError(f"zone.inertia={self.inertia!r} is out of range; allowed: 0 < inertia < 1")
        _check_positive("zone", ("efficiency", "conductance_kw_per_k", "max_power_kw"), self)
        check_range("zone", "solar_aperture_m2", self.solar_aperture_m2, 0.0, MAX_APERTURE_M2, unit=" [m²]")

    @property
    def heating_gain_k_per_kw(self) -> float:
        """Steady-state indoor temperature rise per kW of electric power, eta/A [K/kW]."""
        return self.efficiency / self.conductance_kw_per_k

    @property
    def time_constant_h(self) -> float:
        """Time constant of the zone, ``-1/ln(eps)`` [h]."""
        return -1.0 / math.log(self.inertia)

    def discretise(self, step_h: float = 1.0) -> ZoneModel:
        """The :class:`ZoneModel` of this zone on a step of ``step_h`` hours."""
        step_h = check_step_h(step_h)
        eps = self.inertia ** step_h  # eps**1.0 is eps exactly: hourly results are the paper's to the last bit
        per_kw = (1.0 - eps) / self.conductance_kw_per_k
        return ZoneModel(a=[[eps]], b=[per_kw], e=[[1.0 - eps, per_kw * self.solar_aperture_m2 * KW_PER_W, per_kw]],
                         c=[1.0],
                         step_h=step_h, efficiency=self.efficiency, max_power_kw=self.max_power_kw,
                         state_names=("indoor_temp_c",), name="single")


@dataclass(frozen=True, kw_only=True, slots=True)
class TwoNode:
    """A 2R2C zone: an air node and a thermal-mass node, heat into the air node.

    ``Ca dTa/dt = (Tm - Ta)/Ram + (Tout - Ta)/Rao + q``, ``Cm dTm/dt = (Ta - Tm)/Ram``,
    discretised exactly (zero-order hold, scipy ``expm``) for the step.

    Parameters
    ----------
    air_capacity_kwh_per_k : float
        Ca, heat capacity of the air and light contents [kWh/K], > 0.
    mass_capacity_kwh_per_k : float
        Cm, heat capacity of the building mass [kWh/K], > 0.
    air_mass_resistance_k_per_kw : float
        Ram, thermal resistance between air and mass [K/kW], > 0.
    air_outdoor_resistance_k_per_kw : float
        Rao, thermal resistance between air and outdoors [K/kW], > 0.
    efficiency : float
        Heat per unit of electric power [-], > 0.
    max_power_kw : float
        Largest electric power [kW], > 0.
    solar_aperture_m2 : float
        Effective aperture for the sun [m²], >= 0 (see :class:`SingleZone`). Sun and internal gains heat the air
        node, as the heater does.
    """

    air_capacity_kwh_per_k: float = 0.5
    mass_capacity_kwh_per_k: float = 10.0
    air_mass_resistance_k_per_kw: float = 0.5
    air_outdoor_resistance_k_per_kw: float = 4.0
    efficiency: float = 2.5
    max_power_kw: float = 15.0
    solar_aperture_m2: float = 0.0

    model = "two-node"

    def __post_init__(self) -> None:
        _check_positive("zone", ("air_capacity_kwh_per_k", "mass_capacity_kwh_per_k", "air_mass_resistance_k_per_kw",
                                 "air_outdoor_resistance_k_per_kw", "efficiency", "max_power_kw"), self)
        check_range("zone", "solar_aperture_m2", self.solar_aperture_m2, 0.0, MAX_APERTURE_M2, unit=" [m²]")

    def continuous(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time ``A_c`` [1/h] and ``[B_c E_c]`` of the states (Ta, Tm): heat [K/kWh], outdoor
        temperature [1/h], irradiance [K/h per W/m²], internal gains [K/kWh]."""
        ca, cm = self.air_capacity_kwh_per_k, self.mass_capacity_kwh_per_k
        ram, rao = self.air_mass_resistance_k_per_kw, self.air_outdoor_resistance_k_per_kw
        a_c = np.array([[-(1.0 / ram + 1.0 / rao) / ca, 1.0 / (ram * ca)],
                        [1.0 / (ram * cm), -1.0 / (ram * cm)]])
        inputs_c = np.array([[1.0 / ca, 1.0 / (rao * ca), self.solar_aperture_m2 * KW_PER_W / ca, 1.0 / ca],
                             [0.0, 0.0, 0.0, 0.0]])
        return a_c, inputs_c

    def discretise(self, step_h: float = 1.0) -> ZoneModel:
        """The :class:`ZoneModel` of this zone on a step of ``step_h`` hours."""
        step_h = check_step_h(step_h)
        a, inputs = zero_order_hold(*self.continuous(), step_h)
        return ZoneModel(a=a, b=inputs[:, 0], e=inputs[:, 1:], c=[1.0, 0.0], step_h=step_h,
                         efficiency=self.efficiency, max_power_kw=self.max_power_kw,
                         state_names=("indoor_temp_c", "mass_temp_c"), name="two-node")


@dataclass(frozen=True, kw_only=True, slots=True)
class LinearZone:
    """A user's own discrete-time linear zone model, given as matrices on the step ``step_h``.

    Parameters
    ----------
    a : sequence of sequences, n x n
        State transition per step [-]; spectral radius < 1.
    b : sequence, n
        Node temperature change per kW of heat over one step [K/kW].
    e : sequence of sequences, n x 1 or n x 3
        Effect of the outdoor temperature [-] (and of the irradiance [K per W/m²] and internal gains [K/kW],
        columns that must be multiples of the first).
    c : sequence, n
        Indoor air temperature from the states [-].
    step_h : float
        The step the matrices are for [h]; another step is reached through
        :meth:`ZoneModel.resample`.
    efficiency, max_power_kw : float
        The ideal heater [-], [kW].
    """

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    e: tuple[tuple[float, ...], ...]
    c: tuple[float, ...]
    step_h: float = 1.0
    efficiency: float = 1.0
    max_power_kw: float = 15.0

    model = "linear"

    def __post_init__(self) -> None:
        for name in ("a", "e"):
            rows = getattr(self, name)
            if not isinstance(rows, (list, tuple)) or not all(isinstance(r, (list, tuple)) for r in rows):
                raise ConfigError(f"zone.{name}={rows!r} must be a matrix (a list of rows)")
            object.__setattr__(self, name, tuple(tuple(_check_number("zone", name, v) for v in r) for r in rows))
        for name in ("b", "c"):
            values = getattr(self, name)
            if not isinstance(values, (list, tuple)):
                raise ConfigError(f"zone.{name}={values!r} must be a list of numbers")
            object.__setattr__(self, name, tuple(_check_number("zone", name, v) for v in values))
        check_step_h(self.step_h, "zone")
        self._model(self.step_h)  # validates shapes, stability and C·B > 0

    def _model(self, step_h: float) -> ZoneModel:
        n = len(self.a)
        return ZoneModel(a=self.a, b=self.b, e=self.e, c=self.c, step_h=step_h, efficiency=self.efficiency,
                         max_power_kw=self.max_power_kw, state_names=tuple(f"state_{i}_c" for i in range(n)),
                         name="linear")

    def discretise(self, step_h: float | None = None) -> ZoneModel:
        """The :class:`ZoneModel` on ``step_h`` (default: the matrices' own step)."""
        own = self._model(self.step_h)
        return own if step_h is None else own.resample(step_h)


ZoneDescription = SingleZone | TwoNode | LinearZone
ZONE_KINDS: dict[str, type] = {"single": SingleZone, "two-node": TwoNode, "linear": LinearZone}
