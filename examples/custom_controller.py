"""Write your own controller and compare it with the optimum on the packaged test days.

Run: python examples/custom_controller.py
"""

from hvacil import PAPER, load_default_test_days
from hvacil.control import DayContext, Observation
from hvacil.experiments.reproduce import evaluate_controllers
from hvacil.evaluation.report import format_extended_table, format_paper_table


class FixedSetpoint:
    """Heat towards 19.5 °C with a proportional rule (a controller needs only these four members)."""

    name = "proportional to 19.5 °C"
    forecast = None  # or a hvacil.forecasts model, delivered in DayContext.outdoor_forecast_c

    def reset(self, context: DayContext) -> None:
        pass

    def decide(self, observation: Observation) -> float:
        # steady-state power to hold 19.5 °C (A/eta = 0.1008 kW/K) plus a proportional correction
        return 0.1008 * (19.5 - observation.outdoor_temp_c) + 0.3 * (19.5 - observation.indoor_temp_c)


if __name__ == "__main__":
    days = load_default_test_days()
    evaluation = evaluate_controllers({"mine": FixedSetpoint()}, days, PAPER)
    print(format_paper_table(evaluation.metrics))
    print()
    print(format_extended_table(evaluation.metrics))
