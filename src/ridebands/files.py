"""Files (layer 1): atomic writes (a temporary file, then a rename), a staging folder swapped
in whole, an exclusive lock, and errors that name the path and what went wrong (a full disk
included) instead of a traceback.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_text(d / "a.txt", "hello").read_text()
'hello'
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from pathlib import Path

from .errors import ParameterError, ResourceError

__all__: list[str] = []  # internal helpers, imported by name

#: the file that marks a folder as written by ridebands (so it may be replaced whole)
MARKER = ".ridebands"


def prepare_out(out, *, field: str = "--out") -> Path:
    """Create the output folder ``out`` (or check it); errors name the path.

    Parameters
    ----------
    out : str or Path
    field : str
        Name of the option, for messages.
    """
    if out is None or str(out).strip() == "":
        raise ParameterError(field, out, "a folder name (not empty)")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ParameterError(field, str(out), "a folder (this path is a file)")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _os_error(field, str(out), e, "a folder that can be created") from None
    if not os.access(p, os.W_OK):
        raise ParameterError(field, str(out), "a writable folder")
    return p


def _os_error(field: str, path: str, e: OSError, what: str):
    if e.errno in (errno.ENOSPC, errno.EDQUOT):
        return ResourceError(field, f"more disk space than is free at {path}",
                             "free some space or choose another folder")
    reason = e.strerror or type(e).__name__
    return ParameterError(field, path, f"{what} ({reason})")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as e:
        raise _os_error("--out", str(path.parent), e, "a writable folder") from None
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise _os_error("--out", str(path), e, "a file that can be written") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
    text : str
    """
    return _atomic(Path(path), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def save_figure(fig, path, dpi: int = 120) -> Path:
    """Save a matplotlib figure to ``path`` (format from the suffix) atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
    dpi : int
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    return _atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt, bbox_inches="tight"))


def check_replaceable(out, *, field: str = "--out") -> Path:
    """Check, before any work, that ``out`` can be written whole by :func:`staging`: a folder
    name, not a file, empty or written by ridebands, in a writable parent.

    Parameters
    ----------
    out : str or Path
    field : str
    """
    if out is None or str(out).strip() == "":
        raise ParameterError(field, out, "a folder name (not empty)")
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise ParameterError(field, str(out), "a folder (this path is a file)")
        if any(out.iterdir()) and not (out / MARKER).exists():
            raise ParameterError(field, str(out), "an empty folder or one ridebands wrote "
                                 "(this one holds other files; choose another --out)")
    parent = out.resolve().parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise ParameterError(field, str(out), "a folder in a writable place")
    return out


@contextlib.contextmanager
def staging(out, *, kind: str = "study", field: str = "--out"):
    """Write a set of files into a staging folder beside ``out`` and swap it in whole.

    Yields the staging folder. On success the previous ``out`` (if any) is replaced in one
    rename, so a reader sees either the old set or the new one, never a mix; on an error or
    an interrupt the staging folder is removed and ``out`` is left as it was. An existing
    ``out`` is replaced only if ridebands wrote it (it holds :data:`MARKER`) or it is empty.

    Parameters
    ----------
    out : str or Path
    kind : str
        What writes the folder (recorded in the marker).
    field : str
        Name of the option, for messages.
    """
    out = check_replaceable(out, field=field)
    parent = out.resolve().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}.staging-"))
    except OSError as e:
        raise _os_error(field, str(parent), e, "a folder where the results can be written") \
            from None
    try:
        yield tmp
        write_text(tmp / MARKER, f"written by ridebands {kind}\n")
        os.chmod(tmp, 0o777 & ~_umask())
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}.old-"))
            os.rmdir(old)
            os.replace(out, old)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _os_error(field, str(out), e, "a folder that can be written") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def exclusive_lock(path, what: str, *, field: str = "--out"):
    """Hold an exclusive advisory lock on ``path`` (created if needed) for the duration; a
    second holder is refused at once with a message naming ``what``. The lock dies with the
    process (a killed run leaves no stale lock).

    Parameters
    ----------
    path : str or Path
    what : str
        What the lock protects, for the message.
    field : str
    """
    import fcntl

    path = Path(path)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
    except OSError as e:
        raise _os_error(field, str(path), e, "a lock file that can be created") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ParameterError(field, str(path.parent), f"a folder no other process is "
                                 f"writing: {what} is already running there") from None
        yield path
    finally:
        os.close(fd)


def json_default(v):
    """``json.dumps``'s ``default`` for ridebands' results: numpy scalars and arrays as
    numbers and lists, anything else by ``str``."""
    import numpy as np

    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)
