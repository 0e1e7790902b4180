"""The scaled inputs and output a reinforcement-learning agent sees (``HvacilEnv(normalize=True)``).

Deep-RL libraries expect an action in ``[-1, 1]`` and observations of order one; hvacil's
inputs are in physical units (:data:`~hvacil.policy.features.FEATURE_UNITS`). One
:class:`AgentScaling` maps both ways, with constants fixed per kind of input (not fitted to
any data, so an agent trained on one set of days sees the same scale on any other):

=================================================  ================  ==========================
input                                              scaled as         so that
=================================================  ================  ==========================
temperatures [°C]: outdoor, indoor, mass, Tmin     (x - 10) / 20     -30 °C -> -2, 30 °C -> 1
hour, hours to the band's next change [h]          (x - 12) / 12     0 h -> -1, 24 h -> 1
prices and price differences [cents/kWh]           x / 10            wholesale ~0.3
powers [kW]: need, greedy, Pmax                    x / Pmax          Pmax -> 1
the unit ran (0 or 1)                              x                 as it is
hours in state [h]                                 x / 24            the cap -> 1
change of Tmin [K]                                 x / 5
=================================================  ================  ==========================

The observation space is ``[-1000, 1000]`` per input (:data:`OBSERVATION_BOUND`), a
finite box as RL libraries prefer: every temperature, price and tariff hvacil's readers
admit scales well inside it (a 10,000 $/MWh price with the largest adder and tax is
about 250). It bounds nothing: an input is scaled, never clipped.

``Pmax`` is the most the equipment can draw at any outdoor temperature from -40 to 40 °C
(:func:`max_power_kw`). The action ``a`` is the electric power ``(a + 1) / 2 * Pmax``: -1 is
off, 1 full power. For a unit that also cools (up to ``Cmax``, :func:`min_power_kw`) the action
spans both modes: ``-Cmax + (a + 1) / 2 * (Pmax + Cmax)``, -1 full cooling.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .features import FEATURE_UNITS, feature_names

#: (offset, scale) of each kind of input: scaled = (x - offset) / scale; the kind is read off the input's unit.
TEMPERATURE_SCALE = (10.0, 20.0)
HOURS_OF_DAY_SCALE = (12.0, 12.0)
PRICE_SCALE = (0.0, 10.0)
HOURS_IN_STATE_SCALE = (0.0, 24.0)
BAND_CHANGE_SCALE = (0.0, 5.0)
#: The bound of the scaled observation space (each input in [-bound, bound]).
OBSERVATION_BOUND = 1000.0
#: The outdoor temperatures over which Pmax is taken [°C].
PMAX_GRID_C = np.linspace(-40.0, 40.0, 161)


def max_power_kw(params) -> float:
    """The most the equipment of ``params`` draws [kW] at any outdoor temperature from -40 to 40 °C: the top of the
    environment's action."""
    return float(np.max(params.equipment.limits(params.model, PMAX_GRID_C).max_power_kw))


def min_power_kw(params) -> float:
    """The bottom of the environment's action [kW]: minus the most the equipment cools with at any outdoor
    temperature from -40 to 40 °C (0 for a unit that only heats)."""
    return -float(np.max(params.equipment.cooling_limits(params.model, PMAX_GRID_C)[1]))


def _offset_scale(name: str, pmax_kw: float) -> tuple[float, float]:
    unit = FEATURE_UNITS[name]
    if name in ("hour", "hours_to_band_change"):
        return HOURS_OF_DAY_SCALE
    if name == "hours_in_state":
        return HOURS_IN_STATE_SCALE
    if name == "on":
        return (0.0, 1.0)
    if name == "band_change_k":
        return BAND_CHANGE_SCALE
    if unit.startswith("°C"):
        return TEMPERATURE_SCALE
    if unit.startswith("cents/kWh"):
        return PRICE_SCALE
    if unit.startswith("kW"):
        return (0.0, pmax_kw)
    raise AssertionError(f"no scale for input {name!r} ({unit})")  # pragma: no cover - a new input needs its scale


class AgentScaling:
    """The observation and action scaling of one feature set and one building (see the module docstring).

    Parameters
    ----------
    feature_set : str
    params : Parameters
        The building: its equipment gives ``Pmax``.
    """

    def __init__(self, feature_set: str, params) -> None:
        self.feature_set = feature_set
        self.names = feature_names(feature_set)
        self.max_power_kw = max_power_kw(params)
        self.min_power_kw = min_power_kw(params)
        if not self.max_power_kw > 0.0:
            raise ConfigError(f"the equipment's largest power is {self.max_power_kw!r} kW: nothing to scale by")
        pairs = np.array([_offset_scale(n, self.max_power_kw) for n in self.names], dtype=float)
        self.offset, self.scale = pairs[:, 0], pairs[:, 1]

    def observation(self, inputs: np.ndarray) -> np.ndarray:
        """The scaled observation (float32) of a row of inputs in their physical units."""
        return ((np.asarray(inputs, dtype=float) - self.offset) / self.scale).astype(np.float32)

    def inputs(self, observation: np.ndarray) -> np.ndarray:
        """The inputs in physical units of a scaled observation (the inverse of :meth:`observation`)."""
        return np.asarray(observation, dtype=float) * self.scale + self.offset

    def power_kw(self, action: float) -> float:
        """The electric power [kW] of a scaled action: ``(a + 1) / 2 * Pmax`` (outside [-1, 1] it leaves [0, Pmax]
        and the plant holds it, as it holds any command); for a unit that cools, ``-Cmax + (a + 1) / 2 * (Pmax +
        Cmax)``, -1 full cooling."""
        return self.min_power_kw + (float(action) + 1.0) / 2.0 * (self.max_power_kw - self.min_power_kw)

    def action(self, power_kw: float) -> float:
        """The scaled action of a power [kW] (the inverse of :meth:`power_kw`)."""
        return 2.0 * (float(power_kw) - self.min_power_kw) / (self.max_power_kw - self.min_power_kw) - 1.0
