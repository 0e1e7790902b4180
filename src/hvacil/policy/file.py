"""The policy file: one ``.npz`` holding a trained network's weights, scaling, inputs and building; read, checked,
and matched against the parameters it is run with."""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError, ModelMismatchError
from ..params import Parameters, parameters_from_dict
from .features import FEATURE_SETS
from .inference import Network, PriceRegime, fold_arrays

POLICY_FORMAT = "hvacil-policy-1"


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
    regime = meta.get("price_regime")
    if regime is not None and PriceRegime.from_dict(regime) is None:
        raise DataError(f"{path}: metadata price_regime must hold day_mean_min and day_mean_max, finite "
                        f"numbers [cents/kWh]; got {str(regime)[:200]}")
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
    if not params.same_building(stored):
        diffs = "; ".join(_differences(stored.to_dict(), params.replace(tariff=stored.tariff).to_dict()))
        raise ModelMismatchError(f"{file.path}: the policy imitates other parameters ({diffs}); retrain it for "
                                 "these parameters, or pass allow_mismatch=True (--allow-mismatch) to use it anyway")
    return stored.replace(tariff=params.tariff)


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


def network_from_file(file: PolicyFile, params: Parameters | None = None, allow_mismatch: bool = False) -> Network:
    """The file's network ready to evaluate, with the parameters :func:`check_parameters` accepts."""
    meta = file.metadata
    weights, biases = fold_scaling(file)
    ranges = meta.get("input_range")
    return Network(feature_names=tuple(meta["feature_names"]), weights=tuple(weights), biases=tuple(biases),
                   members=meta["settings"].get("members", 1),
                   input_min=None if ranges is None else np.asarray(ranges["min"], dtype=float),
                   input_max=None if ranges is None else np.asarray(ranges["max"], dtype=float),
                   params=check_parameters(file, params, allow_mismatch), forecast=meta.get("forecast"),
                   price_regime=PriceRegime.from_dict(meta.get("price_regime")))
