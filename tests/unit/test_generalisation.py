"""Learned control outside its training data: the out-of-range guard in closed loop, metrics with negative
prices, controllers by name on a user's files, and the stress suite."""

import dataclasses
import hashlib
import json

import numpy as np
import pytest

from hvacil import PAPER
from hvacil.cli import main
from hvacil.control.base import DayContext, Observation
from hvacil.control.imitation import ImitationController
from hvacil.control.planning import reference_controller
from hvacil.control.rules import GreedyController
from hvacil.data import DaySet
from hvacil.errors import ConfigError, DataError
from hvacil.evaluation.metrics import compute_metrics, regret_pct
from hvacil.evaluation.simulation import simulate_controller
from hvacil.experiments.controllers import build_controllers, needs_policy, parse_controller_list
from hvacil.experiments.stress import HOT_CASES, STRESS_CASES, make_stress_cases, run_stress
from hvacil.comfort import greedy_power
from hvacil.runtime import Runtime


# --------------------------------------------------------------------------- regret with negative optima

def test_regret_divides_by_the_size_of_the_optimum_so_worse_is_always_positive():
    assert regret_pct(110.0, 100.0) == pytest.approx(10.0)
    assert regret_pct(-90.0, -100.0) == pytest.approx(10.0)  # 10 cents worse than an optimum of -100 cents
    assert regret_pct(-100.0, -100.0) == 0.0
    assert np.isnan(regret_pct(5.0, 0.0))


def test_a_day_of_negative_prices_keeps_regret_meaningful(test_days):
    day = test_days[10]
    negative = DaySet((dataclasses.replace(day, price_cents_per_kwh=np.full(24, -5.0)),))
    optimum = simulate_controller(reference_controller(PAPER, negative), negative, PAPER)
    greedy = simulate_controller(GreedyController(PAPER), negative, PAPER)
    m_opt, m_greedy = compute_metrics(optimum, optimum, PAPER), compute_metrics(greedy, optimum, PAPER)
    assert m_opt.objective_cents < 0  # paid to heat: the optimum heats to the band's top
    assert m_greedy.objective_gap_cents > 0 and m_greedy.objective_regret_pct > 0
    assert m_greedy.objective_regret_pct == pytest.approx(100 * m_greedy.objective_gap_cents
                                                          / abs(m_opt.objective_cents))
    # daily cost MAPE skips the day whose optimal cost is not positive, and says so
    assert np.isnan(m_greedy.daily_cost_mape_pct) and m_greedy.daily_cost_mape_skipped_days == 1


# --------------------------------------------------------------------------- the guard in closed loop

def _observation(outdoor, indoor=19.0, hour=3, price=2.5):
    return Observation(hour=hour, step=hour, indoor_temp_c=indoor, outdoor_temp_c=outdoor,
                       price_cents_per_kwh=price, state=np.array([indoor]))


def test_outside_the_trained_range_the_greedy_rule_decides_as_in_the_runtime(paper_policy, paper_policy_file):
    guarded, raw = ImitationController(paper_policy), ImitationController(paper_policy, fallback="none")
    runtime = Runtime.load(paper_policy_file, safety=False)
    prices = np.full(24, 2.5)
    for controller in (guarded, raw):
        controller.reset(DayContext(date=None, price_cents_per_kwh=prices, initial_indoor_temp_c=19.0))
    inside = _observation(outdoor=-2.0)
    assert guarded.decide(inside) == raw.decide(inside) == pytest.approx(paper_policy.decide(
        np.array([-2.0, 19.0, 2.5, 3.0])))
    assert guarded.ood_steps == 0
    cold = _observation(outdoor=-45.0)
    power, info = guarded.decide(cold)
    assert power == pytest.approx(greedy_power(PAPER, np.array([19.0]), -45.0)) and power > 0
    assert info == {"ood_steps": 1.0, "ood_fallback": 1.0} and guarded.ood_steps == 1
    decision = runtime.decide(step=3, outdoor_temp_c=-45.0, indoor_temp_c=19.0, prices_cents_per_kwh=prices)
    assert decision.ood_fallback and decision.power_kw == pytest.approx(power, abs=1e-12)
    raw_power, raw_info = raw.decide(cold)
    assert raw_info["ood_fallback"] == 0.0
    assert raw_power == pytest.approx(paper_policy.decide(np.array([-45.0, 19.0, 2.5, 3.0])))
    with pytest.raises(DataError, match="fallback='mpc' is not allowed"):
        ImitationController(paper_policy, fallback="mpc")


def test_in_closed_loop_every_out_of_range_step_is_the_greedy_power(paper_policy):
    days = make_stress_cases(["colder -20 K"])["colder -20 K"][:5]
    controller = ImitationController(paper_policy)
    result = simulate_controller(controller, days, PAPER)
    fell_back = result.info["ood_fallback"] == 1.0
    assert fell_back.sum() == controller.ood_steps > 0
    for d, k in zip(*np.nonzero(fell_back)):
        expected = greedy_power(PAPER, result.state[d, k], result.outdoor_temp_c[d, k])
        assert result.requested_power_kw[d, k] == pytest.approx(expected, abs=1e-12)


