"""Run a trained policy on a building with numpy alone: load it, build its inputs, decide.

This module and what it imports (``params``, ``model``, ``equipment``,
``learning.features``) need numpy and the standard library only, so a controller
box installs ``numpy`` and ``hvacil`` without its dependencies (``pip install numpy
&& pip install --no-deps hvacil``) and runs a policy trained elsewhere::

    from hvacil.runtime import Runtime

    runtime = Runtime.load("policy.npz")
    decision = runtime.decide(hour=7, outdoor_temp_c=-4.2, indoor_temp_c=19.6,
                              prices_cents_per_kwh=day_prices)   # the day's 24 day-ahead prices
    decision.power_kw, decision.setpoint_c

A decision is the network's power held within what the equipment can do, moved by
the comfort safety rule when it would leave the band next step (ideal heater; for
an on/off unit the comfort guard, which also keeps its minimum run and rest times),
and replaced by the one-step greedy rule when an input lies outside the range the
network was trained on (the out-of-distribution fallback). Each of those is
reported on the decision, never applied silently.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ._version import __version__
from .equipment import IdealHeater, OnOffStatus, enforce_on_off
from .errors import DataError, ModelMismatchError
from .learning.features import (AHEAD_HOURS, FEATURE_SETS, PAPER_FEATURES, feature_set_of, hours_in_state,
                                needs_forecast, needs_need_power, price_position)
from .params import Parameters, parameters_from_dict

POLICY_FORMAT = "hvacil-policy-1"
#: Corrections up to 1 W are counted as not acting: they only undo the network's round-off.
ACT_TOLERANCE_KW = 1e-3
#: How far outside its training range an input may lie, as a fraction of that range, before it counts.
OOD_MARGIN = 0.05
FALLBACKS = ("greedy", "none")


@dataclass(frozen=True, slots=True)
class PolicyFile:
    """The contents of a policy ``.npz``, checked: metadata, raw weights and biases, and the file's digest."""

    path: Path
    metadata: dict[str, Any]
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    sha256: str


