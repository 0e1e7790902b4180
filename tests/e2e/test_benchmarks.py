"""The benchmarks keep working: a smoke run of every one (tiny sizes), as CI runs it."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_benchmark_runner_smoke(tmp_path):
    out = tmp_path / "results.json"
    done = subprocess.run([sys.executable, "-m", "benchmarks", "--smoke", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads(out.read_text())
    assert results["smoke"] is True and results["machine"]["versions"]["numpy"]
    assert set(results["benchmarks"]) == {"bench_optimize", "bench_model", "bench_pipeline", "bench_fleet",
                                          "bench_equipment", "bench_labelling", "bench_serve"}
    for name, result in results["benchmarks"].items():
        assert result["rows"], name
        assert "baseline" in result, name
    fleet = results["benchmarks"]["bench_fleet"]
    assert fleet["closed_loop"]["speedup"] > 1.0  # batching must beat the loop even at smoke size
    equipment = results["benchmarks"]["bench_equipment"]["rows"]
    assert {r["equipment"] for r in equipment} == {"ideal heater, LP", "on/off heat pump, MILP"}
    assert [r["binaries"] for r in equipment] == [0, 24]
    assert results["benchmarks"]["bench_labelling"]["identical"] is True
