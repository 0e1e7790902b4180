"""Shared fixtures: the packaged real days and the paper's parameters."""

import pytest

from hvacil import PAPER, load_default_test_days, load_default_train_days


@pytest.fixture(scope="session")
def train_days():
    return load_default_train_days()


@pytest.fixture(scope="session")
def test_days():
    return load_default_test_days()


@pytest.fixture(scope="session")
def params():
    return PAPER


@pytest.fixture(scope="session")
def solved_as_simulated():
    """``check(lp, params, day, start)``: the day's LP (or an on/off unit's MILP) schedule from ``start`` [°C], after
    checking it one mode per step (where the unit cools), that its powers run through the plant (the unit at the
    day's outdoor air temperature, the zone at its sol-air one where sun and people are folded in) give its
    temperatures to 1e-6 K and that the objective of those temperatures (and of its starts) is its own to 1e-6
    cents: the independent check of an optimum."""
    import numpy as np

    from hvacil.objective import compute_objective
    from hvacil.plant import Plant

    def check(lp, params, day, start):
        s = lp.solve(day.outdoor_temp_c, day.price_cents_per_kwh, start, date=day.date, air_temp_c=day.air_temp_c)
        if params.equipment.cools:
            values = np.asarray(lp._highs.getSolution().col_value)
            assert np.minimum(values[lp._p], values[lp._c]).max() < 1e-9  # heating and cooling never both
        plant, model = Plant(params), params.model
        plant.begin_day(day.air_temp_c)  # the unit follows the outdoor air, the zone the sol-air temperature
        state = model.uniform_state(start)
        temps = [model.indoor_one(state)]
        for k, power in enumerate(s.power_kw):
            state, applied, changed = plant.step(state, k, float(day.outdoor_temp_c[k]), float(power))
            assert not changed or abs(applied - power) < 1e-7
            temps.append(model.indoor_one(state))
        np.testing.assert_allclose(temps, s.indoor_temp_c, atol=1e-6)
        # an on/off unit's starts counted from its pattern (off before the day, the solve's default)
        starts = 0 if s.on is None else int(np.sum(np.diff(np.concatenate([[0.0], s.on])) > 0.5))
        check_cents = compute_objective(s.power_kw, day.price_cents_per_kwh, np.array(temps), params,
                                        starts).objective_cents
        assert check_cents == pytest.approx(s.objective_cents, abs=1e-6)
        return s

    return check


@pytest.fixture(scope="session")
def paper_policy(train_days):
    """A paper-feature policy trained briefly on 30 real labelled days (seed 0, one thread): for deployment tests."""
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import MLPPolicy, TrainingSettings

    dataset = label_days(list(train_days)[:30], PAPER)
    settings = TrainingSettings(max_epochs=40, patience=40, seed=0)
    return MLPPolicy(settings=settings, feature_names=dataset.feature_names).fit(
        dataset.features(), dataset.labels, groups=dataset.groups, params=PAPER)


@pytest.fixture(scope="session")
def paper_policy_file(paper_policy, tmp_path_factory):
    return paper_policy.save(tmp_path_factory.mktemp("policy") / "policy.npz")


@pytest.fixture(scope="session")
def air_only_policy(test_days):
    """A physics-input policy for the two-node house that measures only its air temperature (its parameters
    estimate the state), trained for 3 epochs on 4 labelled days (seed 0): for the estimator's deployment tests."""
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import MLPPolicy, TrainingSettings

    params = packaged_scenarios()["two-node, air temperature only"].params
    data = label_days(list(test_days)[:4], params, feature_set="physics")
    return MLPPolicy(settings=TrainingSettings(max_epochs=3, patience=3), feature_names=data.feature_names).fit(
        data.features(), data.labels, groups=data.groups, params=params)


@pytest.fixture(scope="session")
def air_only_policy_file(air_only_policy, tmp_path_factory):
    return air_only_policy.save(tmp_path_factory.mktemp("air_only") / "site.npz")


# Generated tests replay a fixed sequence by default, so that a run (and CI) is reproducible; set
# HVACIL_HYPOTHESIS_EXPLORE=1 to explore new examples on every run, as a developer should now and then.
try:
    import os as _os

    from hypothesis import settings as _settings

    _settings.register_profile("replay", derandomize=True, print_blob=True)
    _settings.register_profile("explore", print_blob=True)
    _settings.load_profile("explore" if _os.environ.get("HVACIL_HYPOTHESIS_EXPLORE") else "replay")
except ImportError:  # pragma: no cover - hypothesis is in the test extra
    pass


def pytest_collection_modifyitems(config, items):
    """Every test under tests/e2e/ is an end-to-end run (``-m "not e2e"`` is the fast loop); under
    tests/properties/, a generated-input test."""
    for item in items:
        parts = item.path.parts
        if "e2e" in parts:
            item.add_marker(pytest.mark.e2e)
        elif "properties" in parts:
            item.add_marker(pytest.mark.properties)
