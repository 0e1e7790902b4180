"""Run a trained policy with numpy only, as a deployed controller would (hvacil.runtime).

First: hvacil reproduce --out hvacil-output   (writes hvacil-output/policy.npz)
Then:  python examples/run_policy_without_torch.py hvacil-output/policy.npz

On the controller box: pip install numpy && pip install --no-deps hvacil
"""

import sys

from hvacil.runtime import Runtime

runtime = Runtime.load(sys.argv[1] if len(sys.argv) > 1 else "hvacil-output/policy.npz")
print("model", runtime.version, "inputs:", ", ".join(runtime.feature_names))
day_prices = [2.1, 2.0, 1.9, 1.9, 2.0, 2.3, 2.6, 2.4, 2.3, 2.2, 2.1, 2.1,
              2.0, 2.0, 2.1, 2.3, 2.7, 3.1, 3.0, 2.8, 2.6, 2.4, 2.3, 2.2]  # cents/kWh, 00:00-24:00 EST
# 07:00 EST, indoor 19.0 °C, outdoor -6.5 °C
decision = runtime.decide(step=7, outdoor_temp_c=-6.5, indoor_temp_c=19.0, prices_cents_per_kwh=day_prices)
print(f"heat pump power for the coming hour: {decision.power_kw:.3f} kW "
      f"(thermostat setpoint {decision.setpoint_c:.2f} °C; safety acted: {decision.safety_acted}; "
      f"out-of-range fallback: {decision.ood_fallback})")
