import dataclasses

import pytest

from hvacil.errors import ConfigError
from hvacil.params import PAPER, ComfortBand, Horizon, Parameters, Zone, parameters_from_dict, read_parameters, to_toml


def test_paper_preset_converts_the_papers_fahrenheit_inputs():
    assert PAPER.zone.conductance_kw_per_k == 0.252  # 0.14 kW/°F x 1.8 °F/K
    assert PAPER.alpha_cents_per_kh == 7.2  # 4 cents/(°F·h) x 1.8 °F/K
    assert (PAPER.comfort.lower_c, PAPER.comfort.upper_c) == (19.0, 24.0)
    assert (PAPER.zone.inertia, PAPER.zone.efficiency, PAPER.zone.max_power_kw) == (0.7, 2.5, 15.0)
    assert PAPER.horizon.mode == "paper" and PAPER.horizon.hours == 24


def test_parameters_are_frozen_and_keyword_only():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PAPER.zone.inertia = 0.5
    with pytest.raises(TypeError):
        Zone(0.7, 2.5, 0.252, 15.0)


@pytest.mark.parametrize("kwargs, message", [
    ({"inertia": 1.0}, r"zone.inertia=1.0 is out of range; allowed: 0 < inertia < 1"),
    ({"inertia": 0.0}, r"zone.inertia=0.0 is out of range"),
    ({"max_power_kw": 0.0}, r"zone.max_power_kw=0.0 is out of range; allowed: > 0"),
    ({"efficiency": -1.0}, r"zone.efficiency=-1.0 is out of range; allowed: > 0"),
    ({"conductance_kw_per_k": float("nan")}, r"zone.conductance_kw_per_k=nan must be a finite number"),
    ({"inertia": "0.7"}, r"zone.inertia='0.7' must be a number"),
])
def test_zone_rejects_out_of_range_values(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Zone(**kwargs)


def test_comfort_band_needs_lower_below_upper():
    with pytest.raises(ConfigError, match=r"comfort.lower_c=24.0 must be below comfort.upper_c=19.0"):
        ComfortBand(lower_c=24.0, upper_c=19.0)


def test_horizon_and_alpha_are_checked():
    with pytest.raises(ConfigError, match=r"horizon.mode='weekly' is not allowed; allowed: paper, continuous"):
        Horizon(mode="weekly")
    with pytest.raises(ConfigError, match=r"horizon.hours=0 is out of range"):
        Horizon(hours=0)
    with pytest.raises(ConfigError, match=r"objective.alpha_cents_per_kh=-1.0 is out of range; allowed: >= 0"):
        Parameters(alpha_cents_per_kh=-1.0)


def test_toml_round_trip(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(to_toml(PAPER))
    assert read_parameters(path) == PAPER


def _layout():
    return PAPER.to_dict()


def test_toml_unknown_key_is_named():
    data = _layout()
    data["zone"]["inertai"] = 0.7
    with pytest.raises(ConfigError, match=r"unknown key zone.inertai; allowed: inertia, efficiency"):
        parameters_from_dict(data)


def test_toml_missing_value_is_named():
    data = _layout()
    del data["comfort"]["upper_c"]
    with pytest.raises(ConfigError, match=r"missing value comfort.upper_c"):
        parameters_from_dict(data)


def test_toml_unknown_and_missing_sections():
    data = _layout()
    data["solver"] = {}
    with pytest.raises(ConfigError, match=r"unknown section \[solver\]"):
        parameters_from_dict(data)
    data = _layout()
    del data["objective"]
    with pytest.raises(ConfigError, match=r"missing section \[objective\]"):
        parameters_from_dict(data)


def test_toml_out_of_range_value_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(to_toml(PAPER).replace("max_power_kw = 15.0", "max_power_kw = -3.0"))
    with pytest.raises(ConfigError, match=r"bad.toml: zone.max_power_kw=-3.0 is out of range; allowed: > 0"):
        read_parameters(path)


def test_toml_syntax_error_and_missing_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[zone\n")
    with pytest.raises(ConfigError, match=r"broken.toml: not valid TOML"):
        read_parameters(path)
    with pytest.raises(ConfigError, match=r"nope.toml: cannot read parameter file"):
        read_parameters(tmp_path / "nope.toml")


OLD_LAYOUT = """[zone]
inertia = 0.7
efficiency = 2.5
conductance_kw_per_k = 0.252
max_power_kw = 15.0

[comfort]
lower_c = 19.0
upper_c = 24.0

[objective]
alpha_cents_per_kh = 7.2

[horizon]
mode = "paper"
hours = 24
"""


def test_files_of_earlier_versions_stay_valid(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text(OLD_LAYOUT)
    assert read_parameters(path) == PAPER


def test_two_node_and_linear_zones_round_trip(tmp_path):
    from hvacil.model import LinearZone, TwoNode

    for zone in (TwoNode(air_capacity_kwh_per_k=0.7, mass_capacity_kwh_per_k=9.0),
                 LinearZone(a=[[0.8, 0.1], [0.05, 0.9]], b=[0.3, 0.0], e=[[0.1], [0.05]], c=[1.0, 0.0],
                            efficiency=3.0)):
        params = PAPER.replace(zone=zone, horizon=Horizon(mode="continuous", step_h=0.5))
        path = tmp_path / "p.toml"
        path.write_text(to_toml(params))
        assert read_parameters(path) == params
        assert read_parameters(path).model.n_states == 2


def test_zone_model_keys_are_checked():
    data = _layout()
    data["zone"]["model"] = "three-node"
    with pytest.raises(ConfigError, match=r"zone.model='three-node' is not allowed; allowed: single, two-node, linear"):
        parameters_from_dict(data)
    data["zone"]["model"] = "two-node"
    with pytest.raises(ConfigError, match=r"unknown key zone.inertia; allowed: air_capacity_kwh_per_k"):
        parameters_from_dict(data)
    data["zone"] = {"model": "two-node", "air_capacity_kwh_per_k": 0.5}
    with pytest.raises(ConfigError, match=r"missing value zone.mass_capacity_kwh_per_k"):
        parameters_from_dict(data)


def test_horizon_step_must_divide_an_hour():
    assert Horizon(step_h=0.25).steps == 96
    assert Horizon(hours=12, step_h=0.5).steps == 24
    with pytest.raises(ConfigError, match=r"horizon.step_h=0.4 is out of range; allowed: a step that divides an hour"):
        Horizon(step_h=0.4)
