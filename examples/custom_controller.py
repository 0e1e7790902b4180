"""Write your own controller and compare it with the optimum on the packaged test days.

Run: python examples/custom_controller.py
Or beside every built-in controller, in every scenario:
     hvacil compare --controller examples/custom_controller.py:FixedSetpoint
"""

from hvacil import PAPER, load_default_test_days
from hvacil.control import DayContext, Observation
from hvacil.evaluation.report import format_extended_table, format_paper_table
from hvacil.experiments.reproduce import evaluate_controllers


class FixedSetpoint:
    """Heat towards 19.5 °C, with the power solved from the zone model (a controller needs only four members).

    ``hvacil compare --controller`` calls the class with the scenario's parameters, so
    the same rule works for the paper's zone, a two-node house or your own model.
    """

    forecast = None  # or a hvacil.forecasts model, delivered in DayContext.outdoor_forecast_c

    def __init__(self, params, setpoint_c: float = 19.5):
        self.model = params.model
        self.setpoint_c = setpoint_c
        self.name = f"setpoint {setpoint_c} °C (example)"

    def reset(self, context: DayContext) -> None:
        pass

    def decide(self, observation: Observation) -> float:
        # The power that lands the indoor temperature on the setpoint after one step (the simulator clips it).
        return float(self.model.power_to_reach(self.setpoint_c, observation.state, observation.outdoor_temp_c))


if __name__ == "__main__":
    days = load_default_test_days()
    evaluation = evaluate_controllers({"mine": FixedSetpoint(PAPER)}, days, PAPER)
    print(format_paper_table(evaluation.metrics))
    print()
    print(format_extended_table(evaluation.metrics))
