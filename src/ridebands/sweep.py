"""Parameter sweeps (layer 7): a scenario plus a ``[grid]`` table, every combination a case,
run on a local process pool (default), threads, or a ``dask.distributed`` cluster, resumable.

Each finished case is appended at once to ``results.csv`` as one complete line (a single
``write`` on a file opened for appending, then ``fsync``), so a killed sweep leaves every line
whole; a trailing partial line, if the machine itself died mid-write, is dropped on resume.
One sweep writes a folder at a time (an exclusive lock on ``results.csv.lock``, released by
the operating system if the process dies). At most a few cases per worker are in flight, so a
huge grid costs no memory up front; local workers exit when the sweep's process goes away.

A case's ``band = "auto"`` means what it means everywhere: the tracked DFD band of that
case's passive car (``ridebands.analyses.tracked_band``).
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
from pathlib import Path

from .errors import ConfigError, ParameterError, RidebandsError
from .files import exclusive_lock, prepare_out, write_text
from .parallel import kill_workers
from .processes import sigint_blocked, sigterm_as_interrupt, worker_init
from .scenario import Scenario
from .study import metric_keys

__all__ = ["load_sweep", "expand", "case_hash", "run_case", "run_sweep", "read_results",
           "sample_cases", "describe_counts", "write_heatmap", "plot_heatmap"]


def _set(d: dict, dotted: str, value) -> None:
    """``d`` with ``dotted`` (``"vehicle.k_f"``, ``"weights.lqr.pitch"``) set to ``value``."""
    *tables, key = dotted.split(".")
    for t in tables:
        d = d.setdefault(t, {})
        if not isinstance(d, dict):
            raise ConfigError(f"grid.{dotted}", value, f"a key inside a table ({t} is a value)")
    d[key] = value


def load_sweep(path) -> tuple[dict, dict]:
    """Read a sweep file: (base scenario dict, grid {key: [values]}). Validates both.

    Parameters
    ----------
    path : str or Path
        The sweep file (a scenario with a ``[grid]`` table).

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path("sweep.toml").write_text('[vehicle]\\nkind = "quarter"\\n'
    ...                                   '[grid]\\n"vehicle.c_s" = [1000.0, 1500.0]\\n')
    >>> base, grid = load_sweep("sweep.toml")
    >>> base["vehicle"]["kind"], grid
    ('quarter', {'vehicle.c_s': [1000.0, 1500.0]})
    """
    from .vehicles import read_toml

    data = read_toml(Path(path))
    grid = data.pop("grid", None)
    if not isinstance(grid, dict) or not grid:
        raise ConfigError("grid", grid, "a non-empty [grid] table of key = [values]")
    Scenario.from_dict(data)  # the base must be valid on its own
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"grid.{key}", values, "a non-empty list of values")
        seen = []
        for v in values:
            if any(v == w and type(v) is type(w) for w in seen):
                raise ConfigError(f"grid.{key}", v, "each value once (a duplicate would run "
                                  "the same case twice)")
            seen.append(v)
        if key == "vehicle.kind":
            raise ConfigError("grid.vehicle.kind", values, "one vehicle kind per sweep (run a "
                              "sweep per kind: their metrics differ)")
        if key == "controller":
            from .synthesis import METHODS

            for v in values:  # a case is one closed loop (preview is a bank of them)
                if v != "passive" and v not in METHODS:
                    raise ConfigError("grid.controller", v, "passive or a design method with "
                                      "one closed loop: " + ", ".join(METHODS))
            continue
        if key.split(".")[0] == "controllers" and key.split(".")[-1] == "methods":
            raise ConfigError(f"grid.{key}", values, "the grid key 'controller' (a case runs "
                              "one controller; [controllers] methods are the study's)")
        if "." not in key:
            raise ConfigError(f"grid.{key}", values, "a dotted scenario field such as "
                              "'vehicle.k_f' or 'road.class', or 'controller'")
        table = key.split(".")[0]
        # the other keys of the same table at their first value: a field is checked with
        # the kind it is gridded with (motion.v beside motion.kind)
        others = {k: v[0] for k, v in grid.items() if k != key and isinstance(v, list) and v
                  and k.split(".")[0] == table}
        for v in values:  # each value must make a valid scenario
            trial = copy.deepcopy(data)
            for k, w in others.items():
                _set(trial, k, w)
            _set(trial, key, v)
            Scenario.from_dict(trial)
    return data, grid


def expand(base: dict, grid: dict):
    """Every combination of the grid, {key: value} one at a time, in a stable order (an
    iterator: a huge grid is never held in memory).

    Parameters
    ----------
    base : dict
    grid : dict

    Examples
    --------
    >>> list(expand({}, {"road.class": ["B", "C"], "controller": ["passive"]}))
    [{'road.class': 'B', 'controller': 'passive'}, {'road.class': 'C', 'controller': 'passive'}]
    """
    keys = list(grid)
    return (dict(zip(keys, combo, strict=True)) for combo in itertools.product(*grid.values()))


def case_hash(base: dict, params: dict) -> str:
    """A stable 16-hex-digit identity of one case (base scenario and grid values): the key
    by which ``resume`` recognises a case already in ``results.csv``.

    Parameters
    ----------
    base : dict
        The base scenario (parsed TOML).
    params : dict
        Grid key → value of this case.

    Examples
    --------
    >>> h = case_hash({}, {"road.class": "B"})
    >>> len(h), h == case_hash({}, {"road.class": "B"}), h == case_hash({}, {"road.class": "C"})
    (16, True, False)
    """
    # a [run] table (a time limit) changes no result: not part of the case
    base = {k: v for k, v in base.items() if k != "run"}
    blob = json.dumps({"base": base, "params": params}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def run_case(base: dict, params: dict) -> dict:
    """One case: the scenario with ``params`` applied; the study's metrics of its controller
    (no figures). Failures are returned as a row with status "error" (or "breaks limits"),
    never raised.

    Parameters
    ----------
    base : dict
        The base scenario (parsed TOML).
    params : dict
        Grid key → value of this case.

    Examples
    --------
    >>> base = {"vehicle": {"kind": "quarter"}, "simulation": {"duration": 2.0}}
    >>> row = run_case(base, {"road.class": "B"})
    >>> row["status"], row["a_w"] > 0
    ('ok', True)
    """
    t0 = time.perf_counter()
    row = {"case": case_hash(base, params), **params}
    try:
        row.update(_metrics(base, params))
        row.setdefault("status", "ok")
        row.setdefault("error", "")
    except Exception as e:  # noqa: BLE001 - a failed case is a result, not a crash
        row["status"] = "error"
        row["error"] = f"{type(e).__name__}: {e}".replace("\n", " ")[:500]
    row["wall_time_s"] = round(time.perf_counter() - t0, 4)
    return row


def _metrics(base: dict, params: dict) -> dict:
    from .errors import LimitViolation
    from .simulation import simulate
    from .study import controller_metrics
    from .synthesis import METHODS, design
    from .synthesis.controller import lti_statistics, signals
    from .synthesis.norms import band_peak, hinf_norm
    from .synthesis.plants import performance_outputs, road_velocity_inputs
    from .synthesis.verify import deflate_kinematic

    d = copy.deepcopy(base)
    controller = params.get("controller", "passive")
    if controller != "passive" and controller not in METHODS:  # preview: a bank, no loop
        raise ParameterError("controller", controller, "passive or a design method with one "
                             "closed loop: " + ", ".join(METHODS))
    for k, v in params.items():
        if k != "controller":
            _set(d, k, v)
    sc = Scenario.from_dict(d)
    car = sc.vehicle
    passive = sc.model(road_input="velocity")
    # the case's design context: its band ("auto": the tracked DFD band of this case's
    # passive car), check, road, actuator, sensors, payload and design speed
    ctx = sc.design_context()
    band, check = ctx.band_hz, ctx.check
    extra = {}
    perf = performance_outputs(car)
    if controller == "passive":
        pd = deflate_kinematic(passive)
        w = road_velocity_inputs(car)
        peak = band_peak(pd, band, inputs=w, outputs=perf[:1])[0]
        hinf = hinf_norm(pd, inputs=w, outputs=perf[:1])
        dsg = None
    else:
        try:
            dsg = design(controller, ctx)
        except LimitViolation as e:
            if e.design is None:
                raise
            dsg = e.design
            extra = {"status": "breaks limits", "error": str(e)[:500]}
        peak, hinf = dsg.verification.band_peak, dsg.verification.hinf
    t = sc.time_grid()
    # the design through the controller interface (ridebands.synthesis.controller): its
    # loop on the case's realisation, and the exact comfort values where it is one LTI loop
    # (a time-varying design's would be a Monte Carlo: not part of a sweep's row)
    y = signals(simulate(passive, t, check.inputs, gl3_form="product", check_rate=False)) \
        if dsg is None else dsg.simulate(check.inputs, t)
    # the study's exact values on the study's times, with the sensor noise's share
    exact = None
    if dsg is None:
        exact = lti_statistics(passive, sc)[1]
    elif dsg.time_invariant:
        exact = dsg.statistics(sc)[1]
    m = controller_metrics(t, y, car, band_peak_value=peak, hinf_value=hinf, exact=exact)
    return {**m, **extra}


# -- the results file -----------------------------------------------------------------------

def _columns(base: dict, grid: dict) -> list[str]:
    return ["case", *grid.keys(), "status", "wall_time_s", *metric_keys(
        Scenario.from_dict(base).vehicle), "error"]


def read_results(path) -> list[dict]:
    """Rows of a results file; a trailing partial line (no newline) is ignored.

    Parameters
    ----------
    path : str or Path

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path("results.csv").write_text("case,a_w\\nabc,0.5\\ndef,0.")   # last line cut off
    >>> read_results("results.csv")
    [{'case': 'abc', 'a_w': '0.5'}]
    """
    p = Path(path)
    if not p.exists():
        return []
    text = p.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return list(csv.DictReader(io.StringIO(text)))


def _repair(path: Path) -> None:
    """Drop a trailing partial line left by a crash mid-write."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)


