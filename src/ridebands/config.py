"""Reading scenario files (layer 1): the one place where a TOML document becomes the models'
keyword arguments.

Every table of a scenario (``[vehicle]``, ``[actuator]``, ``[constraints]``, …) is read by
:func:`from_table`: a table must be a table, an unknown key is refused naming the keys the
table takes, and the model's own :class:`~ridebands.errors.ParameterError` (the models
validate their arguments, and know nothing of files) comes out as a
:class:`~ridebands.errors.ConfigError` naming the key's TOML path (``actuator.bandwidth``).
:func:`check_keys` is the unknown-key rule alone, for tables that are not one model
(``[road]``, ``[simulation]``, ``[motion]``); :func:`read_toml` reads the file.

Examples
--------
>>> from ridebands.vehicles.hardware import Actuator
>>> from_table(Actuator, {"bandwidth": 40.0}, "actuator")
Actuator(bandwidth=40.0, delay=0.0)
>>> from_table(Actuator, {"bandwith": 40.0}, "actuator")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ridebands.errors.ConfigError: actuator.bandwith = 40 is not allowed: a known key of ...
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Callable, Iterable, Mapping
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError, ParameterError, ParameterTypeError

__all__ = ["read_toml", "check_keys", "from_table", "config_errors"]


def read_toml(path: str | Path) -> dict:
    """Parse a TOML file; errors name the file and what went wrong.

    Parameters
    ----------
    path : str or Path

    Examples
    --------
    >>> read_toml("no-such-file.toml")
    Traceback (most recent call last):
    ...
    ridebands.errors.ConfigError: config = 'no-such-file.toml' is not allowed: an existing TOML file
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError("config", str(path), "an existing TOML file") from None
    except IsADirectoryError:
        raise ConfigError("config", str(path), "a TOML file (this path is a folder)") from None
    except PermissionError:
        raise ConfigError("config", str(path), "a readable file") from None
    except UnicodeDecodeError:
        raise ConfigError("config", str(path), "a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("config", str(path), f"valid TOML ({e})") from None
    except OSError as e:
        raise ConfigError("config", str(path), f"a readable file ({e.strerror})") from None


def check_keys(table: str, data, allowed: Iterable[str]) -> None:
    """Refuse a value that is not a table, and a key the table does not take.

    Parameters
    ----------
    table : str
        The table's TOML path, for the message.
    data : object
    allowed : iterable of str

    Examples
    --------
    >>> check_keys("road", {"class": "C"}, ("class", "seed"))
    >>> check_keys("road", {"clas": "C"}, ("class", "seed"))
    Traceback (most recent call last):
    ...
    ridebands.errors.ConfigError: road.clas = 'C' is not allowed: a known key of [road]: class, seed
    """
    allowed = list(allowed)
    if not isinstance(data, Mapping):
        raise ConfigError(table, data, "a TOML table")
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{table}.{key}", data[key],
                              f"a known key of [{table}]: " + ", ".join(allowed))


@contextmanager
def config_errors(table: str):
    """Turn a model's :class:`ParameterError` (and a wrong type) raised inside the block into
    a :class:`ConfigError` naming its key under ``table``; a ConfigError passes unchanged.

    Parameters
    ----------
    table : str
        The table's TOML path.

    Examples
    --------
    >>> from ridebands.errors import ParameterError
    >>> with config_errors("payload"):
    ...     raise ParameterError("mass", 2.0, "a fraction below 0.9")
    Traceback (most recent call last):
    ...
    ridebands.errors.ConfigError: payload.mass = 2 is not allowed: a fraction below 0.9
    """
    try:
        yield
    except ConfigError:
        raise
    except (ParameterError, ParameterTypeError) as e:
        # "bandwidth" or "actuator.bandwidth" → actuator.bandwidth; "sensors" (the block
        # as a whole) → sensors
        field = str(e.field)
        key = field.split(".", 1)[1] if "." in field else \
            "" if field == table.rsplit(".", 1)[-1] else field
        raise ConfigError(f"{table}.{key}" if key else table, e.value, e.allowed) from None


def from_table(cls, data, table: str, *, convert: Mapping[str, Callable] | None = None,
               allowed: Iterable[str] | None = None):
    """A model from one table: ``cls(**data)``, its keys checked and its errors named by
    their TOML path.

    Parameters
    ----------
    cls : type
        A dataclass (its fields are the keys allowed) or any callable with ``allowed``.
    data : dict
    table : str
        The table's TOML path (``"actuator"``, ``"vehicle"``, or a file name).
    convert : mapping, optional
        Key → function applied to its value first (``bandwidth = "ideal"`` → inf).
    allowed : iterable of str, optional
        The keys, when ``cls`` is not a dataclass.

    Examples
    --------
    >>> from ridebands.vehicles.hardware import Actuator
    >>> from_table(Actuator, {"bandwidth": "ideal"}, "actuator",
    ...            convert={"bandwidth": lambda v: float("inf") if v == "ideal" else v})
    Actuator(bandwidth=inf, delay=0.0)
    """
    names = list(allowed) if allowed is not None else [f.name for f in dataclasses.fields(cls)]
    check_keys(table, data, names)
    kw = {k: (convert or {}).get(k, lambda v: v)(v) for k, v in data.items()}
    with config_errors(table):
        return cls(**kw)