# --------------------------------------------------------------------------- controllers by name

def test_controller_lists_are_checked():
    assert parse_controller_list("imitation, greedy,mpc:boptest-high") == ("imitation", "greedy", "mpc:boptest-high")
    for text, message in (("greedy,nope", "unknown controller 'nope'"), ("greedy,greedy", "named twice"),
                          ("mpc:fog", "unknown forecast 'fog'"), ("", "comma-separated"), ("greedy,", "comma")):
        with pytest.raises(ConfigError, match=message):
            parse_controller_list(text)
    assert needs_policy(("greedy", "imitation+safety")) and not needs_policy(("greedy", "mpc"))
    names = build_controllers(("greedy", "thermostat", "mpc", "forecast-milp", "forecast-milp:perfect"), PAPER)
    assert list(names) == ["greedy one-step", "thermostat (hysteresis)", "MPC (ar1-daily-high)",
                           "forecast-based MILP", "forecast-based MILP (perfect)"]
    with pytest.raises(ConfigError, match="needs a trained policy"):
        build_controllers(("imitation",), PAPER)


def _write_user_files(folder, days):
    """The days as a user's long-format temperature and price files (EST timestamps, $/MWh)."""
    temps, prices = ["timestamp,outdoor_temp_c"], ["timestamp,price_usd_per_mwh"]
    for day in days:
        for h in range(24):
            stamp = f"{day.date}T{h:02d}:00:00-05:00"
            temps.append(f"{stamp},{float(day.outdoor_temp_c[h])!r}")
            prices.append(f"{stamp},{float(day.price_cents_per_kwh[h]) * 10!r}")
    (folder / "t.csv").write_text("\n".join(temps) + "\n")
    (folder / "p.csv").write_text("\n".join(prices) + "\n")
    return folder / "t.csv", folder / "p.csv"


@pytest.mark.e2e
def test_evaluate_any_controllers_on_user_files(tmp_path, test_days, paper_policy_file, capsys):
    temps, prices = _write_user_files(tmp_path, test_days[:4])
    out = tmp_path / "e"
    argv = ["evaluate", "--temperature", str(temps), "--prices", str(prices), "--out", str(out), "--quiet"]
    assert main([*argv, "--model", str(paper_policy_file), "--controllers",
                 "imitation,imitation+safety,greedy,thermostat,mpc:ar1-daily-high,forecast-milp"]) == 0
    printed = capsys.readouterr().out
    results = json.loads((out / "results.json").read_text())
    assert set(results["methods"]) == {"imitation learning", "imitation learning + safety", "greedy one-step",
                                       "thermostat (hysteresis)", "MPC (ar1-daily-high)", "forecast-based MILP",
                                       "optimum"}
    assert "| greedy one-step | hvacil |" in printed
    inputs = results["inputs"]
    digests = {f["role"]: f["sha256"] for f in inputs["files"]}
    for role, path in (("temperature", temps), ("prices", prices), ("model", paper_policy_file)):
        assert digests[role] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert inputs["days"] == {"n": 4, "first": str(test_days[0].date), "last": str(test_days[3].date)}
    assert inputs["data"] == "user files" and inputs["seed"] == 0 and inputs["threads"]["cpu_affinity"] >= 1
    assert results["out_of_range"]["imitation learning"]["ood_steps"] == 0
    # rules and MPC need no model; the imitation controllers do, and say so
    assert main([*argv, "--controllers", "greedy,mpc:perfect"]) == 0
    assert set(json.loads((out / "results.json").read_text())["methods"]) == {"greedy one-step", "MPC (perfect)",
                                                                             "optimum"}
    capsys.readouterr()
    assert main([*argv, "--controllers", "greedy,imitation"]) == 2
    assert "need a trained policy: give --model FILE" in capsys.readouterr().err
    assert main([*argv, "--controllers", "greedy,wrong"]) == 2
    assert "unknown controller 'wrong'" in capsys.readouterr().err


