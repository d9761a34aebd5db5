"""Validation at the boundary (layer 1): numbers, integers, choices, seeds, bands, arrays,
keyword aliases, and a memory estimate before a large allocation.

Every helper returns the cleaned value or raises a :mod:`ridebands.errors` exception that
names the field, the value and what is allowed. One validator per kind, shared by the
configuration layer (which names the field by its TOML path, ``actuator.bandwidth``, and
re-raises as :class:`ridebands.errors.ConfigError` through :func:`config_value`) and the API:
:func:`check_real` (a number), :func:`check_positive` (a positive number), :func:`check_int`,
:func:`check_choice` and :func:`check_bool`. A number is a real number that is not a bool
(``True``, ``numpy.bool_``) nor a string; NaN is never a number here, and inf only where a
field allows it (``allow_inf``).

Examples
--------
>>> from ridebands.checks import check_positive, check_int
>>> check_positive("fs", 1000)
1000.0
>>> check_int("n_runs", 3.0, minimum=1)
3
>>> check_int("seed", 1.5)
Traceback (most recent call last):
...
ridebands.errors.ParameterError: seed = 1.5 is not allowed: an integer
"""

from __future__ import annotations

import math
import numbers
import os

import numpy as np

from .errors import ParameterError, ParameterTypeError, ResourceError

__all__: list[str] = []  # internal helpers, imported by name


def _to_float(field: str, value) -> float:
    """float(value) for a real number; a wrong type (str, bool, None, a sequence) is a
    :class:`ParameterTypeError`."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.ndim == 0 and \
                np.issubdtype(value.dtype, np.number) and value.dtype != bool:
            return float(value)
        raise ParameterTypeError(field, value, "a real number")
    return float(value)


def check_real(field: str, value, *, minimum: float | None = None,
               maximum: float | None = None, allow_inf: bool = False) -> float:
    """A finite real number, optionally within [minimum, maximum]; a wrong type is a
    :class:`ParameterTypeError`, a bad value a :class:`ParameterError`."""
    x = _to_float(field, value)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ParameterError(field, value, "a finite real number")
    if minimum is not None and x < minimum:
        raise ParameterError(field, value, f"a number >= {minimum:g}")
    if maximum is not None and x > maximum:
        raise ParameterError(field, value, f"a number <= {maximum:g}")
    return x


def check_positive(field: str, value, *, allow_zero: bool = False, allow_inf: bool = False,
                   maximum: float | None = None) -> float:
    """``float(value)`` if finite and > 0 (or >= 0 with ``allow_zero``; inf accepted with
    ``allow_inf``; at most ``maximum``); a wrong type is a :class:`ParameterTypeError`, a bad
    value a :class:`ParameterError`."""
    x = _to_float(field, value)
    ok = x >= 0.0 if allow_zero else x > 0.0
    if not (ok and (math.isfinite(x) or (allow_inf and x == math.inf))):
        bound = ">= 0" if allow_zero else "> 0"
        raise ParameterError(field, value, f"a number {bound} (or inf)" if allow_inf
                             else f"a finite number {bound}")
    if maximum is not None and x > maximum and not (allow_inf and x == math.inf):
        raise ParameterError(field, value, f"a number <= {maximum:g}")
    return x


def config_value(check, field: str, value, **options):
    """``check(field, value, **options)`` for a configuration key: its errors (of value or
    type) become a :class:`ridebands.errors.ConfigError` naming the TOML path ``field``.

    Examples
    --------
    >>> config_value(check_positive, "actuator.bandwidth", 60)
    60.0
    >>> config_value(check_positive, "actuator.bandwidth", "60")
    Traceback (most recent call last):
    ...
    ridebands.errors.ConfigError: actuator.bandwidth = '60' is not allowed: a real number
    """
    from .errors import ConfigError

    try:
        return check(field, value, **options)
    except (ParameterError, ParameterTypeError) as e:
        raise ConfigError(field, value, e.allowed) from None


def check_int(field: str, value, *, minimum: int | None = None,
              maximum: int | None = None) -> int:
    """An integer (an integral float such as 3.0 is accepted; 1.5 is a bad value, True and
    "3" a wrong type)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ParameterTypeError(field, value, "an integer")
    if isinstance(value, numbers.Integral):
        n = int(value)
    elif isinstance(value, numbers.Real) and math.isfinite(float(value)) \
            and float(value).is_integer():
        n = int(value)
    else:
        raise ParameterError(field, value, "an integer")
    if minimum is not None and n < minimum:
        raise ParameterError(field, value, f"an integer >= {minimum}")
    if maximum is not None and n > maximum:
        raise ParameterError(field, value, f"an integer <= {maximum}")
    return n


