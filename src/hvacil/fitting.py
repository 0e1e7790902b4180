"""Fitting a zone model to a building's log: SingleZone or TwoNode by least squares on simulation error.

The fit minimises the error of the model *simulated* over the training part of the
log from its first measured state (output-error identification), so the model is
chosen for what MPC and the optimiser use it for, many hours ahead, not only for
one-step prediction. The last days of the log are held out and reported: the
1-step RMSE (from the measured indoor temperature and, for the mass node, the
state the model itself carries along) and the RMSE of 24-h free-run simulations
started at each held-out day.

Parameter uncertainty is the usual Gauss-Newton estimate ``s² (JᵀJ)⁻¹`` at the
optimum (on log-parameters, mapped by the delta method). Simulation residuals are
autocorrelated, so these standard deviations are optimistic: use them to spot a
parameter the log does not determine (a large relative spread), not as exact
confidence intervals.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .data.readers import ZoneLog
from .errors import ConfigError, DataError
from .model import SingleZone, TwoNode, ZoneModel

FIT_MODELS = ("single", "two-node")
#: Fewest days a log must cover: training days to fit and at least one day held out.
MIN_LOG_DAYS = 4.0
#: Spread of the heat input below which the log says nothing about the heating gain [kW].
MIN_HEAT_SPREAD_KW = 1e-3


@dataclass(frozen=True, slots=True)
class FitResult:
    """A zone model fitted to a log, with its held-out accuracy.

    Attributes
    ----------
    kind : {"single", "two-node"}
    zone : SingleZone or TwoNode
        The fitted zone (with the efficiency and Pmax given to the fit).
    parameters, std : dict of str to float
        Fitted physical parameters and their standard deviations (units in the names).
    train_steps, held_out_steps : int
    step_h : float
        The log's step [h].
    rmse_train_sim_c : float
        RMSE of the simulation over the training part [K].
    rmse_1step_c : float
        Held-out RMSE of one-step predictions [K].
    rmse_24h_c : float
        Held-out RMSE of 24-h free-run simulations, one per held-out day, all lead times [K].
    simulated_indoor_temp_c : numpy.ndarray
        The fitted model simulated over the whole log from its first measured state [°C].
    log : ZoneLog
    """

    kind: str
    zone: SingleZone | TwoNode
    parameters: dict
    std: dict
    train_steps: int
    held_out_steps: int
    step_h: float
    rmse_train_sim_c: float
    rmse_1step_c: float
    rmse_24h_c: float
    simulated_indoor_temp_c: np.ndarray = field(repr=False)
    log: ZoneLog = field(repr=False)

    def to_pandas(self) -> pd.DataFrame:
        """Measured and simulated indoor temperature per step, with the part each step belongs to."""
        frame = self.log.to_pandas()
        frame["simulated_indoor_temp_c"] = self.simulated_indoor_temp_c
        frame["part"] = np.where(np.arange(len(frame)) < self.train_steps, "train", "held-out")
        return frame

    def summary(self) -> dict:
        """Plain numbers for JSON and printing."""
        return {"model": self.kind, "parameters": self.parameters, "std": self.std, "step_h": self.step_h,
                "train_days": self.train_steps * self.step_h / 24,
                "held_out_days": self.held_out_steps * self.step_h / 24,
                "rmse_train_simulation_c": self.rmse_train_sim_c, "rmse_held_out_1step_c": self.rmse_1step_c,
                "rmse_held_out_24h_c": self.rmse_24h_c, "source": self.log.source}

    def plot(self, path):
        """Measured vs simulated indoor temperature over the log, held-out part shaded; written as PNG."""
        from .evaluation.report import pyplot, save_figure

        plt = pyplot()
        frame = self.to_pandas()
        fig, axes = plt.subplots(2, 1, figsize=(12, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
        axes[0].plot(frame.index, frame["indoor_temp_c"], lw=0.8, label="measured indoor")
        axes[0].plot(frame.index, frame["simulated_indoor_temp_c"], lw=0.8, label=f"{self.kind} model, simulated")
        axes[0].plot(frame.index, frame["outdoor_temp_c"], lw=0.5, color="0.6", label="outdoor")
        axes[1].step(frame.index, frame["heat_kw"], where="post", lw=0.6, color="tab:red")
        split = frame.index[self.train_steps]
        for ax in axes:
            ax.axvspan(split, frame.index[-1], color="0.9", lw=0)
        axes[0].set_ylabel("°C")
        axes[0].set_title(f"{self.kind} fit: held-out RMSE 1 step {self.rmse_1step_c:.3f} K, "
                          f"24 h {self.rmse_24h_c:.3f} K (held-out days shaded)")
        axes[0].legend(fontsize=8, loc="upper right")
        axes[1].set_ylabel("heat [kW]")
        return save_figure(fig, path)


# --------------------------------------------------------------------------- models for the fit

def _model_of(kind: str, theta: np.ndarray, step_h: float, gains: tuple[str, ...] = ()) -> ZoneModel:
    """The zone of ``theta`` with efficiency 1, so that its power input is the log's heat [kW]."""
    return _zone_of(kind, theta, gains=gains).discretise(step_h)


