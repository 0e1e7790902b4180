"""Every case of the bad-input audit: a typed error naming file, line, field, value and what is allowed, or an
explicit reported choice; never silent, never a traceback."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hvacil.cli import main
from hvacil.data import packaged_path, parse_months
from hvacil.errors import DataError
from hvacil.files import replaced_folder
from hvacil.params import PAPER, to_toml

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Bad variants of the packaged Detroit 2010 temperatures and Michigan prices."""
    folder = tmp_path_factory.mktemp("bad")
    prices = pd.read_csv(packaged_path("prices"), comment="#")
    temps = pd.read_csv(packaged_path("detroit_2010"), comment="#")
    out = {"temps": packaged_path("detroit_2010"), "prices": packaged_path("prices")}

    def write(name, frame, **kwargs):
        frame.to_csv(folder / name, index=False, **kwargs)
        out[name] = folder / name

    write("cents.csv", prices.assign(price_usd_per_mwh=prices.price_usd_per_mwh / 10))
    one = prices.copy()
    feb = one.timestamp.str.startswith("2019-02")
    one.loc[feb, "price_usd_per_mwh"] /= 1000
    write("one_month_kwh.csv", one)
    negative = prices.copy()
    negative.loc[negative.index % 7 == 0, "price_usd_per_mwh"] = -35.0  # negative hours are real, not an error
    write("negative.csv", negative)
    january = temps[temps.timestamp.str.startswith("2010-01")]
    write("fahrenheit.csv", january.assign(outdoor_temp_c=january.outdoor_temp_c * 1.8 + 32))
    dup = temps.copy()
    dup["second"] = dup.outdoor_temp_c + 3
    write("dup.csv", dup.rename(columns={"second": "outdoor_temp_c"}))
    write("semicolon.csv", temps, sep=";", decimal=",")
    write("july.csv", temps[temps.timestamp.str.startswith("2010-07")])
    for name, header in (("header_t.csv", "timestamp,outdoor_temp_c"), ("header_p.csv", "timestamp,price_usd_per_mwh")):
        (folder / name).write_text(header + "\n")
        out[name] = folder / name
    base = to_toml(PAPER)
    for name, text in (("latin1.toml", (base + "# f\u00fcr\n").encode("latin-1")),
                       ("absurd.toml", base.replace("lower_c = 19.0", "lower_c = -300.0").encode()),
                       ("huge.toml", base.replace("upper_c = 24.0", "upper_c = 1e300").encode()),
                       ("h12.toml", base.replace("hours = 24", "hours = 12").encode())):
        (folder / name).write_bytes(text)
        out[name] = folder / name
    head = '[scenario]\nname = "mine"\ndescription = "x"\nprice = "time-of-use"\n'
    for name, extra in (("scen_str.toml", 'peak_start_hour = "17"\n'),
                        ("scen_nan.toml", "peak_adder_cents_per_kwh = nan\n"),
                        ("scen_frac.toml", "peak_start_hour = 17.5\n")):
        (folder / name).write_text(head + extra + base)
        out[name] = folder / name
    out["folder"] = folder
    return out


