"""Options for a user's controller, the deep-RL algorithm list and the learning curve's draws of training weeks."""

import datetime as dt

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hvacil.control.plugins import make_controller, parse_option
from hvacil.errors import ConfigError, DataError
from hvacil.experiments.controllers import build_controller, user_specs
from hvacil.experiments.learning_curve import draw_weeks, parse_day_counts
from hvacil.params import PAPER
from hvacil.rl import parse_algorithms, row_name


@pytest.mark.parametrize("text, expected", [
    ("model=agent.zip", ("model", "agent.zip")), ("setpoint_c=20.5", ("setpoint_c", 20.5)), ("n=3", ("n", 3)),
    ("on=true", ("on", True)), ('name="my agent"', ("name", "my agent")), ("name=my agent", ("name", "my agent")),
    ("sizes=[1, 2]", ("sizes", [1, 2])), ("path=C:/a=b", ("path", "C:/a=b")), (" k = 1 ", ("k", 1)),
])
def test_an_option_value_is_toml_where_it_is_toml_and_text_otherwise(text, expected):
    assert parse_option(text) == expected


@pytest.mark.parametrize("text", ["novalue", "=3", "two words=1", "1x=2"])
def test_an_option_without_an_identifier_key_is_refused(text):
    with pytest.raises(ConfigError, match="allowed: KEY=VALUE with KEY a Python identifier"):
        parse_option(text)


class Mine:
    forecast = None

    def __init__(self, params, level: float = 1.0, *, name: str = "mine"):
        self.level, self.name = level, name

    def reset(self, context):
        pass

    def decide(self, observation):
        return self.level


def test_options_reach_the_factory_and_unknown_ones_are_refused_before_it_runs():
    made = make_controller(Mine, PAPER, "x.py:Mine", options={"level": 2.5, "name": "two"})
    assert (made.inner.level, made.name) == (2.5, "two")
    with pytest.raises(ConfigError, match=r"--controller-option levle: 'levle' not among its options; it takes: "
                                          r"level, name"):
        make_controller(Mine, PAPER, "x.py:Mine", options={"levle": 2.5})

    def anything(params, **options):
        assert options == {"a": 1}
        return Mine(params)

    make_controller(anything, PAPER, "x.py:anything", options={"a": 1})  # **kwargs takes any option


def test_hvacils_own_controllers_take_no_options():
    with pytest.raises(ConfigError, match=r"'greedy' is hvacil's own controller, which takes no options"):
        build_controller("greedy", PAPER, options={"level": 1})
    with pytest.raises(ConfigError, match=r"'mpc:gaussian' is hvacil's own controller"):
        build_controller("mpc:gaussian", PAPER, options={"level": 1})
    assert user_specs(["greedy", "mpc:perfect", "imitation+safety", "a.py:X", "sb3"]) == ["a.py:X", "sb3"]


def test_the_algorithm_list():
    assert parse_algorithms("SAC, ppo") == ("sac", "ppo")
    for text, message in (("", r"unknown algorithm \(none\)"), ("sac,dqn", "unknown algorithm 'dqn'"),
                          ("ppo,ppo", "an algorithm named twice")):
        with pytest.raises(ConfigError, match=message):
            parse_algorithms(text)
    assert row_name("sac", 40_000) == "SAC (40k steps)" and row_name("ppo", 2048) == "PPO (2,048 steps)"


def test_day_counts():
    assert parse_day_counts("14,28,all") == ("14", "28", "all")
    for text in ("28,14", "all,14", "0", "14,14", "x", "all,all", ""):
        with pytest.raises(ConfigError, match="allowed: increasing positive day counts"):
            parse_day_counts(text)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 60), seed=st.integers(0, 2 ** 32 - 1))
def test_drawn_weeks_are_n_days_in_whole_weeks_in_date_order(train_days, n, seed):
    days = train_days[:45]  # 6 whole weeks and a short one of 3 days
    drawn = draw_weeks(days, n, seed)
    assert len(drawn) == min(n, len(days))
    assert drawn.dates == sorted(drawn.dates) and len(set(drawn.dates)) == len(drawn)
    index = {d: i for i, d in enumerate(days.dates)}
    weeks = {}
    for d in drawn.dates:
        weeks.setdefault(index[d] // 7, []).append(index[d])
    partial = [w for w, members in weeks.items() if len(members) != min(7, len(days) - 7 * w)]
    assert len(partial) <= 1  # every drawn week whole but the last one taken
    for members in weeks.values():
        assert members == list(range(members[0], members[0] + len(members)))
    assert draw_weeks(days, n, seed).dates == drawn.dates  # the seed decides
    assert isinstance(drawn.dates[0], dt.date)


def test_an_on_off_learning_curve_takes_its_points_from_one_labelled_chain(train_days, test_days, tmp_path):
    """An on/off unit's curve labels every training day once (one chain, cached) and each point trains the
    shipped variant (five networks behind the comfort guard) on the drawn days' rows of that chain."""
    from hvacil.equipment import OnOffHeatPump
    from hvacil.experiments.learning_curve import imitation_curve
    from hvacil.experiments.scenario import Scenario
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.params import PAPER, Horizon

    params = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0), horizon=Horizon(mode="continuous"))
    scenario = Scenario("on/off, hourly", "a small on/off case", params)
    train, test = train_days[:14], test_days[:2]
    rows = imitation_curve(scenario, train, test, day_counts=("7", "all"), seeds=(0,),
                           settings=TrainingSettings(max_epochs=3), cache_dir=tmp_path)
    assert [r["days"] for r in rows] == [7, 14] and rows[0]["features"] == "on-off"
    assert rows[0]["rows"] == 7 * 24 and "5 networks + comfort guard" in rows[0]["variant"]
    year = label_days(train, params, feature_set="on-off", progress=False, cache_dir=tmp_path)
    week = draw_weeks(train, 7, 0)
    np.testing.assert_array_equal(year.of_dates(week.dates).labels,
                                  year.table[year.table["date"].isin(week.dates)]["power_kw"])
    with pytest.raises(DataError, match=r"the data set holds no rows of 2017-01-01"):
        year.of_dates([test_days[0].date])
