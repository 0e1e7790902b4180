"""The numpy-only runtime: same decisions as the closed loop, OOD fallback reported, bad files refused."""

import dataclasses
import hashlib
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import hvacil
from hvacil.control.base import ControllerWrapper
from hvacil.control.imitation import ImitationController
from hvacil.errors import DataError, ModelMismatchError
from hvacil.tariff import Tariff
from hvacil.evaluation.simulation import simulate_controller
from hvacil.learning.network import load_policy
from hvacil.params import PAPER
from hvacil.comfort import greedy_power
from hvacil.policy.file import read_policy_file
from hvacil.runtime import Runtime


def test_the_runtime_is_the_policys_network_and_names_its_version(paper_policy, paper_policy_file):
    runtime = Runtime.load(paper_policy_file, fallback="none")
    row = np.array([[-3.0, 19.5, 2.2, 7.0]])
    np.testing.assert_allclose(runtime.predict(row), paper_policy.predict(row), rtol=0, atol=1e-12)
    assert runtime.version == f"{hvacil.__version__}+{read_policy_file(paper_policy_file).sha256[:12]}"
    decision = runtime.decide(step=7, outdoor_temp_c=-3.0, indoor_temp_c=19.5, prices_cents_per_kwh=[2.2] * 24)
    # The setpoint is the zone model's next temperature at the decided power (DESIGN: the paper's zone equation).
    expected = 0.7 * 19.5 + 0.3 * (-3.0 + 2.5 * decision.power_kw / 0.252)
    assert decision.setpoint_c == pytest.approx(expected, abs=1e-12)


