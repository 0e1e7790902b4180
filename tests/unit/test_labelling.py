import dataclasses

import numpy as np
import pandas as pd
import pytest

from hvacil.learning.labelling import label_days, read_labelled_dataset
from hvacil.policy.features import PAPER_FEATURES
from hvacil.errors import ConfigError, DataError
from hvacil.optimize import solve_day
from hvacil.params import PAPER


def test_labels_are_the_optimal_schedules(train_days):
    days = train_days[:5]
    dataset = label_days(days, PAPER, progress=False)
    assert len(dataset.table) == 5 * 24 and dataset.n_days == 5
    for i, day in enumerate(days):
        schedule = solve_day(day, PAPER)
        rows = dataset.table.iloc[24 * i: 24 * (i + 1)]
        np.testing.assert_allclose(rows.power_kw, schedule.power_kw)
        np.testing.assert_allclose(rows.indoor_temp_c, schedule.indoor_temp_c[:-1])
        np.testing.assert_allclose(rows.outdoor_temp_c, day.outdoor_temp_c)
        np.testing.assert_allclose(rows.hour, np.arange(24))
    assert dataset.features().shape == (120, len(PAPER_FEATURES))


@pytest.mark.parametrize("engine", ["dask", "processes"])
def test_labelling_is_identical_whatever_the_number_of_workers(train_days, engine):
    one = label_days(train_days[:100], PAPER, progress=False, workers=1)
    two = label_days(train_days[:100], PAPER, progress=False, workers=2, engine=engine)  # dask: a real LocalCluster
    assert one.table.equals(two.table)


def test_on_off_milp_labels_are_identical_on_a_dask_cluster(train_days):
    from hvacil.equipment import OnOffHeatPump

    params = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0))
    days = train_days[::60][:4]  # one MILP day per task
    one = label_days(days, params, progress=False, feature_set="on-off")
    two = label_days(days, params, progress=False, feature_set="on-off", workers=2)
    assert one.table.equals(two.table) and set(one.table["on"]) <= {0.0, 1.0}
    pool = label_days(days, params, progress=False, feature_set="on-off", workers=2, engine="processes")
    assert one.table.equals(pool.table)  # taken in the likely-longest-first order, returned in day order


def test_the_likely_long_milp_days_go_first(train_days, monkeypatch):
    """The relaxation's fractional on/off count: zero on a day the unit never needs, more on days that cycle;
    the workers take the days in decreasing count, ties in day order."""
    from hvacil.equipment import OnOffHeatPump
    from hvacil.learning import labelling
    from hvacil.learning.labelling import relaxation_work

    params = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0))
    days = list(train_days[::60][:4])
    items = labelling.day_items(days, [30.0] + [float(d.outdoor_temp_c[0]) for d in days[1:]], params)
    work = relaxation_work(params, items)
    warm = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0),
                         comfort=dataclasses.replace(PAPER.comfort, lower_c=-80.0))
    assert relaxation_work(warm, items[:1]) == [0]  # no heat is ever needed: nothing to branch on
    assert all(isinstance(w, int) and w >= 0 for w in work) and max(work) > 0
    seen = {}

    def spy(chunks, workers, engine, scheduler, bar, order=None, dashboard=None):
        seen["order"] = order
        return [labelling._label_chunk(c) for c in chunks]
    monkeypatch.setattr(labelling, "_run_chunks", spy)
    label_days(days, params, progress=False, workers=2, feature_set="on-off")
    expected_work = relaxation_work(params, labelling.day_items(days, [float(d.outdoor_temp_c[0]) for d in days],
                                                                params))
    assert seen["order"] == sorted(range(4), key=lambda i: (-expected_work[i], i))
    label_days(days, params, progress=False, workers=1, feature_set="on-off")
    assert seen["order"] is None  # one worker: no point in probing


