"""What a run read and how it was configured, for its ``results.json``: files with their sha256, the period,
the seed, the threads."""

from __future__ import annotations

import datetime as dt
import hashlib
import importlib.metadata as metadata
import os
import platform
from pathlib import Path
from typing import Iterable, Mapping

from .._version import __version__
from ..data import DaySet, packaged_path
from ..params import Parameters


def file_digest(path: Path) -> str:
    """The sha256 of a file, read in blocks (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def machine() -> dict:
    """The machine a run came from: platform, Python, processor, cores it may use, versions, and when."""
    versions = {"hvacil": __version__}
    for name in ("numpy", "scipy", "highspy", "torch", "pandas"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"platform": platform.platform(), "python": platform.python_version(), "processor": platform.processor(),
            "cores_available": len(os.sched_getaffinity(0)), "versions": versions,
            "when": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")}


def run_inputs(command: str, *, files: Mapping[str, Iterable[str | Path | None]] | None = None,
               user_data: bool = False, city: str | None = None, start=None, end=None, months=None,
               price_year: int | None = None, price_year_offset: int | None = None, days: DaySet | None = None,
               params: Parameters | None = None, seed: int | None = None, training_threads: int | None = None
               ) -> dict:
    """The provenance block of a run: every file it read (role, path, sha256; the packaged files when it read no
    user data), the period and pairing, the days, the parameters, the seed, the threads it could use and the
    machine (:func:`machine`)."""
    listed = []
    for role, paths in (files or {}).items():
        for path in paths:
            if path is not None and Path(path).is_file():
                listed.append({"role": role, "path": str(Path(path).resolve()), "sha256": file_digest(Path(path))})
    if not user_data:
        listed += [{"role": f"packaged {name}", "path": str(packaged_path(name)),
                    "sha256": file_digest(packaged_path(name))} for name in ("kaggle", "detroit_2010", "prices")]
    threads = {"cpu_affinity": len(os.sched_getaffinity(0)),
               **{k: os.environ[k] for k in ("OMP_NUM_THREADS", "MKL_NUM_THREADS") if k in os.environ}}
    if training_threads is not None:
        threads["training_torch"] = training_threads
    return {
        "command": command, "hvacil_version": __version__, "files": listed,
        "data": "user files" if user_data else "packaged",
        "city": city or ("Detroit" if not user_data else None),
        "period": {"start": str(start) if start else None, "end": str(end) if end else None,
                   "months": list(months) if months is not None else "all but June-August"},
        "price_year": price_year, "price_year_offset": price_year_offset,
        "days": None if days is None or not len(days) else {"n": len(days), "first": str(days.dates[0]),
                                                           "last": str(days.dates[-1])},
        "params": None if params is None else params.to_dict(), "seed": seed,
        "threads": threads, "machine": machine(),
    }