def read_policy_file(path: str | Path) -> PolicyFile:
    """Read and check a policy file written by :meth:`hvacil.learning.network.MLPPolicy.save`.

    Raises :class:`DataError` naming the file and what is wrong for anything that is
    not a complete, finite hvacil policy (pickled data is never loaded).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise DataError(f"{path}: is a folder, not a policy file") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not raw.startswith(b"PK\x03\x04"):  # np.load would take any other bytes for a pickle
        raise DataError(f"{path}: not an hvacil policy file (not a readable .npz archive: it does not start as a "
                        "zip file)")
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as archive:
            arrays = {k: archive[k] for k in archive.files}
    except ValueError as exc:
        if "pickle" in str(exc):
            raise DataError(f"{path}: not an hvacil policy file (it holds pickled objects, which hvacil never "
                            "loads)") from None
        raise DataError(f"{path}: not an hvacil policy file (not a readable .npz archive: {exc})") from None
    except Exception as exc:  # zipfile.BadZipFile, EOFError, OSError on truncated files
        raise DataError(f"{path}: not an hvacil policy file (not a readable .npz archive: "
                        f"{type(exc).__name__}: {exc})") from None
    if "metadata" not in arrays:
        raise DataError(f"{path}: not an hvacil policy file (no metadata)")
    try:
        meta = json.loads(str(arrays["metadata"]))
    except ValueError as exc:
        raise DataError(f"{path}: the policy's metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise DataError(f"{path}: the policy's metadata is not a JSON object")
    if meta.get("format") != POLICY_FORMAT:
        raise DataError(f"{path}: policy format {meta.get('format')!r}; this hvacil reads {POLICY_FORMAT!r}")
    missing = [k for k in ("feature_names", "input_mean", "input_scale", "output_mean", "output_scale", "settings")
               if k not in meta]
    if missing:
        raise DataError(f"{path}: the policy's metadata lacks {', '.join(missing)}")
    names = meta["feature_names"]
    if not isinstance(names, list) or tuple(names) not in FEATURE_SETS.values():
        raise DataError(f"{path}: feature_names {names!r} are not one of the feature sets "
                        f"{', '.join(FEATURE_SETS)}")
    n = len([k for k in arrays if k.startswith("weight_")])
    if n == 0 or any(f"weight_{i}" not in arrays or f"bias_{i}" not in arrays for i in range(n)):
        raise DataError(f"{path}: the policy's weight_0..weight_{max(n - 1, 0)} and bias_0.. arrays are incomplete")
    weights = tuple(np.asarray(arrays[f"weight_{i}"], dtype=np.float64) for i in range(n))
    biases = tuple(np.asarray(arrays[f"bias_{i}"], dtype=np.float64) for i in range(n))
    width = len(names)
    for i, (w, b) in enumerate(zip(weights, biases)):
        if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
            raise DataError(f"{path}: layer {i} has weights {w.shape} and bias {b.shape}; expected "
                            f"({width}, k) and (k,)")
        if not (np.isfinite(w).all() and np.isfinite(b).all()):
            raise DataError(f"{path}: layer {i} holds NaN or infinite weights")
        width = w.shape[1]
    if width != 1:
        raise DataError(f"{path}: the last layer has {width} outputs; a policy has one (power)")
    members = meta["settings"].get("members", 1) if isinstance(meta["settings"], dict) else None
    if isinstance(members, bool) or not isinstance(members, int) or members < 1:
        raise DataError(f"{path}: settings.members={members!r}; allowed: an integer >= 1")
    if members > 1:  # an ensemble (combine_members): every hidden layer after the first block-diagonal
        for i, w in [*enumerate(weights[1:-1], start=1), (0, weights[0])]:
            blocks = w.shape[1] % members == 0 and (i == 0 or w.shape[0] % members == 0)
            if blocks and i > 0:
                outside = np.kron(1.0 - np.eye(members), np.ones((w.shape[0] // members, w.shape[1] // members)))
                blocks = not np.any(w[outside > 0.0])
            if not blocks:
                raise DataError(f"{path}: layer {i} ({w.shape}) is not {members} members' blocks (settings.members)")
    scaling = {key: _finite_numbers(meta[key], len(names)) for key in ("input_mean", "input_scale")}
    for key, value in scaling.items():
        if value is None:
            raise DataError(f"{path}: metadata {key} must be {len(names)} finite numbers")
    if np.any(scaling["input_scale"] <= 0):
        raise DataError(f"{path}: metadata input_scale must be > 0")
    for key in ("output_mean", "output_scale"):
        if not isinstance(meta[key], (int, float)) or isinstance(meta[key], bool) or not math.isfinite(meta[key]):
            raise DataError(f"{path}: metadata {key}={meta[key]!r}; allowed: a finite number")
    if meta["output_scale"] <= 0:
        raise DataError(f"{path}: metadata output_scale={meta['output_scale']!r}; allowed: a number > 0")
    ranges = meta.get("input_range")
    if ranges is not None:
        if not isinstance(ranges, dict) or any(_finite_numbers(ranges.get(k), len(names)) is None
                                               for k in ("min", "max")):
            raise DataError(f"{path}: metadata input_range must hold 'min' and 'max', {len(names)} finite numbers "
                            "each")
    return PolicyFile(path, meta, weights, biases, hashlib.sha256(raw).hexdigest())


def _finite_numbers(value, n: int) -> np.ndarray | None:
    """``value`` as ``n`` finite floats if it is a JSON list of that many numbers, else None."""
    if not isinstance(value, list) or len(value) != n or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return None
    array = np.array(value, dtype=float)
    return array if np.isfinite(array).all() else None


def check_parameters(file: PolicyFile, params: Parameters | None, allow_mismatch: bool = False
                     ) -> Parameters | None:
    """The parameters a policy runs with: the stored ones, checked against ``params`` if both are given.

    A policy saved without parameters runs only with ``allow_mismatch`` when
    ``params`` are given, since nothing can show they match.
    """
    meta = file.metadata
    stored = parameters_from_dict(meta["params"], where=str(file.path)) if meta.get("params") else None
    if params is None or allow_mismatch:
        return params if params is not None else stored
    if stored is None:
        raise ModelMismatchError(f"{file.path}: the policy does not record the parameters it imitates, so they "
                                 "cannot be checked against these; pass allow_mismatch=True (--allow-mismatch) "
                                 "to use it anyway")
    if params != stored:
        diffs = "; ".join(_differences(stored.to_dict(), params.to_dict()))
        raise ModelMismatchError(f"{file.path}: the policy imitates other parameters ({diffs}); retrain it for "
                                 "these parameters, or pass allow_mismatch=True (--allow-mismatch) to use it anyway")
    return stored


def _differences(expected: dict, given: dict, prefix: str = "") -> list[str]:
    out = []
    for key in sorted(set(expected) | set(given)):
        a, b = expected.get(key), given.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out.extend(_differences(a, b, f"{prefix}{key}."))
        elif a != b:
            out.append(f"{prefix}{key}: model {a!r}, given {b!r}")
    return out


def fold_scaling(file: PolicyFile) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The weights with the input and output scaling folded in: ``power = f(raw inputs)`` directly [kW]."""
    meta = file.metadata
    return fold_arrays(file.weights, file.biases, np.asarray(meta["input_mean"], dtype=float),
                       np.asarray(meta["input_scale"], dtype=float), meta["output_mean"], meta["output_scale"])