def test_parquet_round_trip_keeps_parameters(tmp_path, train_days):
    dataset = label_days(train_days[:3], PAPER, progress=False)
    path = dataset.save(tmp_path / "sub" / "data.parquet")
    back = read_labelled_dataset(path)
    assert back.params == PAPER
    assert back.table.equals(dataset.table)
    assert not list((tmp_path / "sub").glob(".*tmp"))


def test_reading_bad_data_sets(tmp_path):
    with pytest.raises(DataError, match=r"missing.parquet: file not found"):
        read_labelled_dataset(tmp_path / "missing.parquet")
    (tmp_path / "junk.parquet").write_text("not parquet")
    with pytest.raises(DataError, match=r"junk.parquet: not a Parquet file"):
        read_labelled_dataset(tmp_path / "junk.parquet")
    import pandas as pd

    pd.DataFrame({"a": [1]}).to_parquet(tmp_path / "plain.parquet")
    with pytest.raises(DataError, match=r"plain.parquet: Parquet file without hvacil metadata"):
        read_labelled_dataset(tmp_path / "plain.parquet")


def test_unknown_feature_is_named(train_days):
    dataset = label_days(train_days[:1], PAPER, progress=False)
    with pytest.raises(DataError, match=r"data set has no column\(s\) humidity"):
        dataset.features(["humidity"])


def test_labelled_data_sets_are_cached_by_content(tmp_path, train_days):
    from hvacil.learning.labelling import dataset_key

    days = train_days[:6]
    first = label_days(days, PAPER, progress=False, cache_dir=tmp_path)
    files = list(tmp_path.glob("labels-*.parquet"))
    assert len(files) == 1
    again = label_days(days, PAPER, progress=False, cache_dir=tmp_path)
    pd.testing.assert_frame_equal(again.table, first.table)
    # Anything the labels depend on changes the key: parameters, days, feature set.
    keys = {dataset_key(list(days), PAPER, "lp", "paper", None, 0, None),
            dataset_key(list(days), PAPER.replace(alpha_cents_per_kh=3.6), "lp", "paper", None, 0, None),
            dataset_key(list(days)[:5], PAPER, "lp", "paper", None, 0, None),
            dataset_key(list(days), PAPER, "lp", "prices", None, 0, None)}
    assert len(keys) == 4
    label_days(days, PAPER.replace(alpha_cents_per_kh=3.6), progress=False, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("labels-*.parquet"))) == 2


def test_dask_workers_leave_ctrl_c_to_the_hvacil_process():
    """The workers' preload ignores SIGINT (a terminal's Ctrl-C reaches the whole process group; hvacil itself
    handles it and closes the cluster)."""
    import signal

    from hvacil import _dask_worker

    before = signal.getsignal(signal.SIGINT)
    try:
        _dask_worker.dask_setup(object())
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def test_the_dask_cluster_listens_on_loopback_with_no_dashboard_unless_asked(train_days, monkeypatch):
    """Every listener hvacil starts binds to loopback; the unauthenticated dashboard is off by default."""
    import dask.distributed

    seen = []

    class Refused(Exception):
        pass

    def fake_cluster(**kwargs):
        seen.append(kwargs)
        raise Refused  # nothing is started: only the arguments are checked

    monkeypatch.setattr(dask.distributed, "LocalCluster", fake_cluster)
    for dashboard in (None, "127.0.0.1:8787"):
        with pytest.raises(Refused):
            label_days(list(train_days)[:60], PAPER, workers=2, progress=False, dashboard=dashboard)
    assert [(k["host"], k["dashboard_address"]) for k in seen] == [("127.0.0.1", None), ("127.0.0.1", "127.0.0.1:8787")]


def test_a_data_set_naming_an_unknown_feature_set_names_the_file(train_days, tmp_path):
    import json

    import pyarrow.parquet as pq

    path = label_days(list(train_days)[:2], PAPER, progress=False).save(tmp_path / "d.parquet")
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    key = next(k for k in meta if b"hvacil" in k)
    doc = json.loads(meta[key])
    doc["feature_set"] = "nope"
    meta[key] = json.dumps(doc).encode()
    pq.write_table(table.replace_schema_metadata(meta), path)
    with pytest.raises(DataError, match=r"d\.parquet: the data set's metadata names the feature set 'nope'; allowed: "
                                        r"paper, prices"):
        read_labelled_dataset(path)


