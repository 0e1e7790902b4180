"""The imitation policy (Algorithm 1, step 2): a 4:100:100:1 ReLU network trained with Adam, run in numpy."""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._lazy import require
from .._version import __version__
from ..errors import DataError
from ..files import write_atomic
from ..params import Parameters
from ..progress import progress_bar
from ..policy.features import FEATURE_UNITS, HOUR_NAME, PAPER_FEATURES, PRICE_NAME
from ..policy.file import POLICY_FORMAT, check_parameters, read_policy_file
from ..policy.inference import BatchForward, Network, PriceRegime, fold_arrays, forward_folded

LOSSES = ("mse", "l1", "huber")
SCHEDULES = ("one-cycle", "plateau")
#: Rows per block in batched inference: 100 hidden float64 values x 2048 rows stay within a core's cache.
PREDICT_CHUNK_ROWS = 2048
FLOAT64 = np.dtype(np.float64)


@dataclass(frozen=True, slots=True)
class TrainingSettings:
    """How the network is trained (the paper's Table: 4:100:100:1, Adam).

    Parameters
    ----------
    hidden_sizes : tuple of int
        Neurons per hidden layer (ReLU).
    learning_rate : float
        Adam's step size: the peak of the one-cycle schedule, or the start of the
        plateau schedule (divided by 10 each time the validation loss stalls for
        ``patience // 2`` epochs).
    batch_size : int
    max_epochs : int
        Epochs to run (one-cycle: exactly these; plateau: at most these).
    patience : int
        Plateau schedule only: epochs without a better validation loss before
        training stops. Either way the weights of the best validation loss are kept.
    validation_fraction : float
        Share of days (not rows) held out for early stopping.
    seed : int
        Seeds the split, the initial weights and the batch order.
    schedule : {"one-cycle", "plateau"}
        ``"one-cycle"`` (default): the learning rate rises to ``learning_rate`` and
        anneals to nearly 0 over ``max_epochs`` (Smith's one-cycle policy, torch's
        ``OneCycleLR``). Chosen by measurement on the default scenario (seeds 0-3):
        batch 256, peak 1e-2, 200 epochs reach hourly-power MAE 0.0066-0.0071 kW and
        regret 0.29-0.39 % in about 6 s on one thread, where the plateau schedule
        (batch 128, 1e-3, up to 1000 epochs, patience 100) needed 57 s for 0.0063 kW
        and 0.25 % (seed 0). ``"plateau"`` is that earlier schedule.
    threads : int
        torch threads while training (default 1). A network this small gains nothing
        from more threads on a quiet machine and loses many times its time when the
        cores are shared (each thread spins waiting for the others); results also
        depend on the thread count, so the default keeps them reproducible.
    loss : {"mse", "l1", "huber"}
        Training loss on the standardised power. The paper names none; its headline
        metric is the mean absolute error, which ``"l1"`` (the default) targets
        directly: where the four inputs cannot tell whether the optimum pre-heats
        (that depends on later prices), L1 learns the conditional median and MSE the
        mean, which is wrong on every day. On the default test this cuts the hourly
        power MAE from 0.022 to 0.006 kW (`hvacil reproduce --loss mse` vs the default).
    members : int
        Networks trained (seeds ``seed``, ``seed + 1``, ...; each with its own validation
        split) whose mean power is the policy's (an ensemble; default 1, the paper's one
        network). The trained policy is one network: ``hidden_sizes`` times ``members``
        neurons per layer, each member a block of them (see :func:`combine_members`).
    """

    hidden_sizes: tuple[int, ...] = (100, 100)
    learning_rate: float = 1e-2
    batch_size: int = 256
    max_epochs: int = 200
    patience: int = 100
    validation_fraction: float = 0.15
    seed: int = 0
    loss: str = "l1"
    schedule: str = "one-cycle"
    threads: int = 1
    members: int = 1

    def __post_init__(self) -> None:
        if self.loss not in LOSSES:
            raise DataError(f"loss={self.loss!r} is not allowed; allowed: {', '.join(LOSSES)}")
        if not self.hidden_sizes or any(int(h) < 1 for h in self.hidden_sizes):
            raise DataError(f"hidden_sizes={self.hidden_sizes!r}: every layer needs at least one neuron")
        if not 0.0 <= self.validation_fraction < 1.0:
            raise DataError(f"validation_fraction={self.validation_fraction!r}; allowed: 0 <= value < 1")
        for name in ("batch_size", "max_epochs", "patience", "threads", "members"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise DataError(f"{name}={value!r}; allowed: an integer >= 1")
        if self.schedule not in SCHEDULES:
            raise DataError(f"schedule={self.schedule!r} is not allowed; allowed: {', '.join(SCHEDULES)}")
        if not (isinstance(self.learning_rate, (int, float)) and np.isfinite(self.learning_rate)
                and self.learning_rate > 0):
            raise DataError(f"learning_rate={self.learning_rate!r}; allowed: a number > 0")


@dataclass(slots=True)
class MLPPolicy:
    """A feed-forward ReLU network mapping real-time measurements to heating power [kW].

    ``fit`` trains it with torch; ``predict`` and ``decide`` run in numpy, so a trained
    controller runs without torch. Learned attributes end in ``_``.
    """

    settings: TrainingSettings = field(default_factory=TrainingSettings)
    feature_names: tuple[str, ...] = PAPER_FEATURES
    params: Parameters | None = None
    weights_: list[np.ndarray] = field(default_factory=list)
    biases_: list[np.ndarray] = field(default_factory=list)
    input_mean_: np.ndarray | None = None
    input_scale_: np.ndarray | None = None
    input_min_: np.ndarray | None = None
    input_max_: np.ndarray | None = None
    output_mean_: float = 0.0
    output_scale_: float = 1.0
    history_: dict[str, Any] = field(default_factory=dict)
    #: The forecast model the ``outdoor_forecast_ahead_*`` inputs were drawn from in training (or None).
    forecast: str | None = None
    #: The price regime of the training days (:class:`~hvacil.policy.inference.PriceRegime`; None without days).
    price_regime_: PriceRegime | None = None
    _folded: Network | None = None

    # ------------------------------------------------------------------ training
    def fit(self, inputs: np.ndarray, labels: np.ndarray, *, groups: np.ndarray | None = None,
            params: Parameters | None = None, progress: bool = False,
            warm_start: "MLPPolicy | None" = None) -> "MLPPolicy":
        """Train on ``inputs`` (rows x features) and ``labels`` [kW].

        Parameters
        ----------
        inputs : numpy.ndarray, shape (rows, len(feature_names))
        labels : numpy.ndarray, shape (rows,)
            Optimal power [kW].
        groups : numpy.ndarray, optional
            Day of each row; the validation split holds out whole days.
        params : Parameters, optional
            The parameters the labels were made with; stored with the model.
        progress : bool
            Show a progress bar over epochs.
        warm_start : MLPPolicy, optional
            A trained policy with the same inputs and layers to start from: its weights
            and its input and output scaling are taken over (DAgger's later rounds).
        """
        torch = require("torch", "training a policy")

        if self.settings.members > 1:
            if warm_start is not None:
                raise DataError(f"warm_start needs a policy of one network; members={self.settings.members}")
            members = [MLPPolicy(settings=dataclasses.replace(self.settings, seed=self.settings.seed + k, members=1),
                                 feature_names=self.feature_names, forecast=self.forecast).fit(
                inputs, labels, groups=groups, params=params, progress=progress)
                for k in range(self.settings.members)]
            combined = combine_members(members, settings=self.settings)
            for name in ("params", "weights_", "biases_", "input_mean_", "input_scale_", "input_min_", "input_max_",
                         "output_mean_", "output_scale_", "history_", "price_regime_"):
                setattr(self, name, getattr(combined, name))
            self._folded = None
            return self
        if warm_start is not None:
            warm_start._check_fitted()
            if (tuple(warm_start.feature_names) != tuple(self.feature_names)
                    or [w.shape for w in warm_start.weights_]
                    != [(a, b) for a, b in zip([len(self.feature_names), *self.settings.hidden_sizes],
                                               [*self.settings.hidden_sizes, 1])]):
                raise DataError("warm_start: the policy has other inputs or layers than this one")
        previous_threads = torch.get_num_threads()
        torch.set_num_threads(self.settings.threads)
        try:
            return self._fit(torch, inputs, labels, groups, params, progress, warm_start)
        finally:
            torch.set_num_threads(previous_threads)

    def _fit(self, torch, inputs, labels, groups, params, progress, warm_start) -> "MLPPolicy":
        s = self.settings
        x = np.asarray(inputs, dtype=np.float64)
        y = np.asarray(labels, dtype=np.float64).reshape(-1)
        if x.ndim != 2 or x.shape[1] != len(self.feature_names) or x.shape[0] != y.shape[0]:
            raise DataError(f"inputs must have shape (rows, {len(self.feature_names)}) and labels (rows,); "
                            f"got {x.shape} and {y.shape}")
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise DataError("inputs and labels must be finite")
        self.params = params if params is not None else self.params
        rng = np.random.default_rng(s.seed)
        # The days' price regime, from the price now and the hour of the day among the inputs (rows in day order).
        self.price_regime_ = (PriceRegime.of_rows(x[:, self.feature_names.index(PRICE_NAME)],
                                                  x[:, self.feature_names.index(HOUR_NAME)])
                              if {PRICE_NAME, HOUR_NAME} <= set(self.feature_names) else None)
        groups = np.arange(len(y)) if groups is None else np.asarray(groups)
        unique = np.unique(groups)
        n_val = int(round(s.validation_fraction * unique.size))
        val_groups = rng.choice(unique, size=n_val, replace=False) if n_val else np.array([], dtype=unique.dtype)
        is_val = np.isin(groups, val_groups)
        self.input_min_, self.input_max_ = x.min(axis=0), x.max(axis=0)
        train_x, train_y = x[~is_val], y[~is_val]
        if warm_start is None:
            self.input_mean_ = train_x.mean(axis=0)
            scale = train_x.std(axis=0)
            self.input_scale_ = np.where(scale > 0, scale, 1.0)
            self.output_mean_ = float(train_y.mean())
            self.output_scale_ = float(train_y.std()) or 1.0
        else:  # keep the scaling the warm weights were trained for
            self.input_mean_, self.input_scale_ = warm_start.input_mean_.copy(), warm_start.input_scale_.copy()
            self.output_mean_, self.output_scale_ = warm_start.output_mean_, warm_start.output_scale_

        def scaled(a, b):
            return (torch.tensor((a - self.input_mean_) / self.input_scale_, dtype=torch.float32),
                    torch.tensor((b - self.output_mean_) / self.output_scale_, dtype=torch.float32).unsqueeze(1))

        tx, ty = scaled(train_x, train_y)
        vx, vy = scaled(x[is_val], y[is_val]) if is_val.any() else (tx, ty)
        torch.manual_seed(s.seed)
        sizes = [len(self.feature_names), *map(int, s.hidden_sizes), 1]
        layers: list[torch.nn.Module] = []
        for i in range(len(sizes) - 1):
            layers.append(torch.nn.Linear(sizes[i], sizes[i + 1]))
            if i < len(sizes) - 2:
                layers.append(torch.nn.ReLU())
        net = torch.nn.Sequential(*layers)
        if warm_start is not None:
            with torch.no_grad():
                for module, w, b in zip([m for m in net if isinstance(m, torch.nn.Linear)], warm_start.weights_,
                                        warm_start.biases_):
                    module.weight.copy_(torch.tensor(w.T, dtype=torch.float32))
                    module.bias.copy_(torch.tensor(b, dtype=torch.float32))
        optimiser = torch.optim.Adam(net.parameters(), lr=s.learning_rate, foreach=True)
        if s.schedule == "one-cycle":
            steps_per_epoch = -(-tx.shape[0] // s.batch_size)
            scheduler = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=s.learning_rate, epochs=s.max_epochs,
                                                            steps_per_epoch=steps_per_epoch)
        else:
            scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(optimiser, factor=0.1,
                                                                   patience=max(1, s.patience // 2))
        loss_fn = {"mse": torch.nn.MSELoss, "l1": torch.nn.L1Loss, "huber": torch.nn.HuberLoss}[s.loss]()
        generator = torch.Generator().manual_seed(s.seed)
        best, best_state, best_epoch, stale = np.inf, None, 0, 0
        train_curve, val_curve = [], []
        start = time.perf_counter()
        with progress_bar(total=s.max_epochs, desc="training", unit="epoch", enabled=progress) as bar:
            for epoch in range(s.max_epochs):
                net.train()
                order = torch.randperm(tx.shape[0], generator=generator)
                total = 0.0
                for i in range(0, tx.shape[0], s.batch_size):
                    batch = order[i:i + s.batch_size]
                    optimiser.zero_grad()
                    loss = loss_fn(net(tx[batch]), ty[batch])
                    loss.backward()
                    optimiser.step()
                    if s.schedule == "one-cycle":
                        scheduler.step()
                    total += loss.item() * batch.numel()
                net.eval()
                with torch.no_grad():
                    val = float(loss_fn(net(vx), vy))
                if s.schedule != "one-cycle":
                    scheduler.step(val)
                train_curve.append(total / tx.shape[0])
                val_curve.append(val)
                bar.update(1)
                if val < best - 1e-12:
                    best, best_epoch, stale = val, epoch, 0
                    best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
                else:
                    stale += 1
                    if s.schedule == "plateau" and stale >= s.patience:
                        break
        net.load_state_dict(best_state)
        linear = [m for m in net if isinstance(m, torch.nn.Linear)]
        self.weights_ = [m.weight.detach().numpy().T.astype(np.float64).copy() for m in linear]
        self.biases_ = [m.bias.detach().numpy().astype(np.float64).copy() for m in linear]
        self.history_ = {"train_loss": train_curve, "val_loss": val_curve, "best_epoch": best_epoch,
                         "epochs_run": len(val_curve), "best_val_loss": best, "train_rows": int(tx.shape[0]),
                         "val_rows": int(is_val.sum()), "val_days": int(n_val),
                         "fit_time_s": time.perf_counter() - start}
        self._folded = None
        return self

    # ------------------------------------------------------------------ inference (numpy)
    def _check_fitted(self) -> None:
        if not self.weights_:
            raise DataError("policy is not trained: call fit() or load_policy() first")

    def to_network(self) -> Network:
        """The trained network as numpy arrays, scaling folded in (kept until the next fit)."""
        if self._folded is None:
            self._check_fitted()
            w, b = fold_arrays(self.weights_, self.biases_, self.input_mean_, self.input_scale_, self.output_mean_,
                               self.output_scale_)
            self._folded = Network(feature_names=tuple(self.feature_names), weights=tuple(w), biases=tuple(b),
                                   members=self.settings.members, input_min=self.input_min_,
                                   input_max=self.input_max_, params=self.params, forecast=self.forecast,
                                   price_regime=self.price_regime_)
        return self._folded

    def _fold(self, dtype=FLOAT64) -> tuple:
        return self.to_network().folded(dtype)

    def predict(self, inputs: np.ndarray, dtype=np.float64) -> np.ndarray:
        """Power for each row of ``inputs`` [kW] (unclipped), computed in numpy.

        ``dtype=numpy.float32`` halves the work per decision for large batches; its
        results differ from float64 by about 1e-6 kW.
        """
        weights, biases = self._fold(np.dtype(dtype))
        x = np.asarray(inputs)
        if x.ndim != 2 or x.shape[1] != len(self.feature_names):
            raise DataError(f"inputs must have shape (rows, {len(self.feature_names)}): "
                            f"{', '.join(self.feature_names)}")
        if x.shape[0] <= PREDICT_CHUNK_ROWS:
            return forward_folded(weights, biases, x.astype(dtype, copy=False)).astype(np.float64, copy=False)
        out = np.empty(x.shape[0], dtype=np.float64)
        for i in range(0, x.shape[0], PREDICT_CHUNK_ROWS):  # blocks keep each layer's activations in cache
            out[i:i + PREDICT_CHUNK_ROWS] = forward_folded(weights, biases,
                                                            x[i:i + PREDICT_CHUNK_ROWS].astype(dtype, copy=False))
        return out

    def forward(self, inputs: np.ndarray, dtype=np.float64) -> np.ndarray:
        """:meth:`predict` without its checks and blocks, for a caller that owns a well-formed batch.

        ``inputs`` must be a C-contiguous array of ``dtype`` with one column per feature.
        """
        weights, biases = self._fold(np.dtype(dtype))
        return forward_folded(weights, biases, inputs)

    def batch_forward(self, rows: int, dtype=np.float64) -> BatchForward:
        """A :class:`~hvacil.policy.inference.BatchForward` for batches of ``rows`` inputs (a fleet's step)."""
        return BatchForward(self.to_network(), rows, dtype)

    def decide(self, features: np.ndarray) -> float:
        """Power for one input vector [kW] (unclipped): the real-time path."""
        return self.to_network().decide(features)

    def predict_torch(self, inputs: np.ndarray) -> np.ndarray:
        """The same network evaluated in torch (float64), to check the numpy path."""
        torch = require("torch", "predict_torch")

        self._check_fitted()
        h = torch.tensor((np.asarray(inputs, dtype=np.float64) - self.input_mean_) / self.input_scale_)
        for i, (w, b) in enumerate(zip(self.weights_, self.biases_)):
            h = h @ torch.tensor(w) + torch.tensor(b)
            if i < len(self.weights_) - 1:
                h = torch.relu(h)
        return (h[:, 0] * self.output_scale_ + self.output_mean_).numpy()

    # ------------------------------------------------------------------ files
    def metadata(self) -> dict[str, Any]:
        return {
            "format": POLICY_FORMAT,
            "hvacil_version": __version__,
            "feature_names": list(self.feature_names),
            "feature_units": {n: FEATURE_UNITS.get(n, "") for n in self.feature_names},
            "output": {"name": "power_kw", "unit": "kW"},
            "input_mean": self.input_mean_.tolist(),
            "input_scale": self.input_scale_.tolist(),
            "output_mean": self.output_mean_,
            "output_scale": self.output_scale_,
            "input_range": (None if self.input_min_ is None
                            else {"min": self.input_min_.tolist(), "max": self.input_max_.tolist()}),
            "price_regime": None if self.price_regime_ is None else self.price_regime_.to_dict(),
            "params": self.params.to_dict() if self.params is not None else None,
            "forecast": self.forecast,
            "settings": {**{k: getattr(self.settings, k) for k in self.settings.__slots__},
                         "hidden_sizes": list(self.settings.hidden_sizes)},
            "history": {k: v for k, v in self.history_.items() if k not in ("train_loss", "val_loss")},
        }

    def save(self, path: str | Path) -> Path:
        """Write the model as one ``.npz`` file, atomically: weights, scaling, features, parameters, version."""
        self._check_fitted()
        arrays = {f"weight_{i}": w for i, w in enumerate(self.weights_)}
        arrays.update({f"bias_{i}": b for i, b in enumerate(self.biases_)})
        arrays["metadata"] = np.array(json.dumps(self.metadata()))

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as handle:
                np.savez(handle, **arrays)

        return write_atomic(path, write)


def train_policy(dataset, settings: TrainingSettings, progress: bool = False,
                 warm_start: MLPPolicy | None = None) -> MLPPolicy:
    """Algorithm 1, step 2: the network trained on a labelled data set (a
    :class:`~hvacil.learning.labelling.LabelledDataset`), the one way hvacil trains a policy.

    Rows are grouped by date, so a day's expert rows (and every DAgger round's visited
    rows) fall on the same side of the validation split. ``warm_start`` continues from a
    trained network of the same shape (DAgger's rounds).
    """
    return MLPPolicy(settings=settings, feature_names=dataset.feature_names, forecast=dataset.forecast).fit(
        dataset.features(), dataset.labels, groups=dataset.groups, params=dataset.params, progress=progress,
        warm_start=warm_start)


def combine_members(members: list[MLPPolicy], settings: TrainingSettings | None = None) -> MLPPolicy:
    """One network whose power is the mean of ``members``' (same inputs and layers): exact to round-off.

    Layer by layer the members sit side by side: the first layer's matrices are joined,
    every later hidden layer is block-diagonal (no member sees another's neurons), and
    the output layer averages. Each member's input and output scaling is folded into
    its block and expressed in the first member's, so the result is an ordinary
    :class:`MLPPolicy` for every consumer (files, the torch-free runtime, ONNX).
    """
    if not members:
        raise DataError("combine_members needs at least one trained policy")
    for m in members:
        m._check_fitted()
    base = members[0]
    shapes = [w.shape for w in base.weights_]
    if any(tuple(m.feature_names) != tuple(base.feature_names) or [w.shape for w in m.weights_] != shapes
           for m in members):
        raise DataError("combine_members: the policies have other inputs or layers")
    k = len(members)
    folded = [fold_arrays(m.weights_, m.biases_, m.input_mean_, m.input_scale_, m.output_mean_, m.output_scale_)
              for m in members]
    mean, scale, out_mean, out_scale = base.input_mean_, base.input_scale_, base.output_mean_, base.output_scale_
    weights = [np.hstack([w[0] * scale[:, None] for w, _ in folded])]
    biases = [np.concatenate([b[0] + mean @ w[0] for w, b in folded])]
    for layer in range(1, len(shapes) - 1):
        rows, cols = shapes[layer]
        block = np.zeros((rows * k, cols * k))
        for i, (w, _) in enumerate(folded):
            block[i * rows:(i + 1) * rows, i * cols:(i + 1) * cols] = w[layer]
        weights.append(block)
        biases.append(np.concatenate([b[layer] for _, b in folded]))
    weights.append(np.vstack([w[-1] for w, _ in folded]) / (k * out_scale))
    biases.append((np.mean([b[-1] for _, b in folded], axis=0) - out_mean) / out_scale)
    histories = [m.history_ for m in members]
    history = {"members": k, "member_seeds": [m.settings.seed for m in members],
               "best_val_loss": float(np.mean([h.get("best_val_loss", np.nan) for h in histories])),
               "best_epoch": int(min(h.get("best_epoch", 0) for h in histories)),
               "epochs_run": int(max(h.get("epochs_run", 0) for h in histories)),
               "train_rows": int(histories[0].get("train_rows", 0)), "val_rows": int(histories[0].get("val_rows", 0)),
               "val_days": int(histories[0].get("val_days", 0)),
               "fit_time_s": float(sum(h.get("fit_time_s", 0.0) for h in histories))}
    settings = settings if settings is not None else dataclasses.replace(base.settings, members=k)
    if settings.members != k or tuple(settings.hidden_sizes) != tuple(s[1] for s in shapes[:-1]):
        raise DataError(f"combine_members: settings say members={settings.members}, hidden_sizes="
                        f"{settings.hidden_sizes}; the policies are {k} of {tuple(s[1] for s in shapes[:-1])}")
    return MLPPolicy(settings=settings, feature_names=base.feature_names, params=base.params, weights_=weights,
                     biases_=biases, input_mean_=mean.copy(), input_scale_=scale.copy(),
                     input_min_=None if base.input_min_ is None else base.input_min_.copy(),
                     input_max_=None if base.input_max_ is None else base.input_max_.copy(),
                     output_mean_=out_mean, output_scale_=out_scale, history_=history, forecast=base.forecast,
                     price_regime_=base.price_regime_)


def load_policy(path: str | Path, params: Parameters | None = None, *, allow_mismatch: bool = False) -> MLPPolicy:
    """Read a policy written by :meth:`MLPPolicy.save` (needs numpy only).

    Parameters
    ----------
    path : str or Path
    params : Parameters, optional
        The parameters it will control with. If they differ from those it imitates, or
        the policy records none, :class:`ModelMismatchError` says so, unless
        ``allow_mismatch``.
    """
    file = read_policy_file(path)
    meta = file.metadata
    used = check_parameters(file, params, allow_mismatch)
    settings = dict(meta["settings"])
    try:
        settings["hidden_sizes"] = tuple(settings["hidden_sizes"])
        training = TrainingSettings(**settings)
    except (KeyError, TypeError, DataError) as exc:
        raise DataError(f"{file.path}: the policy's training settings are not valid ({exc})") from None
    if (tuple(h * training.members for h in training.hidden_sizes)
            != tuple(w.shape[1] for w in file.weights[:-1])):
        raise DataError(f"{file.path}: the settings' hidden_sizes {training.hidden_sizes} (members "
                        f"{training.members}) do not match the weights")
    ranges = meta.get("input_range")
    return MLPPolicy(
        settings=training, feature_names=tuple(meta["feature_names"]), params=used,
        weights_=list(file.weights), biases_=list(file.biases),
        input_mean_=np.array(meta["input_mean"], dtype=float), input_scale_=np.array(meta["input_scale"], dtype=float),
        input_min_=None if ranges is None else np.array(ranges["min"], dtype=float),
        input_max_=None if ranges is None else np.array(ranges["max"], dtype=float),
        output_mean_=float(meta["output_mean"]), output_scale_=float(meta["output_scale"]),
        history_=dict(meta.get("history") or {}), forecast=meta.get("forecast"),
        price_regime_=PriceRegime.from_dict(meta.get("price_regime")))
