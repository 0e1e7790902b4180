"""The command-line contract, generated: every subcommand given bad arguments or bad files ends with one line
``hvacil: error: ...`` on standard error and exit status 2 (bad input) or 1 (the system refused), never a
traceback or an internal error; and the readers, fuzzed, raise a typed hvacil error or return exactly the valid
input."""

import io
import re
import json
import os
import string
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hvacil.cli import build_parser, main
from hvacil.data import read_price_csv, read_temperature_csv
from hvacil.errors import HvacilError
from hvacil.params import read_parameters
from hvacil.policy.file import read_policy_file

COMMANDS = ("solve", "alpha-sweep", "reproduce", "label", "train", "evaluate", "fit-zone", "export", "serve",
            "compare", "stress")
#: Options that name an input file, per command, and what each needs to be valid.
FILE_OPTIONS = {"--temperature": "csv", "--prices": "csv", "--params": "toml", "--model": "npz", "--data": "parquet",
                "--log": "csv", "--scenario-file": "toml", "--token-file": "text"}
BAD_VALUES = ["", "nan", "inf", "-inf", "-1", "0", "1e400", "abc", "1,5", "2017-13-45", "-", "--", "😀", "1" * 400]


def _options(command: str) -> dict:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    return {opt: a for a in sub._actions for opt in a.option_strings if opt.startswith("--") and opt != "--help"}


def _required(command: str) -> list[str]:
    base = {"train": ["--data", "DATA"], "evaluate": ["--model", "MODEL"], "fit-zone": ["--log", "LOG"],
            "export": ["--model", "MODEL"], "serve": ["--model", "MODEL"], "solve": ["--date", "2017-01-15"]}
    return base.get(command, [])


def _out(command: str) -> list[str]:
    names = {"train": "OUT/p.npz", "fit-zone": "OUT/z.toml", "label": "OUT/x.parquet", "export": "OUT/p.onnx",
             "reproduce": "OUT/r", "evaluate": "OUT/e", "compare": "OUT/c", "alpha-sweep": "OUT/a",
             "stress": "OUT/s"}
    return ["--out", names[command]] if command in names else []


@pytest.fixture(scope="module", autouse=True)
def _in_scratch_folder(tmp_path_factory):
    """Generated values can be valid relative paths (``--cache-dir nan``): let them land in a scratch folder."""
    before = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    yield
    os.chdir(before)


@pytest.fixture(scope="module")
def garbage(tmp_path_factory):
    folder = tmp_path_factory.mktemp("garbage")
    (folder / "text.csv").write_text("timestamp,outdoor_temp_c\n2017-01-01,hot\n")
    (folder / "bytes.bin").write_bytes(bytes(range(256)) * 4)
    (folder / "empty").write_bytes(b"")
    return folder


def _fill(argv: list[str], folder: Path) -> list[str]:
    mapping = {"DATA": folder / "bytes.bin", "MODEL": folder / "bytes.bin", "LOG": folder / "text.csv",
               "OUT": folder / "out"}
    out = []
    for a in argv:
        head = a.split("/", 1)[0]
        out.append(str(mapping[head]) + (a[len(head):] if head == "OUT" else "") if head in mapping else a)
    return out


def _check_contract(argv, capsys, valid_ok: bool = False):
    rc = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert "Traceback" not in captured.err, argv
    if valid_ok and rc == 0:
        return  # the generated value happened to be valid for this option
    assert rc in (1, 2), (argv, rc, captured.err[-500:])
    assert err and err[-1].startswith("hvacil: error: "), (argv, captured.err[-500:])
    assert "internal error" not in captured.err, (argv, captured.err[-500:])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(COMMANDS), data=st.data())