def _append_line(fd: int, row: dict, columns: list[str]) -> None:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(["" if row.get(c) is None else row.get(c, "")
                                                   for c in columns])
    os.write(fd, buf.getvalue().encode("utf-8"))  # one write: the line lands whole
    os.fsync(fd)


# -- running ----------------------------------------------------------------------------------

def _sweep_id(base: dict, grid: dict) -> str:
    return hashlib.sha1(json.dumps({"base": base, "grid": grid}, sort_keys=True,
                                   default=str).encode()).hexdigest()[:16]


_ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _executor(scheduler: str, workers: int | None):
    if scheduler == "processes":
        import concurrent.futures
        import multiprocessing

        # one BLAS thread per worker (as Dask's nanny does): N workers on N cores must not
        # each start N BLAS threads. Spawned workers read this environment when they start.
        os.environ.update({k: v for k, v in _ONE_THREAD.items() if k not in os.environ})
        # spawn, not fork: a sweep may be run from a program with threads. The initializer
        # (ridebands.processes, standard library only) runs before the heavy imports: the
        # workers die with this process and leave SIGINT to it (T1, O1 of #25)
        return concurrent.futures.ProcessPoolExecutor(
            max_workers=workers or os.cpu_count(), mp_context=multiprocessing.get_context("spawn"),
            initializer=worker_init, initargs=(os.getpid(), False))
    if scheduler == "threads":
        import concurrent.futures

        return concurrent.futures.ThreadPoolExecutor(max_workers=workers or os.cpu_count())
    if scheduler.startswith("tcp://"):
        try:
            from dask.distributed import Client
        except ImportError:
            raise ParameterError("--scheduler", scheduler, 'the distributed extra: pip install '
                                 '"ridebands[distributed]"') from None
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise ParameterError("--scheduler", scheduler, f"a reachable Dask scheduler "
                                 f"({type(e).__name__} within 10 s)") from None
        return client.get_executor()
    raise ParameterError("--scheduler", scheduler, "'processes', 'threads' or tcp://HOST:PORT")


