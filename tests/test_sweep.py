"""Sweeps: expansion, the results file, resume after SIGTERM, a real Dask LocalCluster,
bad input."""

import csv
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import ridebands as rb
from ridebands import sweep
from ridebands.cli import main
from ridebands.errors import ConfigError, ParameterError

SWEEP = """
[simulation]
duration = 2.0
[grid]
"vehicle.k_f" = [8000.0, 10000.0, 12000.0]
"vehicle.c_f" = [800.0, 1200.0]
"road.class" = ["B", "C"]
"""


# The 0.1 report's 40 cases at 14 s (about 10 s of work on one worker here), for the tests that
# act on a sweep while it runs: the 12-case sweep finishes in 2 s, before a second process has
# even started.
LONG_SWEEP = """
[simulation]
duration = 6.0
[grid]
"vehicle.k_f" = [8000.0, 8500.0, 9000.0, 9500.0, 10000.0, 10500.0, 11000.0, 11500.0, 12000.0,
                 12500.0]
"vehicle.c_f" = [800.0, 1200.0]
"road.class" = ["B", "C"]
"""


@pytest.fixture
def long_sweep_file(tmp_path):
    p = tmp_path / "long.toml"
    p.write_text(LONG_SWEEP)
    return p


@pytest.fixture
def sweep_file(tmp_path):
    p = tmp_path / "sweep.toml"
    p.write_text(SWEEP)
    return p


