"""Export a trained policy for other runtimes: ONNX, with the input and output scaling folded in.

The graph maps the raw inputs (rows x features, in the units of the policy's
``feature_units``) to the network's power [kW], unclipped, exactly as
:meth:`hvacil.runtime.Runtime.predict`: ``MatMul + Add`` per layer with ``Relu``
between. The caller holds the power within the equipment's limits (the metadata
says how). The policy's metadata travels in the model's ``metadata_props``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ._lazy import require
from ._version import __version__
from .errors import ConfigError
from .files import write_atomic
from .params import parameters_from_dict
from .policy.features import FEATURE_UNITS
from .policy.file import PolicyFile, fold_scaling, read_policy_file
from .policy.inference import forward_folded

FORMATS = ("onnx",)
DTYPES = ("float64", "float32")
#: ONNX operator set the graph is written for (MatMul, Add, Relu, Reshape exist unchanged since far earlier).
OPSET = 17
INPUT_NAME, OUTPUT_NAME = "inputs", "power_kw"


def onnx_model(file: PolicyFile, dtype: str = "float64"):
    """The policy as an ``onnx.ModelProto`` (checked by ``onnx.checker``)."""
    if dtype not in DTYPES:
        raise ConfigError(f"dtype={dtype!r} is not allowed; allowed: {', '.join(DTYPES)}")
    onnx = require("onnx", "exporting to ONNX")
    from onnx import TensorProto, helper, numpy_helper

    np_type = np.dtype(dtype)
    elem = TensorProto.DOUBLE if dtype == "float64" else TensorProto.FLOAT
    weights, biases = fold_scaling(file)
    names = list(file.metadata["feature_names"])
    nodes, initialisers = [], []
    current = INPUT_NAME
    for i, (w, b) in enumerate(zip(weights, biases)):
        initialisers += [numpy_helper.from_array(w.astype(np_type), f"weight_{i}"),
                         numpy_helper.from_array(b.astype(np_type), f"bias_{i}")]
        nodes += [helper.make_node("MatMul", [current, f"weight_{i}"], [f"matmul_{i}"]),
                  helper.make_node("Add", [f"matmul_{i}", f"bias_{i}"], [f"layer_{i}"])]
        current = f"layer_{i}"
        if i < len(weights) - 1:
            nodes.append(helper.make_node("Relu", [current], [f"relu_{i}"]))
            current = f"relu_{i}"
    initialisers.append(numpy_helper.from_array(np.array([-1], dtype=np.int64), "flat"))
    nodes.append(helper.make_node("Reshape", [current, "flat"], [OUTPUT_NAME]))
    graph = helper.make_graph(
        nodes, "hvacil_policy", [helper.make_tensor_value_info(INPUT_NAME, elem, ["rows", len(names)])],
        [helper.make_tensor_value_info(OUTPUT_NAME, elem, ["rows"])], initialisers)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="hvacil", producer_version=__version__,
                              doc_string="hvacil imitation policy: raw measurements -> power [kW] (negative cools, "
                                         "where the unit can), unclipped")
    meta = file.metadata
    params = parameters_from_dict(meta["params"]) if meta.get("params") else None
    limits = ("[-Cmax, Pmax] of the equipment at the outdoor temperature (params; a negative power cools)"
              if params is not None and params.equipment.cools
              else "[0, Pmax] of the equipment at the outdoor temperature (params)")
    props = {
        "hvacil_version": str(meta.get("hvacil_version")),
        "source_sha256": file.sha256,
        "feature_names": json.dumps(names),
        "feature_units": json.dumps({n: FEATURE_UNITS.get(n, "") for n in names}),
        "output": json.dumps({"name": OUTPUT_NAME, "unit": "kW", "clipped": False, "clip_to": limits}),
        "params": json.dumps(meta.get("params")),
        "input_range": json.dumps(meta.get("input_range")),
        "settings": json.dumps(meta.get("settings")),
        "dtype": dtype,
    }
    helper.set_model_props(model, props)
    onnx.checker.check_model(model, full_check=True)
    return model


def export_policy(model_path: str | Path, out: str | Path, *, fmt: str = "onnx", dtype: str = "float64") -> Path:
    """Write ``model_path`` (a policy ``.npz``) as ``out`` in ``fmt``, atomically; returns the path."""
    if fmt not in FORMATS:
        raise ConfigError(f"format {fmt!r} is not allowed; allowed: {', '.join(FORMATS)}")
    model = onnx_model(read_policy_file(model_path), dtype)
    data = model.SerializeToString()
    return write_atomic(out, lambda tmp: tmp.write_bytes(data))


def sample_inputs(file: PolicyFile, rows: int, seed: int = 0) -> np.ndarray:
    """``rows`` inputs drawn uniformly in the trained range (or mean +- 3 scale where the policy records none)."""
    meta = file.metadata
    if meta.get("input_range"):
        low, high = np.asarray(meta["input_range"]["min"], float), np.asarray(meta["input_range"]["max"], float)
    else:
        mean, scale = np.asarray(meta["input_mean"], float), np.asarray(meta["input_scale"], float)
        low, high = mean - 3 * scale, mean + 3 * scale
    return np.random.default_rng(seed).uniform(low, high, size=(rows, low.size))


def check_onnx_export(model_path: str | Path, onnx_path: str | Path, rows: int = 2000) -> float | None:
    """Largest absolute difference of ONNX and numpy power over ``rows`` inputs [kW]; None without onnxruntime."""
    try:
        import onnxruntime
    except ImportError:
        return None
    file = read_policy_file(model_path)
    x = sample_inputs(file, rows)
    expected = forward_folded(*fold_scaling(file), x)
    session = onnxruntime.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    dtype = session.get_inputs()[0].type
    got = session.run([OUTPUT_NAME], {INPUT_NAME: x.astype(np.float64 if "double" in dtype else np.float32)})[0]
    return float(np.max(np.abs(got.astype(np.float64) - expected)))