def test_out_of_range_inputs_fall_back_to_greedy_and_say_so(paper_policy_file, test_days):
    runtime = Runtime.load(paper_policy_file)
    prices = list(test_days)[0].price_cents_per_kwh
    inside = runtime.decide(step=5, outdoor_temp_c=-2.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
    assert not inside.ood_fallback and inside.out_of_range == ()
    cold = runtime.decide(step=5, outdoor_temp_c=-45.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
    assert cold.ood_fallback and [r.name for r in cold.out_of_range] == ["outdoor_temp_c"]
    assert "outdoor_temp_c=-45 outside the trained range [" in cold.out_of_range[0].describe()
    state = PAPER.model.uniform_state(19.5)
    assert cold.power_kw == pytest.approx(greedy_power(PAPER, state, -45.0))
    kept = Runtime.load(paper_policy_file, fallback="none").decide(
        step=5, outdoor_temp_c=-45.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
    assert not kept.ood_fallback and kept.out_of_range  # still reported


def test_decision_inputs_are_checked(paper_policy_file, test_days):
    runtime = Runtime.load(paper_policy_file)
    prices = list(test_days)[0].price_cents_per_kwh
    with pytest.raises(DataError, match=r"prices_cents_per_kwh must hold the day's 24 values"):
        runtime.decide(step=0, outdoor_temp_c=0.0, indoor_temp_c=20.0, prices_cents_per_kwh=prices[:23])
    with pytest.raises(DataError, match=r"indoor_temp_c=nan; allowed: a finite number"):
        runtime.decide(step=0, outdoor_temp_c=0.0, indoor_temp_c=float("nan"), prices_cents_per_kwh=prices)
    with pytest.raises(DataError, match=r"step=24; allowed: an integer 0..23"):
        runtime.decide(step=24, outdoor_temp_c=0.0, indoor_temp_c=20.0, prices_cents_per_kwh=prices)
    with pytest.raises(DataError, match=r"prices_cents_per_kwh must be 24 numbers"):
        runtime.decide(step=0, outdoor_temp_c=0.0, indoor_temp_c=20.0, prices_cents_per_kwh=["x"] * 24)


def test_a_policy_without_parameters_is_not_run_with_others(paper_policy, tmp_path):
    bare = paper_policy.__class__(settings=paper_policy.settings, weights_=paper_policy.weights_,
                                  biases_=paper_policy.biases_, input_mean_=paper_policy.input_mean_,
                                  input_scale_=paper_policy.input_scale_, output_mean_=paper_policy.output_mean_,
                                  output_scale_=paper_policy.output_scale_)
    path = bare.save(tmp_path / "bare.npz")
    with pytest.raises(ModelMismatchError, match=r"does not record the parameters it imitates"):
        load_policy(path, PAPER)
    assert load_policy(path, PAPER, allow_mismatch=True).params == PAPER
    with pytest.raises(ModelMismatchError, match=r"records no parameters; give the building's parameters"):
        Runtime.load(path)


def _rewrite(src: Path, dst: Path, change) -> Path:
    with np.load(src) as archive:
        arrays = {k: archive[k] for k in archive.files}
    change(arrays)
    with open(dst, "wb") as handle:
        np.savez(handle, **arrays)
    return dst


def _meta(key, value):
    def change(arrays):
        meta = json.loads(str(arrays["metadata"]))
        meta[key] = value
        arrays["metadata"] = np.array(json.dumps(meta))
    return change


@pytest.mark.parametrize("change, message", [
    (lambda a: a.pop("weight_1"), r"weight_0..weight_\d and bias_0.. arrays are incomplete"),
    (lambda a: a.__setitem__("weight_1", a["weight_1"][:50]), r"layer 1 has weights \(50, 100\)"),
    (lambda a: a["weight_2"].__setitem__((0, 0), np.nan), r"layer 2 holds NaN or infinite weights"),
    (lambda a: a.__setitem__("metadata", np.array("{not json")), r"metadata is not valid JSON"),
    (lambda a: a.pop("metadata"), r"no metadata"),
    (_meta("input_scale", [1.0, 0.0, 1.0, 1.0]), r"input_scale must be > 0"),
    (_meta("output_scale", 0), r"output_scale=0; allowed: a number > 0"),
    (_meta("feature_names", ["a", "b"]), r"feature_names \['a', 'b'\] are not one of the feature sets"),
    (_meta("input_range", {"min": [0]}), r"input_range must hold 'min' and 'max'"),
    (_meta("settings", {"hidden_sizes": [7, 7]}), r"training settings|hidden_sizes"),
    (lambda a: [a.pop(k) for k in list(a) if k.startswith("weight_")],
     r"the policy's weight_0\.\.weight_0 and bias_0\.\. arrays are incomplete$"),
    (lambda a: a.pop("bias_2"), r"the policy's weight_0\.\.weight_2 and bias_0\.\. arrays are incomplete$"),
    (lambda a: a.__setitem__("metadata", np.array("[1, 2]")), r"the policy's metadata is not a JSON object$"),
    (_meta("format", "x"), r"policy format 'x'; this hvacil reads 'hvacil-policy-1'$"),
    (lambda a: a.__setitem__("metadata", np.array(json.dumps(
        {k: v for k, v in json.loads(str(a["metadata"])).items() if k not in ("input_mean", "settings")}))),
     r"the policy's metadata lacks input_mean, settings$"),
    (lambda a: (a.__setitem__("weight_2", np.zeros((100, 2))), a.__setitem__("bias_2", np.zeros(2))),
     r"the last layer has 2 outputs; a policy has one \(power\)$"),
    (lambda a: a.__setitem__("weight_0", a["weight_0"].astype(np.float32)), None),
    (_meta("input_mean", [0.0, 1.0, 2.0]), r"metadata input_mean must be 4 finite numbers$"),
    (_meta("input_mean", "abcd"), r"metadata input_mean must be 4 finite numbers$"),
    (_meta("input_scale", [1.0, float("nan"), 1.0, 1.0]), r"metadata input_scale must be 4 finite numbers$"),
    (_meta("output_mean", "x"), r"metadata output_mean='x'; allowed: a finite number$"),
    (_meta("output_mean", float("inf")), r"metadata output_mean=inf; allowed: a finite number$"),
    (_meta("output_scale", True), r"metadata output_scale=True; allowed: a finite number$"),
    (_meta("input_range", {"min": [0.0] * 4, "max": [1.0, 1.0, float("nan"), 1.0]}),
     r"metadata input_range must hold 'min' and 'max', 4 finite numbers each$"),
    (_meta("input_range", {"min": [0.0, float("nan"), 0.0, 0.0], "max": [1.0] * 4}),
     r"metadata input_range must hold 'min' and 'max', 4 finite numbers each$"),
    (_meta("input_mean", ["a", "b", "c", "d"]), r"metadata input_mean must be 4 finite numbers$"),  # was a traceback
    (_meta("input_scale", [1.0, "2", 1.0, 1.0]), r"metadata input_scale must be 4 finite numbers$"),
    (_meta("input_scale", [True] * 4), r"metadata input_scale must be 4 finite numbers$"),
    (_meta("input_range", {"min": ["a"] * 4, "max": [1.0] * 4}),
     r"metadata input_range must hold 'min' and 'max', 4 finite numbers each$"),
    (_meta("input_range", [[0.0] * 4, [1.0] * 4]), r"metadata input_range must hold 'min' and 'max', 4 finite"),
])
def test_damaged_policy_files_are_refused_by_name(paper_policy_file, tmp_path, change, message):
    bad = _rewrite(paper_policy_file, tmp_path / "bad.npz", change)
    if message is None:  # not damaged: float32 weights are read as float64
        file = read_policy_file(bad)
        assert file.weights[0].dtype == np.float64 and file.path == bad
        assert file.sha256 == hashlib.sha256(bad.read_bytes()).hexdigest()
        return
    with pytest.raises(DataError, match=r"bad.npz: .*" + message):
        load_policy(bad)


def test_truncated_random_and_pickled_files_are_refused(paper_policy_file, tmp_path):
    raw = paper_policy_file.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    (tmp_path / "random.npz").write_bytes(np.random.default_rng(0).bytes(4000))
    (tmp_path / "empty.npz").write_bytes(b"")
    for name in ("cut.npz", "random.npz", "empty.npz"):
        with pytest.raises(DataError, match=name + r": not an hvacil policy file \(not a readable .npz archive"):
            Runtime.load(tmp_path / name)
    with pytest.raises(DataError, match=r"random.npz: not an hvacil policy file \(not a readable .npz archive: it "
                                        r"does not start as a zip file\)$"):
        Runtime.load(tmp_path / "random.npz")
    with pytest.raises(DataError, match=r"cut.npz: not an hvacil policy file \(not a readable .npz archive: "
                                        r"BadZipFile: "):
        Runtime.load(tmp_path / "cut.npz")
    with pytest.raises(DataError, match=r"nope.npz: file not found$"):
        Runtime.load(tmp_path / "nope.npz")
    with zipfile.ZipFile(tmp_path / "pickle.npz", "w") as archive:
        import io
        buffer = io.BytesIO()
        np.save(buffer, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        archive.writestr("metadata.npy", buffer.getvalue())
    with pytest.raises(DataError, match=r"pickle.npz: not an hvacil policy file \(it holds pickled objects"):
        Runtime.load(tmp_path / "pickle.npz")
    with pytest.raises(DataError, match=r"is a folder, not a policy file"):
        Runtime.load(tmp_path)


@pytest.mark.e2e
def test_the_runtime_and_the_controller_interface_need_numpy_only(paper_policy_file, tmp_path):
    """Import and decide in an interpreter whose only third-party package is numpy (nothing else on its path)."""
    import numpy

    root = tmp_path / "site"
    root.mkdir()
    numpy_dir = Path(numpy.__file__).parent
    (root / "numpy").symlink_to(numpy_dir)
    libs = numpy_dir.parent / "numpy.libs"  # the wheel's bundled BLAS, where it has one
    if libs.exists():
        (root / "numpy.libs").symlink_to(libs)
    (root / "hvacil").symlink_to(Path(hvacil.__file__).parent)
    script = f"""
import sys
sys.path[:0] = [{str(root)!r}]
for name in ("pandas", "scipy", "highspy", "torch", "tqdm", "matplotlib", "pyarrow"):
    try:
        __import__(name)
    except ImportError:
        pass
    else:
        raise SystemExit(name + " is importable: the test interpreter is not numpy-only")
import hvacil.control.base, hvacil.control.rules, hvacil.control.safety, hvacil.control.imitation  # the interface
from hvacil.runtime import Runtime
runtime = Runtime.load({str(paper_policy_file)!r})
decision = runtime.decide(step=7, outdoor_temp_c=-4.0, indoor_temp_c=19.4, prices_cents_per_kwh=[2.5] * 24)
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("pandas", "scipy", "highspy", "torch", "tqdm"))
print(decision.power_kw, heavy)
"""
    out = subprocess.run([sys.executable, "-S", "-E", "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    power, heavy = out.stdout.split(" ", 1)
    assert heavy.strip() == "[]"
    expected = Runtime.load(paper_policy_file).decide(step=7, outdoor_temp_c=-4.0, indoor_temp_c=19.4,
                                                      prices_cents_per_kwh=[2.5] * 24).power_kw
    assert float(power) == pytest.approx(expected, abs=1e-12)


@pytest.mark.e2e
@pytest.mark.parametrize("command, extra", [
    (["train", "--data", "x.parquet", "--out", "p.npz"], "train"),
    (["reproduce", "--out", "o"], "train"),
    (["label", "--out", "x.parquet"], "parquet"),
])
def test_commands_without_their_extra_say_which_to_install(command, extra, tmp_path):
    blocked = {"train": "torch", "parquet": "pyarrow"}[extra]
    script = (f"import sys; sys.modules[{blocked!r}] = None\n"
              f"from hvacil.cli import main; sys.exit(main({command!r}))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip() == (f"hvacil: error: hvacil {command[0]} needs {blocked}, which is not installed: "
                                  f"pip install 'hvacil[{extra}]'")
    assert not list(tmp_path.iterdir())


@pytest.mark.e2e
def test_solving_needs_none_of_the_extras(tmp_path):
    script = ("import sys\nfor m in ('torch', 'matplotlib', 'pyarrow', 'onnx', 'gymnasium', 'fastapi'):\n"
              "    sys.modules[m] = None\n"
              "from hvacil.cli import main; sys.exit(main(['solve', '--date', '2017-01-15', '--format', 'json']))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["objective_cents"] > 0


@pytest.mark.e2e
def test_the_command_line_without_its_dependencies_says_so_in_one_line(tmp_path):
    script = ("import sys; sys.modules['pandas'] = None\n"
              "from hvacil._entry import main; sys.exit(main(['solve', '--date', '2017-01-15']))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().startswith("hvacil: error: the command line needs pandas, which is not installed")
    assert len(out.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("feature_set", ["prices", "prices+forecast", "on-off", "physics", "physics+prices"])
def test_the_runtime_builds_the_inputs_the_closed_loop_builds(feature_set, train_days, test_days, tmp_path):
    """Every feature set: Runtime.inputs equals the simulator's controller inputs, step by step."""
    from hvacil.control.base import day_context
    from hvacil.experiments.reproduce import train_policy
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.forecasts import forecast_model
    from hvacil.policy.features import build_features
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.params import Horizon

    params = PAPER
    forecast = forecast_model("gaussian") if feature_set == "prices+forecast" else None
    if feature_set == "on-off":
        params = packaged_scenarios()["heat-pump-on-off"].params.replace(horizon=Horizon(mode="paper"))
    data = label_days(list(train_days)[:3], params, feature_set=feature_set, forecast=forecast, progress=False)
    policy = train_policy(data, TrainingSettings(max_epochs=2))
    runtime = Runtime(read_policy_file(policy.save(tmp_path / "p.npz")), fallback="none")
    day = list(test_days)[3]
    context = day_context(day, params.model.uniform_state(18.0), forecast, np.random.default_rng(0), params)
    controller = ImitationController(policy, forecast=forecast)
    controller.reset(context)
    rng = np.random.default_rng(1)
    for k in range(params.horizon.steps):
        state = params.model.uniform_state(18.0) + rng.normal(0, 1, params.model.n_states)
        indoor = params.model.indoor_one(state)
        on, since = bool(k % 3), k % 5
        kwargs = dict(step=k, outdoor_temp_c=float(day.outdoor_temp_c[k]), indoor_temp_c=indoor,
                      prices_cents_per_kwh=context.price_cents_per_kwh,
                      outdoor_forecast_c=context.outdoor_forecast_c, state=state, on=on, steps_in_state=since)
        row = runtime.inputs(**kwargs)
        if feature_set == "on-off":
            # by hand: the measurements, the hour, the later prices, the mass node, the unit's state, the greedy
            # power and Pmax at this outdoor temperature
            from hvacil.comfort import greedy_power_and_max
            p = context.price_cents_per_kwh
            greedy, pmax = greedy_power_and_max(params, state, float(day.outdoor_temp_c[k]))
            dt, steps = params.horizon.step_h, params.horizon.steps
            ahead = p[np.minimum(k + round(1 / dt) * np.arange(1, 24), steps - 1)]
            expected = [day.outdoor_temp_c[k], indoor, p[k], k * dt, *ahead, state[-1], float(on),
                        min(since * dt, 24), greedy, pmax]
        elif feature_set in ("physics", "physics+prices"):  # by hand: power to Tmin, the price against later hours
            p = context.price_cents_per_kwh
            later = p[np.minimum(np.arange(k + 1, k + 24), 23)]
            # DESIGN: T+ = eps T + (1 - eps)(T_out + eta p / A), eps 0.7, eta 2.5, A 0.252 kW/K
            need = (19.0 - (0.7 * indoor + 0.3 * day.outdoor_temp_c[k])) / (0.3 * 2.5 / 0.252)
            expected = [day.outdoor_temp_c[k], indoor, p[k], k, need, later[:3].max() - p[k], p[k] - later.min(),
                        p[k] - later.mean()]
            if feature_set == "physics+prices":  # each of the next six hours' price against now, 23:00's past the day
                expected += [p[min(k + j, 23)] - p[k] for j in range(1, 7)]
        else:
            expected = build_features(feature_set, [k], [float(day.outdoor_temp_c[k])], [indoor],
                                      context.price_cents_per_kwh[None, :],
                                      None if forecast is None else context.outdoor_forecast_c[None, :])[0]
        np.testing.assert_allclose(row, expected, rtol=0, atol=1e-12)
        assert runtime.decide(**kwargs).network_power_kw == pytest.approx(float(policy.predict(row[None, :])[0]),
                                                                          abs=1e-9)
    with pytest.raises(DataError, match=r"^this policy drives an on/off unit: give on and steps_in_state$"
                       if feature_set == "on-off" else
                       r"^this policy uses the day's outdoor forecast: give outdoor_forecast_c$"
                       if feature_set == "prices+forecast" else r"^prices_cents_per_kwh must hold the day's 24 values "
                       r"\(one per step\), got shape \(23,\)$"):
        runtime.inputs(step=0, outdoor_temp_c=0.0, indoor_temp_c=20.0,
                       prices_cents_per_kwh=context.price_cents_per_kwh[:-1]
                       if feature_set in ("prices", "physics", "physics+prices")
                       else context.price_cents_per_kwh)
    if feature_set == "prices+forecast":
        with pytest.raises(DataError, match=r"^outdoor_forecast_c must hold the day's 24 values \(one per step\), "
                                            r"got shape \(23,\)$"):
            runtime.inputs(step=0, outdoor_temp_c=0.0, indoor_temp_c=20.0,
                           prices_cents_per_kwh=context.price_cents_per_kwh,
                           outdoor_forecast_c=context.outdoor_forecast_c[:-1])
    if feature_set == "on-off":
        for on, since in ((True, None), (None, 3)):
            with pytest.raises(DataError, match=r"^this policy drives an on/off unit: give on and steps_in_state$"):
                runtime.inputs(step=0, outdoor_temp_c=-3.0, indoor_temp_c=20.5, on=on, steps_in_state=since,
                               prices_cents_per_kwh=context.price_cents_per_kwh)
    if feature_set == "on-off":  # without a state, every node at the indoor temperature
        row = runtime.inputs(step=0, outdoor_temp_c=-3.0, indoor_temp_c=20.5, on=True, steps_in_state=2,
                             prices_cents_per_kwh=context.price_cents_per_kwh)
        assert row[4 + 23] == 20.5


@pytest.mark.e2e
def test_evaluate_warns_about_inputs_outside_the_trained_range(tmp_path, capsys):
    from hvacil.cli import main

    data, model, out = tmp_path / "d.parquet", tmp_path / "p.npz", tmp_path / "e"
    assert main(["label", "--start", "2010-10-01", "--end", "2010-10-08", "--out", str(data), "--quiet"]) == 0
    assert main(["train", "--data", str(data), "--out", str(model), "--epochs", "2", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--model", str(model), "--start", "2017-01-01", "--end", "2017-01-10", "--out", str(out),
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "hvacil: warning: imitation learning: outdoor_temp_c outside the trained range [" in err
    report = json.loads((out / "results.json").read_text())["out_of_range"]["imitation learning"]
    assert 0 < report["ood_steps"] <= report["steps"] == 240
    seen = report["inputs"]["outdoor_temp_c"]
    assert seen["min"] < seen["trained_min"]
    # the same rule as the runtime's fallback: a step the report counts is one the runtime would hand to greedy
    runtime = Runtime.load(model)
    row = np.array([seen["min"], 20.0, 2.5, 3.0])
    assert [r.name for r in runtime.out_of_range(row)] == ["outdoor_temp_c"]


def test_the_folded_network_is_the_scaled_network_by_hand(paper_policy_file):
    """An independent forward pass from the file's raw arrays: scale the inputs, run the layers, unscale."""
    file = read_policy_file(paper_policy_file)
    meta = file.metadata
    x = np.random.default_rng(5).normal([0.0, 20.0, 3.0, 12.0], [8.0, 2.0, 2.0, 7.0], size=(50, 4))
    h = (x - np.array(meta["input_mean"])) / np.array(meta["input_scale"])
    for w, b in zip(file.weights[:-1], file.biases[:-1]):
        h = np.maximum(h @ w + b, 0.0)
    expected = (h @ file.weights[-1] + file.biases[-1])[:, 0] * meta["output_scale"] + meta["output_mean"]
    np.testing.assert_allclose(Runtime(file).predict(x), expected, rtol=1e-12, atol=1e-12)


def test_runtime_options_and_its_widened_ranges(paper_policy_file):
    from hvacil.equipment import HeatPump
    from hvacil.errors import ModelMismatchError
    from hvacil.policy.inference import OOD_MARGIN

    file = read_policy_file(paper_policy_file)
    runtime = Runtime(file)
    low, high = np.array(file.metadata["input_range"]["min"]), np.array(file.metadata["input_range"]["max"])
    np.testing.assert_allclose(runtime.input_low, low - OOD_MARGIN * (high - low))
    np.testing.assert_allclose(runtime.input_high, high + OOD_MARGIN * (high - low))
    assert runtime.safety and not Runtime(file, safety=False).safety
    heat_pump = PAPER.replace(equipment=HeatPump())
    assert Runtime(file, heat_pump, allow_mismatch=True).safety  # the projection at the heat pump's COP
    with pytest.raises(ModelMismatchError, match=r"policy.npz: the policy imitates other parameters "
                                                 r"\(equipment: model None, given \{'kind': 'heat-pump'"):
        Runtime(file, heat_pump)
    heavy = PAPER.replace(zone=dataclasses.replace(PAPER.zone, inertia=0.9, max_power_kw=12.0))
    with pytest.raises(ModelMismatchError, match=r"\(zone\.inertia: model 0\.7, given 0\.9; zone\.max_power_kw: "
                                                 r"model 15\.0, given 12\.0\); retrain it for these parameters, or "
                                                 r"pass allow_mismatch=True \(--allow-mismatch\) to use it anyway$"):
        Runtime(file, heavy)
    with pytest.raises(ModelMismatchError, match=r"\(zone\.inertia: model 0\.7, given 0\.9; zone\.max_power_kw: "
                                                 r"model 15\.0, given 12\.0\); retrain"):  # the tariff is no mismatch
        Runtime(file, heavy.replace(tariff=Tariff(energy="flat", flat_cents_per_kwh=25.0)))
    household = PAPER.replace(tariff=Tariff(energy="flat", flat_cents_per_kwh=25.0))
    assert Runtime(file, household).params == household  # a policy runs under any tariff (its regime check guards)
    with pytest.raises(DataError, match=r"^fallback='mpc' is not allowed; allowed: greedy, none$"):
        Runtime(file, fallback="mpc")


def test_quarter_hour_inputs_look_an_hour_ahead_per_hour(train_days, test_days, tmp_path):
    from hvacil.experiments.reproduce import train_policy
    from hvacil.policy.features import build_features
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.params import Horizon

    params = PAPER.replace(horizon=Horizon(step_h=0.25))
    for feature_set in ("prices", "physics"):
        policy = train_policy(label_days(train_days[:2], params, feature_set=feature_set, progress=False),
                              TrainingSettings(max_epochs=1))
        runtime = Runtime(read_policy_file(policy.save(tmp_path / f"{feature_set}.npz")))
        prices = np.repeat(test_days[0].price_cents_per_kwh, 4) + np.tile([0.0, 0.1, 0.2, 0.3], 24)
        for step in (0, 5, 50, 95):
            row = runtime.inputs(step=step, outdoor_temp_c=-2.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
            assert row[3] == step * 0.25
            need = None if feature_set == "prices" else [params.model.power_to_reach_one(19.0, np.array([19.5]), -2.0)]
            expected = build_features(feature_set, [step], [-2.0], [19.5], prices[None, :], step_h=0.25,
                                      need_power_kw=need)[0]
            np.testing.assert_allclose(row, expected, rtol=0, atol=1e-12)
        if feature_set == "prices":
            assert row[4] == prices[min(95, 95 + 4)] and runtime.inputs(
                step=10, outdoor_temp_c=0.0, indoor_temp_c=20.0, prices_cents_per_kwh=prices)[4] == prices[14]


def test_small_powers_are_kept_by_the_greedy_rule_the_comfort_rule_and_the_runtime(paper_policy_file, test_days):
    """Powers between 0 and 1 kW stay as they are: clipping is at 0 and Pmax, nowhere else."""
    from hvacil.comfort import comfort_projection

    # DESIGN: power to reach T* next step = (T* - 0.7 T - 0.3 T_out) A / ((1 - 0.7) eta), A 0.252 kW/K, eta 2.5
    per_kelvin = 0.252 / (0.3 * 2.5)
    state = np.array([19.0])
    need = (19.0 - 0.7 * 19.0 - 0.3 * 14.0) * per_kelvin  # 0.504 kW
    most = (24.0 - 0.7 * 19.0 - 0.3 * 14.0) * per_kelvin  # 2.184 kW
    assert greedy_power(PAPER, state, 14.0) == pytest.approx(need, abs=1e-12)
    assert comfort_projection(PAPER, state, 14.0, 0.0) == pytest.approx(need, abs=1e-12)
    assert comfort_projection(PAPER, state, 14.0, 3.0) == pytest.approx(most, abs=1e-12)
    warm_most = (24.0 - 0.7 * 19.0 - 0.3 * 30.7) * per_kelvin  # about 0.5 kW; Tmin needs no heat
    assert 0 < warm_most < 1 and greedy_power(PAPER, state, 30.7) == 0.0
    assert comfort_projection(PAPER, state, 30.7, 2.0) == pytest.approx(warm_most, abs=1e-12)
    runtime = Runtime.load(paper_policy_file, safety=False, fallback="none")
    runtime.network.decide = lambda row: 0.5  # a network that asks for half a kilowatt
    prices = list(test_days)[0].price_cents_per_kwh
    decision = runtime.decide(step=5, outdoor_temp_c=-2.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
    assert decision.power_kw == 0.5 and decision.network_power_kw == 0.5 and decision.max_power_kw == 15.0
    assert decision.to_dict() == {"power_kw": 0.5, "network_power_kw": 0.5, "setpoint_c": decision.setpoint_c,
                                  "max_power_kw": 15.0, "safety_acted": False, "ood_fallback": False,
                                  "out_of_range": [], "full_power_rule": False, "price_regime": None}
    # DESIGN: T+ = 0.7 T + 0.3 (T_out + eta p / A)
    assert decision.setpoint_c == pytest.approx(0.7 * 19.5 + 0.3 * (-2.0 + 2.5 * 0.5 / 0.252), abs=1e-12)
    far = runtime.decide(step=5, outdoor_temp_c=-45.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices).to_dict()
    assert far["out_of_range"][0].startswith("outdoor_temp_c=-45 outside the trained range [")
    runtime.network.decide = lambda row: -0.5
    assert runtime.decide(step=5, outdoor_temp_c=-2.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices).power_kw == 0


def test_runtime_messages_and_boundaries(paper_policy_file, test_days, tmp_path):
    runtime = Runtime.load(paper_policy_file)
    prices = list(test_days)[0].price_cents_per_kwh
    with pytest.raises(DataError, match=r"^inputs must have shape \(rows, 4\)$"):
        runtime.predict(np.zeros(4))
    with pytest.raises(DataError, match=r"^inputs must have shape \(rows, 4\)$"):
        runtime.predict(np.zeros((1, 5)))
    with pytest.raises(DataError, match=r"^outdoor_temp_c=nan; allowed: a finite number \[°C\]$"):
        runtime.decide(step=0, outdoor_temp_c=float("nan"), indoor_temp_c=20.0, prices_cents_per_kwh=prices)
    with pytest.raises(DataError, match=r"^indoor_temp_c='20'; allowed: a finite number \[°C\]$"):
        runtime.decide(step=0, outdoor_temp_c=0.0, indoor_temp_c="20", prices_cents_per_kwh=prices)
    with pytest.raises(DataError, match=r"^prices_cents_per_kwh holds NaN or infinite values$"):
        runtime.decide(step=0, outdoor_temp_c=0.0, indoor_temp_c=20.0, prices_cents_per_kwh=[np.nan] * 24)
    for state in ([20.0, 21.0], [np.nan]):
        with pytest.raises(DataError, match=r"^state must be 1 finite temperatures \(indoor_temp_c\)$"):
            runtime.decide(step=0, outdoor_temp_c=0.0, indoor_temp_c=20.0, prices_cents_per_kwh=prices, state=state)
    # The trained range's ends (widened) are inside it; just beyond them is not.
    assert runtime.out_of_range(runtime.input_low.copy()) == ()
    assert runtime.out_of_range(runtime.input_high.copy()) == ()
    above = runtime.input_high.copy()
    above[1] = np.nextafter(above[1], np.inf)
    assert [r.name for r in runtime.out_of_range(above)] == ["indoor_temp_c"]
    # The parameters given to load are the ones it runs with.
    heavy = PAPER.replace(zone=dataclasses.replace(PAPER.zone, inertia=0.9))
    assert Runtime.load(paper_policy_file, heavy, allow_mismatch=True).params == heavy
    # A policy that records no trained range is run without the guard, and says nothing is out of range.
    def drop_range(arrays):
        meta = json.loads(str(arrays["metadata"]))
        meta.pop("input_range")
        arrays["metadata"] = np.array(json.dumps(meta))
    bare = Runtime.load(_rewrite(paper_policy_file, tmp_path / "norange.npz", drop_range))
    assert bare.input_low is None and bare.trained_low is None and bare.out_of_range(np.zeros(4)) == ()
    cold = bare.decide(step=5, outdoor_temp_c=-45.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
    assert not cold.ood_fallback and cold.out_of_range == ()


def test_runtime_inputs_of_a_two_node_house_use_the_given_state(train_days, test_days, tmp_path):
    """The physics input from the full state (mass node included), not from the indoor temperature alone."""
    from hvacil.experiments.reproduce import train_policy
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.params import Horizon

    params = packaged_scenarios()["two-node"].params.replace(horizon=Horizon(mode="paper"))
    policy = train_policy(label_days(train_days[:2], params, feature_set="physics", progress=False),
                          TrainingSettings(max_epochs=1))
    runtime = Runtime(read_policy_file(policy.save(tmp_path / "p.npz")))
    prices = test_days[0].price_cents_per_kwh
    state = np.array([19.5, 12.0])
    row = runtime.inputs(step=3, outdoor_temp_c=-5.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices, state=state)
    model = params.model
    assert row[4] == pytest.approx(model.power_to_reach_one(19.0, state, -5.0), abs=1e-12)
    with pytest.raises(DataError, match=r"^state must be 2 finite temperatures \(indoor_temp_c, mass_temp_c\)$"):
        runtime.inputs(step=3, outdoor_temp_c=-5.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices, state=[19.5])
    uniform = runtime.inputs(step=3, outdoor_temp_c=-5.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
    assert uniform[4] == pytest.approx(model.power_to_reach_one(19.0, np.array([19.5, 19.5]), -5.0), abs=1e-12)
    assert uniform[4] != pytest.approx(row[4])


def test_unreadable_and_undecodable_policy_files_and_missing_parameters_by_message(paper_policy, paper_policy_file,
                                                                                   tmp_path):
    import struct

    from hvacil.policy.file import check_parameters

    long_name = tmp_path / ("x" * 300 + ".npz")
    with pytest.raises(DataError, match=r"x\.npz: cannot read: File name too long$"):
        read_policy_file(long_name)
    header = b"{not a header}".ljust(118) + b"\n"
    with zipfile.ZipFile(tmp_path / "header.npz", "w") as archive:
        archive.writestr("metadata.npy", b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header)
    with pytest.raises(DataError, match=r"header.npz: not an hvacil policy file \(not a readable \.npz archive: "
                                        r"Cannot parse header: '\{not a header\}"):
        read_policy_file(tmp_path / "header.npz")
    with zipfile.ZipFile(tmp_path / "pickle.npz", "w") as archive:
        import io
        buffer = io.BytesIO()
        np.save(buffer, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        archive.writestr("metadata.npy", buffer.getvalue())
    with pytest.raises(DataError, match=r"pickle.npz: not an hvacil policy file \(it holds pickled objects, which "
                                        r"hvacil never loads\)$"):
        read_policy_file(tmp_path / "pickle.npz")
    names = _rewrite(paper_policy_file, tmp_path / "names.npz", _meta("feature_names", ["a"]))
    with pytest.raises(DataError, match=r"names.npz: feature_names \['a'\] are not one of the feature sets paper, "
                                        r"prices, prices\+forecast, on-off, physics"):
        read_policy_file(names)
    bare = paper_policy.__class__(settings=paper_policy.settings, weights_=paper_policy.weights_,
                                  biases_=paper_policy.biases_, input_mean_=paper_policy.input_mean_,
                                  input_scale_=paper_policy.input_scale_, output_mean_=paper_policy.output_mean_,
                                  output_scale_=paper_policy.output_scale_).save(tmp_path / "bare.npz")
    with pytest.raises(ModelMismatchError, match=r"bare.npz: the policy does not record the parameters it imitates, "
                                                 r"so they cannot be checked against these; pass allow_mismatch=True "
                                                 r"\(--allow-mismatch\) to use it anyway$"):
        Runtime(read_policy_file(bare), PAPER)
    heavy = PAPER.replace(zone=dataclasses.replace(PAPER.zone, inertia=0.9))
    with pytest.raises(ModelMismatchError, match=r"the policy imitates other parameters"):
        check_parameters(read_policy_file(paper_policy_file), heavy)  # checked unless asked not to
    assert check_parameters(read_policy_file(paper_policy_file), heavy, allow_mismatch=True) == heavy
    broken = _rewrite(paper_policy_file, tmp_path / "params.npz", _meta("params", {"zone": {"inertia": "x"}}))
    from hvacil.errors import ConfigError

    with pytest.raises(ConfigError, match=r"params.npz: missing section \[comfort\]$"):
        Runtime.load(broken)


def test_runtime_describes_the_model_it_runs(paper_policy_file):
    file = read_policy_file(paper_policy_file)
    runtime = Runtime(file)
    described = runtime.describe()
    assert described == {"version": runtime.version, "hvacil_version": hvacil.__version__, "sha256": file.sha256,
                         "feature_set": "paper", "feature_names": ["outdoor_temp_c", "indoor_temp_c",
                                                                  "price_cents_per_kwh", "hour"],
                         "params": PAPER.to_dict(), "trained_ranges": file.metadata["input_range"],
                         "price_regime": file.metadata["price_regime"],
                         "runtime_hvacil_version": hvacil.__version__}
    assert set(file.metadata["price_regime"]) == {"day_mean_min", "day_mean_max"}


def test_the_comfort_rule_leaves_the_last_step_of_a_paper_day_alone():
    """In the paper's convention the temperature after the day does not count: the safety rule acts on every step
    but the last (heating then would buy nothing the objective values)."""
    from hvacil.policy.inference import Network

    network = Network(feature_names=("outdoor_temp_c", "indoor_temp_c", "price_cents_per_kwh", "hour"),
                      weights=(np.zeros((4, 1)),), biases=(np.zeros(1),))  # a network that never heats
    runtime = Runtime(network, PAPER)
    prices = [2.0] * 24
    cold = {"outdoor_temp_c": -10.0, "indoor_temp_c": 18.0, "prices_cents_per_kwh": prices}
    assert runtime.decide(step=22, **cold).power_kw > 0 and runtime.decide(step=22, **cold).safety_acted
    last = runtime.decide(step=23, **cold)
    assert last.power_kw == 0.0 and not last.safety_acted
    with pytest.raises(DataError, match=r"^mine: fallback='mpc' is not allowed; allowed: greedy, none$"):
        Runtime(network, PAPER, fallback="mpc", name="mine")


def test_a_policy_file_without_members_is_one_network(paper_policy_file, tmp_path):
    def drop(arrays):
        meta = json.loads(str(arrays["metadata"]))
        del meta["settings"]["members"]  # files of versions before ensembles
        arrays["metadata"] = np.array(json.dumps(meta))

    older = _rewrite(paper_policy_file, tmp_path / "single.npz", drop)
    runtime = Runtime.load(older)
    assert runtime.network.members == 1
    assert runtime.decide(step=3, outdoor_temp_c=-2.0, indoor_temp_c=19.0,
                          prices_cents_per_kwh=[2.0] * 24).power_kw >= 0.0


def test_the_description_names_the_version_that_trained_the_policy(paper_policy_file, tmp_path):
    older = _rewrite(paper_policy_file, tmp_path / "older.npz", _meta("hvacil_version", "0.1.0"))
    described = Runtime.load(older).describe()
    assert described["hvacil_version"] == "0.1.0" and described["runtime_hvacil_version"] == hvacil.__version__
    assert Runtime.load(older).version.startswith("0.1.0+")
    assert json.loads(json.dumps(described)) == described  # what a building system logs as JSON


def test_an_on_off_unit_in_a_one_node_house_reads_its_only_node(train_days, test_days, tmp_path):
    from hvacil.equipment import OnOffHeatPump
    from hvacil.experiments.reproduce import train_policy
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings

    params = PAPER.replace(equipment=OnOffHeatPump())
    policy = train_policy(label_days(train_days[:2], params, feature_set="on-off", progress=False),
                          TrainingSettings(max_epochs=1))
    runtime = Runtime(read_policy_file(policy.save(tmp_path / "p.npz")))
    row = runtime.inputs(step=2, outdoor_temp_c=-3.0, indoor_temp_c=19.25, on=False, steps_in_state=4,
                         prices_cents_per_kwh=test_days[0].price_cents_per_kwh)
    assert row[4 + 23] == 19.25 and row[4 + 24] == 0.0 and row[4 + 25] == 4.0  # mass (the one node), on, hours


def test_a_move_of_exactly_the_tolerance_is_not_counted_as_the_safety_layer_acting(paper_policy_file, test_days,
                                                                                   monkeypatch):
    from hvacil import comfort as comfort_module
    from hvacil.comfort import ACT_TOLERANCE_KW

    runtime = Runtime.load(paper_policy_file, fallback="none")
    runtime.network.decide = lambda row: 0.0  # from 0 kW the move is exactly the tolerance, no round-off
    prices = list(test_days)[0].price_cents_per_kwh
    for moved, acted in ((ACT_TOLERANCE_KW, False), (2 * ACT_TOLERANCE_KW, True)):
        monkeypatch.setattr(comfort_module, "comfort_projection",
                            lambda params, x, outdoor, power, band, air, d=moved: power + d)
        decision = runtime.decide(step=5, outdoor_temp_c=-2.0, indoor_temp_c=19.5, prices_cents_per_kwh=prices)
        assert decision.safety_acted is acted and decision.power_kw == moved


def test_the_runtime_guards_an_on_off_unit_as_the_closed_loop_does(train_days, test_days, tmp_path):
    """safety=True on an on/off unit: the runtime's power is the comfort guard's, step by step."""
    from hvacil.control.base import split_decision
    from hvacil.experiments.reproduce import train_policy
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.params import Horizon

    params = packaged_scenarios()["heat-pump-on-off"].params.replace(horizon=Horizon(mode="continuous"))
    policy = train_policy(label_days(list(train_days)[:3], params, feature_set="on-off", progress=False),
                          TrainingSettings(max_epochs=2))
    runtime = Runtime(read_policy_file(policy.save(tmp_path / "p.npz")), fallback="none")
    assert runtime.safety
    seen = []

    class Check(ControllerWrapper):
        def reset(self, context):
            self.prices = context.price_cents_per_kwh
            super().reset(context)

        def decide(self, observation):
            power, info = split_decision(super().decide(observation))
            decision = runtime.decide(step=observation.step, outdoor_temp_c=observation.outdoor_temp_c,
                                      indoor_temp_c=observation.indoor_temp_c, prices_cents_per_kwh=self.prices,
                                      state=observation.state, on=observation.on,
                                      steps_in_state=observation.steps_in_state)
            seen.append((decision.power_kw, power, decision.safety_acted, info["guard_acted"]))
            return power, info

    simulate_controller(Check(ImitationController(policy, fallback="none", safety=True)),
                        list(test_days)[:3], params)
    got, expected, acted, guard_acted = map(np.array, zip(*seen))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(acted, guard_acted)
    assert acted.any()
    # A policy that does not read the unit's state still needs it behind the guard, and says so.
    paper = train_policy(label_days(list(train_days)[:2], params, progress=False), TrainingSettings(max_epochs=2))
    blind = Runtime(read_policy_file(paper.save(tmp_path / "paper.npz")), fallback="none")
    asked = dict(step=0, outdoor_temp_c=-3.0, indoor_temp_c=20.5, prices_cents_per_kwh=np.full(24, 3.0))
    with pytest.raises(DataError, match=r"^the comfort guard of an on/off unit needs its state: give on and "
                                        r"steps_in_state \(or load the runtime with safety=False\)$"):
        blind.decide(**asked)
    unguarded = Runtime(read_policy_file(tmp_path / "paper.npz"), fallback="none", safety=False).decide(**asked)
    assert not unguarded.safety_acted


def test_the_runtime_guard_reads_the_units_state(train_days, tmp_path):
    """At 15-minute steps (1 h on and off: four steps) the unit's state decides; the runtime passes it on exactly."""
    from hvacil.equipment import OnOffStatus, enforce_on_off
    from hvacil.experiments.reproduce import train_policy
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings
    from hvacil.params import Horizon
    from hvacil.comfort import OnOffComfortGuard

    # comfort worth far more than 3 cents/kWh of heat: the guard acts wherever the zone needs it
    quarter = packaged_scenarios()["heat-pump-on-off"].params.replace(alpha_cents_per_kh=50.0)
    hourly = quarter.replace(horizon=Horizon(mode="continuous"))
    policy = train_policy(label_days(list(train_days)[:2], hourly, progress=False), TrainingSettings(max_epochs=2))
    runtime = Runtime(read_policy_file(policy.save(tmp_path / "p.npz")), quarter, fallback="none",
                      allow_mismatch=True)
    guard = OnOffComfortGuard(quarter)
    rng = np.random.default_rng(2)
    moved = 0
    for _ in range(400):
        state = rng.uniform(16.0, 24.0, 2)
        outdoor = float(rng.uniform(-20.0, 10.0))
        status = OnOffStatus(bool(rng.integers(2)), int(rng.integers(1, 7)))
        decision = runtime.decide(step=int(rng.integers(0, 96)), outdoor_temp_c=outdoor,
                                  indoor_temp_c=float(state[0]), prices_cents_per_kwh=np.full(96, 3.0), state=state,
                                  on=status.on, steps_in_state=status.steps_in_state)
        _, pmin, pmax = quarter.equipment.limits_one(quarter.model, outdoor)
        request = min(max(decision.network_power_kw, 0.0), pmax)
        assert decision.power_kw == guard(state, outdoor, request, status, price_cents_per_kwh=3.0)
        plant, _ = enforce_on_off(request, status, pmin, pmax, 4, 4)
        assert decision.safety_acted == (abs(decision.power_kw - plant) > 1e-3)
        moved += decision.safety_acted
    assert moved > 20
    for on, since in ((True, None), (None, 3)):
        with pytest.raises(DataError, match=r"^the comfort guard of an on/off unit needs its state"):
            runtime.decide(step=0, outdoor_temp_c=-3.0, indoor_temp_c=20.5, prices_cents_per_kwh=np.full(96, 3.0),
                           on=on, steps_in_state=since)


def test_an_in_memory_network_runs_with_the_parameters_it_is_given():
    from hvacil.errors import ModelMismatchError
    from hvacil.policy.inference import Network

    network = Network(feature_names=("outdoor_temp_c", "indoor_temp_c", "price_cents_per_kwh", "hour"),
                      weights=(np.array([[0.0], [0.0], [0.0], [0.5]]),), biases=(np.array([1.0]),))
    with pytest.raises(ModelMismatchError, match=r"^the policy records no parameters; give the building's "
                                                 r"parameters \(Runtime\(network, params\)\) to run it$"):
        Runtime(network).decide(step=4, outdoor_temp_c=1.0, indoor_temp_c=19.0, prices_cents_per_kwh=[1.0] * 24)
    decision = Runtime(network, PAPER, safety=False).decide(step=4, outdoor_temp_c=1.0, indoor_temp_c=19.0,
                                                            prices_cents_per_kwh=[1.0] * 24)
    assert decision.power_kw == decision.network_power_kw == 3.0  # 1 + 0.5 x hour 4
    assert Runtime(network, PAPER).version.endswith("+memory")
    described = Runtime(network, PAPER).describe()  # in memory: no file, no ranges, no regime
    assert described["sha256"] is None and described["hvacil_version"] == hvacil.__version__
    assert described["price_regime"] is None and described["trained_ranges"] is None
    ranged = Network(feature_names=network.feature_names, weights=network.weights, biases=network.biases,
                     input_min=np.array([-30.0, 10.0, 0.0, 0.0]), input_max=np.array([20.0, 25.0, 5.0, 23.0]))
    outside = Runtime(ranged, PAPER, safety=False).decide(step=4, outdoor_temp_c=-50.0, indoor_temp_c=19.0,
                                                          prices_cents_per_kwh=[1.0] * 24)
    # the greedy rule decided; the network's own power is still reported
    assert outside.ood_fallback and outside.network_power_kw == 3.0 and outside.power_kw != 3.0


def test_a_new_forecast_with_the_same_prices_begins_a_new_day(train_days, tmp_path):
    from hvacil.forecasts import forecast_model
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import MLPPolicy, TrainingSettings

    data = label_days(list(train_days)[:3], PAPER, feature_set="prices+forecast",
                      forecast=forecast_model("gaussian"))
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=2, patience=2), feature_names=data.feature_names,
                       forecast="gaussian").fit(data.features(), data.labels, groups=data.groups, params=PAPER)
    path = policy.save(tmp_path / "forecast.npz")
    runtime = Runtime.load(path)
    assert runtime.network.forecast == "gaussian"  # the file's forecast reaches the network
    prices = [2.0] * 24
    first = runtime.inputs(step=3, outdoor_temp_c=0.0, indoor_temp_c=19.0, prices_cents_per_kwh=prices,
                           outdoor_forecast_c=[0.0] * 24)
    second = runtime.inputs(step=3, outdoor_temp_c=0.0, indoor_temp_c=19.0, prices_cents_per_kwh=prices,
                            outdoor_forecast_c=[-10.0] * 24)
    index = runtime.feature_names.index("outdoor_forecast_ahead_1h_c")
    assert first[index] == 0.0 and second[index] == -10.0
