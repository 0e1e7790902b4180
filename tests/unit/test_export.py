"""ONNX export: onnxruntime gives the numpy policy's power, the metadata travels, errors are one line."""

import json

import numpy as np
import pytest

onnx = pytest.importorskip("onnx")
onnxruntime = pytest.importorskip("onnxruntime")

from hvacil.cli import main  # noqa: E402
from hvacil.errors import DataError  # noqa: E402
from hvacil.export import export_policy, sample_inputs  # noqa: E402
from hvacil.learning.network import load_policy  # noqa: E402
from hvacil.policy.file import read_policy_file  # noqa: E402


def _run(path, x):
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    return session.run(["power_kw"], {"inputs": x})[0]


def test_onnx_matches_numpy_on_thousands_of_inputs(paper_policy, paper_policy_file, tmp_path):
    path = export_policy(paper_policy_file, tmp_path / "policy.onnx")
    file = read_policy_file(paper_policy_file)
    x = sample_inputs(file, 3000, seed=4)
    x[:100] *= 3.0  # and some far outside the trained range
    expected = paper_policy.predict(x)
    got = _run(path, x)
    assert got.shape == (3000,)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)
    single = _run(path, x[:1])
    assert single.shape == (1,) and abs(single[0] - expected[0]) < 1e-6


def test_float32_export_is_close(paper_policy, paper_policy_file, tmp_path):
    path = export_policy(paper_policy_file, tmp_path / "policy32.onnx", dtype="float32")
    x = sample_inputs(read_policy_file(paper_policy_file), 2000, seed=5)
    np.testing.assert_allclose(_run(path, x.astype(np.float32)), paper_policy.predict(x), rtol=0, atol=1e-4)


def test_metadata_travels(paper_policy_file, tmp_path):
    model = onnx.load(str(export_policy(paper_policy_file, tmp_path / "policy.onnx")))
    props = {p.key: p.value for p in model.metadata_props}
    meta = read_policy_file(paper_policy_file).metadata
    assert json.loads(props["feature_names"]) == meta["feature_names"]
    assert json.loads(props["params"]) == meta["params"]
    assert json.loads(props["input_range"]) == meta["input_range"]
    assert props["source_sha256"] == read_policy_file(paper_policy_file).sha256
    assert json.loads(props["output"])["unit"] == "kW"
    assert model.producer_name == "hvacil"


@pytest.mark.e2e
def test_export_command(paper_policy_file, tmp_path, capsys):
    out = tmp_path / "deployed.onnx"
    assert main(["export", "--model", str(paper_policy_file), "--out", str(out)]) == 0
    line = capsys.readouterr().out
    assert "checked with onnxruntime: max |difference|" in line and out.exists()
    assert load_policy(paper_policy_file).predict(np.zeros((1, 4))).shape == (1,)
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04junk")
    assert main(["export", "--model", str(tmp_path / "junk.npz"), "--out", str(tmp_path / "j.onnx")]) == 2
    assert "junk.npz: not an hvacil policy file" in capsys.readouterr().err
    assert not (tmp_path / "j.onnx").exists()
    with pytest.raises(DataError, match="file not found"):
        export_policy(tmp_path / "none.npz", tmp_path / "none.onnx")


def test_an_ensemble_exports_as_one_network(tmp_path):
    from hvacil.learning.network import MLPPolicy, TrainingSettings
    from hvacil.params import PAPER

    rng = np.random.default_rng(2)
    x = rng.normal(size=(240, 4)) * [5, 2, 1, 7] + [0, 19, 2.5, 11.5]
    y = np.maximum(0.0, 0.3 * (19 - x[:, 1]) - 0.1 * x[:, 0])
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=5, members=3, hidden_sizes=(10, 10))).fit(
        x, y, groups=np.repeat(np.arange(10), 24), params=PAPER)
    path = export_policy(policy.save(tmp_path / "ensemble.npz"), tmp_path / "ensemble.onnx")
    np.testing.assert_allclose(_run(path, x), policy.predict(x), rtol=1e-9, atol=1e-9)