def _envelope_size(kind: str) -> int:
    """Entries of ``theta`` before the gains' (log-parameters and, for two nodes, the mass's start offset)."""
    return 2 if kind == "single" else 5


def _gain_values(kind: str, theta: np.ndarray, gains: tuple[str, ...]) -> dict[str, float]:
    """The fitted aperture [m²] and internal-gain level [kW] of ``theta`` (log-parameters after the envelope's)."""
    start = _envelope_size(kind)
    with np.errstate(over="ignore"):  # a trial point far out: an infinite aperture, refused by the zone's check
        return {GAIN_PARAMETERS[g]: float(np.exp(theta[start + i])) for i, g in enumerate(gains)}


def _zone_of(kind: str, theta: np.ndarray, efficiency: float = 1.0, max_power_kw: float = 1.0,
             gains: tuple[str, ...] = ()):
    aperture = _gain_values(kind, theta, gains).get("solar_aperture_m2", 0.0)
    if kind == "single":
        tau_h, conductance = np.exp(theta[:2])
        return SingleZone(inertia=float(np.exp(-1.0 / tau_h)), efficiency=efficiency,
                          conductance_kw_per_k=float(conductance), max_power_kw=max_power_kw,
                          solar_aperture_m2=aperture)
    ca, cm, ram, rao = np.exp(theta[:4])
    return TwoNode(air_capacity_kwh_per_k=float(ca), mass_capacity_kwh_per_k=float(cm),
                   air_mass_resistance_k_per_kw=float(ram), air_outdoor_resistance_k_per_kw=float(rao),
                   efficiency=efficiency, max_power_kw=max_power_kw, solar_aperture_m2=aperture)


#: The log's columns of free heat and the parameter each one fits.
GAIN_PARAMETERS = {"solar_w_m2": "solar_aperture_m2", "occupancy": "internal_gain_kw"}
#: Starting values of those parameters: a few m² of window, a couple of people.
GAIN_STARTS = {"solar_w_m2": 2.0, "occupancy": 0.2}
#: The largest relative standard deviation at which a gain parameter counts as identified by the log.
MAX_GAIN_RELATIVE_STD = 0.5


def _log_gains(log: ZoneLog) -> tuple[str, ...]:
    """The log's columns of free heat, each checked to vary (a constant says nothing the envelope does not)."""
    out = []
    for name in GAIN_PARAMETERS:
        values = getattr(log, name)
        if values is None:
            continue
        if float(np.ptp(values)) <= 0.0:
            raise DataError(f"{log.source}: {name} does not vary (all {values[0]:g}); a constant cannot be told from "
                            f"the envelope's own heat balance, so {GAIN_PARAMETERS[name]} cannot be identified: "
                            "drop the column or use a log in which it varies")
        if float(np.ptp(log.heat_kw)) > 0.0 and abs(float(np.corrcoef(values, log.heat_kw)[0, 1])) > 0.99:
            raise DataError(f"{log.source}: {name} moves with heat_kw (correlation above 0.99); the log cannot tell "
                            f"{GAIN_PARAMETERS[name]} from the heater's effect")
        out.append(name)
    return tuple(out)


def _sol_air(model: ZoneModel, log: ZoneLog, kind: str, theta: np.ndarray, gains: tuple[str, ...]) -> np.ndarray:
    """The log's outdoor temperature with the sun and the people (at the level of ``theta``) folded in [°C]."""
    if not gains:
        return log.outdoor_temp_c
    level = _gain_values(kind, theta, gains).get("internal_gain_kw", 0.0)
    solar = 0.0 if log.solar_w_m2 is None or "solar_w_m2" not in gains else log.solar_w_m2
    people = 0.0 if log.occupancy is None or "occupancy" not in gains else level * log.occupancy
    return model.sol_air_c(log.outdoor_temp_c, solar, people)