def _rows(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_expand_and_case_function(sweep_file):
    base, grid = sweep.load_sweep(sweep_file)
    cases = list(sweep.expand(base, grid))
    assert len(cases) == 12 and cases[0] == {"vehicle.k_f": 8000.0, "vehicle.c_f": 800.0,
                                             "road.class": "B"}
    assert len({sweep.case_hash(base, c) for c in cases}) == 12
    row = sweep.run_case(base, cases[-1])
    assert row["status"] == "ok" and row["a_w"] > 0 and row["force_peak_n"] == 0.0
    assert row["a_v"] >= row["a_w"] and row["a_w_exact"] > 0
    # the case equals the study's metrics for the same scenario (one code path)
    bad = sweep.run_case(base, {"vehicle.k_f": -1.0})
    assert bad["status"] == "error" and "vehicle.k_f" in bad["error"]


def test_an_output_feedback_case_equals_the_study_with_the_noise_share():
    """A sweep row of h2-of gives the study's exact comfort values for the same scenario
    (before, the sweep left the sensor noise's share out and used other times); the noise
    share itself checked by stochastic.comfort_value with and without the noise inputs."""
    from ridebands.study import run_study

    base = {"vehicle": {"kind": "quarter", "m_s": 380.0}, "road": {"class": "D", "seed": 4},
            "simulation": {"duration": 3.0}, "sensors": {"body_accel": 0.05}}
    row = sweep.run_case(base, {"controller": "h2-of"})
    sc = rb.Scenario.from_dict(base)
    r = run_study(sc, methods=["h2-of"], realism=False)
    assert row["a_w_exact"] == pytest.approx(r.metrics["h2-of"]["a_w_exact"], rel=1e-9)
    loop = r.designs["h2-of"].closed_loop
    t = np.linspace(0.0, 3.0, 151)
    axes = rb.comfort.seat_axes(sc.vehicle)
    quiet = rb.stochastic.comfort_value(loop, axes, sc.road, sc.motion, t)
    noisy = rb.stochastic.comfort_value(loop, axes, sc.road, sc.motion, t,
                                        noise={"n_acc": 0.05, "n_defl": 0.0005})
    assert noisy["a_v"] > quiet["a_v"] * 1.001  # the share is measurable here
    assert row["a_w_exact"] == pytest.approx(noisy["z_s_ddot"], rel=2e-2)


def test_threads_and_resume(sweep_file, tmp_path):
    out = tmp_path / "out"
    c = sweep.run_sweep(sweep_file, out, scheduler="threads", workers=2, progress=False)
    assert c["ok"] == 12 and c["skipped"] == 0
    c2 = sweep.run_sweep(sweep_file, out, scheduler="threads", resume=True, progress=False)
    assert c2["skipped"] == 12 and c2["ok"] == 0
    rows = _rows(out)
    assert len(rows) == 12 and len({r["case"] for r in rows}) == 12
    # class C is rougher than B: a_w larger for every spring and damper
    by = {(r["vehicle.k_f"], r["vehicle.c_f"], r["road.class"]): float(r["a_w"]) for r in rows}
    assert all(by[(k, cf, "C")] > by[(k, cf, "B")] for k, cf, _ in by)


@pytest.mark.slow
def test_sigterm_then_resume_loses_and_duplicates_nothing(long_sweep_file, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "ridebands", "sweep", str(long_sweep_file), "--out", str(out),
           "--workers", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        if (out / "results.csv").exists() and len(_rows(out)) >= 2:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    text = (out / "results.csv").read_text()
    assert text.endswith("\n")  # never a half line
    first = _rows(out)
    assert 2 <= len(first) < 40 and all(r["status"] in ("ok", "error") for r in first)
    r = subprocess.run(cmd + ["--resume", "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    counts = json.loads(r.stdout)
    assert counts["skipped"] == len(first)
    rows = _rows(out)
    assert len(rows) == 40 and len({row["case"] for row in rows}) == 40


@pytest.mark.slow
def test_dask_local_cluster(sweep_file, tmp_path):
    import dask.distributed as distributed  # the dev extra installs it: never a silent skip
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        c = sweep.run_sweep(sweep_file, out, scheduler=cluster.scheduler_address,
                            progress=False)
    assert c["ok"] == 12
    ref = tmp_path / "ref"
    sweep.run_sweep(sweep_file, ref, scheduler="threads", progress=False)
    a = {r["case"]: float(r["a_w"]) for r in _rows(out)}
    b = {r["case"]: float(r["a_w"]) for r in _rows(ref)}
    assert a.keys() == b.keys() and all(abs(a[k] - b[k]) <= 1e-12 * b[k] for k in a)


def test_heatmap_written_by_cli(sweep_file, tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["sweep", str(sweep_file), "--out", str(out), "--scheduler", "threads"]) == 0
    assert (out / "heatmap_a_v.png").stat().st_size > 10000
    capsys.readouterr()


@pytest.mark.slow
def test_bad_input(tmp_path, sweep_file, capsys):
    p = tmp_path / "bad.toml"
    for text, key in (("[grid]\n", "grid"), ("[grid]\nvehicle = [1]\n", "grid.vehicle"),
                      ("[grid]\n'vehicle.k_z' = [1.0]\n", "vehicle.k_z"),
                      ("[grid]\ncontroller = ['fuzzy']\n", "grid.controller"),
                      ("[grid]\n'road.class' = []\n", "grid.road.class"),
                      ("[grid]\n'road.class' = ['C', 'C']\n", "grid.road.class"),
                      ("[grid]\n'vehicle.kind' = ['half', 'full']\n", "vehicle.kind")):
        p.write_text(text)
        with pytest.raises(ConfigError) as e:
            sweep.load_sweep(p)
        assert key in str(e.value)
    t0 = time.time()
    with pytest.raises(ParameterError, match="scheduler"):
        sweep.run_sweep(sweep_file, tmp_path / "x", scheduler="tcp://127.0.0.1:9")
    assert time.time() - t0 < 15
    out = tmp_path / "other"
    sweep.run_sweep(sweep_file, out, scheduler="threads", progress=False)
    p.write_text(SWEEP.replace("12000.0", "14000.0"))
    assert main(["sweep", str(p), "--out", str(out)]) == 2
    assert main(["sweep", str(p), "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "different sweep" in err and "Traceback" not in err



@pytest.mark.slow
def test_a_second_writer_is_refused(long_sweep_file, tmp_path):
    """Two sweeps on one --out: the second is refused at once (0.1 wrote 72 rows for 40
    cases); the first finishes with every case once."""
    p = long_sweep_file
    out = tmp_path / "shared"
    cmd = [sys.executable, "-m", "ridebands", "sweep", str(p), "--out", str(out),
           "--workers", "1"]
    first = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and first.poll() is None and not (
                (out / "results.csv").exists() and _rows(out)):
            time.sleep(0.1)
        second = subprocess.run(cmd + ["--resume"], capture_output=True, text=True,
                                timeout=120)
        assert first.poll() is None, "the first sweep ended before the second started"
        assert second.returncode == 2
        assert "already running" in second.stderr and "Traceback" not in second.stderr
        assert first.wait(timeout=300) == 0
    finally:
        if first.poll() is None:
            first.kill()
        first.wait()
    rows = _rows(out)
    assert len(rows) == 40 and len({r["case"] for r in rows}) == 40


def _running(pid: int) -> bool:
    """A process that exists and is not a zombie."""
    from pathlib import Path

    try:
        return "zombie" not in Path(f"/proc/{pid}/status").read_text().lower()
    except FileNotFoundError:
        return False


@pytest.mark.slow
def test_sigkill_leaves_no_orphan_workers(sweep_file, tmp_path):
    import os

    out = tmp_path / "kill9"
    cmd = [sys.executable, "-m", "ridebands", "sweep", str(sweep_file), "--out", str(out),
           "--workers", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    children = []
    while time.time() < deadline and len(children) < 2:
        time.sleep(0.3)
        children = [int(p) for p in subprocess.run(
            ["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()]
    assert children, "the sweep started no workers"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 20
    alive = children
    while time.time() < deadline and alive:
        time.sleep(0.5)
        alive = [c for c in alive if _running(c)]
    assert alive == [], f"orphan workers still running: {alive}"


def _sweep_with_workers(path, out, busy):
    """A sweep on two spawned workers, in its own process group, once both workers exist
    (they are still importing) or, ``busy``, once a case is done (they are inside cases)."""
    import psutil

    proc = subprocess.Popen([sys.executable, "-m", "ridebands", "sweep", str(path), "--out",
                             str(out), "--workers", "2"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        kids = [k for k in psutil.Process(proc.pid).children(recursive=True)
                if "resource_tracker" not in " ".join(k.cmdline())]
        if len(kids) >= 2:
            break
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        time.sleep(0.05)
    else:
        raise AssertionError("the sweep started no workers")
    while busy and time.monotonic() < deadline and not (
            (out / "results.csv").exists() and _rows(out)):
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        time.sleep(0.05)
    time.sleep(0.5)
    return proc, psutil.Process(proc.pid).children(recursive=True)


def _alive(procs):
    import psutil

    out = []
    for k in procs:
        try:
            if k.is_running() and k.status() != psutil.STATUS_ZOMBIE:
                out.append(k)
        except psutil.NoSuchProcess:
            pass
    return out


# FF-H∞ cases: each worker spends seconds in one native LMI solve, where a Python thread
# watching the parent cannot run
DESIGN_SWEEP = """
[simulation]
duration = 6.0
[controllers]
band = [4.0, 7.0]
[grid]
"vehicle.k_f" = [8000.0, 10000.0, 12000.0]
"vehicle.c_f" = [700.0, 1050.0, 1400.0]
controller = ["ffhinf"]
"""


@pytest.mark.slow
@pytest.mark.parametrize("how", ["SIGTERM", "SIGINT to the group", "SIGKILL"])
def test_a_sweep_on_process_workers_obeys_signals(tmp_path, how):
    """#25: SIGTERM ends the sweep within 2 s (0.3: 18 s, the running cases were waited for);
    a Ctrl-C to its process group prints no KeyboardInterrupt traceback (0.3: two, from the
    spawned workers inside their imports); after a SIGKILL no worker and no resource tracker
    is left after 1 s (0.3: 5 s and more, the workers still inside their imports)."""
    import os

    path = tmp_path / "design.toml"
    path.write_text(DESIGN_SWEEP)
    proc, kids = _sweep_with_workers(path, tmp_path / "out", busy=how == "SIGTERM")
    try:
        t0 = time.monotonic()
        if how == "SIGTERM":
            proc.send_signal(signal.SIGTERM)
        elif how == "SIGKILL":
            proc.send_signal(signal.SIGKILL)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        code = proc.wait(timeout=30)
        elapsed = time.monotonic() - t0
        deadline = time.monotonic() + 1.0
        alive = _alive(kids)
        while alive and time.monotonic() < deadline:
            time.sleep(0.05)
            alive = _alive(kids)
        assert alive == [], [(k.pid, k.cmdline()) for k in alive]
        err = proc.stderr.read().decode()  # end of file: no process holds the pipe
        if how != "SIGKILL":
            assert code == 130, err[-2000:]
            assert "interrupted" in err and "Traceback" not in err, err[-2000:]
            assert elapsed < 2.0, elapsed
    finally:
        for k in _alive(kids):
            k.kill()
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stderr.close()


def test_a_huge_grid_is_not_submitted_up_front(tmp_path, monkeypatch):
    """10⁶ cases: at most a few per worker are in flight at any time (0.1 submitted every
    future up front: 2.4 GB in 40 s). The run is interrupted after 200 cases."""
    p = tmp_path / "huge.toml"
    p.write_text("[grid]\n'vehicle.k_f' = [" + ", ".join(f"{8000.0 + i}" for i in range(1000))
                 + "]\n'vehicle.c_f' = [" + ", ".join(f"{800.0 + i}" for i in range(1000))
                 + "]\n")
    state = {"running": 0, "peak": 0, "done": 0}
    import threading

    lock = threading.Lock()

    def fake(base, params):
        with lock:
            state["running"] += 1
            state["peak"] = max(state["peak"], state["running"])
        time.sleep(0.001)
        with lock:
            state["running"] -= 1
            state["done"] += 1
            if state["done"] >= 200:
                raise KeyboardInterrupt
        return {"case": sweep.case_hash(base, params), **params, "status": "ok", "error": ""}

    monkeypatch.setattr(sweep, "run_case", fake)
    submitted = {"n": 0}
    real = sweep._executor

    def counting(scheduler, workers):
        ex = real(scheduler, workers)
        orig = ex.submit

        def submit(*a, **k):
            submitted["n"] += 1
            return orig(*a, **k)

        ex.submit = submit
        return ex

    monkeypatch.setattr(sweep, "_executor", counting)
    c = sweep.run_sweep(p, tmp_path / "o", scheduler="threads", workers=2, progress=False)
    assert c["total"] == 10**6
    assert submitted["n"] <= 200 + 4 * 2


def test_a_dead_worker_is_a_clear_error(sweep_file, tmp_path, monkeypatch, capsys):
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    class Dead:
        def submit(self, *a, **k):
            f = Future()
            f.set_exception(BrokenProcessPool("a child process terminated abruptly"))
            return f

        def shutdown(self, wait=True, cancel_futures=False):
            pass

    monkeypatch.setattr(sweep, "_executor", lambda scheduler, workers: Dead())
    assert main(["sweep", str(sweep_file), "--out", str(tmp_path / "dead")]) == 2
    err = capsys.readouterr().err
    assert "worker died" in err and "--resume" in err and "Traceback" not in err


def test_a_threads_sweep_leaves_no_thread_behind(tmp_path):
    """After its last case a sweep joins its threads: a process with threads left would no
    longer fork worker pools (ridebands.parallel) for the rest of its life."""
    import threading

    f = tmp_path / "s.toml"
    f.write_text("[vehicle]\nkind = 'quarter'\n[simulation]\nduration = 1.0\n[grid]\n"
                 "'road.class' = ['B', 'C']\n")
    before = set(threading.enumerate())
    counts = sweep.run_sweep(f, tmp_path / "out", scheduler="threads", workers=2,
                             progress=False)
    assert counts["ok"] == 2
    left = [t.name for t in set(threading.enumerate()) - before
            if type(t).__name__ != "TMonitor"]
    assert left == []
