"""One exception hierarchy for ridebands.

Every error a user can cause is a subclass of :class:`ValueError`, so code that
already catches ``ValueError`` keeps working. Each message names the field, the
value and what is allowed.
"""

from __future__ import annotations

__all__ = [
    "RidebandsError",
    "ParameterError",
    "ConfigError",
    "SimulationError",
    "DesignError",
]


class RidebandsError(ValueError):
    """Base class of every ridebands error."""


class ParameterError(RidebandsError):
    """A parameter is outside what is allowed.

    Parameters
    ----------
    field : str
        Name of the offending parameter.
    value : object
        The value given.
    allowed : str
        What would have been accepted.
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed: {allowed}")


class ConfigError(ParameterError):
    """A configuration file has an unknown key or an impossible value."""


class SimulationError(ParameterError):
    """A simulation request cannot be carried out as asked (grid, rate, range)."""


class DesignError(RidebandsError):
    """A controller synthesis failed, was infeasible, or failed its own verification."""


def check_positive(field: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``float(value)`` if finite and positive (or zero when allowed), else raise."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(field, value, "a real number") from None
    ok = x >= 0.0 if allow_zero else x > 0.0
    if not (x == x and abs(x) != float("inf") and ok):
        what = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise ParameterError(field, value, what)
    return x


def check_choice(field: str, value: object, choices) -> object:
    """Return ``value`` if it is one of ``choices``, else raise naming them."""
    if value not in choices:
        raise ParameterError(field, value, "one of " + ", ".join(repr(c) for c in choices))
    return value
