"""Independent solves on worker processes give what a sequential run gives."""

import os
import pickle

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands import parallel
from ridebands.synthesis import design_scheduled


def _square(x):
    return x * x


def _nested(_):
    return parallel.workers_available(8)


def test_map_processes_keeps_order_and_reports_each_result():
    seen = []
    out = parallel.map_processes(_square, range(7), workers=2,
                                 done=lambda i, r: seen.append((i, r)))
    assert out == [x * x for x in range(7)]
    assert seen == list(enumerate(out))


def test_no_nested_pools_and_env_override(monkeypatch):
    if parallel.workers_available(2) == 1:
        pytest.skip("one core or no fork here: the pool is not used")
    # inside a worker, a second pool would oversubscribe the cores: it runs sequentially
    assert parallel.map_processes(_nested, [0, 1], workers=2) == [1, 1]
    monkeypatch.setenv("RIDEBANDS_WORKERS", "1")
    assert parallel.workers_available(8) == 1


def test_an_error_in_a_worker_is_raised_here():
    with pytest.raises(TypeError):
        parallel.map_processes(_square, [1, "a", 3], workers=2)


def test_statespace_pickles_with_its_names_and_attributes():
    sys = rb.half_car_model(rb.HalfCar(a=0.9, b=1.1))
    back = pickle.loads(pickle.dumps(sys))
    assert isinstance(back, control.StateSpace)
    assert list(back.output_labels) == list(sys.output_labels)
    assert back.wheels == sys.wheels
    np.testing.assert_array_equal(back.A, sys.A)


def test_bank_on_processes_equals_the_sequential_bank(monkeypatch):
    """A non-default quarter car, three speeds (three bands): the gains on two processes are
    bitwise those of one process (every solve is deterministic on one thread)."""
    car = rb.QuarterCar(m_s=320.0, k_s=18000.0)
    speeds = (8.0, 16.0, 26.0)
    par = design_scheduled(car, speeds=speeds)
    monkeypatch.setenv("RIDEBANDS_WORKERS", "1")
    seq = design_scheduled(car, speeds=speeds)
    assert par.extra["bands"] == seq.extra["bands"]
    np.testing.assert_array_equal(par.extra["gains"], seq.extra["gains"])
    assert par.bound == seq.bound
    assert os.environ["RIDEBANDS_WORKERS"] == "1"


def test_no_fork_after_native_threads_or_beside_other_threads(monkeypatch):
    """A fork copies held locks and drops threads: after a multi-threaded Clarabel solve, or
    with another Python thread running, the solves run in this process."""
    import threading

    monkeypatch.setattr(parallel, "_NATIVE_THREADS", False)
    ev = threading.Event()
    th = threading.Thread(target=ev.wait, daemon=True)
    th.start()
    try:
        assert parallel.workers_available(8) == 1
    finally:
        ev.set()
        th.join()
    parallel.note_native_threads()
    assert parallel.workers_available(8) == 1


@pytest.mark.slow
def test_workers_are_used_in_a_clean_process():
    """In a fresh interpreter (no other threads: what a user's script is), the pool really
    forks — the results come from other processes — and the bank on two processes equals the
    bank in one, bitwise."""
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent("""
        import os
        import numpy as np
        import ridebands as rb
        from ridebands import parallel
        from ridebands.synthesis import design_scheduled
        assert parallel.workers_available(2) == 2, parallel.workers_available(2)
        pids = parallel.map_processes(parallel._pid, range(4))
        assert os.getpid() not in pids, pids
        base = 7  # closures need not pickle: the forked workers find them
        got = parallel.map_calls([lambda: (os.getpid(), base + 1), lambda: (os.getpid(), base)])
        assert [g[1] for g in got] == [8, 7] and os.getpid() not in [g[0] for g in got]
        car = rb.QuarterCar(m_s=320.0, k_s=18000.0)
        par = design_scheduled(car, speeds=(8.0, 16.0, 26.0))
        os.environ["RIDEBANDS_WORKERS"] = "1"
        seq = design_scheduled(car, speeds=(8.0, 16.0, 26.0))
        assert np.array_equal(par.extra["gains"], seq.extra["gains"])
        print("ok", len(set(pids)))
    """)
    if os.cpu_count() < 2 or not sys.platform.startswith("linux"):
        pytest.skip("the pool needs two cores and Linux")
    r = subprocess.run([sys.executable, "-W", "error", "-c", script], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("ok")


@pytest.mark.parametrize("value", ["abc", "0", "-2", "1.5"])
def test_bad_worker_count_is_a_clean_error(monkeypatch, value):
    from ridebands.errors import ParameterError

    monkeypatch.setenv("RIDEBANDS_WORKERS", value)
    with pytest.raises(ParameterError, match="RIDEBANDS_WORKERS"):
        parallel.workers_available(4)
