"""Labelling (Algorithm 1, step 1): solve historical days and build the imitation data set, saved as Parquet."""

from __future__ import annotations

import dataclasses

import contextlib
import datetime as dt
import hashlib
import logging
import json
import signal
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as as_completed_futures
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from .._lazy import require
from .._version import __version__
from ..data import Day, DaySet, episode_air_temps, episode_inputs, hold_hourly
from ..equipment import OnOffStatus, trace_on_off
from ..errors import DataError, shown
from ..files import refuse_folder, write_atomic
from ..forecasts import ForecastModel, make_forecasts
from ..optimize import DayOptimizer, Formulation, check_node_limit, needs_mip
from ..params import Parameters, parameters_from_dict
from ..progress import progress_bar
from ..comfort import band_rows, greedy_power_kw, need_power_kw, step_bounds
from ..policy.features import (FEATURE_SETS, FEATURE_UNITS, build_features, day_schedules, feature_names,
                               needs_forecast, needs_schedule,
                               needs_need_power)

LABEL = "power_kw"
#: Days per labelling chunk. Each chunk is solved on a fresh model, in order, whatever the number of
#: workers, so the warm starts, and therefore the labels, do not depend on how many workers ran.
CHUNK_DAYS = 32
_METADATA_KEY = b"hvacil"


@dataclass(frozen=True, slots=True)
class LabelledDataset:
    """Inputs and optimal power of every slot of every labelled day.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per (day, step): ``date``, ``hour`` (start of the step [h]), ``outdoor_temp_c`` [°C],
        ``indoor_temp_c`` [°C] (the optimum's T at the start of the step),
        ``price_cents_per_kwh`` [cents/kWh], and the label ``power_kw`` [kW].
    params : Parameters
        What the optimiser was given.
    formulation : str
    feature_set : str
    forecast : str or None
        Name of the forecast model the ``outdoor_forecast_ahead_*`` inputs were drawn
        from (``prices+forecast``), so that a policy trained on them is run with it.
    node_limit : int or None
        The MILP node limit the days were labelled with (``label_days``); None: every
        day's label is a proven optimum.
    max_mip_gap : float
        The largest relative MIP gap of a labelled day (0 when every day was proven).
    """

    table: pd.DataFrame
    params: Parameters
    formulation: str = "lp"
    feature_set: str = "paper"
    forecast: str | None = None
    node_limit: int | None = None
    max_mip_gap: float = 0.0

    @property
    def n_days(self) -> int:
        return int(self.table["date"].nunique())

    @property
    def feature_names(self) -> tuple[str, ...]:
        return feature_names(self.feature_set)

    def features(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Input matrix, shape (rows, len(names)); by default the data set's feature set."""
        names = self.feature_names if names is None else names
        missing = [n for n in names if n not in self.table.columns]
        if missing:
            raise DataError(f"data set has no column(s) {', '.join(missing)}; has: {', '.join(self.table.columns)}")
        return self.table[list(names)].to_numpy(dtype=float)

    @property
    def labels(self) -> np.ndarray:
        """Optimal power, shape (rows,) [kW]."""
        return self.table[LABEL].to_numpy(dtype=float)

    @property
    def groups(self) -> np.ndarray:
        """Day index of each row, for splits that keep a day's hours together."""
        return pd.factorize(self.table["date"])[0]

    def of_dates(self, dates) -> "LabelledDataset":
        """The rows of the given dates (a subset of the days labelled, in the set's order); a date the set does not
        hold is an error naming it."""
        wanted = pd.to_datetime(pd.Series(list(dates))).dt.date
        held = set(pd.to_datetime(self.table["date"]).dt.date)
        missing = [d for d in wanted if d not in held]
        if missing:
            raise DataError(f"the data set holds no rows of {missing[0]} ({len(missing)} of {len(wanted)} dates "
                            "missing)")
        keep = pd.to_datetime(self.table["date"]).dt.date.isin(set(wanted))
        return dataclasses.replace(self, table=self.table[keep.to_numpy()].reset_index(drop=True))

    def concat(self, other: "LabelledDataset") -> "LabelledDataset":
        """Rows of both sets (parameters must agree); the node limit of the weaker labels, the larger gap."""
        if other.params != self.params or other.feature_set != self.feature_set:
            raise DataError("cannot join data sets labelled with different parameters or feature sets")
        if other.forecast != self.forecast:
            raise DataError(f"cannot join data sets labelled with different forecasts ({self.forecast!r}, "
                            f"{other.forecast!r})")
        limits = [v for v in (self.node_limit, other.node_limit) if v is not None]  # the weakest labels' limit
        return LabelledDataset(pd.concat([self.table, other.table], ignore_index=True), self.params,
                               self.formulation, self.feature_set, self.forecast, min(limits, default=None),
                               max(self.max_mip_gap, other.max_mip_gap))

    def save(self, path: str | Path) -> Path:
        """Write Parquet atomically, with the parameters and package version in the file's metadata."""
        pa, pq = _pyarrow("writing a labelled data set (Parquet)")
        table = pa.Table.from_pandas(self.table, preserve_index=False)
        meta = {"params": self.params.to_dict(), "formulation": self.formulation, "hvacil_version": __version__,
                "feature_set": self.feature_set, "forecast": self.forecast, "node_limit": self.node_limit,
                "max_mip_gap": self.max_mip_gap,
                "units": {**{n: FEATURE_UNITS[n] for n in self.feature_names}, LABEL: "kW"}}
        table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                               _METADATA_KEY: json.dumps(meta).encode()})
        return write_atomic(path, lambda tmp: pq.write_table(table, tmp))


