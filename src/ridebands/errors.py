"""One exception hierarchy for ridebands (layer 1).

Every error a user can cause derives from :class:`RidebandsError`. A value outside what is
allowed raises a :class:`ValueError` subclass (:class:`ParameterError` and its children), an
argument of the wrong type a :class:`TypeError` subclass (:class:`ParameterTypeError`), so
code that catches the built-in exceptions keeps working, as with python-control and
scipy. Each message names the field, the value and what is allowed.

Examples
--------
>>> import ridebands as rb
>>> try:
...     rb.HalfCar(m_c=-1.0)
... except rb.ParameterError as e:
...     print(e)
m_c = -1 is not allowed: a finite number > 0
>>> isinstance(rb.ParameterError("x", 1, "2"), ValueError)
True
>>> isinstance(rb.ParameterTypeError("x", 1, "a str"), TypeError)
True
"""

from __future__ import annotations

import math

__all__ = [
    "RidebandsError",
    "ParameterError",
    "ParameterTypeError",
    "ConfigError",
    "SimulationError",
    "ResourceError",
    "DesignError",
    "LimitViolation",
    "WorkerError",
]


def describe(value, limit: int = 80) -> str:
    """A value as the user would write it: numbers plainly (no ``np.float64(…)``), strings
    quoted, long things shortened."""
    try:
        import numpy as np

        if isinstance(value, np.generic):
            value = value.item()
        elif isinstance(value, np.ndarray):
            if value.size > 6:
                return f"an array of shape {value.shape}"
            value = value.tolist()
    except ImportError:  # pragma: no cover - numpy is a dependency
        pass
    if isinstance(value, float):
        text = "nan" if math.isnan(value) else f"{value:g}" if abs(value) < 1e16 else repr(value)
    elif isinstance(value, str):
        text = repr(value)
    elif isinstance(value, type):
        text = value.__name__
    elif isinstance(value, list | tuple):
        text = "[" + ", ".join(describe(v, 20) for v in value) + "]"
    elif value is None or isinstance(value, bool | int):
        text = repr(value)
    else:
        text = f"a {type(value).__name__}"
    return text if len(text) <= limit else text[: limit - 1] + "…"


class RidebandsError(Exception):
    """Base class of every ridebands error.

    Examples
    --------
    >>> import ridebands as rb
    >>> issubclass(rb.DesignError, RidebandsError), issubclass(rb.ParameterTypeError, TypeError)
    (True, True)
    """


class ParameterError(RidebandsError, ValueError):
    """A parameter has a value outside what is allowed.

    Parameters
    ----------
    field : str
        Name of the offending parameter, as the user wrote it (``"m_c"``, ``"--fs"``,
        ``"road.class"``).
    value : object
        The value given.
    allowed : str
        What would have been accepted.

    Examples
    --------
    >>> str(ParameterError("fs", 50.0, "a rate >= 85.4 Hz"))
    'fs = 50 is not allowed: a rate >= 85.4 Hz'
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {describe(value)} is not allowed: {allowed}")

    def __reduce__(self):  # picklable across process pools
        return (type(self), (self.field, self.value, self.allowed))


class ParameterTypeError(RidebandsError, TypeError):
    """An argument has the wrong type.

    Parameters
    ----------
    field : str
        Name of the argument.
    value : object
        The value given (its type is named in the message).
    allowed : str
        The types accepted.

    Examples
    --------
    >>> str(ParameterTypeError("car", 3, "a ridebands.HalfCar"))
    'car: an int is not allowed: a ridebands.HalfCar'
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        article = "an" if type(value).__name__[:1].lower() in "aeiou" else "a"
        super().__init__(f"{field}: {article} {type(value).__name__} is not allowed: {allowed}")

    def __reduce__(self):
        return (type(self), (self.field, self.value, self.allowed))


class ConfigError(ParameterError):
    """A configuration file has an unknown key or an impossible value.

    Examples
    --------
    >>> str(ConfigError("road.class", "Z", "an ISO 8608 class A..H"))
    "road.class = 'Z' is not allowed: an ISO 8608 class A..H"
    """


class SimulationError(ParameterError):
    """A simulation request cannot be carried out as asked (grid, rate, range).

    Examples
    --------
    >>> isinstance(SimulationError("fs", 50.0, ">= 85.4 Hz"), ValueError)
    True
    """


class ResourceError(ParameterError):
    """A request would need more memory (or disk) than is allowed; the message gives the
    estimate and the limit.

    Parameters
    ----------
    field : str
        What would be allocated (``"simulate"``, ``"--runs"``…).
    value : str
        The estimate, e.g. ``"2.4 GB"``.
    allowed : str
        The limit and what to change.

    Examples
    --------
    >>> str(ResourceError("--fs", "9.6 GB", "at most 12 GB"))
    '--fs would need about 9.6 GB: at most 12 GB'
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        RidebandsError.__init__(self, f"{field} would need about {value}: {allowed}")


class DesignError(RidebandsError, ValueError):
    """A controller synthesis failed, was infeasible, or failed its own verification.

    The message names the cause and what to relax.

    Examples
    --------
    >>> import ridebands as rb
    >>> try:
    ...     rb.synthesis.design_ffhinf(rb.QuarterCar(), rb.synthesis.Constraints(stroke=0.001),
    ...                               check=None)
    ... except DesignError as e:
    ...     print("stroke" in str(e))
    True
    """


class LimitViolation(DesignError):
    """A design breaks a hard limit in the time-domain check of the scenario it runs on.

    Parameters
    ----------
    message : str
        What broke.
    broken : dict
        Limit name → (value reached, limit), e.g. ``{"stroke": (0.157, 0.08)}``.
    peaks : dict
        Every peak measured (stroke, tire-load ratio, force).
    design : object, optional
        The design that breaks the limits (a ``ridebands.synthesis.Design``, its figures in
        ``design.verification``), for a caller that reports it; kept through pickling (a
        worker process's error reaches the parent with it).

    Examples
    --------
    >>> e = LimitViolation("stroke 0.157 m > 0.08 m", {"stroke": (0.157, 0.08)})
    >>> e.broken["stroke"], isinstance(e, DesignError), e.design
    ((0.157, 0.08), True, None)
    """

    def __init__(self, message: str, broken: dict | None = None, peaks: dict | None = None,
                 *, design=None):
        self.broken = dict(broken or {})
        self.peaks = dict(peaks or {})
        self.design = design
        super().__init__(message)

    def __reduce__(self):
        return (type(self), (str(self), self.broken, self.peaks), {"design": self.design})


class WorkerError(RidebandsError, RuntimeError):
    """A worker process died before returning its result (killed from outside, or out of
    memory).

    Examples
    --------
    >>> isinstance(WorkerError("a worker process died"), RuntimeError)
    True
    """