def check_seed(field: str, value) -> int:
    """A random seed: an integer >= 0."""
    return check_int(field, value, minimum=0)


def check_bool(field: str, value) -> bool:
    """A real ``bool`` (not 0/1, not a string)."""
    if not isinstance(value, bool | np.bool_):
        raise ParameterTypeError(field, value, "True or False")
    return bool(value)


def check_choice(field: str, value, choices):
    """``value`` if it is one of ``choices``, else ParameterError naming them."""
    try:
        ok = value in choices
    except TypeError:
        ok = False
    if not ok:
        raise ParameterError(field, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


def check_band(field: str, band, *, fmax: float = math.inf, allow_edges: bool = False
               ) -> tuple[float, float]:
    """A frequency band (f1, f2) in Hz with 0 < f1 < f2 (<= fmax). With ``allow_edges``,
    f1 = 0 (a low band) and f2 = inf (a high band) are accepted."""
    try:
        f1, f2 = band
        f1, f2 = float(f1), float(f2)
    except (TypeError, ValueError):
        raise ParameterError(field, band, "two frequencies (f1, f2) in Hz") from None
    low_ok = f1 >= 0 if allow_edges else f1 > 0
    high_ok = (f2 <= fmax or (allow_edges and math.isinf(f2))) and not math.isnan(f2)
    if not (math.isfinite(f1) and low_ok and f2 > f1 and high_ok):
        edges = "0 <= f1 < f2 (f2 may be inf)" if allow_edges else "0 < f1 < f2"
        cap = f" <= {fmax:g} Hz" if math.isfinite(fmax) else " Hz"
        raise ParameterError(field, (f1, f2), f"{edges}{cap}")
    if allow_edges and f1 == 0 and math.isinf(f2):
        raise ParameterError(field, (f1, f2), "a band narrower than (0, inf): use band_hz=None "
                             "for the entire frequency range")
    return f1, f2


def _has_bool(value) -> bool:
    """True for a bool array, or a (nested) list or tuple holding a bool."""
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype == bool or (value.dtype == object
                                       and any(_has_bool(v) for v in value.flat))
    if isinstance(value, list | tuple):
        return any(_has_bool(v) for v in value)
    return False


def check_finite_array(field: str, value, *, shape=None, ndim: int | None = None) -> np.ndarray:
    """A float array with no NaN or inf (and a given shape or number of dimensions); bools
    (``True``, ``numpy.bool_``, a bool array) are not numbers here."""
    if _has_bool(value):
        raise ParameterTypeError(field, value, "an array of real numbers (not bools)")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(field, value, "an array of real numbers") from None
    if ndim is not None and a.ndim != ndim:
        raise ParameterError(field, f"shape {a.shape}", f"a {ndim}-D array")
    if shape is not None and a.shape != tuple(shape):
        raise ParameterError(field, f"shape {a.shape}", f"shape {tuple(shape)}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(field, "NaN or inf values", "finite numbers")
    return a


def pop_aliases(kwargs: dict, aliases: dict, given: dict, defaults: dict,
                function: str) -> dict:
    """Map accepted aliases onto their parameters, python-control style.

    ``aliases`` maps a parameter name to its alias names, ``given`` holds the parameters'
    values as passed and ``defaults`` their signature defaults. An alias and its parameter
    both given, or an unknown keyword, is a :class:`TypeError` as for any Python function.

    Examples
    --------
    >>> pop_aliases({"x0": None}, {"initial_state": ["x0"]}, {"initial_state": "equilibrium"},
    ...             {"initial_state": "equilibrium"}, "simulate")
    {'initial_state': None}
    """
    out = dict(given)
    for name, names in aliases.items():
        for alias in names:
            if alias in kwargs:
                if not _is_default(out[name], defaults[name]):
                    raise ParameterTypeError(alias, kwargs[alias],
                                             f"only one of '{name}' and its alias '{alias}'")
                out[name] = kwargs.pop(alias)
    if kwargs:
        key = sorted(kwargs)[0]
        raise TypeError(f"{function}() got an unexpected keyword argument '{key}'")
    return out


#: every retired parameter name of the public API → its name now (docs/architecture.md's
#: glossary); :func:`renamed` accepts the old names for one release
RETIRED_NAMES = {"car": "vehicle", "n_realisations": "n_runs", "runs": "n_runs",
                 "mc_runs": "n_runs", "report_band": "report_band_hz",
                 "weights": "lqr_weights or comfort_weights"}


def old_name(old: str, new: str) -> None:
    """Warn that the attribute ``old`` is now called ``new`` (a :class:`DeprecationWarning`;
    the alias of an attribute, as :func:`renamed` is of a keyword).

    Parameters
    ----------
    old, new : str

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     old_name("car", "vehicle")
    >>> w[0].category.__name__
    'DeprecationWarning'
    """
    import warnings

    warnings.warn(f"'{old}' is now called '{new}' (the old name goes in the next release)",
                  DeprecationWarning, stacklevel=3)


def renamed(**old_to_new):
    """Keep a function's retired keyword names working for one release (python-control's
    alias tables): a call with an old name passes it on under its new name with a
    :class:`DeprecationWarning`; the old and the new name together are a
    :class:`ridebands.errors.ParameterTypeError`.

    Parameters
    ----------
    **old_to_new
        Old name = new name.

    Examples
    --------
    >>> import warnings
    >>> @renamed(car="vehicle")
    ... def mass(vehicle):
    ...     return vehicle
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     mass(car=3)
    3
    """
    import functools
    import inspect
    import warnings

    def wrap(fn):
        positional = [p.name for p in inspect.signature(fn).parameters.values()
                      if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]

        @functools.wraps(fn)
        def call(*args, **kwargs):
            for old, new in old_to_new.items():
                if old in kwargs:
                    if new in kwargs or new in positional[:len(args)]:
                        raise ParameterTypeError(old, kwargs[old],
                                                 f"only one of '{new}' and its old name "
                                                 f"'{old}'")
                    warnings.warn(f"{fn.__qualname__}: '{old}' is now called '{new}' (the "
                                  "old name goes in the next release)", DeprecationWarning,
                                  stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            return fn(*args, **kwargs)

        call.renamed_parameters = dict(old_to_new)
        return call

    return wrap


def _is_default(value, default) -> bool:
    if value is default:
        return True
    simple = (str, bool, int, float, type(None))
    return isinstance(value, simple) and isinstance(default, simple) and value == default


def memory_limit() -> int:
    """Bytes one array may take: ``RIDEBANDS_MAX_MEMORY`` (bytes) if set, else half of the
    physical memory."""
    env = os.environ.get("RIDEBANDS_MAX_MEMORY")
    if env:
        try:
            value = float(env)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value >= 1):
            raise ParameterError("RIDEBANDS_MAX_MEMORY", env, "a number of bytes >= 1")
        return int(value)
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - non-POSIX
        total = 8 << 30
    return int(total // 2)


def check_memory(what: str, n_bytes: float, hint: str) -> None:
    """Refuse an allocation of ``n_bytes`` above :func:`memory_limit`, naming the estimate,
    the limit and what to change (``hint``)."""
    limit = memory_limit()
    if n_bytes > limit:
        raise ResourceError(what, _size(n_bytes), f"at most {_size(limit)} of memory "
                            f"(RIDEBANDS_MAX_MEMORY); {hint}")


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    return f"{n:.3g} PB"  # pragma: no cover


#: the range of a design weight: the weights scale outputs normalised by their limits (the
#: body acceleration's weight is 1), so beyond 1e6 either way the weighted plant spans more
#: than 12 decades and the Riccati and LMI solvers lose the small terms (overflow, or a
#: "rank-deficient D12" that is only rounding)
WEIGHT_RANGE = (1e-6, 1e6)


def check_weight(field: str, value) -> float:
    """A design weight: a finite number within :data:`WEIGHT_RANGE`.

    Examples
    --------
    >>> check_weight("lqr_weights.force", 0.1)
    0.1
    >>> check_weight("lqr_weights.force", 1e300)
    Traceback (most recent call last):
    ...
    ridebands.errors.ParameterError: lqr_weights.force = 1e+300 is not allowed: a number in \
[1e-06, 1e+06] (a weight relative to the body acceleration's 1)
    """
    x = check_positive(field, value)
    lo, hi = WEIGHT_RANGE
    if not lo <= x <= hi:
        raise ParameterError(field, value, f"a number in [{lo:g}, {hi:g}] (a weight relative "
                             "to the body acceleration's 1)")
    return x


def check_weights(field: str, value, names) -> dict:
    """A dict of design weights keyed by some of ``names`` (None: empty), each checked by
    :func:`check_weight` as ``field.name``."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ParameterTypeError(field, value, "a dict of weights keyed by "
                                 + ", ".join(names))
    for k in value:
        if k not in names:
            raise ParameterError(field, k, "one of " + ", ".join(names))
    return {k: check_weight(f"{field}.{k}", v) for k, v in value.items()}


def check_numbers(field: str, value, *, positive: bool = False) -> tuple[float, ...]:
    """A non-empty sequence (list, tuple, 1-D array) of finite numbers (> 0 with
    ``positive``), each checked as ``field[i]``; a string or a scalar is a
    :class:`ParameterTypeError`."""
    if isinstance(value, np.ndarray):
        value = value.tolist() if value.ndim == 1 else value
    if not isinstance(value, list | tuple):
        raise ParameterTypeError(field, value, "a list of numbers")
    if not value:
        raise ParameterError(field, value, "a non-empty list of numbers")
    check = check_positive if positive else check_real
    return tuple(check(f"{field}[{i}]", v) for i, v in enumerate(value))


#: the keys of a dilated-LMI scalar search (``search=`` of the H∞ designs)
SEARCH_KEYS = ("sigmas", "deltas", "budget")


def check_search(field: str, value) -> dict:
    """A scalar search: a dict (None: empty) with some of ``sigmas``, ``deltas`` (non-empty
    lists of finite numbers > 0) and ``budget`` (an integer >= 1, the solves).

    Examples
    --------
    >>> check_search("search", {"sigmas": [1, 3], "budget": 4.0})
    {'sigmas': (1.0, 3.0), 'budget': 4}
    """
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ParameterTypeError(field, value, "a dict with the keys " + ", ".join(SEARCH_KEYS))
    out = {}
    for k, v in value.items():
        if k not in SEARCH_KEYS:
            raise ParameterError(field, k, "the keys " + ", ".join(repr(s) for s in SEARCH_KEYS))
        out[k] = check_int(f"{field}.budget", v, minimum=1) if k == "budget" else \
            check_numbers(f"{field}.{k}", v, positive=True)
    return out


def check_callable(field: str, value):
    """``value`` if it is None or callable."""
    if value is not None and not callable(value):
        raise ParameterTypeError(field, value, "a callable or None")
    return value
