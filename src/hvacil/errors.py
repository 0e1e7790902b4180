"""Typed errors raised by hvacil."""


class HvacilError(Exception):
    """Base class of every error hvacil raises on purpose."""


class ConfigError(HvacilError, ValueError):
    """A parameter or configuration value is missing, unknown or out of range."""


class DataError(HvacilError, ValueError):
    """Input data cannot be read or is not what the reader allows."""


class SolverError(HvacilError, RuntimeError):
    """The optimiser did not reach a proven optimum."""


class ModelMismatchError(HvacilError, ValueError):
    """A saved policy is used with parameters other than those it imitates."""


class MissingDependencyError(HvacilError, ImportError):
    """A step needs an optional dependency that is not installed; the message names the extra that adds it."""


class ControllerError(HvacilError, RuntimeError):
    """A user's controller raised, returned something that is not a decision, or took too long."""


def shown(value, limit: int = 60) -> str:
    """``repr(value)`` of at most ``limit`` characters, for messages: an error never echoes a whole field of
    garbage (or megabytes of input) back."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 3]}... ({len(str(value))} characters)"
