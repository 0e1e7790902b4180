"""Controllers behind one interface (``base``): learned, planning (MPC, plans, optimum), rules, safety layer.

``hvacil.control.base`` needs neither HiGHS nor torch; the other modules are
imported on first use of their names.
"""

from __future__ import annotations

from .._lazy import lazy_getattr
from .base import Controller, ControllerWrapper, DayContext, Decision, Observation, day_context, split_decision

_LAZY = {
    "ImitationController": "imitation",
    "MPCController": "planning", "PlanController": "planning", "PeriodOptimumController": "planning",
    "forecast_milp_controller": "planning", "optimum_controller": "planning", "reference_controller": "planning",
    "GreedyController": "rules", "HysteresisThermostat": "rules", "observed_state": "rules",
    "SafetyLayer": "safety", "FeasibilityLayer": "safety",
    "load_controller_factory": "plugins", "make_controller": "plugins", "GuardedController": "plugins",
}

__all__ = ["Controller", "ControllerWrapper", "DayContext", "Decision", "Observation", "day_context",
           "split_decision", *sorted(_LAZY)]


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
