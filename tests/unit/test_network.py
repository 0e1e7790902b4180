import json

import numpy as np
import pytest

from hvacil.errors import DataError, ModelMismatchError
from hvacil.params import PAPER, Zone
from hvacil.learning.network import MLPPolicy, TrainingSettings, load_policy


@pytest.fixture(scope="module")
def small_policy():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(600, 4)) * [5, 2, 1, 7] + [0, 19, 2.5, 11.5]
    y = 0.1 * (19 - x[:, 1]) * 3 - 0.1 * x[:, 0] + 1.0
    groups = np.repeat(np.arange(25), 24)
    settings = TrainingSettings(max_epochs=60, patience=20, seed=3)
    return MLPPolicy(settings=settings).fit(x, y, groups=groups, params=PAPER), x, y


def test_policy_learns_a_smooth_function(small_policy):
    policy, x, y = small_policy
    assert np.abs(policy.predict(x) - y).mean() < 0.1 * np.abs(y - y.mean()).mean()
    assert policy.history_["val_days"] == 4  # 15 % of 25 days, rounded
    assert len(policy.weights_) == 3 and policy.weights_[0].shape == (4, 100) and policy.weights_[1].shape == (100, 100)


def test_numpy_and_torch_predictions_agree(small_policy):
    policy, x, _ = small_policy
    np.testing.assert_allclose(policy.predict(x), policy.predict_torch(x), atol=1e-6)
    assert policy.decide(x[7].copy()) == pytest.approx(policy.predict(x[7:8])[0], abs=1e-9)


def test_training_is_seeded(small_policy):
    policy, x, y = small_policy
    again = MLPPolicy(settings=policy.settings).fit(x, y, groups=np.repeat(np.arange(25), 24), params=PAPER)
    np.testing.assert_array_equal(again.predict(x), policy.predict(x))


def test_save_load_round_trip(tmp_path, small_policy):
    policy, x, _ = small_policy
    path = policy.save(tmp_path / "model.npz")
    loaded = load_policy(path, PAPER)
    np.testing.assert_array_equal(loaded.predict(x), policy.predict(x))
    assert loaded.feature_names == policy.feature_names
    assert loaded.params == PAPER
    meta = loaded.metadata()
    assert meta["feature_units"]["indoor_temp_c"] == "°C" and meta["hvacil_version"]


def test_mismatched_parameters_are_refused_unless_overridden(tmp_path, small_policy):
    policy, x, _ = small_policy
    path = policy.save(tmp_path / "model.npz")
    heavy = PAPER.replace(zone=Zone(inertia=0.9, efficiency=2.5, conductance_kw_per_k=0.252, max_power_kw=15.0))
    with pytest.raises(ModelMismatchError, match=r"model.npz: the policy imitates other parameters "
                                                 r"\(zone.inertia: model 0.7, given 0.9\)"):
        load_policy(path, heavy)
    assert load_policy(path, heavy, allow_mismatch=True).params == heavy


def test_interrupted_save_keeps_the_old_model(tmp_path, small_policy, monkeypatch):
    policy, x, _ = small_policy
    path = policy.save(tmp_path / "model.npz")
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", broken)
    with pytest.raises(KeyboardInterrupt):
        policy.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]


def test_bad_files_and_inputs(tmp_path):
    with pytest.raises(DataError, match=r"none.npz: file not found"):
        load_policy(tmp_path / "none.npz")
    (tmp_path / "junk.npz").write_text("junk")
    with pytest.raises(DataError, match=r"junk.npz: not an hvacil policy file"):
        load_policy(tmp_path / "junk.npz")
    with pytest.raises(DataError, match=r"policy is not trained"):
        MLPPolicy().predict(np.zeros((1, 4)))
    with pytest.raises(DataError, match=r"inputs must have shape \(rows, 4\)"):
        MLPPolicy().fit(np.zeros((5, 3)), np.zeros(5))
    with pytest.raises(DataError, match=r"loss='hinge' is not allowed; allowed: mse, l1, huber"):
        TrainingSettings(loss="hinge")


@pytest.mark.e2e
def test_a_saved_policy_runs_without_torch(tmp_path, small_policy):
    import subprocess
    import sys

    policy, x, _ = small_policy
    path = policy.save(tmp_path / "model.npz")
    np.save(tmp_path / "x.npy", x[:5])
    script = (
        "import sys; sys.modules['torch'] = None\n"  # any 'import torch' now fails
        "import numpy as np\n"
        "from hvacil.learning.network import load_policy\n"
        f"p = load_policy({str(path)!r})\n"
        f"print(repr(p.predict(np.load({str(tmp_path / 'x.npy')!r})).tolist()))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    np.testing.assert_allclose(eval(out), policy.predict(x[:5]), rtol=1e-12)


@pytest.fixture(scope="module")
def members_data():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(480, 4)) * [5, 2, 1, 7] + [0, 19, 2.5, 11.5]
    y = np.maximum(0.0, 0.3 * (19 - x[:, 1]) - 0.1 * x[:, 0] + 1.0) + 0.2 * np.sin(x[:, 3])
    return x, y, np.repeat(np.arange(20), 24)


