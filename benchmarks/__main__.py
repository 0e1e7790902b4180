"""Run every benchmark and write ``benchmarks/results.json`` (machine, versions, figures, ratios).

Run from the repository root: ``python -m benchmarks`` (a few minutes), or
``python -m benchmarks --smoke`` (seconds; run by the test suite so that the
benchmarks keep working). Every ratio is against a baseline measured in the same
process; see each module's docstring for its baseline.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from pathlib import Path

from hvacil.experiments.provenance import machine

MODULES = ("bench_optimize", "bench_model", "bench_pipeline", "bench_fleet", "bench_equipment", "bench_labelling",
           "bench_serve")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes: checks that every benchmark runs")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "results.json"),
                        help="JSON file to write (default benchmarks/results.json)")
    parser.add_argument("--only", action="append", choices=MODULES, help="run only these (repeatable)")
    args = parser.parse_args(argv)
    results = {"machine": machine(), "smoke": args.smoke, "benchmarks": {}}
    out = Path(args.out)
    if args.only and out.exists():  # --only refreshes those entries and keeps the others
        previous = json.loads(out.read_text())
        if previous.get("smoke") == args.smoke:
            results["benchmarks"] = previous.get("benchmarks", {})
    for name in args.only or MODULES:
        module = importlib.import_module(f"benchmarks.{name}")
        start = time.perf_counter()
        kwargs = {"reproduce": not args.smoke} if name == "bench_pipeline" else {}
        results["benchmarks"][name] = {**module.run(smoke=args.smoke, **kwargs),
                                       "wall_s": time.perf_counter() - start}
        print(f"{name}: done in {results['benchmarks'][name]['wall_s']:.1f} s", file=sys.stderr)
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=2) + "\n")
    tmp.replace(out)
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