def _pyarrow(purpose: str):
    pa = require("pyarrow", purpose)
    return pa, require("pyarrow.parquet", purpose)


def read_labelled_dataset(path: str | Path) -> LabelledDataset:
    """Read a data set written by :meth:`LabelledDataset.save`."""
    path = Path(path)
    pa, pq = _pyarrow("reading a labelled data set (Parquet)")
    refuse_folder(path, "a data set file written by 'hvacil label'")
    try:
        table = pq.read_table(path)
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except (pa.ArrowInvalid, OSError) as exc:
        raise DataError(f"{path}: not a Parquet file: {exc}") from None
    raw = (table.schema.metadata or {}).get(_METADATA_KEY)
    if raw is None:
        raise DataError(f"{path}: Parquet file without hvacil metadata; write data sets with 'hvacil label'")
    try:
        meta = json.loads(raw)
        stored_params = meta["params"]
    except (ValueError, KeyError, TypeError) as exc:
        raise DataError(f"{path}: the data set's hvacil metadata is damaged ({type(exc).__name__}: {exc})") from None
    frame = table.to_pandas()
    feature_set = meta.get("feature_set", "paper")
    if feature_set not in FEATURE_SETS:
        raise DataError(f"{path}: the data set's metadata names the feature set {shown(feature_set)}; allowed: "
                        f"{', '.join(FEATURE_SETS)} (a data set of another hvacil version?)")
    required = ["date", "hour", *feature_names(feature_set), LABEL]
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise DataError(f"{path}: missing column(s) {', '.join(missing)}")
    if frame.empty:
        raise DataError(f"{path}: the data set has no rows; label some days with 'hvacil label'")
    if frame[LABEL].isna().any() or not np.isfinite(frame[LABEL].to_numpy(dtype=float)).all():
        row = int(np.flatnonzero(~np.isfinite(frame[LABEL].to_numpy(dtype=float)))[0])
        raise DataError(f"{path}: row {row + 1} has label {LABEL}={float(frame[LABEL].iloc[row])!r}; allowed: finite "
                        "optimal powers [kW]")
    return LabelledDataset(frame, parameters_from_dict(stored_params, where=str(path)), meta.get("formulation", "lp"),
                           feature_set, meta.get("forecast"), meta.get("node_limit"),
                           float(meta.get("max_mip_gap") or 0.0))


def _label_chunk(args) -> list[dict]:
    """One chunk's labels; a weekly piece's warm-up day (``warm_up``: its first item) is solved and dropped."""
    params, formulation, chunk, chained, warm_up, node_limit = args
    optimizer = DayOptimizer(params, formulation=formulation, node_limit=node_limit)
    rows = _solve_items(optimizer, chunk, chained)
    return rows[1:] if warm_up else rows


