"""The day-level price regime check: what training saw, when a day is outside, what the runtime and the reports
do then; and the ``levels`` augmentation that lets a network learn household price levels."""

import io
import json
import logging

import numpy as np
import pytest

from hvacil.data.augment import LEVEL_FACTOR, augment_days
from hvacil.data.tariffs import apply_tariff
from hvacil.errors import DataError
from hvacil.params import PAPER
from hvacil.policy.file import read_policy_file
from hvacil.policy.inference import REGIME_MARGIN, PriceRegime
from hvacil.runtime import Runtime
from hvacil.tariff import Tariff

FLAT_25 = Tariff(energy="flat", flat_cents_per_kwh=25.0)


def test_the_regime_of_days_and_when_a_day_is_outside():
    days = [np.full(24, 2.0), np.r_[np.full(12, 3.0), np.full(12, 5.0)], np.linspace(1.0, 7.0, 24)]
    regime = PriceRegime.of_days(days)
    assert (regime.mean_low, regime.mean_high) == (2.0, 4.0)
    pad = REGIME_MARGIN * 2.0
    assert regime.outside(np.full(24, 4.0 + 0.99 * pad)) is None  # inside the widened range
    assert regime.outside(np.full(24, 2.0 - 0.99 * pad)) is None
    assert regime.outside(np.full(24, 3.0)) is None  # a flat day at a trained level: calmer, not outside
    assert regime.outside(np.full(24, 25.0)) == ("the day's mean price 25 cents/kWh is outside the training days' "
                                                 "2 to 4")
    assert regime.outside(np.full(24, 4.0 + 1.01 * pad)) is not None
    wild = np.r_[np.full(12, -5.0), np.full(12, 11.0)]  # a wild day at a trained level: left to the inputs' boxes
    assert regime.outside(wild) is None
    assert PriceRegime.from_dict(regime.to_dict()) == regime
    assert PriceRegime.from_dict(None) is None and PriceRegime.from_dict({"day_mean_min": 1.0}) is None


def test_rows_split_into_days_where_the_hour_starts_again():
    hours = np.tile(np.arange(24.0), 3)  # three days with one date: a day and two changed copies of it
    ramp = np.linspace(-1.0, 1.0, 24)  # each day's prices vary about its mean
    prices = np.r_[2.0 + ramp, 30.0 + 5 * ramp, 4.0 + ramp]
    regime = PriceRegime.of_rows(prices, hours)
    assert (regime.mean_low, regime.mean_high) == pytest.approx((2.0, 30.0))
    quarter = np.tile(np.arange(96) * 0.25, 2)  # quarter-hour rows: the hour input rises by 0.25 a step
    assert PriceRegime.of_rows(np.r_[np.full(96, 1.0), np.full(96, 3.0)], quarter) == PriceRegime(1.0, 3.0)


def test_a_trained_policy_records_its_days_regime(paper_policy, train_days):
    regime = paper_policy.price_regime_
    means = [d.price_cents_per_kwh.mean() for d in list(train_days)[:30]]
    assert regime.mean_low == pytest.approx(min(means)) and regime.mean_high == pytest.approx(max(means))


def test_a_day_outside_the_regime_is_decided_by_the_greedy_rule_and_said(paper_policy_file, test_days):
    from hvacil.comfort import greedy_power

    runtime = Runtime.load(paper_policy_file)
    # 9 cents/kWh: within the price input's box (the 30 training days reach about 10), above every day's mean
    day = apply_tariff(test_days[:1], Tariff(energy="flat", flat_cents_per_kwh=9.0))[0]
    decision = runtime.decide(step=3, outdoor_temp_c=-5.0, indoor_temp_c=18.0,
                              prices_cents_per_kwh=day.price_cents_per_kwh)
    assert decision.ood_fallback and decision.out_of_range == ()  # every input inside its box, the day is not
    assert decision.price_regime.startswith("the day's mean price 9 cents/kWh is outside the training days'")
    assert decision.power_kw == pytest.approx(greedy_power(PAPER, np.array([18.0]), -5.0))
    inside = runtime.decide(step=3, outdoor_temp_c=-5.0, indoor_temp_c=18.0,
                            prices_cents_per_kwh=test_days[0].price_cents_per_kwh)
    assert inside.price_regime is None and not inside.ood_fallback
    unguarded = Runtime.load(paper_policy_file, fallback="none").decide(
        step=3, outdoor_temp_c=-5.0, indoor_temp_c=18.0, prices_cents_per_kwh=day.price_cents_per_kwh)
    assert unguarded.price_regime is not None and not unguarded.ood_fallback
    assert unguarded.power_kw == pytest.approx(max(unguarded.network_power_kw, 0.0))


