"""The expert: the day-ahead optimisation (the paper's MILP and its exact LP) on one reusable HiGHS model per
shape (``day``), and its results (``schedule``)."""

from .day import (FORMULATIONS, PAPER_BIG_M, DayOptimizer, Formulation, check_node_limit, needs_mip, new_highs,
                  solve_day, solve_days)
from .schedule import Schedule, SolveStatus, map_highs_status

__all__ = ["FORMULATIONS", "PAPER_BIG_M", "DayOptimizer", "Formulation", "Schedule", "SolveStatus", "check_node_limit",
           "map_highs_status", "needs_mip", "new_highs", "solve_day", "solve_days"]
