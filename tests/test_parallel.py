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
    assert par.details.bands == seq.details.bands
    np.testing.assert_array_equal(par.details.gains, seq.details.gains)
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
        assert np.array_equal(par.details.gains, seq.details.gains)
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


def _descendants(pid):
    import psutil

    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _start_study(tmp_path, *extra):
    import subprocess
    import sys

    env = {**os.environ, "RIDEBANDS_CACHE": str(tmp_path / "cache")}
    return subprocess.Popen([sys.executable, "-m", "ridebands", "study", "--no-cache",
                             "--vehicle", "quarter", "--duration", "30",
                             "--out", str(tmp_path / "out"), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)


def _wait_for_workers(proc, n, timeout=120.0):
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = _descendants(proc.pid)
        if len(kids) >= n:
            return kids
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        time.sleep(0.1)
    raise AssertionError(f"fewer than {n} processes under the command after {timeout} s")


def _eof_within(stream, seconds):
    """True if ``stream`` (a pipe) reaches end of file within ``seconds``."""
    import select
    import time

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        ready, _, _ = select.select([stream], [], [], max(0.0, deadline - time.monotonic()))
        if ready and not os.read(stream.fileno(), 65536):
            return True
    return False


@pytest.mark.slow
def test_sigkill_of_a_command_leaves_no_process_and_closes_its_pipes(tmp_path):
    """SIGKILL of ``ridebands study`` while its pool works: the command process and every
    worker are gone within 3 s, and its stdout and stderr pipes reach end of file (so
    ``ridebands study | tee log`` returns)."""
    import signal
    import sys
    import time

    import psutil

    if os.cpu_count() < 2 or not sys.platform.startswith("linux"):
        pytest.skip("the pool needs two cores and Linux")
    proc = _start_study(tmp_path)
    try:
        kids = _wait_for_workers(proc, 3)  # the command and at least two pool workers
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 3.0
        alive = kids
        while alive and time.monotonic() < deadline:
            time.sleep(0.1)
            alive = [k for k in alive if k.is_running() and k.status() != psutil.STATUS_ZOMBIE]
        assert alive == [], [(k.pid, k.name()) for k in alive]
        assert _eof_within(proc.stdout, 3.0)
        assert _eof_within(proc.stderr, 3.0)
    finally:
        for k in _descendants(proc.pid):
            k.kill()
        proc.kill()
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()


@pytest.mark.slow
def test_sigterm_stops_a_command_within_two_seconds_even_in_a_native_solve(tmp_path):
    """SIGTERM while the study's pool works: the command exits 130 within 2 s (the signal is
    passed on, and a command stuck in native code is killed after the grace period) and
    leaves no process; a worker prints no KeyboardInterrupt traceback."""
    import signal
    import time

    proc = _start_study(tmp_path)
    try:
        kids = _wait_for_workers(proc, 2)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=10)
        elapsed = time.monotonic() - t0
        err = proc.stderr.read().decode()
        assert code == 130, err[-2000:]
        assert elapsed < 2.0, elapsed
        assert "interrupted" in err and "Traceback" not in err, err[-2000:]
        time.sleep(0.5)
        assert not [k for k in kids if k.is_running() and k.status() != "zombie"]
    finally:
        for k in _descendants(proc.pid):
            k.kill()
        proc.kill()
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def test_a_worker_killed_from_outside_is_a_ridebands_error_and_quiet(capfd):
    """A worker SIGTERMed by hand dies without a traceback (no Python handler) and the
    caller gets a WorkerError, not BrokenProcessPool."""
    import signal
    import sys

    from ridebands.errors import WorkerError

    if parallel.workers_available(2) == 1 or not sys.platform.startswith("linux"):
        pytest.skip("one core, no fork, or other threads here: the pool is not used")
    with pytest.raises(WorkerError, match="worker process died"):
        parallel.map_processes(_kill_self, [signal.SIGTERM, signal.SIGTERM], workers=2)
    assert "Traceback" not in capfd.readouterr().err


def _kill_self(sig):
    import time

    os.kill(os.getpid(), sig)
    time.sleep(5)
    return sig


@pytest.mark.slow
def test_sigterm_inside_a_long_native_solve_ends_the_command(tmp_path):
    """A full-car H∞ design spends minutes in one Clarabel solve, where Python cannot act on
    a signal: the command is stopped GRACE_S (1.5 s) after the SIGTERM all the same, with
    status 130 and one line. Asserted below 3 s (the target is 2 s; the margin is for a
    loaded machine)."""
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "ridebands", "design", "--method", "hinf",
                             "--vehicle", "full", "--duration", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait_for_workers(proc, 1)
        time.sleep(20.0)  # past the imports and the plant: inside the solve
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=30)
        elapsed = time.monotonic() - t0
        err = proc.stderr.read().decode()
        assert code == 130 and "interrupted" in err and "Traceback" not in err, err[-2000:]
        assert elapsed < 3.0, elapsed
    finally:
        for k in _descendants(proc.pid):
            k.kill()
        proc.kill()
        proc.wait()
        proc.stderr.close()


@pytest.mark.slow
def test_a_long_command_is_announced_and_then_reported_while_it_runs(tmp_path):
    """A simulation expected above 10 s prints its estimate before it starts, and the
    supervising process prints the elapsed time against it while it runs (every
    HEARTBEAT_S; 2 s here)."""
    import subprocess
    import sys

    script = ("import sys, ridebands.cli as c; c.HEARTBEAT_S = 2.0; "
              "sys.argv = ['ridebands', 'simulate', '--vehicle', 'full', '--duration', '300']; "
              "raise SystemExit(c.main())")
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "300001 samples, 14 states; expected about" in r.stderr, r.stderr[-2000:]
    assert "still working after" in r.stderr, r.stderr[-2000:]