def run_sweep(path, out, *, scheduler: str = "processes", workers: int | None = None,
              resume: bool = False, progress: bool = True) -> dict:
    """Run (or resume) a sweep; returns the counts and the results path.

    Parameters
    ----------
    path : str or Path
        The sweep file (a scenario with a ``[grid]`` table).
    out : str or Path
        Output folder (``results.csv``, ``sweep.json``).
    scheduler : str
        "processes", "threads" or ``tcp://HOST:PORT`` of a Dask scheduler.
    workers : int, optional
        Local workers (default: one per core).
    resume : bool
        Skip the cases already in ``results.csv``.
    progress : bool
        Progress bar on stderr.

    Returns
    -------
    dict
        ``total``, ``skipped``, ``ok``, ``error``, ``results`` and, if interrupted,
        ``interrupted`` and ``remaining``.

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path("sweep.toml").write_text('[vehicle]\\nkind = "quarter"\\n[simulation]\\n'
    ...     'duration = 2.0\\n[grid]\\n"road.class" = ["B", "C"]\\n')
    >>> c = run_sweep("sweep.toml", "sweep_out", scheduler="threads", progress=False)
    >>> c["total"], c["ok"]
    (2, 2)
    """
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    from tqdm import tqdm

    from .checks import check_int

    if workers is not None:
        workers = check_int("--workers", workers, minimum=1)
    base, grid = load_sweep(path)
    out = prepare_out(out)
    results = out / "results.csv"
    meta = out / "sweep.json"
    sid = _sweep_id(base, grid)
    columns = _columns(base, grid)
    with exclusive_lock(out / "results.csv.lock", "another ridebands sweep"):
        if results.exists() and results.stat().st_size > 0:
            try:
                old = json.loads(meta.read_text()) if meta.exists() else {}
            except (OSError, ValueError):
                old = {}
            if not resume:
                raise ParameterError("--out", str(out), "a folder without results, or --resume "
                                     "(it holds results of " + ("this" if old.get("id") == sid
                                                                else "a different") + " sweep)")
            if old.get("id") != sid:
                raise ParameterError("--out", str(out), "the folder of this sweep: it holds "
                                     "results of a different sweep")
            _repair(results)
        else:
            write_text(meta, json.dumps({"id": sid, "base": base, "grid": grid}, indent=2,
                                        default=str))
            write_text(results, ",".join(columns) + "\n")
        done = {r["case"] for r in read_results(results)}
        total = math.prod(len(v) for v in grid.values())
        pending = (p for p in expand(base, grid) if case_hash(base, p) not in done)
        counts = {"total": total, "skipped": len(done), "ok": 0, "error": 0,
                  "breaks limits": 0}
        fd = os.open(results, os.O_WRONLY | os.O_APPEND)
        # SIGTERM is an interrupt (once: a second one while the pool stops is ignored)
        with sigterm_as_interrupt():
            bar = tqdm(total=total - len(done), desc="sweep", unit="case",
                       disable=not progress, file=sys.stderr)
            ex = None
            try:
                saved = {k: os.environ.get(k) for k in _ONE_THREAD}
                ex = _executor(scheduler, workers)
                window = 2 * (workers or os.cpu_count() or 1)
                inflight = set()
                started = False
                while True:
                    with sigint_blocked():  # a worker spawned now starts with SIGINT held
                        while len(inflight) < window:
                            p = next(pending, None)
                            if p is None:
                                break
                            inflight.add(ex.submit(run_case, base, p))
                    if not started:  # the workers have their environment; restore ours
                        started = True
                        for k, v in saved.items():
                            if v is None:
                                os.environ.pop(k, None)
                            else:
                                os.environ[k] = v
                    if not inflight:
                        break
                    finished, inflight = wait(inflight, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        row = fut.result()
                        _append_line(fd, row, columns)
                        counts[row["status"]] = counts.get(row["status"], 0) + 1
                        bar.update(1)
            except KeyboardInterrupt:
                counts["interrupted"] = True
            except BrokenProcessPool:
                raise ParameterError("--workers", workers, "workers that stay alive: a sweep "
                                     "worker died (killed, or out of memory); the cases done "
                                     "are kept, run again with --resume") from None
            finally:
                bar.close()
                os.close(fd)
                if ex is not None:
                    _shutdown(ex, finished=not counts.get("interrupted"))
    counts["results"] = str(results)
    finished_n = counts["ok"] + counts["error"] + counts["breaks limits"]
    if counts.get("interrupted"):
        counts["remaining"] = counts["total"] - counts["skipped"] - finished_n
    return counts


def _shutdown(ex, finished: bool = False) -> None:
    """Stop an executor (Dask's executor: close its client): after the last case, joining its
    threads or processes (a threads sweep would otherwise leave its idle threads behind, and
    a process with threads no longer forks worker pools); interrupted, without waiting for
    the queued cases."""
    client = getattr(ex, "_client", None)
    if client is not None:
        ex.shutdown(wait=False)
        client.close()
        return
    if not finished and getattr(ex, "_processes", None) is not None:
        # a case runs for seconds, in native code: its worker is killed, not waited for
        # (the interpreter's exit joins the pool: 18 s after a SIGTERM in 0.3)
        kill_workers(ex)
        return
    ex.shutdown(wait=finished, cancel_futures=True)


# -- the heat map ------------------------------------------------------------------------------

def sample_cases(path, most: int = 200) -> tuple[list, int]:
    """(Scenario, controller) of a sweep file's cases, for its up-front estimate, and the
    number of cases: every case of a grid of at most ``most``, else ``most`` of them spread
    over it; a case whose scenario is invalid is left out (the sweep reports it as a failed
    row).

    Parameters
    ----------
    path : str or Path
        The sweep file.
    most : int

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = f.write_text("[grid]\\n'road.class' = ['B', 'C']\\ncontroller = ['passive', 'lqr']\\n")
    >>> cases, n = sample_cases(f)
    >>> n, [c for _, c in cases]
    (4, ['passive', 'lqr', 'passive', 'lqr'])
    """
    base, grid = load_sweep(path)
    n = math.prod(len(v) for v in grid.values())
    keep = set(range(n)) if n <= most else {round(i * (n - 1) / (most - 1)) for i in range(most)}
    cases = []
    for i, params in enumerate(expand(base, grid)):
        if i not in keep:
            continue
        d = copy.deepcopy(base)
        for k, v in params.items():
            if k != "controller":
                _set(d, k, v)
        try:
            cases.append((Scenario.from_dict(d), params.get("controller", "passive")))
        except RidebandsError:
            continue
    return cases, n


def describe_counts(counts: dict, out, written=()) -> list[str]:
    """What ``ridebands sweep`` prints at the end: the cases done, failed and left.

    Parameters
    ----------
    counts : dict
        :func:`run_sweep`'s counts (with ``wall_time_s``).
    out : str or Path
    written : sequence of Path
        The figures written.

    Examples
    --------
    >>> describe_counts({"ok": 3, "error": 0, "skipped": 1, "wall_time_s": 2.0,
    ...                  "results": "r.csv"}, "out")
    ['sweep: 3 ok, 0 failed, 1 already done, 2.0 s; results in r.csv']
    """
    lines = [f"sweep: {counts['ok']} ok, {counts['error']} failed, {counts['skipped']} already "
             f"done, {counts['wall_time_s']:.1f} s; results in {counts['results']}"]
    if counts.get("interrupted"):
        lines.append(f"sweep: interrupted with {counts['remaining']} cases left; run again "
                     "with --resume")
    return lines + [f"sweep: wrote {Path(p).name} to {out}" for p in written]


def write_heatmap(path, out, metric: str = "a_v") -> list[Path]:
    """The heat map of ``metric`` over the first two numeric grid keys, into ``out``, when the
    grid has two and a case succeeded → the paths written (none otherwise).

    Parameters
    ----------
    path : str or Path
        The sweep file.
    out : str or Path
        The sweep's folder (its ``results.csv``).
    metric : str

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "s.toml").write_text("[grid]\\n'road.class' = ['B', 'C']\\n")
    >>> _ = (d / "results.csv").write_text("case,road.class,status\\nx,B,ok\\n")
    >>> write_heatmap(d / "s.toml", d)  # one key: no map
    []
    """
    import matplotlib.pyplot as plt

    from .files import save_figure

    _, grid = load_sweep(path)
    rows = read_results(Path(out) / "results.csv")
    numeric = [k for k, v in grid.items() if all(isinstance(x, int | float) and
                                                 not isinstance(x, bool) for x in v)]
    if len(numeric) < 2 or not any(r.get("status") == "ok" for r in rows):
        return []
    fig, _ = plot_heatmap(rows, grid, metric)
    path = save_figure(fig, Path(out) / f"heatmap_{metric}.png")
    plt.close(fig)
    return [path]


def plot_heatmap(rows: list[dict], grid: dict, metric: str = "a_w", *, ax=None):
    """Heat maps of a sweep's ``metric``: :func:`ridebands.plotting.plot_heatmap` (where the
    figure is made; here for the sweep's users).

    Parameters
    ----------
    rows : list of dict
        The sweep's rows (:func:`read_results`).
    grid : dict
        The swept keys → their values.
    metric : str
        The column shown.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> rows = [{"status": "ok", "a": a, "b": b, "a_w": a + b} for a in (1.0, 2.0)
    ...         for b in (3.0, 4.0)]
    >>> fig, axes = plot_heatmap(rows, {"a": [1.0, 2.0], "b": [3.0, 4.0]})
    >>> axes.shape
    (1, 1)
    >>> plt.close(fig)
    """
    from .plotting import plot_heatmap as plot

    return plot(rows, grid, metric, ax=ax)
