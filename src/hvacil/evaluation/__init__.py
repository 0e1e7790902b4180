"""Evaluation: closed-loop simulation, metrics against the optimum, tables and figures."""