def test_labels_past_midnight_are_the_first_day_of_a_two_day_optimum(train_days):
    from hvacil.data import episode_inputs
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.objective import compute_objective
    from hvacil.optimize import DayOptimizer

    base = packaged_scenarios()["two-node"].params
    params = base.replace(horizon=dataclasses.replace(base.horizon, lookahead="next-day"))
    days = list(train_days[:4])  # four consecutive days: three labelled with the next one, the last with itself
    ahead = label_days(days, params, progress=False, feature_set="physics")
    inputs = [episode_inputs(d, 24, 1.0) for d in days]
    two_days = DayOptimizer(params, steps=48)
    state = params.model.uniform_state(days[0].outdoor_temp_c[0])
    for i in range(3):
        plan = two_days.solve(np.concatenate([inputs[i][0], inputs[i + 1][0]]),
                              np.concatenate([inputs[i][1], inputs[i + 1][1]]), state)
        np.testing.assert_allclose(ahead.labels[24 * i:24 * (i + 1)], plan.power_kw[:24], atol=1e-9)
        state = plan.state[24]
    last = two_days.solve(np.tile(inputs[3][0], 2), np.tile(inputs[3][1], 2), state)
    np.testing.assert_allclose(ahead.labels[72:], last.power_kw[:24], atol=1e-9)
    # An augmented copy (its next calendar day is not in the set) is labelled with itself as its next day too.
    copy = label_days([days[0], days[2]], params, progress=False)
    first = two_days.solve(np.tile(inputs[0][0], 2), np.tile(inputs[0][1], 2),
                           params.model.uniform_state(days[0].outdoor_temp_c[0]))
    np.testing.assert_allclose(copy.labels[:24], first.power_kw[:24], atol=1e-9)
    # The day-by-day chain runs the stored heat down at each midnight; the two-day labels do not, and their
    # schedule over the first four of five days comes closer to the optimum of the whole chain at household prices
    # (compared over those four days: the chain's plan there does not end the period).
    five = list(train_days[:5])
    household = [dataclasses.replace(d, price_cents_per_kwh=d.price_cents_per_kwh * 8 + 15) for d in five]
    chain = DayOptimizer(params.replace(horizon=dataclasses.replace(params.horizon, lookahead="day", hours=120)))
    outdoor = np.concatenate([d.outdoor_temp_c for d in household])
    price = np.concatenate([d.price_cents_per_kwh for d in household])
    start = params.model.uniform_state(five[0].outdoor_temp_c[0])
    four = params.replace(horizon=dataclasses.replace(params.horizon, lookahead="day", hours=96))

    def objective(power):
        temps = params.model.simulate(start, outdoor[:96], power[:96]) @ params.model.c
        return float(compute_objective(power[:96], price[:96], temps, four).objective_cents)

    best = objective(chain.solve(outdoor, price, start).power_kw)
    regrets = {}
    for lookahead in ("day", "next-day"):
        labelled = label_days(household, params.replace(horizon=dataclasses.replace(params.horizon,
                                                                                    lookahead=lookahead)),
                              progress=False)
        regrets[lookahead] = objective(labelled.labels) / best - 1.0
    assert regrets["next-day"] < 0.5 * regrets["day"] and regrets["next-day"] < 0.01, regrets


def test_planning_past_midnight_is_for_chained_days():
    from hvacil.errors import ConfigError
    from hvacil.params import Horizon

    with pytest.raises(ConfigError, match=r'horizon.lookahead = "next-day" needs mode = "continuous" and hours = 24'):
        Horizon(lookahead="next-day")
    with pytest.raises(ConfigError, match=r"horizon.lookahead='week' is not allowed; allowed: day, next-day"):
        Horizon(mode="continuous", lookahead="week")
    assert "lookahead" not in Horizon().to_dict()
    assert Horizon(mode="continuous", lookahead="next-day").to_dict()["lookahead"] == "next-day"