def _err(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    return err.splitlines()[-1] if err else ""


def _solve(files, temperature, prices, *extra):
    return ["solve", "--temperature", str(files[temperature]), "--prices", str(files[prices]), "--price-year", "2019",
            "--date", "2010-01-15", *extra]


@pytest.mark.parametrize("prices, message", [
    ("cents.csv", r"cents.csv, field price_usd_per_mwh: month 2019-01 has a median price of 2\.\d+ \$/MWh; allowed: a "
                  r"monthly median of at least 5 \$/MWh \(it looks like cents/kWh: multiply by 10; 24 months checked"),
    ("one_month_kwh.csv", r"one_month_kwh.csv, field price_usd_per_mwh: month 2019-02 has a median price of 0\.0\d+ "
                          r"\$/MWh.*looks like \$/kWh: multiply by 1000"),
    ("header_p.csv", r"header_p.csv: header only, no data rows"),
])
def test_prices_in_the_wrong_unit_are_refused_per_month(files, capsys, prices, message):
    import re

    assert main(_solve(files, "temps", prices)) == 2
    assert re.search(message, _err(capsys))


def test_the_price_check_is_an_explicit_choice_and_negative_prices_pass(files, capsys):
    assert main(_solve(files, "temps", "cents.csv", "--skip-plausibility-checks", "--format", "json")) == 0
    assert main(_solve(files, "temps", "negative.csv", "--format", "json")) == 0
    capsys.readouterr()


@pytest.mark.parametrize("temperature, message", [
    ("fahrenheit.csv", r"fahrenheit.csv: the 1 selected days average \d+\.\d °C outdoors, above the comfort band's "
                       r"top \(24 °C\): nothing to heat. Is the file in °F\?"),
    ("dup.csv", r"dup.csv, line 1: column\(s\) outdoor_temp_c appear more than once"),
    ("header_t.csv", r"header_t.csv: header only, no data rows"),
    ("semicolon.csv", r"semicolon.csv, line 1: missing column\(s\) timestamp, outdoor_temp_c; found: "
                      r"timestamp;outdoor_temp_c; the header is separated by ';'"),
])
def test_temperature_files_that_lie_are_refused(files, capsys, temperature, message):
    import re

    assert main(_solve(files, temperature, "prices")) == 2
    assert re.search(message, _err(capsys))


def test_a_folder_given_as_a_file(files, capsys):
    assert main(_solve(files, "folder", "prices")) == 2
    assert _err(capsys).endswith(": is a folder; expected a CSV file")


@pytest.mark.parametrize("name, message", [
    ("latin1.toml", r"latin1.toml: the parameter file is not UTF-8 text \(byte \d+: invalid start byte\)"),
    ("absurd.toml", r"absurd.toml: \[comfort\]: comfort.lower_c=-300.0 is out of range; allowed: -100 to 200"),
    ("huge.toml", r"huge.toml: \[comfort\]: comfort.upper_c=1e\+300 is out of range"),
])
def test_parameter_files(files, capsys, name, message):
    import re

    assert main(["solve", "--params", str(files[name]), "--date", "2017-01-15"]) == 2
    assert re.search(message, _err(capsys))


@pytest.mark.parametrize("name, message", [
    ("scen_str.toml", r"scenario.peak_start_hour='17'; allowed: a whole hour 0-24 \(an integer\)"),
    ("scen_nan.toml", r"scenario.peak_adder_cents_per_kwh=nan; allowed: a finite number >= 0"),
    ("scen_frac.toml", r"scenario.peak_start_hour=17.5; allowed: a whole hour"),
])
def test_scenario_files_are_checked_before_any_work(files, capsys, name, message):
    import re

    start = time.perf_counter()
    assert main(["compare", "--scenario-file", str(files[name]), "--out", str(files["folder"] / "cmp")]) == 2
    assert re.search(message, _err(capsys))
    assert time.perf_counter() - start < 20  # refused up front, not after the default scenarios ran


def test_left_out_days_are_reported_and_the_month_filter_is_an_option(tmp_path, capsys):
    out = tmp_path / "x.parquet"
    assert main(["label", "--start", "2017-01-01", "--end", "2017-11-28", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "days: 240 selected; 92 days of months 6, 7, 8 left out (--months to choose)" in captured.err
    assert "labelled 240 days" in captured.out
    assert main(["label", "--start", "2017-06-01", "--end", "2017-06-30", "--months", "all", "--out", str(out),
                 "--quiet"]) == 0
    assert "labelled 30 days" in capsys.readouterr().out
    assert parse_months("1-5,9-12") == (1, 2, 3, 4, 5, 9, 10, 11, 12)
    with pytest.raises(DataError, match=r"--months '13': '13' is out of range"):
        parse_months("13")
    assert main(["label", "--months", "1-3,x", "--out", str(out)]) == 2
    assert "argument --months: '1-3,x': 'x' is not a month or range" in _err(capsys)


def test_user_files_report_trimmed_hours_and_summer_days(files, tmp_path, capsys):
    out = tmp_path / "x.parquet"
    assert main(["label", "--temperature", str(files["temps"]), "--prices", str(files["prices"]), "--price-year",
                 "2019", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "temperature hours and 0 price hours outside full EST days trimmed" in err
    assert "days of June, July, August left out (--months to choose)" in err
    assert main(["label", "--temperature", str(files["july.csv"]), "--prices", str(files["prices"]),
                 "--price-year", "2019", "--out", str(out)]) == 2
    assert "no complete day in the selected period (30 day(s) left out by the month filter: --months all keeps them)" \
        in _err(capsys)  # July 2010 in UTC: 30 full EST days


def test_the_alpha_sweep_follows_the_horizon_and_shows_no_paper_values_beside_another_day(files, tmp_path, capsys):
    assert main(["alpha-sweep", "--params", str(files["h12.toml"]), "--alpha", "4", "--out", str(tmp_path)]) == 0
    table = capsys.readouterr().out
    assert "indoor temperature of slots 2..12" in table
    assert "| 4 | 7.2 |" in table and table.count("| — | — |") == 1


def test_the_last_packaged_day_is_named(capsys):
    assert main(["solve", "--date", "2017-11-29"]) == 2
    assert _err(capsys) == ("hvacil: error: no packaged day 2017-11-29; the packaged data hold the full EST days "
                            "2010-01-02..2011-01-03 and 2016-12-01..2017-11-28 (a day runs 00:00-24:00 EST; the "
                            "files' first and last days are partial)")


@pytest.mark.parametrize("argv, message", [
    (["label", "--workers", "-3", "--out", "x.parquet"], "argument --workers: '-3'; allowed: an integer >= 1"),
    (["label", "--node-limit", "0", "--out", "x.parquet"], "argument --node-limit: '0'; allowed: an integer >= 1"),
    (["learning-curve", "--node-limit", "-5"], "argument --node-limit: '-5'; allowed: an integer >= 1"),
    (["compare", "--workers", "0"], "argument --workers: '0'; allowed: an integer >= 1"),
    (["train", "--data", "d", "--out", "p.npz", "--learning-rate", "0"], "argument --learning-rate: '0'; allowed: "
                                                                         "a number > 0"),
    (["compare", "--dagger-iterations", "-1"], "argument --dagger-iterations: '-1'; allowed: an integer >= 0"),
    (["train", "--data", "d", "--out", "p.npz", "--epochs", "nan"], "argument --epochs: 'nan'; allowed: an integer"),
    (["solve", "--date", "2017-01-15", "--initial-temp", "-300"], "argument --initial-temp: '-300'; allowed: a "
                                                                 "number >= -90 and <= 80 [°C]"),
    (["solve", "--date", "2017-01-15", "--time-limit", "inf"], "argument --time-limit: 'inf'; allowed: a number > 0"),
    (["alpha-sweep", "--alpha", "-1"], "argument --alpha: '-1'; allowed: a number > 0"),
    (["solve", "--date", "2017-02-30"], "argument --date: '2017-02-30' is not a date; allowed: YYYY-MM-DD"),
])
def test_numbers_on_the_command_line_are_checked_as_typed(capsys, argv, message):
    assert main(argv) == 2
    err = _err(capsys)
    assert err.startswith("hvacil: error: hvacil ") and message in err
    assert len(capsys.readouterr().err.splitlines()) == 0


def test_outputs_are_checked_before_any_work(tmp_path, capsys):
    a_file = tmp_path / "taken"
    a_file.write_text("mine")
    start = time.perf_counter()
    assert main(["reproduce", "--out", str(a_file)]) == 2
    assert _err(capsys) == f"hvacil: error: --out {a_file} is a file; give a folder (it is created if missing)"
    assert time.perf_counter() - start < 10 and a_file.read_text() == "mine"
    assert main(["label", "--out", str(tmp_path), "--start", "2010-01-02", "--end", "2010-01-03"]) == 2
    assert _err(capsys) == f"hvacil: error: --out {tmp_path} is a folder; give a file name"
    assert main(["label", "--out", str(a_file / "x.parquet")]) == 2
    assert f"{a_file} is a file, so {a_file / 'x.parquet'} cannot be created" in _err(capsys)


def test_a_folder_of_outputs_is_swapped_in_whole(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "results.json").write_text("old run")
    (out / "notes.txt").write_text("the user's own")
    with pytest.raises(KeyboardInterrupt):
        with replaced_folder(out) as stage:
            (stage / "results.json").write_text("new run, interrupted")
            raise KeyboardInterrupt
    assert (out / "results.json").read_text() == "old run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # no staging folder left
    with replaced_folder(out) as stage:
        (stage / "results.json").write_text("new run")
        (stage / "figures").mkdir()
    assert (out / "results.json").read_text() == "new run"
    assert (out / "notes.txt").read_text() == "the user's own"  # carried over, not lost
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
    assert oct(out.stat().st_mode & 0o777) != "0o700"  # the umask's mode, not mkdtemp's private one


def _packaged_parquet(tmp_path, change):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from hvacil import load_default_train_days
    from hvacil.learning.labelling import label_days

    path = label_days(list(load_default_train_days())[:2], PAPER, progress=False).save(tmp_path / "ok.parquet")
    table = pq.read_table(path)
    table = change(pa, table)
    pq.write_table(table, tmp_path / "bad.parquet")
    return tmp_path / "bad.parquet"


@pytest.mark.parametrize("change, message", [
    (lambda pa, t: t.slice(0, 0), "bad.parquet: the data set has no rows"),
    (lambda pa, t: t.set_column(t.schema.get_field_index("power_kw"), "power_kw",
                                pa.array([float("nan")] * t.num_rows)), r"bad.parquet: row 1 has label power_kw=nan"),
    (lambda pa, t: t.replace_schema_metadata({b"hvacil": b"{broken"}), "bad.parquet: the data set's hvacil metadata "
                                                                      "is damaged"),
])
def test_damaged_data_sets_are_refused_by_name(tmp_path, capsys, change, message):
    path = _packaged_parquet(tmp_path, change)
    assert main(["train", "--data", str(path), "--out", str(tmp_path / "p.npz")]) == 2
    assert message in _err(capsys)
    assert main(["train", "--data", str(tmp_path), "--out", str(tmp_path / "p.npz")]) == 2
    assert "is a folder; expected a data set file written by 'hvacil label'" in _err(capsys)


def test_a_full_disk_keeps_the_old_file_and_says_so(tmp_path, capsys, monkeypatch):
    import errno

    import pyarrow.parquet as pq

    out = tmp_path / "x.parquet"
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-03", "--out", str(out), "--quiet"]) == 0
    before = out.read_bytes()
    capsys.readouterr()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pq, "write_table", full)
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-04", "--out", str(out), "--quiet"]) == 1
    assert _err(capsys) == "hvacil: error: No space left on device"
    assert out.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["x.parquet"]


def test_a_closed_stdout_ends_quietly():
    script = ("import subprocess, sys\n"
              "p = subprocess.Popen([sys.executable, '-m', 'hvacil', 'solve', '--date', '2017-01-15'],"
              " stdout=subprocess.PIPE, stderr=subprocess.PIPE)\n"
              "p.stdout.readline(); p.stdout.close()\n"
              "err = p.stderr.read().decode(); p.wait()\n"
              "print(p.returncode, repr(err))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    rc, err = out.stdout.split(" ", 1)
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert rc in ("0", "1")


def test_ctrl_c_during_reproduce_stops_cleanly_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    process = subprocess.Popen([sys.executable, "-m", "hvacil", "reproduce", "--out", str(out), "--quiet"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6)  # inside the work (labelling or training)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["hvacil: interrupted; files already written are complete, none is "
                                        "half-written"]
    assert not out.exists() and os.listdir(tmp_path) == []


def test_ctrl_c_that_passed_through_execd_code_still_ends_python_m_with_130(tmp_path):
    """CPython ends a ``python -m`` run by SIGINT, whatever it returned, when a KeyboardInterrupt left code run by
    ``exec`` (a dataclass's generated methods while torch imports, as a Ctrl-C at the wrong moment does)."""
    (tmp_path / "sitecustomize.py").write_text("import hvacil.cli.commands as commands\n"
                                               "commands.cmd_solve = lambda args: exec('raise KeyboardInterrupt')\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    out = subprocess.run([sys.executable, "-m", "hvacil", "solve", "--date", "2017-01-10"], capture_output=True,
                         text=True, timeout=120, env=env)
    assert out.returncode == 130, out.stderr
    assert out.stderr.strip().splitlines() == ["hvacil: interrupted; files already written are complete, none is "
                                               "half-written"]


def test_ctrl_c_leaves_no_traceback_from_a_librarys_clean_up_at_exit():
    """A Dask LocalCluster stopped while its workers start fails in Dask's own atexit hook; after the interrupt
    line nothing else is printed (the hook's failure is simulated: the real one depends on the moment)."""
    script = (
        "import atexit, sys\n"
        "import hvacil.cli as cli\n"
        "import hvacil.cli.commands as commands\n"
        "def interrupted(args):\n"
        "    raise KeyboardInterrupt\n"
        "def failing_clean_up():\n"
        "    raise AssertionError('Status.init')\n"
        "atexit.register(failing_clean_up)\n"
        "commands.cmd_solve = interrupted\n"
        "sys.exit(cli.main(['solve', '--date', '2017-01-10']))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 130
    assert out.stderr.strip().splitlines() == ["hvacil: interrupted; files already written are complete, none is "
                                               "half-written"]


def test_policy_metadata_forecast_is_recorded(tmp_path):
    from hvacil import load_default_train_days
    from hvacil.experiments.reproduce import train_policy
    from hvacil.forecasts import forecast_model
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings, load_policy

    data = label_days(list(load_default_train_days())[:3], PAPER, feature_set="prices+forecast",
                      forecast=forecast_model("boptest-low"), progress=False)
    assert data.forecast == "boptest-low"
    path = train_policy(data, TrainingSettings(max_epochs=2)).save(tmp_path / "p.npz")
    assert load_policy(path).forecast == "boptest-low"
    assert json.loads(str(np.load(path)["metadata"]))["forecast"] == "boptest-low"


def test_a_tokenizer_error_is_one_clean_line(tmp_path, capsys):
    bad = tmp_path / "ragged.csv"
    bad.write_text("timestamp\n" + "2019-01-01T00:00:00Z\n" * 3 + "a,b,c,d\n")
    assert main(["solve", "--date", "2019-01-01", "--temperature", str(bad), "--prices", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("Expected 1 fields in line 5, saw 4"), err


def test_no_command_writes_over_its_own_input(tmp_path, capsys, monkeypatch):
    """fit-zone once turned its own log into TOML: an output that is an input (same file, via '..', via a symlink,
    a file written beside the output, a file a folder output replaces) is refused before any work, naming both."""
    monkeypatch.chdir(tmp_path)
    log = tmp_path / "h.csv"
    log.write_text("timestamp,indoor_temp_c,outdoor_temp_c,heat_kw\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "link.csv").symlink_to(log)
    (tmp_path / "h_fit.json").write_text("{}")
    out = tmp_path / "out"
    out.mkdir()
    (out / "alpha_sweep.csv").write_text("x")
    cases = [(["fit-zone", "--log", "h.csv", "--out", "h.csv"], "--out h.csv: this run writes h.csv, which is the "
              "--log file h.csv it reads"),
             (["fit-zone", "--log", "h.csv", "--out", "sub/../h.csv"], "--out sub/../h.csv: this run writes "
              "sub/../h.csv, which is the --log file h.csv"),
             (["fit-zone", "--log", "link.csv", "--out", "h.csv"], "which is the --log file link.csv"),
             (["fit-zone", "--log", "h_fit.json", "--out", "h.toml"], "--out h.toml: this run writes h_fit.json, "
              "which is the --log file h_fit.json"),
             (["alpha-sweep", "--params", "out/alpha_sweep.csv", "--out", "out"], "--out out: this run writes "
              "out/alpha_sweep.csv, which is the --params file out/alpha_sweep.csv")]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.startswith("hvacil: error: ") and message in err, err
        assert err.endswith("a run never writes over its own input: give another output"), err
    assert log.read_text() == "timestamp,indoor_temp_c,outdoor_temp_c,heat_kw\n"  # untouched
    assert (out / "alpha_sweep.csv").read_text() == "x" and not (tmp_path / "h.toml").exists()


PLUGIN = '''
import sys

class Controller:
    forecast = None

    def __init__(self, params):
        self.name = "mine"

    def reset(self, context):
        {reset}

    def decide(self, observation):
        {decide}
'''


@pytest.mark.parametrize("reset, decide, message", [
    ("pass", "sys.exit(0)", "decide raised SystemExit: 0"),
    ("pass", "raise KeyError('boom')", "decide raised KeyError: 'boom'"),
    ("raise RuntimeError('no day for me')", "return 1.0", "raised RuntimeError: no day for me"),
    ("pass", "return '5'", "returned '5' (str); allowed: a number, the power [kW]"),
    ("pass", "return True", "returned True (bool); allowed: a number, the power [kW]"),
    ("pass", "return None", "returned None (NoneType); allowed: a number, the power [kW]"),
    ("pass", "return (1.0, 2.0)", "returned (1.0, 2.0); allowed: a power [kW], or (power, info) with info a dict"),
    ("pass", "return float('nan')", "returned power nan; allowed: a finite number [kW]"),
    ("pass", "observation.state[0] = 700.0\n        return 0.0", "decide raised ValueError: assignment destination "
     "is read-only"),
])
def test_a_faulty_user_controller_is_named_with_its_day_and_step(tmp_path, capsys, reset, decide, message):
    """A user's controller that exits, raises, returns what is not a power or writes into the plant's state ends
    evaluate with one line naming it, the day and the step, exit status 2 (the user's code is bad input)."""
    path = tmp_path / "mine.py"
    path.write_text(PLUGIN.format(reset=reset, decide=decide))
    out = tmp_path / "out"
    assert main(["evaluate", "--controllers", f"{path}:Controller", "--start", "2017-01-02", "--end", "2017-01-02",
                 "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    where = "on 2017-01-02, reset" if reset != "pass" else "on 2017-01-02 step 0"
    assert err[-1] == f"hvacil: error: controller 'mine' ({path}:Controller) {where}: {message}", err
    assert not out.exists()


def test_a_user_controller_that_exits_on_import_or_is_slow_is_refused(tmp_path, capsys):
    exits = tmp_path / "exits.py"
    exits.write_text("import sys\nsys.exit(0)\n")
    assert main(["evaluate", "--controllers", f"{exits}:Nope", "--out", str(tmp_path / "o")]) == 2
    assert "importing " in capsys.readouterr().err and not (tmp_path / "o").exists()
    slow = tmp_path / "slow.py"
    slow.write_text(PLUGIN.format(reset="pass", decide="import time; time.sleep(0.05)\n        return 0.0"))
    assert main(["evaluate", "--controllers", f"{slow}:Controller", "--decision-time-limit", "0.01", "--start",
                 "2017-01-02", "--end", "2017-01-02", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("hvacil: error: controller 'mine'") and "step 0: decide took" in err
    assert err.endswith("allowed: at most 0.01 s")


def test_compare_tries_a_user_controller_before_it_trains(tmp_path, capsys):
    path = tmp_path / "mine.py"
    path.write_text(PLUGIN.format(reset="pass", decide="return 'x'"))
    start = __import__("time").perf_counter()
    assert main(["compare", "--scenario", "paper", "--controller", f"{path}:Controller", "--out",
                 str(tmp_path / "c"), "--quiet"]) == 2
    assert __import__("time").perf_counter() - start < 20  # no labelling or training ran first
    assert "step 0: returned 'x' (str)" in capsys.readouterr().err


def test_quiet_is_not_silent_about_the_data(tmp_path, capsys):
    """--quiet silences progress; what the selection did to the data (the months left out) is still said."""
    assert main(["label", "--start", "2017-05-30", "--end", "2017-06-02", "--months", "1-5", "--out",
                 str(tmp_path / "d.parquet"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "days: 2 selected; 2 days of months 6, 7, 8, 9, 10, 11, 12 left out (--months to choose)" in err, err


def test_options_that_would_be_ignored_are_refused(tmp_path, capsys):
    assert main(["label", "--features", "paper", "--forecast", "gaussian", "--out", str(tmp_path / "d.parquet")]) == 2
    assert capsys.readouterr().err.strip() == ("hvacil: error: --forecast gaussian: the 'paper' features use no "
                                               "forecast; leave --forecast out (it is for --features prices+forecast)")
    log = tmp_path / "h.csv"
    lines = ["timestamp,indoor_temp_c,outdoor_temp_c,heat_kw"]
    for k in range(24 * 4 * 5):  # five days at 15 minutes, heating at up to 6 kW
        lines.append(f"{(pd.Timestamp('2017-01-01T00:00-05:00') + pd.Timedelta(minutes=15 * k)).isoformat()},"
                     f"{19 + (k % 7) * 0.1:.2f},{-5 + (k % 11) * 0.3:.2f},{6.0 * (k % 3 == 0):.1f}")
    log.write_text("\n".join(lines) + "\n")
    assert main(["fit-zone", "--log", str(log), "--out", str(tmp_path / "h.toml"), "--max-power-kw", "0.5"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"hvacil: error: {log}: the log heats at up to 6 kW") and "max_power_kw=0.5" in err, err
    assert not (tmp_path / "h.toml").exists()


def test_fahrenheit_in_a_celsius_column_is_caught(tmp_path, capsys, test_days):
    """A January read in °F as °C (mean about 20 "°C") is warned about; a building log whose outdoor column is in °F
    is refused before a fit that would give the house a mass of thousands of kWh/K."""
    from hvacil.units import celsius_to_fahrenheit

    hours = pd.date_range("2017-01-01T00:00-05:00", periods=24 * 31, freq="h")
    january = celsius_to_fahrenheit(np.concatenate([d.outdoor_temp_c for d in list(test_days)[:31]]))
    january += 21.0 - january[24 * 9:24 * 10].mean()  # a winter day of 21 °F on average, as in the audit
    path = tmp_path / "t.csv"
    path.write_text("timestamp,outdoor_temp_c\n"
                    + "".join(f"{t.isoformat()},{v:.2f}\n" for t, v in zip(hours, january)))
    prices = tmp_path / "p.csv"
    prices.write_text("timestamp,price_usd_per_mwh\n" + "".join(f"{t.isoformat()},25.0\n" for t in hours))
    assert main(["solve", "--date", "2017-01-10", "--temperature", str(path), "--prices", str(prices),
                 "--price-year", "2017"]) == 0
    err = capsys.readouterr().err
    assert "hvacil: warning:" in err and "at or above the comfort band's bottom (19 °C)" in err and "°F" in err, err
    log = tmp_path / "h.csv"
    lines = ["timestamp,indoor_temp_c,outdoor_temp_c,heat_kw"]
    for k in range(24 * 4 * 5):
        lines.append(f"{(pd.Timestamp('2017-01-01T00:00-05:00') + pd.Timedelta(minutes=15 * k)).isoformat()},"
                     f"{19 + (k % 7) * 0.1:.2f},{celsius_to_fahrenheit(-5 + (k % 11) * 0.3):.2f},"
                     f"{3.0 * (k % 3 == 0):.1f}")
    log.write_text("\n".join(lines) + "\n")
    assert main(["fit-zone", "--log", str(log), "--out", str(tmp_path / "h.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "outdoor_temp_c averages" in err and "at or above indoor_temp_c" in err and "in °F" in err, err


def test_the_smaller_findings_each_get_their_own_line(tmp_path, capsys):
    """Audit item 10: a comma-decimal file, a NUL field, a 'Datetime' header, --scheduler with --engine processes
    or a bad port, an unknown feature set in a data set."""
    decimal = tmp_path / "t.csv"
    decimal.write_text("timestamp,outdoor_temp_c\n2017-01-01T00:00-05:00,-3,5\n")
    nul = tmp_path / "p.csv"
    nul.write_text("timestamp,price_usd_per_mwh\n2017-01-01T00:00-05:00," + "\0" * 8000 + "\n")
    upper = tmp_path / "k.csv"
    upper.write_text("Datetime,Detroit\n2017-01-01 00:00:00,270.1\n")
    cases = [(["evaluate", "--controllers", "greedy", "--temperature", str(decimal), "--prices", str(nul), "--out",
               str(tmp_path / "o")], f"{decimal}, line 2: 3 fields, the header has 2 "
              "('2017-01-01T00:00-05:00,-3,5'): a decimal comma?"),
             (["label", "--scheduler", "tcp://host:99999", "--out", str(tmp_path / "d.parquet")],
              "argument --scheduler: 'tcp://host:99999'; allowed: a Dask scheduler address such as tcp://host:8786"),
             (["label", "--scheduler", "tcp://127.0.0.1:8786", "--engine", "processes", "--out",
               str(tmp_path / "d.parquet")], "--engine processes runs a local process pool: give one of them"),
             (["evaluate", "--controllers", "greedy", "--temperature", str(upper), "--prices", str(nul), "--out",
               str(tmp_path / "o")], "the first column is 'Datetime'; Kaggle's layout starts 'datetime,<city>,...' in "
              "lower case")]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, err
    from hvacil.data import read_price_csv

    with pytest.raises(DataError, match=r"unparsable number '\\x00\\x00.*\.\.\. \(8000 characters\); allowed"):
        read_price_csv(nul)
    assert len(str(pytest.raises(DataError, read_price_csv, nul).value)) < 300


def test_ctrl_c_while_the_command_line_loads_is_one_line(tmp_path):
    """A Ctrl-C during the first imports (about two seconds) ends with one line, not a traceback."""
    script = ("import builtins, sys\n"
              "real = builtins.__import__\n"
              "def interrupt(name, *args, **kwargs):\n"
              "    if name == 'cli' or name.endswith('.cli'):\n"
              "        raise KeyboardInterrupt\n"
              "    return real(name, *args, **kwargs)\n"
              "builtins.__import__ = interrupt\n"
              "from hvacil._entry import main\n"
              "sys.exit(main(['solve', '--date', '2017-01-10']))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert out.returncode == 130 and out.stderr.strip() == "hvacil: interrupted; nothing was written", out.stderr
