"""Run a trained policy with numpy only, as a deployed controller would.

First: hvacil reproduce --out hvacil-output   (writes hvacil-output/policy.npz)
Then:  python examples/run_policy_without_torch.py hvacil-output/policy.npz
"""

import sys

import numpy as np

from hvacil import PAPER
from hvacil.learning.network import load_policy

policy = load_policy(sys.argv[1] if len(sys.argv) > 1 else "hvacil-output/policy.npz", PAPER)
print("inputs:", ", ".join(f"{n} [{policy.metadata()['feature_units'][n]}]" for n in policy.feature_names))
# 07:00, indoor 19.0 °C, outdoor -6.5 °C, price 2.4 cents/kWh
power = policy.decide(np.array([-6.5, 19.0, 2.4, 7.0]))
print(f"heat pump power for the coming hour: {min(max(power, 0.0), PAPER.zone.max_power_kw):.3f} kW")
