"""Independent solves on several processes (layer 1): the design bank's bands, the robust
design's candidates, the study's exact statistics and its cost-of-realism stages.

:func:`map_processes` runs ``fn`` over items on worker processes forked from this one (so they
start in milliseconds, with everything imported), each limited to one BLAS thread (threadpoolctl)
— Clarabel runs on one thread already (``synthesis.lmi.CLARABEL_OPTIONS``) — so two workers on
two cores do not each start two threads. The results come back in the order of the items and
are the ones a sequential run gives (each solve is deterministic on one thread: tested).

It runs sequentially instead when there is one item or one core, when ``RIDEBANDS_WORKERS=1``,
inside a worker process already (a sweep's or Dask's: no nested pools), where fork is not
available (Windows; macOS, where forking a process that loaded system frameworks is unsafe),
and whenever forking could copy a lock held by another thread: this process runs other Python
threads (tqdm's sleeping monitor aside), or a native thread pool was started in it
(:func:`note_native_threads`: a Clarabel solve on more than one thread — its workers do not
survive a fork, and a forked solve waits for them forever). Fork, not spawn or forkserver:
those re-run the user's script in every worker, which a script without an
``if __name__ == "__main__"`` guard cannot survive.

``control.StateSpace`` (and an interconnection, as the StateSpace it is) is pickled by its
matrices, signal names and the attributes ridebands attaches (``wheels``, ``noise_inputs``):
registered here, used by the workers' results and by the design cache.

**The workers die with this process** (``ridebands.processes.worker_init``). Each worker asks
the kernel to SIGKILL it when its parent dies (``prctl(PR_SET_PDEATHSIG)``, then checks that
the parent did not die before the request; a thread watching the parent's id where prctl is not
available), so a SIGKILLed command leaves nothing running. The workers' standard input, output
and error are ``/dev/null`` (their results and errors come back through the pool), so a pipe
such as ``ridebands study | tee log`` closes when the command dies. In a worker SIGTERM kills
at once (no Python handler: no ``KeyboardInterrupt`` traceback) and SIGINT is ignored: a Ctrl-C
reaches the whole process group, and the parent, which stops its workers itself, decides. When
this process leaves :func:`map_processes` by an exception (an interrupt, an error in a worker),
the workers still running are killed at once rather than waited for.
"""

from __future__ import annotations

import copyreg
import multiprocessing
import os
import sys
import threading
import warnings

import control
import numpy as np

from .checks import check_int
from .errors import ParameterError, WorkerError
from .processes import WATCH_NAME, die_with_parent, worker_init

__all__ = ["die_with_parent", "kill_workers", "map_calls", "map_processes",
           "note_native_threads", "workers_available"]

_NATIVE_THREADS = False

_EXTRA = ("wheels", "noise_inputs")


def _rebuild_ss(A, B, C, D, dt, inputs, outputs, states, name, extra):
    ss = control.ss(A, B, C, D, dt, inputs=inputs, outputs=outputs, states=states, name=name)
    for k, v in extra.items():
        setattr(ss, k, v)
    return ss


def _reduce_ss(ss):
    extra = {k: getattr(ss, k) for k in _EXTRA if hasattr(ss, k)}
    return _rebuild_ss, (np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C),
                         np.asarray(ss.D), ss.dt, list(ss.input_labels),
                         list(ss.output_labels), list(ss.state_labels), ss.name, extra)


# an interconnection is stored as the StateSpace it is (its subsystem map is not kept)
for _cls in (control.StateSpace, control.statesp.LinearICSystem):
    copyreg.pickle(_cls, _reduce_ss)


def note_native_threads() -> None:
    """Record that a native thread pool was started in this process: :func:`map_processes`
    runs sequentially from then on (module docstring).

    Examples
    --------
    >>> import ridebands.parallel as par
    >>> before = par._NATIVE_THREADS
    >>> par.note_native_threads()
    >>> par.workers_available(4)
    1
    >>> par._NATIVE_THREADS = before
    """
    global _NATIVE_THREADS
    _NATIVE_THREADS = True


def _other_threads() -> bool:
    return any(t is not threading.main_thread() and type(t).__name__ != "TMonitor"
               and t.name != WATCH_NAME for t in threading.enumerate())


def _env_workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ParameterError("RIDEBANDS_WORKERS", text, "a whole number of processes >= 1") \
            from None
    return check_int("RIDEBANDS_WORKERS", value, minimum=1)