def _initial_state(kind: str, theta: np.ndarray, indoor0: float) -> np.ndarray:
    # The mass node is not measured: its start is a parameter of the fit (offset from the air).
    return np.array([indoor0]) if kind == "single" else np.array([indoor0, indoor0 + theta[4]])


def _check_log(log: ZoneLog) -> None:
    if log.n_days < MIN_LOG_DAYS:
        raise DataError(f"{log.source}: the log covers {log.n_days:.2f} days; allowed: at least {MIN_LOG_DAYS:g} "
                        "days (days to fit and at least one held-out day)")
    if float(np.ptp(log.heat_kw)) < MIN_HEAT_SPREAD_KW:
        raise DataError(f"{log.source}: heat_kw does not vary (all {log.heat_kw[0]:g} kW); a log without heating "
                        "variation cannot tell the heater's effect from the envelope's: use a log with the heating "
                        "switching or modulating")
    if float(np.ptp(log.indoor_temp_c)) < 1e-6:
        raise DataError(f"{log.source}: indoor_temp_c does not vary; nothing to fit")


def fit_zone(log: ZoneLog, kind: str = "two-node", *, efficiency: float = 1.0, max_power_kw: float = 15.0,
             held_out_days: int = 1) -> FitResult:
    """Fit ``SingleZone`` or ``TwoNode`` to a log by least squares on simulation error.

    Parameters
    ----------
    log : ZoneLog
        From :func:`hvacil.data.read_zone_log`.
    kind : {"single", "two-node"}
    efficiency : float
        Heat per unit of electric power of the heater [-], stored in the fitted zone
        (the fit itself uses the log's heat).
    max_power_kw : float
        Largest electric power of the heater [kW], stored in the fitted zone.
    held_out_days : int
        Whole days at the end of the log kept out of the fit and used for the reported RMSEs.

    Raises
    ------
    DataError
        A log too short, without heating variation, or one the fit cannot explain.
    """
    from scipy.optimize import least_squares

    if kind not in FIT_MODELS:
        raise DataError(f"model {kind!r} cannot be fitted; allowed: {', '.join(FIT_MODELS)}")
    if isinstance(held_out_days, bool) or not isinstance(held_out_days, int) or held_out_days < 1:
        raise DataError(f"held_out_days={held_out_days!r}; allowed: an integer >= 1")
    _check_log(log)
    most = float(np.max(log.heat_kw)) / efficiency  # the electric power the log itself shows the heater running
    if max_power_kw < most - 1e-9:
        raise DataError(f"{log.source}: the log heats at up to {float(np.max(log.heat_kw)):g} kW, i.e. "
                        f"{most:g} kW of electric power at efficiency {efficiency:g}; max_power_kw="
                        f"{max_power_kw:g} (--max-power-kw) is below what the heater ran: allowed: >= {most:g}")
    _check_climate(log)
    step_h = log.step_h
    per_day = int(round(24 / step_h))
    n = log.indoor_temp_c.size
    n_test = held_out_days * per_day
    n_train = n - n_test
    if n_train * step_h / 24.0 < MIN_LOG_DAYS - 1:
        raise DataError(f"{log.source}: {log.n_days:.2f} days leave {n_train * step_h / 24:.2f} days to fit after "
                        f"holding out {held_out_days}; allowed: at least {MIN_LOG_DAYS - 1:g} days to fit")
    gains = _log_gains(log)
    indoor, heat = log.indoor_temp_c, log.heat_kw
    train_heat, train_in = heat[:n_train - 1], indoor[:n_train]

    def residuals(theta: np.ndarray) -> np.ndarray:
        try:
            model = _model_of(kind, theta, step_h, gains)
        except ConfigError:  # a trial point outside the physical range (e.g. inertia rounding to 1)
            return np.full(n_train, 1e3)
        train_out = _sol_air(model, log, kind, theta, gains)[:n_train - 1]
        states = model.simulate(_initial_state(kind, theta, train_in[0]), train_out, train_heat)
        return states @ model.c - train_in

    best = None
    for start in _starting_points(kind, log):
        start = np.concatenate([start, np.log([GAIN_STARTS[g] for g in gains])])
        try:
            found = least_squares(residuals, start, method="trf", x_scale="jac", max_nfev=400 * start.size)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError):
            continue
        if np.isfinite(found.cost) and (best is None or found.cost < best.cost):
            best = found
    if best is None:
        raise DataError(f"{log.source}: the {kind} model could not be fitted (every start failed)")
    theta = best.x
    zone = _zone_of(kind, theta, efficiency, max_power_kw, gains)
    model = _model_of(kind, theta, step_h, gains)  # driven by the log's heat
    outdoor = _sol_air(model, log, kind, theta, gains)
    x0 = _initial_state(kind, theta, indoor[0])
    full = model.simulate(x0, outdoor[:-1], heat[:-1])
    simulated = full @ model.c
    rmse_train = float(np.sqrt(np.mean(best.fun ** 2)))
    # Held-out one step: measured air temperature, the model's own mass temperature.
    estimate = full.copy()
    estimate[:, 0] = indoor
    test = np.arange(n_train, n - 1)
    one_step = model.indoor_temp_c(model.step(estimate[test], outdoor[test], heat[test]))
    rmse_1 = float(np.sqrt(np.mean((one_step - indoor[test + 1]) ** 2)))
    errors = []
    for day in range(held_out_days):
        k0 = n_train + day * per_day
        k1 = min(k0 + per_day, n - 1)
        run = model.simulate(estimate[k0], outdoor[k0:k1], heat[k0:k1]) @ model.c
        errors.append(run[1:] - indoor[k0 + 1:k1 + 1])
    rmse_24 = float(np.sqrt(np.mean(np.concatenate(errors) ** 2)))
    parameters, std = _physical(kind, theta, best.jac, best.fun, gains)
    for name in (GAIN_PARAMETERS[g] for g in gains):
        if not std[name] <= MAX_GAIN_RELATIVE_STD * parameters[name]:
            raise DataError(f"{log.source}: the log does not identify {name}: {parameters[name]:.3g} ± "
                            f"{std[name]:.2g} (more than {MAX_GAIN_RELATIVE_STD:.0%} of the value); use a longer log, "
                            "one with more sun or occupancy variation, or drop the column")
    if not all(np.isfinite(v) and v > 0 for k, v in parameters.items() if k != "mass_start_offset_k"):
        raise DataError(f"{log.source}: the {kind} fit gave non-physical parameters {parameters}")
    slowest = (parameters["time_constant_h"] if kind == "single" else parameters["mass_capacity_kwh_per_k"]
               * (parameters["air_mass_resistance_k_per_kw"] + parameters["air_outdoor_resistance_k_per_kw"]))
    if slowest > MAX_TIME_CONSTANT_H:
        raise DataError(f"{log.source}: the {kind} fit gives the building a time constant of {slowest:,.0f} h; "
                        f"allowed: at most {MAX_TIME_CONSTANT_H:g} h (a heavy house is 100-300 h). The likely cause "
                        "is a column in the wrong unit (a temperature in °F, heat in W) or a log too short to tell")
    return FitResult(kind=kind, zone=zone, parameters=parameters, std=std, train_steps=n_train,
                     held_out_steps=n - n_train, step_h=step_h, rmse_train_sim_c=rmse_train, rmse_1step_c=rmse_1,
                     rmse_24h_c=rmse_24, simulated_indoor_temp_c=simulated, log=log)