def test_the_closed_loop_counts_and_reports_the_days_outside(paper_policy, test_days, caplog):
    import dataclasses

    from hvacil.evaluation.metrics import out_of_range_reports
    from hvacil.experiments.controllers import build_controllers
    from hvacil.experiments.reproduce import evaluate_controllers

    days = test_days[:2].concat(apply_tariff(test_days[2:3], FLAT_25)).concat(
        apply_tariff(test_days[3:4], Tariff(energy="flat", flat_cents_per_kwh=30.0)))
    controllers = build_controllers(["greedy", "imitation", "imitation-unguarded", "imitation+safety",
                                     "imitation+feasibility"], PAPER, paper_policy)
    evaluation = evaluate_controllers(controllers, days, PAPER)
    _, guarded, unguarded, safe, layered = controllers.values()
    assert guarded.regime_steps == 48 and guarded.ood_steps >= 48 and unguarded.regime_steps == 48
    with caplog.at_level(logging.WARNING, logger="hvacil.evaluation"):
        reports = out_of_range_reports(controllers, evaluation.results, paper_policy)
    # the rule is no network; the one inside the feasibility layer is
    assert set(reports) == {guarded.name, unguarded.name, safe.name, layered.name}
    report = reports[guarded.name]
    assert report["regime_steps"] == 48 and report["fallback_steps"] >= 48
    outside = report["price_regime"]["days_outside"]
    assert [d["date"] for d in outside] == [str(d) for d in days.dates[2:]]
    assert [d["reason"][:24] for d in outside] == ["the day's mean price 25 ", "the day's mean price 30 "]
    assert report["price_regime"]["day_mean_min"] == paper_policy.price_regime_.mean_low
    warned = [r for r in caplog.records if "price regime" in r.getMessage()]
    assert {r.name for r in warned} == {"hvacil.evaluation"} and len(warned) == 4
    text = warned[0].getMessage()
    assert text == (f"hvacil: warning: {guarded.name}: 2 of 4 days have prices outside the price regime of the "
                    f"training days (first, {days.dates[2]}: {outside[0]['reason']}); the greedy rule decided on "
                    "those days. Train on days at this price level (hvacil label --augment levels, or --params "
                    "with your tariff)")
    assert "; the network extrapolated there. Train on" in warned[1].getMessage()
    boxed = [r.getMessage() for r in caplog.records if "outside the trained range" in r.getMessage()]
    assert any(m.startswith(f"hvacil: warning: {guarded.name}: price_cents_per_kwh outside the trained range")
               and m.endswith("; the greedy rule decided there") for m in boxed)
    assert any(m.startswith(f"hvacil: warning: {unguarded.name}: price_cents_per_kwh")
               and m.endswith("; the network extrapolated there") for m in boxed)
    # a policy of an earlier version records no regime: nothing is outside, nothing said
    caplog.clear()
    plain = dataclasses.replace(paper_policy, price_regime_=None, _folded=None)
    again = build_controllers(["imitation"], PAPER, plain)
    with caplog.at_level(logging.WARNING, logger="hvacil.evaluation"):
        quiet = out_of_range_reports(again, evaluate_controllers(again, days, PAPER).results, plain)
    assert next(iter(quiet.values()))["price_regime"] is None and next(iter(quiet.values()))["regime_steps"] == 0
    assert not [r for r in caplog.records if "price regime" in r.getMessage()]


def test_policies_whose_inputs_cannot_be_rebuilt_are_still_warned_of_each_day_outside(train_days, test_days,
                                                                                     caplog):
    from hvacil.evaluation.metrics import out_of_range_reports
    from hvacil.experiments.controllers import build_controllers
    from hvacil.experiments.reproduce import evaluate_controllers
    from hvacil.forecasts import forecast_model
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import MLPPolicy, TrainingSettings

    forecast = forecast_model("gaussian")
    data = label_days(list(train_days)[:3], PAPER, feature_set="prices+forecast", forecast=forecast)
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=2, patience=2), feature_names=data.feature_names,
                       forecast="gaussian").fit(data.features(), data.labels, groups=data.groups, params=PAPER)
    controllers = build_controllers(["imitation", "imitation-unguarded"], PAPER, policy, policy_forecast=forecast)
    days = apply_tariff(test_days[:2], FLAT_25)
    with caplog.at_level(logging.WARNING, logger="hvacil.evaluation"):
        reports = out_of_range_reports(controllers, evaluate_controllers(controllers, days, PAPER).results, policy)
    assert list(reports.values()) == [None, None]  # a forecast's inputs cannot be rebuilt from the trajectory
    assert len([r for r in caplog.records if "price regime" in r.getMessage()]) == 2  # but each is warned of


def test_a_malformed_regime_in_a_policy_file_is_refused(paper_policy_file, tmp_path):
    with np.load(paper_policy_file) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata"]))
    meta["price_regime"] = {"day_mean_min": 1.0, "day_mean_max": "x"}
    arrays["metadata"] = np.array(json.dumps(meta))
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path = tmp_path / "bad.npz"
    path.write_bytes(buffer.getvalue())
    with pytest.raises(DataError, match=r"bad.npz: metadata price_regime must hold day_mean_min and day_mean_max, "
                                        r"finite numbers \[cents/kWh\]; got "
                                        r"\{'day_mean_min': 1\.0, 'day_mean_max': 'x'\}$"):
        read_policy_file(path)
    del meta["price_regime"]  # a policy of an earlier version: no regime, no check
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    assert Runtime.load(path).regime is None


def test_the_levels_augmentation_draws_household_levels_flat_and_time_of_use_days(train_days):
    base = train_days[:9]
    out = augment_days(base, ["levels"], seed=3)
    assert len(out) == 9 + 9 + 3 + 3
    original = base.price_cents_per_kwh
    scaled = out.price_cents_per_kwh[9:18]
    factors = scaled[:, 0] / original[:, 0]
    np.testing.assert_allclose(scaled, original * factors[:, None])  # one factor per day
    assert ((factors >= LEVEL_FACTOR[0]) & (factors <= LEVEL_FACTOR[1])).all() and len(set(factors.round(9))) == 9
    flat = out.price_cents_per_kwh[18:21]
    assert (flat == flat[:, :1]).all()
    tou = out.price_cents_per_kwh[21:24]
    assert (tou[:, 18] > tou[:, 10]).all() and (tou[:, 3] < tou[:, 10]).all()
    np.testing.assert_array_equal(out.outdoor_temp_c[9:18], base.outdoor_temp_c)
    again = augment_days(base, ["levels"], seed=3)
    np.testing.assert_array_equal(again.price_cents_per_kwh, out.price_cents_per_kwh)
    assert not np.array_equal(augment_days(base, ["levels"], seed=4).price_cents_per_kwh, out.price_cents_per_kwh)