@pytest.mark.e2e
def test_evaluate_warns_and_falls_back_on_inputs_it_never_saw(tmp_path, test_days, paper_policy_file, capsys):
    cold = [dataclasses.replace(d, outdoor_temp_c=d.outdoor_temp_c - 25.0) for d in test_days[:2]]
    temps, prices = _write_user_files(tmp_path, cold)
    out = tmp_path / "e"
    assert main(["evaluate", "--temperature", str(temps), "--prices", str(prices), "--model",
                 str(paper_policy_file), "--controllers", "imitation,imitation-unguarded", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "warning: imitation learning: outdoor_temp_c outside the trained range" in err
    assert "the greedy rule decided there" in err and "the network extrapolated there" in err
    report = json.loads((out / "results.json").read_text())["out_of_range"]
    assert report["imitation learning"]["ood_steps"] == report["imitation learning"]["fallback_steps"] > 0
    assert report["imitation learning (unguarded)"]["fallback_steps"] == 0


@pytest.mark.e2e
def test_no_price_day_names_the_price_year_option(tmp_path, test_days, capsys):
    (tmp_path / "a").mkdir(), (tmp_path / "b").mkdir()
    temps, _ = _write_user_files(tmp_path / "a", test_days[:2])
    _, prices = _write_user_files(tmp_path / "b", [dataclasses.replace(d, date=d.date.replace(year=2016))
                                                   for d in test_days[:2]])
    assert main(["evaluate", "--temperature", str(temps), "--prices", str(prices), "--controllers", "greedy",
                 "--out", str(tmp_path / "e")]) == 2
    assert "--price-year YEAR" in capsys.readouterr().err


@pytest.mark.e2e
def test_compare_runs_on_user_files(tmp_path, test_days, capsys):
    temps, prices = _write_user_files(tmp_path, test_days[:3])
    out = tmp_path / "c"
    assert main(["compare", "--scenario", "paper", "--temperature", str(temps), "--prices", str(prices),
                 "--epochs", "2", "--dagger-iterations", "0", "--workers", "1", "--out", str(out), "--quiet"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["inputs"]["days"]["n"] == 3 and results["inputs"]["data"] == "user files"
    assert results["scenarios"]["paper"]["methods"]["optimum"]["n_days"] == 3
    capsys.readouterr()
    assert main(["compare", "--scenario", "paper", "--temperature", str(temps), "--out", str(out)]) == 2
    assert "give both --temperature FILE and --prices FILE" in capsys.readouterr().err


# --------------------------------------------------------------------------- the stress suite

def test_stress_cases_change_what_they_say_and_nothing_else(test_days):
    cases = make_stress_cases()
    assert list(cases) == [n for n in STRESS_CASES if n not in HOT_CASES]  # the hot ones are for a unit that cools
    base_t, base_p = test_days.outdoor_temp_c, test_days.price_cents_per_kwh
    for name, shift in (("colder -10 K", -10.0), ("colder -20 K", -20.0), ("warmer +5 K", 5.0)):
        np.testing.assert_allclose(cases[name].outdoor_temp_c, base_t + shift)
        np.testing.assert_array_equal(cases[name].price_cents_per_kwh, base_p)
    for city in ("Chicago", "Toronto"):
        assert cases[city].dates == test_days.dates
        np.testing.assert_array_equal(cases[city].price_cents_per_kwh, base_p)
        assert np.abs(cases[city].outdoor_temp_c - base_t).mean() > 1.0
    spikes = cases["price spikes"].price_cents_per_kwh
    changed = spikes != base_p
    assert (changed.sum(axis=1) <= 2).all() and changed.any(axis=1).mean() > 0.9
    assert (spikes[changed] >= 6 * base_p.mean(axis=1, keepdims=True).repeat(24, 1)[changed] - 1e-9).all()
    negative = cases["negative prices"].price_cents_per_kwh
    assert ((negative < 0).sum(axis=1) == 3).all()
    assert negative.min() >= -20 and negative[negative < 0].max() <= -2
    assert not (negative[:, 8:] < 0).any()  # night hours only
    np.testing.assert_array_equal(cases["prices x3"].price_cents_per_kwh, 3 * base_p)
    mean = base_p.mean(axis=1, keepdims=True)
    amplified = cases["real-time-like B"].price_cents_per_kwh
    negative_b = amplified < 0
    assert not negative_b[:, :10].any() and not negative_b[:, 17:].any()  # negative only 10:00-16:00
    assert 0.15 < negative_b.any(axis=1).mean() < 0.35 and amplified.min() >= -15
    spiked_b = amplified > 10 * mean - 1e-9
    assert (spiked_b.sum(axis=1) <= 1).all() and 0.15 < spiked_b.any(axis=1).mean() < 0.35
    assert not (spiked_b.any(axis=1) & negative_b.any(axis=1)).any()  # one event a day at most
    quiet = ~(spiked_b | negative_b)
    assert (amplified[quiet] >= 0.2 * np.broadcast_to(mean, base_p.shape)[quiet] - 1e-9).all()
    # the day's shape, amplified: deviations from the mean correlate with the day-ahead ones
    assert np.corrcoef((amplified - mean)[quiet], (base_p - mean)[quiet])[0, 1] > 0.5
    shuffled = cases["shuffled prices"].price_cents_per_kwh
    assert (shuffled > 0).all() and (shuffled != base_p).all(axis=1).all()
    for row in shuffled:  # another test day's prices times a slow random walk (a surge aside)
        steps = np.abs(np.diff(np.log(row / base_p), axis=1))
        assert (np.sort(steps, axis=1)[:, :-2] < 0.6).all(axis=1).any()
    again, other = make_stress_cases(["real-time-like"]), make_stress_cases(["real-time-like"], seed=1)
    np.testing.assert_array_equal(again["real-time-like"].price_cents_per_kwh,
                                  cases["real-time-like"].price_cents_per_kwh)
    assert not np.array_equal(other["real-time-like"].price_cents_per_kwh, cases["real-time-like"].price_cents_per_kwh)
    with pytest.raises(ConfigError, match="unknown stress case"):
        make_stress_cases(["colder -30 K"])


def test_the_hot_cases_are_summer_days_hotter_or_of_southern_sites():
    pytest.importorskip("pvlib")
    from hvacil.data import load_split

    summer = load_split("test", "summer")
    cases = make_stress_cases(list(HOT_CASES), cools=True)
    assert list(cases) == list(HOT_CASES) and cases["summer test days"].dates == summer.dates
    np.testing.assert_allclose(cases["heat wave +5 K"].outdoor_temp_c, summer.outdoor_temp_c + 5.0)
    for site, (mean_lo, mean_hi) in (("Greensboro NC", (23.0, 27.0)), ("Miami FL", (27.0, 29.5))):
        t = cases[site].outdoor_temp_c
        assert cases[site].dates == summer.dates
        np.testing.assert_array_equal(cases[site].price_cents_per_kwh, summer.price_cents_per_kwh)
        assert mean_lo < t.mean() < mean_hi  # July-August in the south: warmer than Detroit's 21.9 °C
        profile = t.mean(axis=0)
        assert 12 <= int(np.argmax(profile)) <= 17 and int(np.argmin(profile)) <= 7  # afternoon highs, dawn lows
    assert cases["Miami FL"].outdoor_temp_c.min() > summer.outdoor_temp_c.min() + 5.0  # warm nights
    assert make_stress_cases(["test days"], cools=True).keys() == {"test days"}
    assert "Miami FL" in make_stress_cases(cools=True) and "colder -20 K" in make_stress_cases(cools=True)
    with pytest.raises(ConfigError, match=r"stress case\(s\) 'heat wave \+5 K' need a unit that cools"):
        make_stress_cases(["heat wave +5 K"])


def test_run_stress_counts_out_of_range_steps_per_case(paper_policy):
    cases = {k: v[:3] for k, v in make_stress_cases(["test days", "colder -20 K"]).items()}
    result = run_stress(paper_policy, PAPER, cases, controllers=("imitation", "greedy"))
    assert result.ood_steps["test days"]["imitation learning"] < result.ood_steps["colder -20 K"]["imitation learning"]
    table = result.regret_table()
    assert list(table.columns) == ["test days", "colder -20 K"]
    assert list(table.index) == ["imitation learning", "greedy one-step"]
    two = run_stress({"a": paper_policy, "b": paper_policy}, PAPER, cases, controllers=("imitation", "greedy"))
    assert list(two.regret_table().index) == ["imitation learning [a]", "imitation learning [b]", "greedy one-step"]
    np.testing.assert_array_equal(two.regret_table().iloc[0], two.regret_table().iloc[1])


@pytest.mark.e2e
def test_stress_through_the_cli(tmp_path, paper_policy_file, capsys):
    out = tmp_path / "s"
    assert main(["stress", "--model", str(paper_policy_file), "--cases", "test days,negative prices",
                 "--controllers", "imitation,greedy", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "| controller | test days | negative prices |" in printed and "| greedy one-step | 3.5" in printed
    results = json.loads((out / "results.json").read_text())
    assert set(results["cases"]) == {"test days", "negative prices"}
    assert results["cases"]["negative prices"]["ood_steps"]["imitation learning"] > 0
    assert "| negative prices | three night hours" in (out / "tables.md").read_text()
    assert main(["stress", "--cases", "hotter", "--out", str(out)]) == 2
    assert "unknown case(s) 'hotter'" in capsys.readouterr().err


# --------------------------------------------------------------------------- augmented days, physics inputs

def test_augmented_days_are_the_days_plus_changed_copies(train_days):
    from hvacil.data.augment import augment_days

    days = train_days[:12]
    cold = augment_days(days, ["cold"])
    assert len(cold) == 24 and cold.dates[:12] == days.dates
    np.testing.assert_allclose(cold.outdoor_temp_c[12:18], days.outdoor_temp_c[::2] - 12.0)
    np.testing.assert_allclose(cold.outdoor_temp_c[18:], days.outdoor_temp_c[1::2] - 24.0)
    prices = augment_days(days, ["prices"], seed=3)
    assert len(prices) == 12 + 4 + 4
    spiked, negative = prices.price_cents_per_kwh[12:16], prices.price_cents_per_kwh[16:]
    assert ((spiked != days.price_cents_per_kwh[::3]).sum(axis=1) == 2).all()
    assert ((negative < 0).sum(axis=1) == 3).all()
    np.testing.assert_array_equal(prices.outdoor_temp_c[12:16], days.outdoor_temp_c[::3])
    np.testing.assert_array_equal(augment_days(days, ["prices"], seed=3).price_cents_per_kwh,
                                  prices.price_cents_per_kwh)
    with pytest.raises(ConfigError, match="unknown augmentation"):
        augment_days(days, ["hot"])


def test_noise_copies_are_real_time_like_prices_of_the_same_days(train_days):
    from hvacil.data.augment import NEGATIVE_PRICE_NOISE, augment_days

    days = train_days[:120]
    noisy = augment_days(days, ["noise"], seed=2)
    assert len(noisy) == 240 and noisy.dates[120:] == days.dates
    np.testing.assert_array_equal(noisy.outdoor_temp_c[120:], days.outdoor_temp_c)
    np.testing.assert_array_equal(noisy.price_cents_per_kwh[:120], days.price_cents_per_kwh)
    copy, base = noisy.price_cents_per_kwh[120:], days.price_cents_per_kwh
    assert (copy != base).all(axis=1).mean() > 0.9  # every hour moves, bar injected hours equal by chance
    negative = copy < 0
    assert 0.25 < negative.any(axis=1).mean() < 0.55 and (negative.sum(axis=1) <= 4).all()
    assert copy[negative].min() >= NEGATIVE_PRICE_NOISE[0] and copy[negative].max() <= NEGATIVE_PRICE_NOISE[1]
    assert negative[:, 12:].any()  # at any time of day, not only at night
    spiked = copy >= 3 * base.mean(axis=1, keepdims=True) - 1e-9
    assert 0.3 < spiked.any(axis=1).mean() < 0.8
    ratio = np.log(copy[~negative & ~spiked] / base[~negative & ~spiked])
    assert 0.1 < ratio.std() < 0.6  # the hourly noise: a spread of 0.1-0.6 in log
    np.testing.assert_array_equal(augment_days(days, ["noise"], seed=2).price_cents_per_kwh, noisy.price_cents_per_kwh)
    assert not np.array_equal(augment_days(days, ["noise"], seed=3).price_cents_per_kwh, noisy.price_cents_per_kwh)
    both = augment_days(days, ["prices", "noise"], seed=2)  # noise draws its own stream: prices' copies unchanged
    np.testing.assert_array_equal(both.price_cents_per_kwh[:200], augment_days(days, ["prices"], seed=2)
                                  .price_cents_per_kwh)
    np.testing.assert_array_equal(both.price_cents_per_kwh[200:], copy)


def test_physics_inputs_of_the_labelled_rows_follow_the_zone_model(train_days):
    from hvacil.learning.labelling import label_days
    from hvacil.optimize import DayOptimizer

    days = train_days[:2]
    data = label_days(days, PAPER, feature_set="physics")
    table = data.table
    schedule = DayOptimizer(PAPER).solve_day(days[1])
    rows = table[table["date"] == days[1].date]
    indoor, outdoor, price = schedule.indoor_temp_c[:-1], days[1].outdoor_temp_c, days[1].price_cents_per_kwh
    np.testing.assert_allclose(rows["indoor_temp_c"], indoor, atol=1e-9)
    need = (PAPER.comfort.lower_c - (0.7 * indoor + 0.3 * outdoor)) / (0.3 * 2.5 / 0.252)
    np.testing.assert_allclose(rows["need_power_kw"], need, atol=1e-9)
    later = price[np.minimum(np.arange(24)[:, None] + np.arange(1, 24)[None, :], 23)]
    np.testing.assert_allclose(rows["price_rise_next_3h_cents_per_kwh"], later[:, :3].max(axis=1) - price)
    np.testing.assert_allclose(rows["price_above_later_mean_cents_per_kwh"], price - later.mean(axis=1))
    np.testing.assert_allclose(rows["power_kw"], schedule.power_kw)
    more = label_days(days, PAPER, feature_set="physics+prices").table
    np.testing.assert_array_equal(more[list(table.columns[:-1])], table[table.columns[:-1]])
    rows = more[more["date"] == days[1].date]
    for j in range(1, 7):  # each of the next six hours' price against now; past 23:00 the day's last price
        np.testing.assert_allclose(rows[f"price_in_{j}h_minus_now_cents_per_kwh"], later[:, j - 1] - price)
    assert rows["price_in_6h_minus_now_cents_per_kwh"].iloc[-1] == 0.0


def test_a_physics_policy_needs_more_heat_when_colder(train_days):
    """Trained briefly on augmented days: over -45..10 °C at fixed indoor temperature and prices, the power
    the network asks for never falls as it gets colder (beyond 0.1 kW of noise)."""
    from hvacil.data.augment import augment_days
    from hvacil.experiments.reproduce import train_policy
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings

    days = augment_days(train_days[::6], ["cold"])
    policy = train_policy(label_days(days, PAPER, feature_set="physics"), TrainingSettings(max_epochs=60))
    controller = ImitationController(policy, fallback="none")
    context = DayContext(date=None, price_cents_per_kwh=np.full(24, 2.5), initial_indoor_temp_c=19.0)
    controller.reset(context)
    outdoor = np.linspace(10.0, -45.0, 56)
    power = np.array([_power(controller.decide(_observation(t, indoor=19.0))) for t in outdoor])
    assert (np.diff(power) > -0.1).all(), power
    need = greedy_power(PAPER, np.array([19.0]), -45.0)  # what keeps 19 °C for one more hour at -45 °C
    assert power[-1] > need - 0.5, (power[-1], need)


def _power(decision):
    return decision[0] if isinstance(decision, tuple) else decision


@pytest.mark.e2e
def test_a_negative_last_hour_in_the_paper_convention_is_warned_about(tmp_path, test_days, capsys):
    from hvacil.params import Horizon, to_toml

    days = [dataclasses.replace(d, price_cents_per_kwh=np.r_[d.price_cents_per_kwh[:-1], -4.0]) for d in test_days[:2]]
    temps, prices = _write_user_files(tmp_path, days)
    argv = ["evaluate", "--controllers", "greedy", "--temperature", str(temps), "--prices", str(prices), "--out",
            str(tmp_path / "e")]
    assert main(argv) == 0
    assert "2 day(s) end with a negative price" in capsys.readouterr().err
    continuous = tmp_path / "continuous.toml"
    continuous.write_text(to_toml(PAPER.replace(horizon=Horizon(mode="continuous"))))
    assert main([*argv, "--params", str(continuous)]) == 0
    assert "negative price" not in capsys.readouterr().err


@pytest.mark.e2e
def test_label_augments_and_trains_a_physics_policy_through_the_cli(tmp_path, capsys):
    data, model = tmp_path / "a.parquet", tmp_path / "a.npz"
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-07", "--features", "physics", "--augment",
                 "cold,prices", "--out", str(data), "--quiet"]) == 0
    assert "labelled 16 days (384 rows)" in capsys.readouterr().out  # 6 + 6 colder + 2 spiked + 2 negative
    assert main(["train", "--data", str(data), "--out", str(model), "--epochs", "2", "--quiet"]) == 0
    assert main(["evaluate", "--model", str(model), "--start", "2017-01-01", "--end", "2017-01-03",
                 "--controllers", "imitation,greedy", "--out", str(tmp_path / "e"), "--quiet"]) == 0
    results = json.loads((tmp_path / "e" / "results.json").read_text())
    report = results["out_of_range"]["imitation learning"]  # rebuilt for physics inputs from the trajectory
    assert report["steps"] == 72 and report["ood_steps"] == report["fallback_steps"]
    capsys.readouterr()
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-07", "--features", "physics+prices", "--augment",
                 "noise", "--out", str(data), "--quiet"]) == 0
    assert "labelled 12 days (288 rows)" in capsys.readouterr().out  # 6 + 6 with noisy prices
    assert main(["train", "--data", str(data), "--out", str(model), "--epochs", "2", "--quiet"]) == 0
    assert main(["evaluate", "--model", str(model), "--start", "2017-01-01", "--end", "2017-01-03",
                 "--controllers", "imitation", "--out", str(tmp_path / "e2"), "--quiet"]) == 0
    report = json.loads((tmp_path / "e2" / "results.json").read_text())["out_of_range"]["imitation learning"]
    assert report["steps"] == 72 and report["ood_steps"] == report["fallback_steps"]  # rebuilt for these inputs too
    assert report["full_power_steps"] == 0  # Tmin within reach of 15 kW on every step of these days
    capsys.readouterr()
    assert main(["label", "--augment", "cold,hot", "--out", str(data)]) == 2
    assert "unknown augmentation(s) 'hot'" in capsys.readouterr().err


@pytest.fixture(scope="module")
def physics_policy(train_days):
    from hvacil.experiments.reproduce import train_policy
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings

    return train_policy(label_days(train_days[::10], PAPER, feature_set="physics"), TrainingSettings(max_epochs=5))


def test_where_tmin_is_out_of_reach_a_guarded_physics_policy_runs_full_power(physics_policy, tmp_path):
    """A deeply cold zone (Tmin beyond reach at Pmax): the controller and the runtime run Pmax whatever the network
    says, and say so; a warmer zone the network decides again; unguarded, the network decides everywhere."""
    import copy

    from hvacil.policy.features import build_features
    from hvacil.comfort import need_power_and_max
    from hvacil.policy.file import read_policy_file

    wide = copy.copy(physics_policy)  # trained ranges wide open: the out-of-range guard stays out of this
    wide.input_min_, wide.input_max_ = np.full(8, -1e3), np.full(8, 1e3)
    path = wide.save(tmp_path / "physics.npz")
    prices = np.full(24, 2.5)
    # DESIGN: T+ = 0.7 T + 0.3 (T_out + eta p / A): from -28 °C at -30 °C outside, 15 kW gives 16.0 °C < 19 °C
    cold, warm = _observation(-30.0, indoor=-28.0), _observation(-30.0, indoor=-20.0)
    need, pmax = need_power_and_max(PAPER, cold.state, -30.0)
    assert need == pytest.approx((19.0 + 0.7 * 28.0 + 0.3 * 30.0) / (0.3 * 2.5 / 0.252)) and need > pmax == 15.0
    assert 0.0 < need_power_and_max(PAPER, warm.state, -30.0)[0] < 15.0
    network_says = {k: wide.decide(build_features(
        "physics", [o.step], [o.outdoor_temp_c], [o.indoor_temp_c], prices[None, :],
        need_power_kw=[need_power_and_max(PAPER, o.state, o.outdoor_temp_c)[0]])[0])
        for k, o in (("cold", cold), ("warm", warm))}
    assert abs(network_says["cold"] - 15.0) > 1e-3  # a briefly trained network: the rule has something to change
    for fallback in ("greedy", "none"):
        controller = ImitationController(wide, params=PAPER, fallback=fallback)
        controller.reset(DayContext(date=None, price_cents_per_kwh=prices, initial_indoor_temp_c=19.0))
        runtime = Runtime(read_policy_file(path), safety=False, fallback=fallback)
        for name, obs in (("cold", cold), ("warm", warm)):
            decision = controller.decide(obs)
            live = runtime.decide(step=obs.step, outdoor_temp_c=obs.outdoor_temp_c, indoor_temp_c=obs.indoor_temp_c,
                                  prices_cents_per_kwh=prices)
            ruled = fallback == "greedy" and name == "cold"
            if ruled:
                assert decision == (15.0, {"full_power_rule": 1.0})
                assert live.power_kw == 15.0 and live.full_power_rule and not live.ood_fallback
            else:
                assert _power(decision) == pytest.approx(network_says[name], abs=1e-9)
                assert not live.full_power_rule
                assert live.network_power_kw == pytest.approx(network_says[name], abs=1e-9)
        assert controller.full_power_steps == (1 if fallback == "greedy" else 0)
    # in closed loop: days that start 40 K colder begin with Tmin out of reach, and the report counts those steps
    from hvacil.data import load_default_test_days
    from hvacil.data.augment import shift_temperatures
    from hvacil.evaluation.metrics import out_of_range_reports
    from hvacil.experiments.reproduce import evaluate_controllers

    controllers = {"imitation": ImitationController(wide, params=PAPER)}
    results = evaluate_controllers(controllers, shift_temperatures(load_default_test_days()[:2], -40.0), PAPER).results
    report = out_of_range_reports(controllers, results, wide)["imitation"]
    assert report["full_power_steps"] == controllers["imitation"].full_power_steps >= 2


def test_the_closed_loop_fills_the_physics_prices_inputs_the_builder_builds(train_days, test_days):
    """The controller's per-day rows with the measurements filled in: the same inputs as build_features step by step,
    over a simulated day with noisy prices, so the same decisions."""
    from hvacil.data.augment import augment_days
    from hvacil.experiments.reproduce import train_policy
    from hvacil.policy.features import build_features
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.comfort import need_power_and_max

    policy = train_policy(label_days(train_days[:4], PAPER, feature_set="physics+prices"),
                          TrainingSettings(max_epochs=2))
    days = augment_days(test_days[:2], ["noise"], seed=4)[2:]  # the days again, with real-time-like prices
    seen = []

    class Spy(ImitationController):
        def reset(self, context):
            self.prices = context.price_cents_per_kwh.copy()
            super().reset(context)

        def decide(self, observation):
            decision = super().decide(observation)
            seen.append((observation, self.prices, decision))
            return decision

    simulate_controller(Spy(policy, params=PAPER, fallback="none"), days, PAPER)
    assert len(seen) == 48
    for obs, prices, decision in seen:
        need = need_power_and_max(PAPER, obs.state, obs.outdoor_temp_c)[0]
        x = build_features("physics+prices", [obs.step], [obs.outdoor_temp_c], [obs.indoor_temp_c], prices[None, :],
                           need_power_kw=[need])
        assert _power(decision) == pytest.approx(float(policy.predict(x)[0]), abs=1e-9)


@pytest.mark.parametrize("which", ["paper", "physics"])
def test_the_out_of_range_report_counts_what_the_guard_counted(which, paper_policy, physics_policy):
    """Rebuilt from the trajectory, the report finds exactly the steps the live guard handed to the greedy rule,
    names each input's values seen and trained range, and follows its margin."""
    from hvacil.evaluation.metrics import out_of_range_report
    from hvacil.policy.features import feature_names
    from hvacil.policy.inference import OOD_MARGIN

    policy = paper_policy if which == "paper" else physics_policy
    days = make_stress_cases(["colder -20 K"])["colder -20 K"][:4]
    controller = ImitationController(policy, params=PAPER)
    result = simulate_controller(controller, days, PAPER)
    report = out_of_range_report(policy, result)
    assert report["ood_steps"] == controller.ood_steps == int(np.nansum(result.info["ood_steps"])) > 0
    assert report["steps"] == 96 and report["margin"] == OOD_MARGIN
    names = feature_names(which)
    outdoor = report["inputs"]["outdoor_temp_c"]
    i = names.index("outdoor_temp_c")
    assert outdoor["trained_min"] == policy.input_min_[i] and outdoor["trained_max"] == policy.input_max_[i]
    low = policy.input_min_[i] - OOD_MARGIN * (policy.input_max_[i] - policy.input_min_[i])
    below = result.outdoor_temp_c.ravel()[result.outdoor_temp_c.ravel() < low]
    assert outdoor["steps"] == below.size and outdoor["min"] == below.min() and outdoor["max"] == below.max()
    assert set(report["inputs"]) <= set(names)
    wide = out_of_range_report(policy, result, margin=10.0)
    assert wide["ood_steps"] == 0 and wide["inputs"] == {} and wide["margin"] == 10.0
    unpadded = out_of_range_report(policy, result, margin=0.0)
    assert unpadded["ood_steps"] >= report["ood_steps"]
    assert out_of_range_report(dataclasses.replace(policy, input_min_=None), result) is None


def test_the_out_of_range_report_by_hand_for_every_input(physics_policy, train_days):
    """Each input's count against its widened range, every input rebuilt by hand from the trajectory (DESIGN's
    single zone), so that an input the report leaves out or rebuilds wrongly shows."""
    from hvacil.evaluation.metrics import out_of_range_report
    from hvacil.experiments.reproduce import train_policy
    from hvacil.policy.features import feature_names
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.policy.inference import OOD_MARGIN

    days = make_stress_cases(["colder -20 K"])["colder -20 K"][:3]
    result = simulate_controller(ImitationController(physics_policy, params=PAPER, fallback="none"), days, PAPER)
    outdoor, indoor, price = result.outdoor_temp_c, result.indoor_temp_c[:, :-1], result.price_cents_per_kwh
    hour = np.tile(np.arange(24.0), (3, 1))
    need = (19.0 - 0.7 * indoor - 0.3 * outdoor) * 0.252 / (0.3 * 2.5)
    later = price[:, np.minimum(np.arange(24)[:, None] + np.arange(1, 24)[None, :], 23)]  # (days, 24, 23)
    rise, above_min, above_mean = (later[..., :3].max(-1) - price, price - later.min(-1), price - later.mean(-1))
    by_hand = [outdoor, indoor, price, hour, need, rise, above_min, above_mean]
    report = out_of_range_report(physics_policy, result)
    low, high = physics_policy.input_min_, physics_policy.input_max_
    pad = OOD_MARGIN * (high - low)
    outside_any = np.zeros(outdoor.shape, dtype=bool)
    for i, (name, values) in enumerate(zip(feature_names("physics"), by_hand)):
        outside = (values < low[i] - pad[i]) | (values > high[i] + pad[i])
        outside_any |= outside
        if outside.any():
            entry = report["inputs"][name]
            assert entry["steps"] == outside.sum() and entry["min"] == pytest.approx(values[outside].min())
            assert entry["max"] == pytest.approx(values[outside].max())
        else:
            assert name not in report["inputs"]
    assert "need_power_kw" in report["inputs"]
    assert report["ood_steps"] == outside_any.sum()
    assert out_of_range_report(physics_policy, dataclasses.replace(result, state=None)) is None
    prices_policy = train_policy(label_days(train_days[:3], PAPER, feature_set="prices", progress=False),
                                 TrainingSettings(max_epochs=1))
    prices_report = out_of_range_report(prices_policy, result)
    assert prices_report["steps"] == 72 and "outdoor_temp_c" in prices_report["inputs"]


def test_the_out_of_range_report_reads_the_hour_at_quarter_hour_steps(paper_policy, test_days):
    from hvacil.control.rules import GreedyController
    from hvacil.evaluation.metrics import out_of_range_report
    from hvacil.params import Horizon

    quarter = PAPER.replace(horizon=Horizon(step_h=0.25))
    result = simulate_controller(GreedyController(quarter), test_days[:2], quarter)
    report = out_of_range_report(paper_policy, result)
    assert report["steps"] == 2 * 96 and "hour" not in report["inputs"]  # 0..23.75 h, inside the trained 0..23


def test_an_input_at_the_end_of_its_range_is_inside_it(paper_policy, test_days):
    """With no margin, a value equal to the trained minimum or maximum is in range; beyond it is not."""
    from hvacil.control.rules import GreedyController
    from hvacil.evaluation.metrics import out_of_range_report

    result = simulate_controller(GreedyController(PAPER), test_days[:1], PAPER)
    low, high = paper_policy.input_min_[0], paper_policy.input_max_[0]
    at_ends = dataclasses.replace(result, outdoor_temp_c=np.where(np.arange(24) % 2 == 0, low, high)[None, :])
    assert "outdoor_temp_c" not in out_of_range_report(paper_policy, at_ends, margin=0.0)["inputs"]
    beyond = dataclasses.replace(at_ends, outdoor_temp_c=at_ends.outdoor_temp_c + np.where(
        np.arange(24) % 2 == 0, -1e-9, 1e-9)[None, :])
    assert out_of_range_report(paper_policy, beyond, margin=0.0)["inputs"]["outdoor_temp_c"]["steps"] == 24


def test_imitation_with_safety_on_an_on_off_unit_is_the_comfort_guard(paper_policy):
    from hvacil.control.safety import SafetyLayer
    from hvacil.equipment import HeatPump, OnOffHeatPump

    on_off = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0))
    from hvacil.comfort import ComfortProjection, OnOffComfortGuard
    built = build_controllers(("imitation+safety",), on_off, paper_policy)["imitation learning + safety"]
    assert isinstance(built.runtime.rule, OnOffComfortGuard)
    projected = build_controllers(("imitation+safety",), PAPER, paper_policy)["imitation learning + safety"]
    assert isinstance(projected.runtime.rule, ComfortProjection)
    modulating = build_controllers(("imitation+safety",), PAPER.replace(equipment=HeatPump()), paper_policy)
    assert isinstance(modulating["imitation learning + safety"].runtime.rule, ComfortProjection)  # at its COP
    rules = build_controllers(("greedy+safety", "thermostat+safety", "greedy"), on_off)
    assert list(rules) == ["greedy one-step + safety", "thermostat (hysteresis) + safety", "greedy one-step"]
    assert all(isinstance(rules[n], SafetyLayer) and isinstance(rules[n].rule, OnOffComfortGuard)
               for n in list(rules)[:2])
    assert isinstance(build_controllers(("thermostat+safety",), PAPER)["thermostat (hysteresis) + safety"],
                      SafetyLayer)
    assert parse_controller_list("greedy+safety,thermostat+safety") == ("greedy+safety", "thermostat+safety")