#: The longest time constant a fitted building may have [h]: six weeks, far beyond any house's.
MAX_TIME_CONSTANT_H = 1000.0


def _check_climate(log: ZoneLog) -> None:
    """Refuse a log whose heated building is colder inside than outside on average: heat cannot flow that way
    (the likely cause: an outdoor temperature in °F)."""
    indoor, outdoor, heat = (float(np.mean(log.indoor_temp_c)), float(np.mean(log.outdoor_temp_c)),
                             float(np.mean(log.heat_kw)))
    if heat > 0.0 and outdoor >= indoor:
        raise DataError(f"{log.source}: outdoor_temp_c averages {outdoor:.1f} °C, at or above indoor_temp_c "
                        f"({indoor:.1f} °C), while the heater delivers {heat:.2f} kW on average: a heated building is "
                        "warmer inside than out. Is the outdoor column in °F (or are the columns swapped)? Convert "
                        "it to °C")


def _starting_points(kind: str, log: ZoneLog) -> list[np.ndarray]:
    # A rough steady-state conductance: mean heat over the mean indoor-outdoor difference.
    gap = max(float(np.mean(log.indoor_temp_c - log.outdoor_temp_c)), 1.0)
    conductance = max(float(np.mean(log.heat_kw)) / gap, 0.01)
    if kind == "single":
        return [np.log([tau, conductance]) for tau in (1.0, 5.0, 20.0)]
    rao = 1.0 / conductance
    starts = []
    for air_tau, mass_tau, split in ((0.5, 20.0, 0.1), (1.0, 50.0, 0.3), (0.2, 10.0, 0.05)):
        ca = air_tau / rao
        cm = mass_tau / rao
        ram = split * rao
        starts.append(np.array([*np.log([ca, cm, ram, rao]), 0.0]))
    return starts


