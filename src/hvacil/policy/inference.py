"""A trained network as numpy arrays: the scaling folded into its weights, the forward pass, ensembles' blocks,
batched evaluation, the trained input range and the trained price regime."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np


#: How far outside its training range an input may lie, as a fraction of that range, before it counts.
OOD_MARGIN = 0.05
#: How far outside the training days' range a day's mean price may lie, as a fraction of that range, before the day
#: counts as another price regime. Wider than an input's margin: a day a little cheaper than any trained (a 2020
#: test day against the 2019 training days) is the same regime; a household tariff at 5-10 times the wholesale
#: level is not.
REGIME_MARGIN = 0.5


def fold_arrays(weights, biases, input_mean, input_scale, output_mean: float, output_scale: float
                ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Fold ``(x - input_mean) / input_scale`` and ``y * output_scale + output_mean`` into the first and last layers."""
    w = [x.copy() for x in weights]
    b = [x.copy() for x in biases]
    b[0] = b[0] - (input_mean / input_scale) @ w[0]
    w[0] = w[0] / input_scale[:, None]
    w[-1] = w[-1] * output_scale
    b[-1] = b[-1] * output_scale + output_mean
    return w, b


def forward_folded(weights: Sequence[np.ndarray], biases: Sequence[np.ndarray], inputs: np.ndarray) -> np.ndarray:
    """The network on rows of raw inputs with folded weights (:func:`fold_arrays`): power per row [kW]."""
    h = inputs
    for w, b in zip(weights[:-1], biases[:-1]):
        h = h @ w
        h += b
        np.maximum(h, 0.0, out=h)
    return (h @ weights[-1] + biases[-1])[:, 0]


def member_blocks(weights: Sequence[np.ndarray], biases: Sequence[np.ndarray], members: int) -> tuple:
    """An ensemble's folded weights (see :func:`hvacil.learning.network.combine_members`) as its members' blocks:
    the joined first layer, each later hidden layer's diagonal blocks stacked (members, rows, columns), the
    output layer per member."""
    middle = []
    for w, b in zip(weights[1:-1], biases[1:-1]):
        rows, cols = w.shape[0] // members, w.shape[1] // members
        middle.append((np.stack([w[i * rows:(i + 1) * rows, i * cols:(i + 1) * cols] for i in range(members)]),
                       b.reshape(members, 1, cols).copy()))
    return (weights[0], biases[0], tuple(middle), weights[-1][:, 0].reshape(members, 1, -1).copy(),
            float(biases[-1][0]))


def decide_members(blocks: tuple, features: np.ndarray) -> float:
    """An ensemble's power for one input vector [kW]: one batched product per layer, the work of its members
    instead of the dense matrices' members squared."""
    first_w, first_b, middle, last_w, last_b = blocks
    h = features @ first_w
    h += first_b
    np.maximum(h, 0.0, out=h)
    h = h.reshape(last_w.shape[0], 1, -1)
    for w, b in middle:
        h = np.matmul(h, w)
        h += b
        np.maximum(h, 0.0, out=h)
    return float(np.vdot(h, last_w) + last_b)


