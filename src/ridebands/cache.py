"""A design cache on disk (layer 7): a rerun of a study does not redo identical designs
(nor their statistics, optimality, margins, cost of realism and the report's figures).

Each entry is keyed by the SHA-256 of everything it depends on — the scenario as its TOML
dictionary (car, road, seed, motion, simulation, limits, actuator, sensors, payload), the
method, the band — the package version, the package's own source (:func:`code_fingerprint`:
a development tree keeps its version number while its designs change) and the versions of the
numerical libraries a design comes from (python-control, cvxpy, Clarabel, numpy, scipy), so a
change of any of them misses. Entries are pickles written to a temporary file in the cache
folder and moved into place with ``os.replace`` (atomic on POSIX): two writers of the same key
race harmlessly, a reader never sees half a file, and an unreadable entry is a miss. Each
entry is stored in an envelope that names its key and the type of its value: a file that
unpickles to anything else (another program's pickle, an entry moved to another key, a value
of another type than the caller expects) is a miss too, never a traceback.
``control.StateSpace`` is pickled as :mod:`ridebands.parallel` registers it (matrices, names,
ridebands' attributes).

The folder: ``$RIDEBANDS_CACHE``, else ``$XDG_CACHE_HOME/ridebands``, else
``~/.cache/ridebands``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
import tempfile
from importlib import metadata
from pathlib import Path

from . import parallel  # noqa: F401  (registers the pickling of control.StateSpace)
from .errors import ParameterError

__all__ = ["DesignCache", "code_fingerprint", "default_cache_dir"]

_LIBRARIES = ("control", "cvxpy", "clarabel", "numpy", "scipy")
_MAGIC = "ridebands-cache-1"  # the envelope of an entry: (_MAGIC, key, type name, value)


def default_cache_dir() -> Path:
    """The cache folder (module docstring).

    Examples
    --------
    >>> import os
    >>> os.environ.get("RIDEBANDS_CACHE") is not None or default_cache_dir().name == "ridebands"
    True
    """
    env = os.environ.get("RIDEBANDS_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ridebands"


def code_fingerprint(root=None) -> str:
    """SHA-256 of the package's Python sources (relative paths and contents, sorted).

    Parameters
    ----------
    root : str or Path, optional
        The package folder (default: this package's).

    Examples
    --------
    >>> len(code_fingerprint()) == 64 and code_fingerprint() == code_fingerprint()
    True
    """
    if root is None:
        return _own_fingerprint()
    root = Path(root)
    if not root.is_dir():
        raise ParameterError("root", str(root), "a package folder that exists")
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def _own_fingerprint() -> str:
    return code_fingerprint(Path(__file__).parent)


@functools.lru_cache(maxsize=1)
def _library_versions() -> dict:
    versions = {}
    for name in _LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


class DesignCache:
    """Pickled results on disk, keyed by what they depend on.

    Parameters
    ----------
    directory : str or Path, optional
        Default :func:`default_cache_dir`.
    enabled : bool
        False: every lookup misses and nothing is written (``--no-cache``).

    Examples
    --------
    >>> import tempfile
    >>> c = DesignCache(tempfile.mkdtemp())
    >>> k = c.key(method="lqr", band=[4.0, 7.0])
    >>> c.get(k) is None
    True
    >>> c.put(k, {"gain": 1.0}); c.get(k)
    {'gain': 1.0}
    """

    def __init__(self, directory=None, *, enabled: bool = True):
        self.directory = Path(directory) if directory is not None else default_cache_dir()
        self.enabled = bool(enabled)
        self.hits: list[str] = []

    @staticmethod
    def key(**parts) -> str:
        """SHA-256 of the parts (JSON, sorted keys), the package version, its source and the
        numerical libraries' versions (module docstring).

        Parameters
        ----------
        **parts
            What the entry depends on (JSON-serialisable, or by ``str``).
        """
        from . import __version__

        text = json.dumps({"version": __version__, "code": _own_fingerprint(),
                           "libraries": _library_versions(), **parts}, sort_keys=True,
                          default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def _path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.pkl"

    def get(self, key: str, label: str | None = None, expect=None):
        """The entry, or None (missing, disabled, unreadable or not a ridebands entry of
        this key and of the expected type).

        Parameters
        ----------
        key : str
        label : str, optional
            Recorded in ``hits`` when found.
        expect : type or tuple of types, optional
            The value must be an instance of it (else a miss).
        """
        if not self.enabled:
            return None
        try:
            with open(self._path(key), "rb") as f:
                entry = pickle.load(f)
        except Exception:  # noqa: BLE001 - any damaged or foreign file is a miss
            return None
        if not (isinstance(entry, tuple) and len(entry) == 4 and entry[0] == _MAGIC
                and entry[1] == key):
            return None
        value = entry[3]
        if type(value).__qualname__ != entry[2] or (
                expect is not None and not isinstance(value, expect)):
            return None
        if label is not None:
            self.hits.append(label)
        return value

    def put(self, key: str, value) -> None:
        """Store atomically; a folder that cannot be written is skipped silently (the
        cache is an optimisation, never a failure).

        Parameters
        ----------
        key : str
        value : object
            Picklable.
        """
        if not self.enabled:
            return
        path = self._path(key)
        tmp = None
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".", suffix=".tmp")
            with os.fdopen(fd, "wb") as f:
                pickle.dump((_MAGIC, key, type(value).__qualname__, value), f,
                            protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)
        except (OSError, pickle.PicklingError, TypeError, AttributeError):
            if tmp is not None:
                try:
                    os.unlink(tmp)
                except OSError:
                    pass

    def __repr__(self):
        return f"DesignCache({str(self.directory)!r}, enabled={self.enabled})"