def _physical(kind: str, theta: np.ndarray, jac: np.ndarray, residual: np.ndarray,
              gains: tuple[str, ...] = ()) -> tuple[dict, dict]:
    names = (("time_constant_h", "conductance_kw_per_k") if kind == "single" else
             ("air_capacity_kwh_per_k", "mass_capacity_kwh_per_k", "air_mass_resistance_k_per_kw",
              "air_outdoor_resistance_k_per_kw"))
    dof = max(residual.size - theta.size, 1)
    sigma2 = float(residual @ residual) / dof
    try:
        cov = sigma2 * np.linalg.inv(jac.T @ jac)
        spread = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        spread = np.full(theta.size, np.inf)
    values = np.exp(theta[:len(names)])
    parameters = {name: float(v) for name, v in zip(names, values)}
    std = {name: float(v * s) for name, v, s in zip(names, values, spread)}  # delta method on log-parameters
    if kind == "single":
        parameters["inertia"] = float(np.exp(-1.0 / values[0]))
        std["inertia"] = float(parameters["inertia"] / values[0] ** 2 * std["time_constant_h"])
    else:
        parameters["mass_start_offset_k"] = float(theta[4])
        std["mass_start_offset_k"] = float(spread[4])
    start = _envelope_size(kind)
    for i, g in enumerate(gains):
        value = float(np.exp(theta[start + i]))
        parameters[GAIN_PARAMETERS[g]] = value
        std[GAIN_PARAMETERS[g]] = float(value * spread[start + i])
    return parameters, std


def simulate_zone_log(zone: SingleZone | TwoNode, outdoor_temp_c: np.ndarray, heat_kw: np.ndarray, *,
                      step_h: float, start: pd.Timestamp, initial_state=None, noise_k: float = 0.0,
                      rng: np.random.Generator | None = None, solar_w_m2=None, occupancy=None,
                      internal_gain_kw: float = 0.0) -> pd.DataFrame:
    """A log of ``zone`` driven by given outdoor temperatures and heat, with measurement noise on the indoor reading.

    ``solar_w_m2`` (irradiance on the zone's aperture) and ``occupancy`` (times ``internal_gain_kw`` [kW]) add
    free heat through the zone's E columns (:meth:`hvacil.model.ZoneModel.sol_air_c`, exact for them: a test checks
    it against the ODEs) and become the log's columns.
    Returns the CSV layout :func:`hvacil.data.read_zone_log` reads (heat in ``heat_kw``).
    """
    model = dataclasses.replace(zone, efficiency=1.0).discretise(step_h)  # driven by heat, not power
    outdoor = np.asarray(outdoor_temp_c, dtype=float)
    heat = np.asarray(heat_kw, dtype=float)
    x0 = model.uniform_state(outdoor[0]) if initial_state is None else np.asarray(initial_state, dtype=float)
    sun = np.zeros(outdoor.size) if solar_w_m2 is None else np.asarray(solar_w_m2, dtype=float)
    people = np.zeros(outdoor.size) if occupancy is None else internal_gain_kw * np.asarray(occupancy, dtype=float)
    states = model.simulate(x0, model.sol_air_c(outdoor, sun, people)[:-1], heat[:-1])
    indoor = states @ model.c
    if noise_k:
        indoor = indoor + (rng or np.random.default_rng(0)).normal(0.0, noise_k, indoor.size)
    times = pd.date_range(start, periods=outdoor.size, freq=pd.Timedelta(hours=step_h))
    return pd.DataFrame({"timestamp": times.strftime("%Y-%m-%dT%H:%M:%S%z").str.replace(r"(\d{2})(\d{2})$", r"\1:\2",
                                                                                        regex=True),
                         "indoor_temp_c": indoor, "outdoor_temp_c": outdoor, "heat_kw": heat,
                         **({} if solar_w_m2 is None else {"solar_w_m2": sun}),
                         **({} if occupancy is None else {"occupancy": np.asarray(occupancy, dtype=float)})})
