"""Process plumbing (layer 1, standard library only, so a spawned worker loads it in
milliseconds): workers that die with their parent, SIGTERM as an interrupt.

* :func:`worker_init` — a pool's initializer (the forked pools of ``parallel`` and the
  spawned pool of ``sweep``): SIGTERM kills at once (no Python handler, no traceback),
  SIGINT is ignored (a Ctrl-C reaches the whole process group; the parent stops its workers
  itself), the kernel SIGKILLs the worker when its parent dies (:func:`die_with_parent`),
  and standard input, output and error are ``/dev/null``.
* :func:`sigint_blocked` — SIGINT held back while a pool starts its workers: a spawned
  worker inherits the blocked signal and cannot be interrupted inside its first imports,
  before :func:`worker_init` runs; the parent gets a Ctrl-C of that moment when the block
  ends.
* :func:`sigterm_as_interrupt` — SIGTERM raises ``KeyboardInterrupt`` once while inside
  (nested uses share it): a second SIGTERM while the command is already stopping, or while
  the handler is restored, is ignored rather than a traceback.

Examples
--------
>>> with sigterm_as_interrupt():
...     pass
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

__all__ = ["die_with_parent", "sigint_blocked", "sigterm_as_interrupt", "worker_init"]

_PR_SET_PDEATHSIG = 1  # linux/prctl.h
WATCH_NAME = "ridebands-parent-watch"  # sleeps in time.sleep, holds no lock: fork-safe


def die_with_parent(parent_pid: int) -> str:
    """Make this process (a child of ``parent_pid``) die when its parent dies: the kernel's
    ``PR_SET_PDEATHSIG`` = SIGKILL on Linux, else a daemon thread that polls the parent's id
    every 0.2 s and exits. If the parent died before the request, exit now.

    Parameters
    ----------
    parent_pid : int
        The process id of the parent (``os.getpid()`` there, before the fork).

    Returns
    -------
    str
        ``"prctl"`` or ``"watch"``: how it is done.

    Examples
    --------
    >>> import os
    >>> pid = os.fork()
    >>> if pid == 0:  # the child
    ...     os._exit(0 if die_with_parent(os.getppid()) in ("prctl", "watch") else 1)
    >>> os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
    0
    """
    how = "watch"
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                how = "prctl"
        except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
            pass
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)
    if how == "watch":
        def watch():
            while os.getppid() == parent_pid:
                time.sleep(0.2)
            os._exit(1)

        threading.Thread(target=watch, name=WATCH_NAME, daemon=True).start()
    return how


def _quiet_stdio() -> None:
    """Point fds 0, 1 and 2 at /dev/null: a worker must not keep the caller's pipes open."""
    devnull = os.open(os.devnull, os.O_RDWR)
    try:
        for fd in (0, 1, 2):
            os.dup2(devnull, fd)
    finally:
        if devnull > 2:
            os.close(devnull)


def worker_init(parent_pid: int, one_thread: bool = True) -> None:
    """A pool's initializer (module docstring); ``one_thread``: limit the BLAS pools loaded
    in this process to one thread (a forked worker; a spawned one reads its environment).

    Parameters
    ----------
    parent_pid : int
        The pool owner's process id.
    one_thread : bool

    Examples
    --------
    >>> import concurrent.futures, multiprocessing, os
    >>> with concurrent.futures.ProcessPoolExecutor(
    ...         1, mp_context=multiprocessing.get_context("fork"), initializer=worker_init,
    ...         initargs=(os.getpid(),)) as ex:
    ...     ex.submit(os.getppid).result() == os.getpid()
    True
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):  # held back by sigint_blocked: now ignored
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        signal.set_wakeup_fd(-1)  # the parent's wake-up descriptor is not ours
    except ValueError:  # pragma: no cover - not the main thread
        pass
    die_with_parent(parent_pid)
    _quiet_stdio()
    if one_thread:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)


@contextlib.contextmanager
def sigint_blocked():
    """SIGINT held back in this thread while inside (module docstring); a no-op where
    signal masks are not available.

    Examples
    --------
    >>> with sigint_blocked():
    ...     pass
    """
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - Windows
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


_TERM = {"depth": 0, "armed": False, "old": None}


def _on_term(signum, frame):
    if _TERM["armed"]:  # the first SIGTERM stops the work; later ones find it stopping
        _TERM["armed"] = False
        raise KeyboardInterrupt


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises ``KeyboardInterrupt`` once while inside (module docstring); outside
    the main thread a no-op (Python runs handlers there only).

    Examples
    --------
    >>> import os, signal
    >>> try:
    ...     with sigterm_as_interrupt():
    ...         os.kill(os.getpid(), signal.SIGTERM)
    ...         time.sleep(1)
    ... except KeyboardInterrupt:
    ...     print("interrupted")
    interrupted
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _TERM["depth"] == 0:
        _TERM["armed"] = True
        _TERM["old"] = signal.signal(signal.SIGTERM, _on_term)
    _TERM["depth"] += 1
    try:
        yield
    finally:
        _TERM["depth"] -= 1
        if _TERM["depth"] == 0:
            _TERM["armed"] = False  # leaving: a SIGTERM from here on changes nothing
            old, _TERM["old"] = _TERM["old"], None
            signal.signal(signal.SIGTERM, signal.SIG_DFL if old is None else old)
