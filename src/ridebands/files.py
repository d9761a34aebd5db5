"""Atomic file writing: a temporary file in the same folder, then a rename.

Nothing half-written is left behind when a run is interrupted.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import ParameterError

__all__ = ["prepare_out", "write_text", "save_figure"]


def prepare_out(out) -> Path:
    """Create the output folder ``out`` (or check it); errors name the path."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ParameterError("--out", str(out), "a folder (this path is a file)")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ParameterError("--out", str(out), f"a folder that can be created ({e.strerror})") \
            from None
    if not os.access(p, os.W_OK):
        raise ParameterError("--out", str(out), "a writable folder")
    return p


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return _atomic(Path(path), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def save_figure(fig, path, dpi: int = 120) -> Path:
    """Save a matplotlib figure to ``path`` (format from the suffix) atomically."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    return _atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt, bbox_inches="tight"))