def test_weekly_pieces_label_like_the_whole_chain_away_from_the_cuts_whatever_the_workers():
    """chain="weekly" on the heavy house with its evening peak: the same data set on 1 and 2 worker processes,
    and the labels of the whole chain except on the first day of a piece (where the piece starts from the optimum
    of its warm-up day, not of the chain)."""
    from hvacil.experiments.scenario import packaged_scenarios

    scenario = packaged_scenarios()["heavy-0.95 + time-of-use"]
    days = scenario.select_training(scenario.packaged_days("train"))[:30]
    params = scenario.params
    whole = label_days(days, params, progress=False)
    weekly = label_days(days, params, progress=False, chain="weekly")
    shared = label_days(days, params, progress=False, chain="weekly", workers=2, engine="processes")
    assert weekly.table.equals(shared.table)
    diff = np.abs(whole.labels - weekly.labels).reshape(len(days), -1).max(axis=1)
    assert diff[:7].max() < 1e-9  # the first piece is the chain's own start
    assert set(np.flatnonzero(diff > 1e-6)) <= {7, 14, 21, 28}  # only where a piece starts
    assert weekly.table["date"].equals(whole.table["date"])  # the warm-up days are dropped
    with pytest.raises(DataError, match=r"chain='monthly' is not allowed; allowed: whole, weekly"):
        label_days(days, params, progress=False, chain="monthly")


def test_node_limited_labels_are_recorded_cached_apart_and_the_same_on_any_worker_count(train_days, test_days,
                                                                                       tmp_path):
    from hvacil.equipment import OnOffHeatPump
    from hvacil.params import Horizon

    params = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0, min_off_h=2.0),
                           horizon=Horizon(mode="continuous", hours=24))
    days = test_days[:4]  # one chain: the later days start inside the band, where the MILP is hard
    limited = label_days(days, params, progress=False, feature_set="on-off", node_limit=1, cache_dir=tmp_path)
    proven = label_days(days, params, progress=False, feature_set="on-off", cache_dir=tmp_path)
    assert limited.node_limit == 1 and limited.max_mip_gap > 0
    assert proven.node_limit is None and proven.max_mip_gap == 0.0
    assert not limited.table.equals(proven.table)  # the limit changed some label
    names = sorted(p.name for p in tmp_path.glob("labels-*.parquet"))
    assert len(names) == 2 and sum(name.endswith("-nodes1.parquet") for name in names) == 1
    again = read_labelled_dataset(next(tmp_path.glob("labels-*-nodes1.parquet")))
    assert (again.node_limit, again.max_mip_gap) == (1, limited.max_mip_gap)
    joined = proven.concat(dataclasses.replace(limited, node_limit=5)).concat(limited)
    assert (joined.node_limit, joined.max_mip_gap) == (1, limited.max_mip_gap)  # the weakest labels' limit
    assert proven.concat(proven).node_limit is None
    paper_days = train_days[::60][:4]  # independent days, one MILP per task
    one = label_days(paper_days, params.replace(horizon=Horizon()), progress=False, feature_set="on-off",
                     node_limit=1)
    two = label_days(paper_days, params.replace(horizon=Horizon()), progress=False, feature_set="on-off",
                     node_limit=1, workers=2, engine="processes")
    assert one.table.equals(two.table)
    assert label_days(train_days[:2], PAPER, progress=False, node_limit=1).node_limit is None  # an LP: no nodes


def test_a_bad_node_limit_is_refused_before_any_work(train_days):
    from hvacil.equipment import OnOffHeatPump

    params = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0))
    with pytest.raises(ConfigError, match=r"node_limit=0 is out of range; allowed: an integer >= 1"):
        label_days(train_days[:2], params, progress=False, node_limit=0)