@pytest.mark.parametrize("hidden", [(16,), (12, 10, 8)])
def test_an_ensemble_is_one_network_with_its_members_mean(members_data, hidden, tmp_path):
    from hvacil.learning.network import combine_members
    from hvacil.policy.file import read_policy_file
    from hvacil.runtime import Runtime

    x, y, groups = members_data
    settings = TrainingSettings(max_epochs=15, seed=7, hidden_sizes=hidden)
    alone = [MLPPolicy(settings=TrainingSettings(max_epochs=15, seed=s, hidden_sizes=hidden)).fit(
        x, y, groups=groups, params=PAPER) for s in (7, 8, 9)]
    mean = np.mean([m.predict(x) for m in alone], axis=0)
    assert np.ptp([m.predict(x) for m in alone], axis=0).max() > 1e-3  # the members do differ
    ensemble = MLPPolicy(settings=TrainingSettings(max_epochs=15, seed=7, hidden_sizes=hidden, members=3)).fit(
        x, y, groups=groups, params=PAPER)
    assert [w.shape[1] for w in ensemble.weights_] == [3 * h for h in hidden] + [1]
    np.testing.assert_allclose(ensemble.predict(x), mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose(combine_members(alone).predict(x), mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose([ensemble.decide(row.copy()) for row in x[:40]], mean[:40], rtol=0, atol=1e-12)
    assert ensemble.history_["members"] == 3 and ensemble.history_["member_seeds"] == [7, 8, 9]
    refit = MLPPolicy(settings=ensemble.settings).fit(x, y, groups=groups, params=PAPER)
    refit.decide(x[0].copy())
    refit.fit(x, 2.0 * y, groups=groups, params=PAPER)  # a decision after refitting uses the new weights
    np.testing.assert_allclose([refit.decide(row.copy()) for row in x[:10]], refit.predict(x[:10]), rtol=0,
                               atol=1e-12)
    assert settings.members == 1
    loaded = load_policy(ensemble.save(tmp_path / "ensemble.npz"), PAPER)
    assert loaded.settings.members == 3
    np.testing.assert_allclose([loaded.decide(row.copy()) for row in x[:40]], mean[:40], rtol=0, atol=1e-12)
    runtime = Runtime(read_policy_file(tmp_path / "ensemble.npz"))  # the torch-free runtime
    assert runtime.network.members == 3  # decided by its members' blocks, not the dense matrices
    np.testing.assert_allclose(runtime.predict(x), mean, rtol=0, atol=1e-12)
    rows = x[:24].copy()
    rows[:, 3] = np.arange(24)  # the paper's hour input is the step
    got = [runtime.decide(step=h, outdoor_temp_c=r[0], indoor_temp_c=r[1], prices_cents_per_kwh=[r[2]] * 24
                          ).network_power_kw for h, r in enumerate(rows)]
    np.testing.assert_allclose(got, ensemble.predict(rows), rtol=0, atol=1e-12)


def test_ensemble_errors(members_data, tmp_path, small_policy):
    from hvacil.learning.network import combine_members

    x, y, groups = members_data
    with pytest.raises(DataError, match=r"members=0; allowed: an integer >= 1"):
        TrainingSettings(members=0)
    with pytest.raises(DataError, match=r"warm_start needs a policy of one network; members=2"):
        MLPPolicy(settings=TrainingSettings(members=2, max_epochs=2)).fit(x, y, groups=groups,
                                                                           warm_start=small_policy[0])
    other = MLPPolicy(settings=TrainingSettings(max_epochs=2, hidden_sizes=(8, 8))).fit(x, y, groups=groups)
    with pytest.raises(DataError, match=r"combine_members: the policies have other inputs or layers"):
        combine_members([small_policy[0], other])
    with pytest.raises(DataError, match=r"at least one"):
        combine_members([])
    path = combine_members([other, other]).save(tmp_path / "two.npz")
    bad = dict(np.load(path))
    meta = json.loads(str(bad["metadata"]))
    meta["settings"]["members"] = 3
    bad["metadata"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "bad.npz", **bad)
    with pytest.raises(DataError, match=r"bad.npz: layer 1 \(\(16, 16\)\) is not 3 members' blocks"):
        load_policy(tmp_path / "bad.npz")
    bad["weight_1"] = bad["weight_1"].copy()
    bad["weight_1"][0, 15] = 0.5  # a neuron of one member fed by the other's
    meta["settings"]["members"] = 2
    bad["metadata"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "bad.npz", **bad)
    with pytest.raises(DataError, match=r"bad.npz: layer 1 \(\(16, 16\)\) is not 2 members' blocks"):
        load_policy(tmp_path / "bad.npz")
    meta["settings"]["members"] = 0
    bad["metadata"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "bad.npz", **bad)
    with pytest.raises(DataError, match=r"bad.npz: settings.members=0; allowed: an integer >= 1"):
        load_policy(tmp_path / "bad.npz")
