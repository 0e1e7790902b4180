"""Write a building log to try ``hvacil fit-zone`` on: a two-node house under an on/off thermostat.

The house is simulated on 15-minute steps through January 2017 (the packaged
Detroit outdoor temperatures); a thermostat with a night setback switches 6 kW of
heat, and the indoor sensor reads with 0.1 K of noise. The true parameters are
printed, so you can see how close the fit gets.

Run: python examples/make_zone_log.py zone_log.csv
Then: hvacil fit-zone --log zone_log.csv --efficiency 2.5 --out my_house.toml
"""

import sys

import numpy as np
import pandas as pd

from hvacil.data import hold_hourly, load_packaged_days
from hvacil.model import TwoNode

HOUSE = TwoNode(air_capacity_kwh_per_k=0.6, mass_capacity_kwh_per_k=8.0, air_mass_resistance_k_per_kw=0.3,
                air_outdoor_resistance_k_per_kw=4.0, efficiency=2.5, max_power_kw=15.0)
STEP_H = 0.25


def thermostat_log(days: int = 21, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    period = load_packaged_days("2017-01-01", "2017-01-31")
    outdoor = hold_hourly(np.concatenate([d.outdoor_temp_c for d in period[:days]]), STEP_H)
    model = HOUSE.discretise(STEP_H)
    state = model.uniform_state(18.0)
    on = False
    rows = []
    for k, temp_out in enumerate(outdoor):
        hour = (k * STEP_H) % 24
        setpoint = 20.0 if 6 <= hour < 22 else 17.0  # night setback
        indoor = float(model.indoor_temp_c(state))
        on = indoor < setpoint - 0.5 or (on and indoor < setpoint + 0.5)
        heat = 6.0 if on else 0.0
        rows.append((indoor + rng.normal(0.0, 0.1), temp_out, heat))
        state = model.step(state, temp_out, heat / HOUSE.efficiency)
    times = pd.date_range("2017-01-01", periods=len(rows), freq="15min", tz="EST")
    frame = pd.DataFrame(rows, columns=["indoor_temp_c", "outdoor_temp_c", "heat_kw"])
    frame.insert(0, "timestamp", [t.isoformat() for t in times])
    return frame.round({"indoor_temp_c": 2, "outdoor_temp_c": 2})


if __name__ == "__main__":
    path = sys.argv[1] if len(sys.argv) > 1 else "zone_log.csv"
    thermostat_log().to_csv(path, index=False)
    print(f"wrote {path}; true parameters: {HOUSE}")