def test_bad_option_values_end_in_one_line(command, data, garbage, capsys, monkeypatch):
    monkeypatch.delenv("HVACIL_TOKEN", raising=False)
    options = [o for o, a in _options(command).items() if a.nargs != 0 and o not in ("--out", "--log-level")
               and not getattr(a, "choices", None)]
    option = data.draw(st.sampled_from(options), label="option")
    value = data.draw(st.sampled_from(BAD_VALUES) | st.text(string.printable, min_size=1, max_size=12), label="value")
    action = _options(command)[option]
    argv = [command, *_fill(_required(command), garbage)]
    if option in argv:
        i = argv.index(option)
        argv = argv[:i] + argv[i + 2:]
    argv += [f"{option}={value}"]
    # If the value happens to be valid, the run must still stop before real work: an output it cannot write
    # (checked after the arguments, before any work) ends it.
    out_kind = {"reproduce": "folder", "evaluate": "folder", "compare": "folder", "alpha-sweep": "folder",
                "stress": "folder",
                "label": "file", "train": "file", "fit-zone": "file", "export": "file"}.get(command)
    if out_kind:
        argv += ["--out", str(garbage / "text.csv") if out_kind == "folder" else str(garbage)]
    if action.type is None and option not in FILE_OPTIONS and option not in ("--city", "--controller",
                                                                              "--scheduler", "--host",
                                                                              "--scenario"):
        return  # a free-text option (e.g. a path to create): any text is a value, not an error
    if option == "--city":
        argv += ["--temperature", str(garbage / "text.csv"), "--prices", str(garbage / "text.csv")]
    _check_contract(argv, capsys, valid_ok=command == "solve")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(COMMANDS), option=st.sampled_from(sorted(FILE_OPTIONS)),
       content=st.binary(max_size=300) | st.text(max_size=300).map(str.encode), data=st.data())
def test_bad_input_files_end_in_one_line(command, option, content, data, garbage, capsys, monkeypatch,
                                        tmp_path_factory):
    if option not in _options(command):
        return
    monkeypatch.setenv("HVACIL_TOKEN", "contract-token-0123456789")
    folder = tmp_path_factory.mktemp("f")
    path = folder / "input"
    kind = data.draw(st.sampled_from(["content", "folder", "missing"]), label="kind")
    if kind == "content":
        path.write_bytes(content)
    elif kind == "folder":
        path.mkdir()
    argv = [command, *_fill(_required(command) + _out(command), garbage)]
    if option in argv:
        i = argv.index(option)
        argv = argv[:i] + argv[i + 2:]
    argv += [option, str(path)]
    if option == "--temperature":
        argv += ["--prices", str(garbage / "text.csv")]
    if option == "--prices":
        argv += ["--temperature", str(garbage / "text.csv")]
    _check_contract(argv, capsys)


def test_unknown_options_and_commands(capsys):
    for argv in (["nosuch"], ["solve", "--no-such-option"], ["reproduce", "extra-positional"], []):
        _check_contract(argv, capsys)


# --------------------------------------------------------------------------- readers, fuzzed

HOURS = pd.date_range("2019-01-01 05:00", periods=24 * 9, freq="h", tz="UTC")


@settings(max_examples=40, deadline=None)
@given(values=st.lists(st.floats(-40, 40, allow_nan=False).map(lambda v: round(v, 3)), min_size=24 * 9,
                       max_size=24 * 9))
def test_a_valid_temperature_file_is_read_exactly(values, tmp_path_factory):
    path = tmp_path_factory.mktemp("t") / "t.csv"
    pd.DataFrame({"timestamp": HOURS.tz_convert("-05:00").strftime("%Y-%m-%dT%H:%M:%S-05:00"),
                  "outdoor_temp_c": [repr(v) for v in values]}).to_csv(path, index=False)
    series = read_temperature_csv(path)
    np.testing.assert_array_equal(series.values.to_numpy(), np.array(values))
    assert (series.values.index == HOURS).all()


@settings(max_examples=40, deadline=None)
@given(base=st.floats(10, 200), spread=st.floats(0, 50),
       noise=st.lists(st.floats(-1, 1), min_size=24 * 9, max_size=24 * 9),
       negative=st.lists(st.booleans(), min_size=24 * 9, max_size=24 * 9))