def workers_available(n_items: int, workers: int | None = None) -> int:
    """How many worker processes :func:`map_processes` would use for ``n_items`` (1: it runs
    sequentially in this process).

    Parameters
    ----------
    n_items : int
    workers : int, optional
        At most this many (default: the cores available, or ``$RIDEBANDS_WORKERS``).

    Examples
    --------
    >>> workers_available(1)
    1
    >>> workers_available(8, workers=1)
    1
    """
    if workers is None:
        env = os.environ.get("RIDEBANDS_WORKERS")
        workers = _env_workers(env) if env else \
            len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else \
            (os.cpu_count() or 1)
    workers = check_int("workers", workers, minimum=1)
    if (multiprocessing.parent_process() is not None or not sys.platform.startswith("linux")
            or "fork" not in multiprocessing.get_all_start_methods() or _NATIVE_THREADS
            or _other_threads()):
        return 1
    return max(1, min(workers, n_items))


def _pid(_=None) -> int:
    """This process's id (tests check that the workers are other processes)."""
    return os.getpid()


def map_processes(fn, items, *, workers: int | None = None, done=None) -> list:
    """``[fn(x) for x in items]``, on worker processes when that helps (module docstring).

    Parameters
    ----------
    fn : callable
        A module-level function (it is sent to the workers by reference).
    items : sequence
        Its arguments; each must pickle, and so must each result.
    workers : int, optional
        At most this many processes (see :func:`workers_available`).
    done : callable, optional
        Called as ``done(i, result)`` in this process as each result arrives (in order).

    Returns
    -------
    list
        The results in the order of ``items``. An exception in a worker is raised here.

    Examples
    --------
    >>> map_processes(abs, [-1, 2, -3])
    [1, 2, 3]
    """
    items = list(items)
    n = workers_available(len(items), workers)
    if n == 1:
        out = []
        for i, x in enumerate(items):
            out.append(fn(x))
            if done is not None:
                done(i, out[-1])
        return out
    import concurrent.futures
    from concurrent.futures.process import BrokenProcessPool

    with warnings.catch_warnings():
        # Python >= 3.12 warns on fork from a process with threads (BLAS's, tqdm's monitor):
        # the workers only run ``fn`` on their copy and return, which is safe on Linux
        warnings.simplefilter("ignore", DeprecationWarning)
        ex = concurrent.futures.ProcessPoolExecutor(
            max_workers=n, mp_context=multiprocessing.get_context("fork"),
            initializer=worker_init, initargs=(os.getpid(),))
        try:
            futures = [ex.submit(fn, x) for x in items]
            out = []
            for i, f in enumerate(futures):
                try:
                    out.append(f.result())
                except BrokenProcessPool:
                    raise WorkerError("a worker process died (killed from outside, or out of "
                                      "memory) before its result came back") from None
                if done is not None:
                    done(i, out[-1])
        except BaseException:
            kill_workers(ex)
            raise
        ex.shutdown(wait=True)
    return out


def kill_workers(ex) -> None:
    """Stop a pool now: kill its processes (a running native solve cannot be interrupted
    any other way), drop the queued work and reap the processes (at most 2 s each).

    Parameters
    ----------
    ex : concurrent.futures.ProcessPoolExecutor
        The pool (forked here, or the sweep's spawned one).

    Examples
    --------
    >>> import concurrent.futures
    >>> ex = concurrent.futures.ProcessPoolExecutor(1)
    >>> kill_workers(ex)
    """
    procs = list((getattr(ex, "_processes", None) or {}).values())  # CPython's attribute
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError, AttributeError):
            pass
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.join(timeout=2.0)
        except (OSError, ValueError, AssertionError, AttributeError):
            pass


_CALLS: list = []


def _call(i: int):
    return _CALLS[i]()


def map_calls(calls, *, workers: int | None = None, done=None) -> list:
    """``[f() for f in calls]`` for callables that need not pickle (closures, lambdas), on
    worker processes when that helps: the workers are forked after the calls are stored, so
    they find them in their copy of this module; only the index and the result travel
    (results must pickle).

    Parameters
    ----------
    calls : sequence of callable
        Without arguments.
    workers, done
        As :func:`map_processes`.

    Returns
    -------
    list

    Examples
    --------
    >>> scale = 3
    >>> map_calls([lambda: scale * 1, lambda: scale * 2])
    [3, 6]
    """
    global _CALLS
    calls = list(calls)
    previous, _CALLS = _CALLS, calls
    try:
        return map_processes(_call, range(len(calls)), workers=workers, done=done)
    finally:
        _CALLS = previous