def next_day_inputs(days: Sequence[Day], index: int, params: Parameters
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The outdoor temperatures, prices and outdoor air temperatures per step of the day after ``days[index]`` where
    the parameters plan past midnight (``horizon.lookahead = "next-day"``); None otherwise.

    Where the next calendar day does not follow in ``days`` (the last day, an augmented copy, a gap), the day
    itself stands in for it: a plan that ends at midnight would run the building's stored heat down, the fault the
    lookahead is there to remove."""
    if not params.horizon.looks_past_midnight:
        return None
    day = days[index]
    after = days[index + 1] if index + 1 < len(days) else None
    if after is None or after.date != day.date + dt.timedelta(days=1):
        after = day
    return (*episode_inputs(after, params.horizon.hours, params.horizon.step_h),
            episode_air_temps(after, params.horizon.hours, params.horizon.step_h))


def day_items(days: Sequence[Day], starts: Sequence, params: Parameters) -> list[tuple]:
    """What labelling solves of each day: (date, outdoor temperatures, prices, start state, the next day's inputs
    or None, outdoor air temperatures), per step."""
    horizon = params.horizon
    return [(d.date, *episode_inputs(d, horizon.hours, horizon.step_h), s, next_day_inputs(days, i, params),
             episode_air_temps(d, horizon.hours, horizon.step_h)) for i, (d, s) in enumerate(zip(days, starts))]


def _solve_items(optimizer: DayOptimizer, items, chained: bool) -> list[dict]:
    """Labels of consecutive days on one model (carrying the state, and an on/off unit's status, when chained).

    An item with the next day's inputs is solved together with that day, and keeps its own steps (the state it
    hands on is the two-day plan's at midnight)."""
    out = []
    carried, status = None, OnOffStatus()
    longer: dict[int, DayOptimizer] = {}
    for date, outdoor, price, start, ahead, air in items:
        if not chained:
            status = OnOffStatus()
        steps = outdoor.size
        solver = optimizer
        if ahead is not None:
            outdoor_all, price_all = np.concatenate([outdoor, ahead[0]]), np.concatenate([price, ahead[1]])
            air_all = np.concatenate([air, ahead[2]])
            if outdoor_all.size not in longer:
                longer[outdoor_all.size] = DayOptimizer(optimizer.params, formulation=optimizer.formulation,
                                                        steps=outdoor_all.size, node_limit=optimizer.node_limit)
            solver = longer[outdoor_all.size]
        else:
            outdoor_all, price_all, air_all = outdoor, price, air
        schedule = solver.solve(outdoor_all, price_all, start if carried is None else carried, date=date,
                                initial_status=status, air_temp_c=air_all)
        state = schedule.state[:steps + 1]
        row = {"power_kw": schedule.power_kw[:steps], "indoor_temp_c": schedule.indoor_temp_c[:steps],
               "mass_temp_c": state[:-1, -1], "state": state[:-1], "mip_gap": schedule.mip_gap}
        if schedule.on is not None:
            row["on"], row["steps_in_state"], end = trace_on_off(schedule.on[:steps], status)
            status = end
            bounds = step_bounds(optimizer.params, [date], steps)
            row["greedy_power_kw"], row["max_power_kw"] = greedy_power_kw(
                optimizer.params, state[:-1], outdoor, *band_rows(bounds), air_temp_c=air)
        if chained:
            carried = state[-1]
        out.append(row)
    return out


#: What the labels and the inputs mean, as a number in the cache key: raised when a change of the code changes
#: them without changing the version (2: a unit that cools, its signed power and its ``need_power_kw``), so that a
#: cache made by the earlier code is not read as the current one's.
LABELS_REVISION = 2


def dataset_key(days: Sequence[Day], params: Parameters, formulation: str, feature_set: str,
                forecast: ForecastModel | None, seed: int, initial_temp_c: Sequence[float] | None) -> str:
    """A content hash of everything a labelled data set depends on (inputs, parameters, options, version)."""
    digest = hashlib.sha256()
    for day in days:
        digest.update(str(day.date).encode())
        digest.update(np.ascontiguousarray(day.outdoor_temp_c, dtype=np.float64).tobytes())
        digest.update(np.ascontiguousarray(day.price_cents_per_kwh, dtype=np.float64).tobytes())
    if initial_temp_c is not None:
        digest.update(np.asarray(initial_temp_c, dtype=np.float64).tobytes())
    digest.update(json.dumps({"params": params.to_dict(), "formulation": formulation, "feature_set": feature_set,
                              "forecast": repr(forecast), "seed": seed, "version": __version__,
                              "labels_revision": LABELS_REVISION},
                             sort_keys=True).encode())
    return digest.hexdigest()[:32]


ENGINES = ("dask", "processes")
#: How a continuous-operation chain is labelled: ``"whole"``, one chain of every day, each day starting from the
#: previous day's optimal end (one worker labels it); ``"weekly"``, independent pieces of 7 consecutive days, each
#: started from the optimal end of the day before it, solved as a warm-up from that day's outdoor temperature and
#: dropped (the pieces go to the workers; the labels differ from the whole chain's only near the cuts).
CHAINS = ("whole", "weekly")
WEEK_DAYS = 7


def _weekly_pieces(items: list) -> list[tuple[list, bool]]:
    """The items in pieces of :data:`WEEK_DAYS`, each but the first with the day before it as a warm-up item (the
    previous item, started at its own outdoor temperature): (items, has a warm-up day)."""
    pieces = []
    for i in range(0, len(items), WEEK_DAYS):
        piece = items[i:i + WEEK_DAYS]
        if i == 0:
            pieces.append((piece, False))
        else:
            date, outdoor, price, _, ahead, air = items[i - 1]
            pieces.append(([(date, outdoor, price, float(outdoor[0]), ahead, air), *piece], True))
    return pieces


def _chunks(items: list, chained: bool, size: int = CHUNK_DAYS) -> list[list]:
    """Fixed chunks of days, whatever the number of workers: ``size`` independent days, or in continuous
    operation one chain of every day (each starts from the previous day's optimal end, as the closed loop
    carries its state from one simulated day to the next)."""
    if chained:
        return [items]
    return [items[i:i + size] for i in range(0, len(items), size)]


def relaxation_work(params: Parameters, items) -> list[int]:
    """How much branching each independent on/off day's MILP is likely to need: the number of on/off values its
    LP relaxation leaves fractional (each one is a decision branch and bound has to settle). A few milliseconds
    per day. On the labelling benchmark's 24 days (15-minute steps) it ranks the MILP solve times with a
    Spearman correlation of 0.83; solving the likely-long days first keeps one long day from running alone at
    the end."""
    optimizer = DayOptimizer(params, relax_on_off=True)
    work = []
    for date, outdoor, price, start, _, air in items:
        on = np.asarray(optimizer.solve(outdoor, price, start, date=date, initial_status=OnOffStatus(),
                                        air_temp_c=air).on)
        work.append(int(np.sum((on > 1e-6) & (on < 1.0 - 1e-6))))
    return work


@contextlib.contextmanager
def _sigint_held():
    """Hold SIGINT (Ctrl-C) for the block where the platform allows it; a Ctrl-C meanwhile is delivered after it."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = block(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, previous)


#: The address every listener hvacil starts binds to.
LOOPBACK = "127.0.0.1"


def _run_chunks(chunks: list, workers: int, engine: str, scheduler: str | None, bar,
                order: Sequence[int] | None = None, dashboard: str | None = None) -> list[list[dict]]:
    """Solve the chunks on one process, a process pool or a Dask cluster; results in chunk order.

    ``order`` is the order in which the workers take the chunks (by default as given); the
    results do not depend on it."""
    if scheduler is None and (workers <= 1 or len(chunks) <= 1):
        parts = []
        for chunk in chunks:
            parts.append(_label_chunk(chunk))
            bar.update(len(parts[-1]))
        return parts
    order = list(range(len(chunks))) if order is None else list(order)
    if engine == "processes" and scheduler is None:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            pending = {pool.submit(_label_chunk, chunks[i]): i for i in order}  # the pool takes them in this order
            parts: list = [None] * len(chunks)
            for future in as_completed_futures(pending):
                parts[pending[future]] = future.result()
                bar.update(len(parts[pending[future]]))
        return parts
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise DataError("labelling on Dask needs dask.distributed: pip install 'hvacil[dask]' (or use "
                        "--engine processes)") from None
    cluster = None
    try:
        if scheduler is None:  # one single-threaded worker process per core asked for
            # Dask's own shutdown warnings (after Ctrl-C, say) would bury hvacil's one-line message. A Ctrl-C sent
            # to this process while the workers start is held and delivered right after (interrupted mid-start, the
            # cluster's clean-up failed); the workers themselves ignore Ctrl-C from their preload on, and this
            # process closes the cluster.
            with _sigint_held():
                # Every listener on loopback; the dashboard only where asked for (it has no authentication).
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host=LOOPBACK,
                                       dashboard_address=dashboard, silence_logs=logging.CRITICAL,
                                       preload=["hvacil._dask_worker"])
            client = Client(cluster)
        else:
            client = Client(scheduler, timeout="20s")
    except (OSError, ValueError, TypeError) as exc:  # refused, timed out, or not an address at all
        if cluster is not None:
            cluster.close()
        raise DataError(f"cannot reach the Dask scheduler {scheduler or 'LocalCluster'!r}: {exc} (allowed: an "
                        "address such as tcp://host:8786)") from None
    try:
        # Dask runs higher priorities first: the chunks in ``order``.
        futures = [client.submit(_label_chunk, chunks[i], pure=False, priority=len(order) - rank)
                   for rank, i in enumerate(order)]
        index = {f.key: i for f, i in zip(futures, order)}
        parts: list = [None] * len(chunks)
        for future in as_completed(futures):
            parts[index[future.key]] = future.result()
            bar.update(len(parts[index[future.key]]))
        return parts
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def label_days(days: DaySet | Sequence[Day], params: Parameters, *, formulation: Formulation = "lp",
               workers: int = 1, progress: bool = True, initial_temp_c: Sequence[float] | None = None,
               feature_set: str = "paper", forecast: ForecastModel | None = None, seed: int = 0,
               cache_dir: str | Path | None = None, engine: str = "dask",
               scheduler: str | None = None, dashboard: str | None = None, chain: str = "whole",
               node_limit: int | None = None) -> LabelledDataset:
    """Solve every day and label each slot with the optimal power (Algorithm 1, step 1).

    Parameters
    ----------
    days : DaySet or sequence of Day
    params : Parameters
    formulation : {"lp", "milp"}
        Same optimum either way; the LP is about 50x faster.
    workers : int
        Worker processes; the result is identical for any number (days are solved in
        fixed chunks, each on a fresh optimiser model, so warm starts never depend on
        which worker got which chunk).
    engine : {"dask", "processes"}
        With ``workers > 1``: a Dask ``LocalCluster`` of single-threaded worker
        processes (needs ``hvacil[dask]``), or a standard-library process pool.
    dashboard : str, optional
        Where the ``LocalCluster``'s Dask dashboard listens (``127.0.0.1:8787``); off by
        default. The scheduler and the workers listen on loopback only. The dashboard has
        no authentication: give a loopback address, or put it behind one.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``, e.g. one started by
        dask-jobqueue on a SLURM cluster): the chunks go there instead. Worker processes
        are spawned: a script that calls this with ``workers > 1`` needs the usual
        ``if __name__ == "__main__":`` guard.
    progress : bool
        Show a progress bar on standard error.
    initial_temp_c : sequence of float, optional
        T[1] of each day [°C] (every node of the zone at it); by default its outdoor
        temperature at 00:00 (the paper). In continuous operation only the first
        day's is used: each later day starts from the previous day's optimal final
        state (and an on/off unit's status), so the days are one chain, solved by one
        worker whatever ``workers`` says (unless ``chain="weekly"``).
    chain : {"whole", "weekly"}
        Continuous operation only: one chain of every day (the default), or independent
        weekly pieces (:data:`CHAINS`) that the workers share, the likely-longest first
        for an on/off unit; the data set is the same for any number of workers either way.
    node_limit : int, optional
        An on/off unit's MILP: each day's branch and bound stops after this many nodes and
        its incumbent is the label (:class:`~hvacil.optimize.DayOptimizer`'s ``node_limit``);
        the same labels on any machine. ``max_mip_gap`` of the result says how far from
        proven the worst day was. Default: every day proven optimal.
    feature_set : {"paper", "prices", "prices+forecast"}
        Which inputs to store besides the label (see :mod:`hvacil.policy.features`).
    forecast : ForecastModel, optional
        Needed by ``prices+forecast``: day ``i`` gets the forecast drawn with
        ``numpy.random.default_rng([seed, i])``, as in closed-loop simulation.
    seed : int
    cache_dir : str or Path, optional
        A folder of labelled data sets by content hash (:func:`dataset_key`): a data set
        labelled before with the same days, parameters and options is read from there
        instead of solved again; a new one is written there (atomically).

    Returns
    -------
    LabelledDataset
    """
    days = list(days)
    if not days:
        raise DataError("no days to label")
    if cache_dir is not None:
        key = dataset_key(days, params, formulation, feature_set, forecast, seed, initial_temp_c)
        if chain != "whole":
            key = f"{key}-{chain}"
        if node_limit is not None and needs_mip(params):
            key = f"{key}-nodes{node_limit}"
        path = Path(cache_dir) / f"labels-{key}.parquet"
        if path.exists():
            return read_labelled_dataset(path)
        dataset = label_days(days, params, formulation=formulation, workers=workers, progress=progress,
                             initial_temp_c=initial_temp_c, feature_set=feature_set, forecast=forecast, seed=seed,
                             engine=engine, scheduler=scheduler, dashboard=dashboard, chain=chain,
                             node_limit=node_limit)
        dataset.save(path)
        return dataset
    starts = ([float(d.outdoor_temp_c[0]) for d in days] if initial_temp_c is None
              else [float(t) for t in initial_temp_c])
    if len(starts) != len(days):
        raise DataError(f"{len(starts)} initial temperatures for {len(days)} days")
    if needs_forecast(feature_set) and forecast is None:
        raise DataError(f"feature set {feature_set!r} needs a forecast model")
    if engine not in ENGINES:
        raise DataError(f"labelling engine {engine!r} is not allowed; allowed: {', '.join(ENGINES)}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise DataError(f"workers={workers!r} is out of range; allowed: an integer >= 1")
    if chain not in CHAINS:
        raise DataError(f"chain={chain!r} is not allowed; allowed: {', '.join(CHAINS)}")
    mip = needs_mip(params)
    node_limit = check_node_limit(node_limit) if mip else None  # an LP has no branch and bound to limit
    chained = params.horizon.mode == "continuous"
    items = day_items(days, starts, params)
    # A MILP day takes seconds and gains nothing from a warm start: one day per chunk balances the workers.
    size = 1 if mip else CHUNK_DAYS
    order = None
    if chained and chain == "weekly":
        pieces = _weekly_pieces(items)
        chunks = [(params, formulation, piece, True, warm, node_limit) for piece, warm in pieces]
        if mip and len(chunks) > 1 and (workers > 1 or scheduler is not None):
            work = relaxation_work(params, items)  # a piece's likely work: its days' fractional on/off values
            totals = [sum(work[i:i + WEEK_DAYS]) for i in range(0, len(items), WEEK_DAYS)]
            order = sorted(range(len(chunks)), key=lambda i: -totals[i])
    else:
        chunks = [(params, formulation, chunk, chained, False, node_limit) for chunk in _chunks(items, chained, size)]
    if mip and not chained and len(chunks) > 1 and (workers > 1 or scheduler is not None):
        work = relaxation_work(params, items)  # one day per chunk: the likely-long MILPs first
        order = sorted(range(len(chunks)), key=lambda i: -work[i])
    with progress_bar(total=len(days), desc="labelling days", unit="day", enabled=progress) as bar:
        results = [row for part in _run_chunks(chunks, workers, engine, scheduler, bar, order, dashboard)
                   for row in part]
    dataset = _dataset_from_results(days, results, params, formulation, feature_set, forecast, seed)
    return dataclasses.replace(dataset, node_limit=node_limit,
                               max_mip_gap=max(float(r["mip_gap"]) for r in results))


def _dataset_from_results(days, results, params, formulation, feature_set, forecast, seed) -> LabelledDataset:
    on_off = {}
    if feature_set == "on-off":
        if "on" not in results[0]:
            raise DataError(f"feature set 'on-off' needs an on/off unit; the equipment is {params.equipment.kind!r}")
        on_off = {key: np.stack([r[key] for r in results])
                  for key in ("mass_temp_c", "on", "steps_in_state", "greedy_power_kw", "max_power_kw")}
    table = build_day_table(days, feature_set, indoor_temp_c=np.stack([r["indoor_temp_c"] for r in results]),
                            power_kw=np.stack([r["power_kw"] for r in results]), forecast=forecast, seed=seed,
                            params=params, states=np.stack([r["state"] for r in results]), **on_off)
    return LabelledDataset(table, params, formulation, feature_set,
                           forecast.name if forecast is not None and needs_forecast(feature_set) else None)


def build_day_table(days: Sequence[Day], feature_set: str, *, indoor_temp_c: np.ndarray, power_kw: np.ndarray,
                    params: Parameters, forecast: ForecastModel | None = None, seed: int = 0,
                    mass_temp_c: np.ndarray | None = None, on: np.ndarray | None = None,
                    steps_in_state: np.ndarray | None = None, greedy_power_kw: np.ndarray | None = None,
                    max_power_kw: np.ndarray | None = None, states: np.ndarray | None = None) -> pd.DataFrame:
    """Rows of every step of ``days`` given the indoor temperature and the label of each, shape (days, steps).

    ``states`` (days, steps, n), the zone model's state at each step, is needed by the
    ``physics`` feature set (its ``need_power_kw`` input).

    Forecast features, if the set has them, are drawn hourly for day ``i`` with
    ``numpy.random.default_rng([seed, i])``, the seeding of closed-loop simulation,
    and held over each hour's steps.
    """
    days = list(days)
    horizon = params.horizon
    inputs = [episode_inputs(d, horizon.hours, horizon.step_h) for d in days]
    outdoor = np.stack([i[0] for i in inputs])
    forecasts = None
    if needs_forecast(feature_set):
        sun = None if days[0].solar_gain_k is None else np.stack([d.solar_gain_k for d in days])
        hourly = make_forecasts(forecast, np.stack([d.outdoor_temp_c for d in days]), seed, sun,
                                params.gains.solar_forecast_sd)[:, :horizon.hours]
        forecasts = hold_hourly(hourly, horizon.step_h)
    steps = outdoor.shape[1]
    need = None
    if needs_need_power(feature_set):
        if states is None:
            raise DataError(f"feature set {feature_set!r} needs the zone states of the labelled steps")
        states = np.asarray(states, dtype=float)
        bounds = step_bounds(params, [d.date for d in days], steps)
        air = np.stack([episode_air_temps(d, horizon.hours, horizon.step_h) for d in days])
        need = need_power_kw(params, states.reshape(-1, states.shape[-1]), outdoor.ravel(),
                             *band_rows(bounds), air_temp_c=air.ravel()).reshape(outdoor.shape)
    return build_feature_table(
        feature_set, dates=[d.date for d in days], steps=np.tile(np.arange(steps), (len(days), 1)),
        outdoor_temp_c=outdoor, indoor_temp_c=np.asarray(indoor_temp_c),
        day_price_cents_per_kwh=np.stack([i[1] for i in inputs]), day_forecast_c=forecasts,
        power_kw=np.asarray(power_kw), step_h=horizon.step_h, mass_temp_c=mass_temp_c, on=on,
        steps_in_state=steps_in_state, greedy_power_kw=greedy_power_kw, max_power_kw=max_power_kw,
        need_power_kw=need,
        schedule=(day_schedules(params, [d.date for d in days], steps, horizon.step_h)
                  if needs_schedule(feature_set) else None))


def build_feature_table(feature_set: str, *, dates, steps: np.ndarray, outdoor_temp_c: np.ndarray,
                        indoor_temp_c: np.ndarray, day_price_cents_per_kwh: np.ndarray,
                        day_forecast_c: np.ndarray | None, power_kw: np.ndarray, step_h: float = 1.0,
                        mass_temp_c: np.ndarray | None = None, on: np.ndarray | None = None,
                        steps_in_state: np.ndarray | None = None, greedy_power_kw: np.ndarray | None = None,
                        max_power_kw: np.ndarray | None = None, need_power_kw: np.ndarray | None = None,
                        schedule: np.ndarray | None = None) -> pd.DataFrame:
    """Rows ``date, <features...>, power_kw`` from per-day arrays of shape (days, slots).

    ``steps`` gives the step of the day of each slot (slots may be fewer than a day's steps).
    """
    n_days, slots = steps.shape
    row_day = np.repeat(np.arange(n_days), slots)
    step = steps.ravel().astype(int)
    x = build_features(feature_set, step, outdoor_temp_c[row_day, step], indoor_temp_c.ravel(),
                       day_price_cents_per_kwh[row_day],
                       None if day_forecast_c is None else day_forecast_c[row_day], step_h=step_h,
                       need_power_kw=None if need_power_kw is None else need_power_kw.ravel(),
                       schedule=None if schedule is None else schedule[row_day, step],
                       **({} if on is None else {"mass_temp_c": mass_temp_c.ravel(), "on": on.ravel(),
                                                 "steps_in_state": steps_in_state.ravel(),
                                                 "greedy_power_kw": greedy_power_kw.ravel(),
                                                 "max_power_kw": max_power_kw.ravel()}))
    table = pd.DataFrame(x, columns=feature_names(feature_set))  # "hour" is always one of the features
    table.insert(0, "date", np.repeat(list(dates), slots))
    table[LABEL] = power_kw.ravel()
    return table