def widened_range(low, high, margin: float = OOD_MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """Each input's training range widened by ``margin`` of its width: outside it an input counts as unseen."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    pad = margin * (high - low)
    return low - pad, high + pad


@dataclass(frozen=True, slots=True)
class PriceRegime:
    """The price level of a network's training days: the range of a day's mean price [cents/kWh].

    Each input's range alone does not tell a price level the network never saw: a day of
    household prices (a flat 25 cents/kWh) has every input inside the ranges that
    wholesale days with noise and spikes produced, yet no training day was like it. A
    day whose mean price lies outside the training days' range widened by
    :data:`REGIME_MARGIN` of it is outside the regime. The day's shape is left to the
    inputs' own ranges: a spike or a negative hour is an input outside its box at the
    steps where it matters (a check of the day's spread was tried and moved whole spiky
    days to the fallback rule, which decided them worse than the network).
    """

    mean_low: float
    mean_high: float

    @classmethod
    def of_days(cls, day_prices) -> "PriceRegime":
        """The regime of the days whose prices are ``day_prices`` (one array per day) [cents/kWh]."""
        means = np.array([np.mean(p) for p in day_prices], dtype=float)
        return cls(float(means.min()), float(means.max()))

    @classmethod
    def of_rows(cls, prices, hours) -> "PriceRegime":
        """The regime of training rows in day order, as labelling writes them: each row's price now [cents/kWh] and
        its hour of the day [h]; a day starts where the hour does not increase (the changed copies of a day that
        augmentation adds share its date, so dates cannot tell them apart)."""
        prices, hours = np.asarray(prices, dtype=float), np.asarray(hours, dtype=float)
        starts = np.flatnonzero(np.diff(hours) <= 0.0) + 1
        return cls.of_days(np.split(prices, starts))

    def outside(self, day_prices) -> str | None:
        """Why a day with these prices [cents/kWh] is outside the regime, or None when it is inside."""
        mean = float(np.mean(day_prices))
        pad = REGIME_MARGIN * (self.mean_high - self.mean_low)
        if not self.mean_low - pad <= mean <= self.mean_high + pad:
            return (f"the day's mean price {mean:.3g} cents/kWh is outside the training days' "
                    f"{self.mean_low:.3g} to {self.mean_high:.3g}")
        return None

    def to_dict(self) -> dict[str, float]:
        return {"day_mean_min": self.mean_low, "day_mean_max": self.mean_high}

    @classmethod
    def from_dict(cls, values: Any) -> "PriceRegime | None":
        """The regime a policy file records, or None (files of earlier versions record none)."""
        if not isinstance(values, dict):
            return None
        numbers = [values.get(k) for k in ("day_mean_min", "day_mean_max")]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in numbers):
            return None
        return cls(*(float(v) for v in numbers))


@dataclass(eq=False)
class Network:
    """A trained policy network, ready to evaluate with numpy: folded weights, inputs, trained range, building.

    Attributes
    ----------
    feature_names : tuple of str
        Its inputs, in order (one of :data:`hvacil.policy.features.FEATURE_SETS`).
    weights, biases : tuple of numpy.ndarray
        Per layer, the input and output scaling folded in (:func:`fold_arrays`): the
        network maps raw inputs to power [kW] directly.
    members : int
        Networks averaged in one (an ensemble; the hidden layers are block-diagonal).
    input_min, input_max : numpy.ndarray or None
        Each input's range over the training rows (None when not recorded).
    params : Parameters or None
        The building it imitates.
    forecast : str or None
        The forecast it was trained on, if its inputs use one.
    price_regime : PriceRegime or None
        The price regime of its training days (None when not recorded).
    """

    feature_names: tuple[str, ...]
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    members: int = 1
    input_min: np.ndarray | None = None
    input_max: np.ndarray | None = None
    params: Any = None
    forecast: str | None = None
    price_regime: PriceRegime | None = None
    _blocks: tuple | None = field(default=None, repr=False)
    _cast: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self.weights, self.biases = tuple(self.weights), tuple(self.biases)
        if self.members > 1:
            self._blocks = member_blocks(self.weights, self.biases, self.members)

    def decide(self, features: np.ndarray) -> float:
        """Power for one input vector [kW] (unclipped): the real-time path."""
        if self._blocks is not None:
            return decide_members(self._blocks, features)
        h = features
        weights, biases = self.weights, self.biases
        for w, b in zip(weights[:-1], biases[:-1]):
            h = h @ w
            h += b
            np.maximum(h, 0.0, out=h)
        return float(h @ weights[-1][:, 0] + biases[-1][0])

    def folded(self, dtype=np.float64) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        """The folded weights and biases in ``dtype`` (kept once made)."""
        dtype = np.dtype(dtype)
        if dtype == np.float64:
            return self.weights, self.biases
        if dtype not in self._cast:
            self._cast[dtype] = (tuple(x.astype(dtype) for x in self.weights),
                                 tuple(x.astype(dtype) for x in self.biases))
        return self._cast[dtype]

    def trained_range(self, margin: float = OOD_MARGIN) -> tuple[np.ndarray, np.ndarray] | None:
        """Each input's training range widened by ``margin`` of its width, or None when not recorded."""
        if self.input_min is None:
            return None
        return widened_range(self.input_min, self.input_max, margin)


class BatchForward:
    """The folded network for batches of a fixed size, with every buffer allocated once.

    Each layer's bias rides in its matrix product: the inputs and every hidden layer
    carry a last column of ones (ReLU keeps a one a one), which saves a pass over
    the activations per layer. Write a batch into :attr:`inputs` ``[:, :n_features]``
    and call the object; the returned powers [kW] are a buffer overwritten by the
    next call. The numbers are :func:`forward_folded`'s to round-off.
    """

    def __init__(self, network: Network, rows: int, dtype=np.float64) -> None:
        dtype = np.dtype(dtype)
        weights, biases = network.folded(dtype)
        self.rows = int(rows)
        self.inputs = np.ones((self.rows, weights[0].shape[0] + 1), dtype=dtype)
        self._hidden = [(np.vstack([w, b[None, :]]), np.ones((self.rows, w.shape[1] + 1), dtype=dtype))
                        for w, b in zip(weights[:-1], biases[:-1])]
        self._last = np.concatenate([weights[-1][:, 0], biases[-1]])
        self._out = np.empty(self.rows, dtype=dtype)

    def __call__(self) -> np.ndarray:
        h = self.inputs
        for w, out in self._hidden:
            np.matmul(h, w, out=out[:, :-1])
            np.maximum(out, 0.0, out=out)
            h = out
        return np.matmul(h, self._last, out=self._out)