def test_a_valid_price_file_is_read_exactly_negative_hours_included(base, spread, noise, negative, tmp_path_factory):
    usd = np.round(base + spread * np.array(noise), 2)
    usd = np.where(np.array(negative) & (np.arange(usd.size) % 5 == 0), -usd / 4, usd)
    if np.median(usd) < 5:
        return  # the unit check's domain: covered by its own tests
    path = tmp_path_factory.mktemp("p") / "p.csv"
    pd.DataFrame({"timestamp": HOURS.strftime("%Y-%m-%dT%H:%M:%SZ"), "price_usd_per_mwh": usd}).to_csv(path,
                                                                                                       index=False)
    np.testing.assert_allclose(read_price_csv(path).values.to_numpy(), usd / 10.0, rtol=0, atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(text=st.text(max_size=400), lines=st.lists(st.text(string.printable, max_size=40), max_size=6))
def test_garbage_csv_is_a_typed_error(text, lines, tmp_path_factory):
    folder = tmp_path_factory.mktemp("g")
    for i, body in enumerate((text, "timestamp,price_usd_per_mwh\n" + "\n".join(lines),
                              "timestamp,outdoor_temp_c\n" + "\n".join(lines))):
        path = folder / f"{i}.csv"
        path.write_text(body, encoding="utf-8")
        data_lines = [line for line in body.splitlines()[1:] if line.strip()]
        for reader in (read_price_csv, read_temperature_csv):
            try:
                series = reader(path)
            except HvacilError as exc:  # typed, and it says which file and what in it
                assert str(exc).startswith(str(path)), str(exc)
                assert re.search(r"line \d+|column|header|empty|UTF-8|no data|timestamp|hour", str(exc)), str(exc)
            else:  # garbage that happens to be a valid file: every value read is finite and one per data line
                values = series.values.to_numpy()
                assert np.isfinite(values).all() and 0 < len(values) <= len(data_lines)


@settings(max_examples=80, deadline=None)
@given(doc=st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=8),
                        lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner,
                                                                                    max_size=4), max_leaves=12),
       section=st.sampled_from(["zone", "comfort", "objective", "horizon", "equipment", "other"]))
def test_garbage_parameter_files_are_a_typed_error(doc, section, tmp_path_factory):
    from hvacil.params import PAPER, to_toml

    def toml_value(v):
        return json.dumps(v) if isinstance(v, (str, bool, int)) else ("nan" if v != v else repr(v)) \
            if isinstance(v, float) else json.dumps(str(v))

    path = tmp_path_factory.mktemp("toml") / "p.toml"
    base = to_toml(PAPER)
    extra = f"\n[{section}_x]\nvalue = {toml_value(doc)}\n" if not isinstance(doc, dict) else \
        f"\n[{section}]\n" + "\n".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in doc.items())
    path.write_text(base + extra)
    try:
        params = read_parameters(path)
    except HvacilError as exc:  # typed, naming the file and the section or key at fault
        message = str(exc)
        assert str(path) in message or f"{section}" in message, message
    else:  # accepted: then it is a valid parameter set, and it round-trips exactly through TOML
        again = tmp_path_factory.mktemp("toml") / "again.toml"
        again.write_text(to_toml(params))
        assert read_parameters(again) == params


@settings(max_examples=60, deadline=None)
@given(arrays=st.dictionaries(st.sampled_from(["weight_0", "bias_0", "weight_1", "bias_1", "metadata", "x"]),
                              st.sampled_from([np.zeros((4, 3)), np.zeros(3), np.array("{}"), np.array([np.nan]),
                                               np.ones((3, 1)), np.array('{"format": "hvacil-policy-1"}')]),
                              max_size=6))
def test_garbage_policy_files_are_a_typed_error(arrays, tmp_path_factory):
    path = tmp_path_factory.mktemp("npz") / "p.npz"
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(buffer.getvalue())
    try:
        read_policy_file(path)
    except HvacilError as exc:  # typed, and it names the file
        assert str(exc).startswith(f"{path}: "), str(exc)
    else:  # none of these arrays makes a policy: no metadata holds feature names and scaling
        raise AssertionError(f"{sorted(arrays)} was read as a policy")