def fold_arrays(weights, biases, input_mean, input_scale, output_mean: float, output_scale: float
                ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Fold ``(x - input_mean) / input_scale`` and ``y * output_scale + output_mean`` into the first and last layers."""
    w = [x.copy() for x in weights]
    b = [x.copy() for x in biases]
    b[0] = b[0] - (input_mean / input_scale) @ w[0]
    w[0] = w[0] / input_scale[:, None]
    w[-1] = w[-1] * output_scale
    b[-1] = b[-1] * output_scale + output_mean
    return w, b


def forward_folded(weights: Sequence[np.ndarray], biases: Sequence[np.ndarray], inputs: np.ndarray) -> np.ndarray:
    """The network on rows of raw inputs with folded weights (:func:`fold_scaling`): power per row [kW]."""
    h = inputs
    for w, b in zip(weights[:-1], biases[:-1]):
        h = np.maximum(h @ w + b, 0.0)
    return (h @ weights[-1] + biases[-1])[:, 0]


def member_blocks(weights: Sequence[np.ndarray], biases: Sequence[np.ndarray], members: int) -> tuple:
    """An ensemble's folded weights (see :func:`hvacil.learning.network.combine_members`) as its members' blocks:
    the joined first layer, each later hidden layer's diagonal blocks stacked (members, rows, columns), the
    output layer per member."""
    middle = []
    for w, b in zip(weights[1:-1], biases[1:-1]):
        rows, cols = w.shape[0] // members, w.shape[1] // members
        middle.append((np.stack([w[i * rows:(i + 1) * rows, i * cols:(i + 1) * cols] for i in range(members)]),
                       b.reshape(members, 1, cols).copy()))
    return (weights[0], biases[0], tuple(middle), weights[-1][:, 0].reshape(members, 1, -1).copy(),
            float(biases[-1][0]))


def decide_members(blocks: tuple, features: np.ndarray) -> float:
    """An ensemble's power for one input vector [kW]: one batched product per layer, the work of its members
    instead of the dense matrices' members squared."""
    first_w, first_b, middle, last_w, last_b = blocks
    h = features @ first_w
    h += first_b
    np.maximum(h, 0.0, out=h)
    h = h.reshape(last_w.shape[0], 1, -1)
    for w, b in middle:
        h = np.matmul(h, w)
        h += b
        np.maximum(h, 0.0, out=h)
    return float(np.vdot(h, last_w) + last_b)


def widened_range(low, high, margin: float = OOD_MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """Each input's training range widened by ``margin`` of its width: outside it an input counts as unseen."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    pad = margin * (high - low)
    return low - pad, high + pad


def comfort_projection(params: Parameters, state: np.ndarray, outdoor_temp_c: float, power_kw: float) -> float:
    """The ideal heater's power moved so that next step's model temperature stays in the comfort band.

    The band after one step is reachable within [0, Pmax] when the power needed for
    Tmin is at most Pmax and the power that would reach Tmax is at least 0; the power
    is moved into that interval, or to its closest feasible end.
    """
    model, comfort = params.model, params.comfort
    need = model.power_to_reach_one(comfort.lower_c, state, outdoor_temp_c)
    most = model.power_to_reach_one(comfort.upper_c, state, outdoor_temp_c)
    lo = min(max(need, 0.0), model.max_power_kw)
    hi = min(max(most, 0.0), model.max_power_kw)
    return min(max(power_kw, lo), max(lo, hi))


class OnOffComfortGuard:
    """An on/off unit's command by the plant's rule, then moved so that the zone does not cool below Tmin
    where it could have been prevented.

    The plant's rule (:func:`hvacil.equipment.enforce_on_off`) decides first. Then, with
    the outdoor temperature held at its measurement and the zone model: a running unit
    gets at least the power that reaches Tmin next step (within Pmax); a unit left off
    although it may run is started (or kept running), at that power but at least its
    least power, when the zone would fall below Tmin without heat before it could next
    start: within its minimum off time if it is switching off now, next step if it is
    already off. The guard never pushes the zone above Tmax: where running even at that
    power would take the next step above Tmax, the unit is left off (a zone that cannot
    store enough heat to rest through its minimum off time would otherwise be heated
    without end). A unit that must stay off (within its minimum off time) stays off.

    Built once per building: the indoor temperature 1..min-off steps ahead with the
    unit off is a fixed linear function of the state and the outdoor temperature, kept
    as Python floats, so a decision costs a few microseconds.
    """

    def __init__(self, params: Parameters) -> None:
        self.params = params
        equipment, model = params.equipment, params.model
        self.min_on, self.min_off = equipment.min_steps(params.horizon.step_h)
        self._lower, self._upper = params.comfort.lower_c, params.comfort.upper_c
        # Indoor temperature k steps ahead, unit off: (C A^k) x + (C sum_{j<k} A^j e) T_out, for k = 1..min_off.
        rows, gains = [], []
        a_k, gain = np.eye(model.n_states), np.zeros(model.n_states)
        for _ in range(max(self.min_off, 1)):
            gain = model.a @ gain + model.e[:, 0]
            a_k = model.a @ a_k
            rows.append((model.c @ a_k).tolist())
            gains.append(float(model.c @ gain))
        self._coast = list(zip(rows, gains))
        self._heat_gain = float(model.c @ model.b_power) / model.efficiency  # next-step indoor rise per kW of heat

    def __call__(self, state, outdoor_temp_c: float, power_kw: float, status: OnOffStatus) -> float:
        """The command [kW] for one state (n,), the measured outdoor temperature [°C], the requested power [kW]."""
        return self.apply(state, outdoor_temp_c, power_kw, status)[1]

    def apply(self, state, outdoor_temp_c: float, power_kw: float, status: OnOffStatus) -> tuple[float, float]:
        """The plant's own command and the guarded one [kW] (the first tells whether the guard acted)."""
        params = self.params
        model = params.model
        heat_per_kw, pmin, pmax = params.equipment.limits_one(model, outdoor_temp_c)
        command, _ = enforce_on_off(power_kw, status, pmin, pmax, self.min_on, self.min_off)
        if not status.on and status.steps_in_state < self.min_off:
            return command, 0.0  # resting: the plant has refused a start
        need = model.power_to_reach_one(self._lower, state, outdoor_temp_c) * model.efficiency / heat_per_kw
        if command > 0.0:
            return command, min(max(command, need), pmax)
        x = np.asarray(state, dtype=float).tolist()
        for row, gain in self._coast[:self.min_off if status.on else 1]:
            if sum(r * v for r, v in zip(row, x)) + gain * outdoor_temp_c < self._lower:
                run = min(max(pmin, need), pmax)
                # The next step at that power: Tmin plus what it adds above the need (heat per kW at the COP).
                warm = self._lower + (run - need) * heat_per_kw * self._heat_gain
                return command, (run if warm <= self._upper else 0.0)
        return command, 0.0


def greedy_power(params: Parameters, state: np.ndarray, outdoor_temp_c: float) -> float:
    """The one-step greedy rule's power: the least that reaches Tmin next step, within [0, Pmax(T_out)] [kW]."""
    return greedy_power_and_max(params, state, outdoor_temp_c)[0]


def greedy_power_and_max(params: Parameters, state: np.ndarray, outdoor_temp_c: float) -> tuple[float, float]:
    """:func:`greedy_power` and Pmax at this outdoor temperature [kW], from one look at the equipment's limits."""
    need, pmax = need_power_and_max(params, state, outdoor_temp_c)
    return min(max(need, 0.0), pmax), pmax


def need_power_and_max(params: Parameters, state: np.ndarray, outdoor_temp_c: float) -> tuple[float, float]:
    """The electric power that brings one state's indoor temperature to Tmin next step, unclipped, and Pmax [kW]."""
    model = params.model
    heat_per_kw, _, pmax = params.equipment.limits_one(model, outdoor_temp_c)
    ideal = model.power_to_reach_one(params.comfort.lower_c, state, outdoor_temp_c)
    return ideal * model.efficiency / heat_per_kw, pmax


def tmin_out_of_reach(need_kw: float, pmax_kw: float) -> bool:
    """Whether even Pmax leaves the zone below Tmin at the end of the step (``need_power_and_max``'s two values).

    There a guarded ``physics`` policy runs Pmax whatever its network says. Such states are
    rare in training in continuous operation (the first hours of a cold start: 3 rows of
    19,584 in heavy-0.95 + time-of-use's augmented days) and the optimum ran Pmax in every one of them in
    every labelled set measured (51 of 51 rows of the paper's augmented days), spikes and
    negative prices included; a network left alone there let a cold-started heavy house
    fall to 3 °C.
    """
    return need_kw >= pmax_kw


def need_power_kw(params: Parameters, states: np.ndarray, outdoor_temp_c: np.ndarray) -> np.ndarray:
    """The ``need_power_kw`` input of many states (rows, n) under outdoor temperatures (rows,) [kW].

    The electric power that brings the indoor temperature to Tmin at the end of the
    step by the zone model, at the equipment's COP; unclipped (negative when the zone
    stays warm enough without heat). The greedy rule runs it within [0, Pmax].
    """
    model = params.model
    outdoor = np.asarray(outdoor_temp_c, dtype=float)
    ideal = model.power_to_reach(params.comfort.lower_c, np.asarray(states, dtype=float), outdoor)
    return ideal * model.efficiency / params.equipment.limits(model, outdoor).heat_per_kw


@dataclass(frozen=True, slots=True)
class OutOfRange:
    """An input outside the range the network was trained on."""

    name: str
    value: float
    low: float
    high: float

    def describe(self) -> str:
        return f"{self.name}={self.value:g} outside the trained range [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True, slots=True)
class RuntimeDecision:
    """One decision of :meth:`Runtime.decide`.

    Attributes
    ----------
    power_kw : float
        Electric power to run during the step [kW].
    network_power_kw : float
        The network's own output, unclipped [kW].
    setpoint_c : float
        The indoor temperature the zone model expects at the end of the step with
        ``power_kw``: the setpoint to give a thermostat that follows the decision [°C].
    max_power_kw : float
        Pmax at this outdoor temperature [kW].
    safety_acted : bool
        The comfort rule moved the power by more than ``ACT_TOLERANCE_KW`` (for an on/off
        unit: moved the command its own rule would have made of the power).
    ood_fallback : bool
        An input was outside the trained range and the fallback rule decided.
    out_of_range : tuple of OutOfRange
        The inputs outside the trained range (empty when all are inside or the policy
        records no ranges).
    full_power_rule : bool
        A ``physics`` policy's zone could not reach Tmin this step even at full power,
        so Pmax ran whatever the network said (:func:`tmin_out_of_reach`).
    """

    power_kw: float
    network_power_kw: float
    setpoint_c: float
    max_power_kw: float
    safety_acted: bool
    ood_fallback: bool
    out_of_range: tuple[OutOfRange, ...]
    full_power_rule: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {"power_kw": self.power_kw, "network_power_kw": self.network_power_kw, "setpoint_c": self.setpoint_c,
                "max_power_kw": self.max_power_kw, "safety_acted": self.safety_acted,
                "ood_fallback": self.ood_fallback, "out_of_range": [r.describe() for r in self.out_of_range],
                "full_power_rule": self.full_power_rule}


class Runtime:
    """A trained policy ready to decide, with numpy only.

    Parameters
    ----------
    file : PolicyFile
    params : Parameters, optional
        The building it controls; by default the parameters stored with the policy.
    safety : bool
        Apply the comfort rule: for the ideal heater the comfort projection, for an
        on/off unit the comfort guard (:class:`OnOffComfortGuard`, which also applies
        the unit's minimum run and rest times and its modulation range, so each decision
        then needs ``on`` and ``steps_in_state``). Ignored for a modulating heat pump,
        whose power is held within its limits.
    fallback : {"greedy", "none"}
        What decides when an input is outside the trained range: the one-step greedy
        rule, or the network anyway ("none"; still reported).
    """

    def __init__(self, file: PolicyFile, params: Parameters | None = None, *, safety: bool = True,
                 fallback: str = "greedy", allow_mismatch: bool = False) -> None:
        if fallback not in FALLBACKS:
            raise DataError(f"fallback={fallback!r} is not allowed; allowed: {', '.join(FALLBACKS)}")
        params = check_parameters(file, params, allow_mismatch)
        if params is None:
            raise ModelMismatchError(f"{file.path}: the policy records no parameters; give the building's "
                                     "parameters to run it")
        self.file = file
        self.params = params
        self.feature_names: tuple[str, ...] = tuple(file.metadata["feature_names"])
        self.feature_set = feature_set_of(self.feature_names)
        self.safety = bool(safety) and (isinstance(params.equipment, IdealHeater) or bool(params.equipment.on_off))
        self.fallback = fallback
        self._weights, self._biases = fold_scaling(file)
        members = file.metadata["settings"].get("members", 1)  # checked by read_policy_file
        self._blocks = member_blocks(self._weights, self._biases, members) if members > 1 else None
        self._guard = OnOffComfortGuard(params) if self.safety and params.equipment.on_off else None
        ranges = file.metadata.get("input_range")
        if ranges:
            #: The range of each input over the training rows, and the same widened by ``OOD_MARGIN``.
            self.trained_low = np.asarray(ranges["min"], dtype=float)
            self.trained_high = np.asarray(ranges["max"], dtype=float)
            self.input_low, self.input_high = widened_range(self.trained_low, self.trained_high)
        else:
            self.trained_low = self.trained_high = self.input_low = self.input_high = None

    @classmethod
    def load(cls, path: str | Path, params: Parameters | None = None, **options: Any) -> "Runtime":
        """Read ``path`` (a policy ``.npz``) and make it ready to decide."""
        return cls(read_policy_file(path), params, **options)

    @property
    def version(self) -> str:
        """The model version a building system logs: hvacil version + first 12 hex digits of the file sha256."""
        return f"{self.file.metadata.get('hvacil_version', '?')}+{self.file.sha256[:12]}"

    @property
    def steps_per_day(self) -> int:
        return self.params.horizon.steps

    def predict(self, inputs: np.ndarray) -> np.ndarray:
        """The network's power for each row of ``inputs`` (rows x features) [kW], unclipped."""
        h = np.asarray(inputs, dtype=np.float64)
        if h.ndim != 2 or h.shape[1] != len(self.feature_names):
            raise DataError(f"inputs must have shape (rows, {len(self.feature_names)})")
        return forward_folded(self._weights, self._biases, h)

    def inputs(self, *, step: int, outdoor_temp_c: float, indoor_temp_c: float,
               prices_cents_per_kwh: Sequence[float], outdoor_forecast_c: Sequence[float] | None = None,
               state: Sequence[float] | None = None, on: bool | None = None,
               steps_in_state: int | None = None) -> np.ndarray:
        """The network's input vector for one step (the same as the closed loop builds)."""
        params, step_h = self.params, self.params.horizon.step_h
        steps = self.steps_per_day
        prices = _day_series("prices_cents_per_kwh", prices_cents_per_kwh, steps)
        if not (isinstance(step, (int, np.integer)) and 0 <= step < steps):
            raise DataError(f"step={step!r}; allowed: an integer 0..{steps - 1}")
        per_hour = int(round(1.0 / step_h))
        row = [float(outdoor_temp_c), float(indoor_temp_c), float(prices[step]), step * step_h]
        if needs_need_power(self.feature_set):
            ahead = prices[np.minimum(step + per_hour * np.arange(1, AHEAD_HOURS + 1), steps - 1)]
            need, _ = need_power_and_max(params, self._state(state, indoor_temp_c), float(outdoor_temp_c))
            row.append(need)
            row.extend(price_position(ahead[None, :], np.array([row[2]]), self.feature_set)[0].tolist())
        elif self.feature_set != "paper":
            ahead = np.minimum(step + per_hour * np.arange(1, AHEAD_HOURS + 1), steps - 1)
            row.extend(prices[ahead].tolist())
            if needs_forecast(self.feature_set):
                if outdoor_forecast_c is None:
                    raise DataError("this policy uses the day's outdoor forecast: give outdoor_forecast_c")
                forecast = _day_series("outdoor_forecast_c", outdoor_forecast_c, steps)
                row.extend(forecast[ahead].tolist())
            if self.feature_set == "on-off":
                if on is None or steps_in_state is None:
                    raise DataError("this policy drives an on/off unit: give on and steps_in_state")
                x = self._state(state, indoor_temp_c)
                row.extend([float(x[-1]), float(bool(on)), float(hours_in_state(steps_in_state, step_h)),
                            *greedy_power_and_max(params, x, float(outdoor_temp_c))])
        return np.array(row)

    def out_of_range(self, row: np.ndarray) -> tuple[OutOfRange, ...]:
        """The inputs of ``row`` outside the trained range (widened by ``OOD_MARGIN`` of its width)."""
        if self.input_low is None:
            return ()
        bad = np.flatnonzero((row < self.input_low) | (row > self.input_high))
        return tuple(OutOfRange(self.feature_names[i], float(row[i]), float(self.trained_low[i]),
                                float(self.trained_high[i])) for i in bad)

    def decide(self, *, step: int, outdoor_temp_c: float, indoor_temp_c: float,
               prices_cents_per_kwh: Sequence[float], outdoor_forecast_c: Sequence[float] | None = None,
               state: Sequence[float] | None = None, on: bool | None = None,
               steps_in_state: int | None = None) -> RuntimeDecision:
        """Decide one step from the measurements and the day's prices (and forecast).

        ``step`` is the step of the day (the hour with hourly steps); ``state`` the
        zone's full state where it has more than one node (by default every node at
        the indoor temperature).
        """
        for name, value in (("outdoor_temp_c", outdoor_temp_c), ("indoor_temp_c", indoor_temp_c)):
            if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
                raise DataError(f"{name}={value!r}; allowed: a finite number [°C]")
        row = self.inputs(step=step, outdoor_temp_c=outdoor_temp_c, indoor_temp_c=indoor_temp_c,
                          prices_cents_per_kwh=prices_cents_per_kwh, outdoor_forecast_c=outdoor_forecast_c,
                          state=state, on=on, steps_in_state=steps_in_state)
        params, model = self.params, self.params.model
        x = self._state(state, indoor_temp_c)
        outdoor = float(outdoor_temp_c)
        heat_per_kw, _, pmax = params.equipment.limits_one(model, outdoor)
        network = (decide_members(self._blocks, row) if self._blocks is not None
                   else float(self.predict(row[None, :])[0]))
        far = self.out_of_range(row)
        fallback = bool(far) and self.fallback == "greedy"
        # (where an input is out of range too, the greedy fallback runs Pmax there anyway)
        full = (self.fallback == "greedy" and not fallback and needs_need_power(self.feature_set)
                and tmin_out_of_reach(float(row[len(PAPER_FEATURES)]), pmax))
        power = pmax if full else greedy_power(params, x, outdoor) if fallback else min(max(network, 0.0), pmax)
        acted = False
        counted = params.horizon.counts_end_of(step)
        if self.safety and counted and params.equipment.on_off:
            if on is None or steps_in_state is None:
                raise DataError("the comfort guard of an on/off unit needs its state: give on and steps_in_state "
                                "(or load the runtime with safety=False)")
            plant, power = self._guard.apply(x, outdoor, power, OnOffStatus(bool(on), int(steps_in_state)))
            acted = abs(power - plant) > ACT_TOLERANCE_KW
        elif self.safety and counted:
            safe = comfort_projection(params, x, outdoor, power)
            acted = abs(safe - power) > ACT_TOLERANCE_KW
            power = safe
        ideal_power = power * heat_per_kw / model.efficiency  # the zone model's input: heat / efficiency
        setpoint = model.indoor_one(model.step_one(x, outdoor, ideal_power))
        return RuntimeDecision(power_kw=float(power), network_power_kw=network, setpoint_c=float(setpoint),
                               max_power_kw=float(pmax), safety_acted=acted, ood_fallback=fallback,
                               out_of_range=far, full_power_rule=full)

    def _state(self, state, indoor_temp_c) -> np.ndarray:
        model = self.params.model
        if state is None:
            return model.uniform_state(float(indoor_temp_c))
        x = np.asarray(state, dtype=float)
        if x.shape != (model.n_states,) or not np.isfinite(x).all():
            raise DataError(f"state must be {model.n_states} finite temperatures ({', '.join(model.state_names)})")
        return x

    def describe(self) -> dict[str, Any]:
        """What a building system shows about the model: version, inputs, building, training."""
        meta = self.file.metadata
        return {"version": self.version, "hvacil_version": meta.get("hvacil_version"), "sha256": self.file.sha256,
                "feature_set": self.feature_set, "feature_names": list(self.feature_names),
                "params": self.params.to_dict(), "trained_ranges": meta.get("input_range"),
                "runtime_hvacil_version": __version__}


def _day_series(name: str, values: Sequence[float], steps: int) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name} must be {steps} numbers") from None
    if array.shape != (steps,):
        raise DataError(f"{name} must hold the day's {steps} values (one per step), got shape {array.shape}")
    if not np.isfinite(array).all():
        raise DataError(f"{name} holds NaN or infinite values")
    return array
