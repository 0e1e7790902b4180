"""hvacil: MILP-based imitation learning for HVAC control.

The package is laid out along its data flow: ``data`` (real series in, Days out) ->
``model`` (the building) -> ``objective`` -> ``optimize`` (the expert) -> ``learning``
(features, labels, network, DAgger) -> ``control`` (controllers) -> ``evaluation``
(closed loop, metrics, report) -> ``experiments`` (reproduce, compare, alpha sweep).
The names a user scripts with are imported on first use, so ``import hvacil`` loads
neither HiGHS nor torch: the data (``load_default_train_days``,
``load_default_test_days``, ``read_temperature_csv``, ``read_price_csv``,
``build_days``), the building (``PAPER``, ``Parameters``, ``read_parameters``,
``SingleZone``, ``TwoNode``, ``LinearZone``), the optimiser (``DayOptimizer``,
``solve_day``, ``solve_days``), labelling and training (``label_days``,
``MLPPolicy``, ``TrainingSettings``, ``load_policy``), the controllers
(``ImitationController``, ``GreedyController``, ``HysteresisThermostat``,
``MPCController``, ``SafetyLayer``, ``FeasibilityLayer``), the closed loop and its
metrics (``simulate_controller``, ``evaluate_controllers``, ``compute_metrics``) and
the numpy runtime (``Runtime``).
"""

from __future__ import annotations

from ._lazy import lazy_getattr
from ._version import __version__
from .errors import ConfigError, DataError, HvacilError, ModelMismatchError, SolverError

_LAZY = {
    "Day": "data", "DaySet": "data", "build_days": "data", "load_default_test_days": "data",
    "load_default_train_days": "data", "read_kaggle_temperature": "data", "read_price_csv": "data",
    "read_temperature_csv": "data",
    "ZoneModel": "model", "SingleZone": "model", "TwoNode": "model", "LinearZone": "model",
    "PAPER": "params", "ComfortBand": "params", "Horizon": "params", "Parameters": "params", "Zone": "params",
    "read_parameters": "params",
    "compute_objective": "objective", "evaluate_objective": "objective",
    "DayOptimizer": "optimize", "Schedule": "optimize", "SolveStatus": "optimize", "solve_day": "optimize",
    "solve_days": "optimize",
    "Runtime": "runtime", "load_policy": "learning.network", "MLPPolicy": "learning.network",
    "TrainingSettings": "learning.network", "label_days": "learning.labelling",
    "Controller": "control.base", "Observation": "control.base", "DayContext": "control.base",
    "ImitationController": "control.imitation", "GreedyController": "control.rules",
    "HysteresisThermostat": "control.rules", "MPCController": "control.planning",
    "SafetyLayer": "control.safety", "FeasibilityLayer": "control.safety",
    "simulate_controller": "evaluation.simulation", "compute_metrics": "evaluation.metrics",
    "evaluate_controllers": "experiments.reproduce",
}

__all__ = ["__version__", "ConfigError", "DataError", "HvacilError", "ModelMismatchError", "SolverError",
           *sorted(_LAZY)]


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
