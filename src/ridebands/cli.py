"""The ``ridebands`` command (layer 8): parse → one library call → write/print.

Every command reproduces the paper's case by default, takes ``--config FILE`` (a scenario
TOML; flags given on the command line override it), ``--out DIR`` for files and ``--json`` for
one JSON object on stdout. Human text and progress go to stderr. Bad input prints one line
and exits with status 2; an interrupt (Ctrl-C or SIGTERM) exits with 130 and says what was
done.

On Linux the command runs in a child process and the ``ridebands`` process only waits for it
(:func:`_supervise`): a SIGTERM is passed on, and a command that has not stopped
:data:`GRACE_S` seconds later — inside a long native solve, where Python cannot act on a
signal — is killed, so SIGTERM ends any command within 2 s. The child (and its workers, see
:mod:`ridebands.parallel`) dies with the ``ridebands`` process, so a SIGKILL leaves nothing
behind. ``sweep`` runs in the process itself (it only dispatches cases to its workers).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time

from .errors import ConfigError, ParameterError, RidebandsError
from .files import json_default as _json_default

__all__ = ["main", "build_parser"]

#: the design methods the flags offer: ``ridebands.synthesis.METHODS``, written out so that
#: parsing the arguments (and ``--help``) does not load the synthesis layer (cvxpy,
#: python-control); tests/test_cli.py checks the two are the same
METHODS = ("passive-opt", "lqr", "hinf", "ffhinf", "scheduled", "h2", "h2-of", "hinf-of",
           "ffhinf-of", "robust")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _say(msg: str) -> None:
    from tqdm import tqdm

    tqdm.write(msg, file=sys.stderr)  # above a progress bar, if one is shown


def _finite(text: str) -> float:
    """A float option that is a finite number."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return x


def _add_scenario_flags(p: argparse.ArgumentParser, motion: bool = True) -> None:
    p.add_argument("--config", metavar="FILE", help="scenario TOML (defaults: the paper's case)")
    if motion:
        p.add_argument("--accel", type=_finite, help="constant acceleration, m/s² (paper: 2)")
        p.add_argument("--v0", type=_finite, help="initial speed, m/s (paper: 0)")
        p.add_argument("--duration", type=_finite, help="simulated time, s (paper: 14)")
    p.add_argument("--fs", type=_finite, help="sampling rate, Hz (paper: 1000)")
    p.add_argument("--road-class", help="ISO 8608 class A..H (paper: C)")
    p.add_argument("--seed", type=int, help="road seed (default 0)")
    p.add_argument("--vehicle", choices=("quarter", "half", "full"),
                   help="vehicle model with its default parameters (paper: half)")
    p.add_argument("--delay", choices=("exact", "pade"),
                   help="rear-wheel model: exact spatial delay (default) or the paper's Padé")
    _add_max_time(p)


def _add_max_time(p: argparse.ArgumentParser) -> None:
    p.add_argument("--max-time", type=_positive, metavar="S",
                   help="refuse the work if its up-front estimate exceeds S seconds "
                   "(default: no limit; the estimate is printed when above "
                   "10 s)")


def _positive(text: str) -> float:
    """A float option that is a number > 0 (inf allowed: no limit)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number > 0")
    return x


def _budget(args, command: str, sc, **options):
    """The up-front estimate (ridebands.budget): memory refused first, then --max-time;
    printed when long."""
    from .budget import ANNOUNCE_S, check_estimate, estimate

    e = estimate(command, sc, **options)
    hint = _SIZE_HINTS.get(args.command, "a smaller case")
    if command == "design":
        hint = ("a shorter --lookahead, a shorter --duration or a lower --fs"
                if options.get("method") == "preview" else
                "a smaller --vehicle, a faster --method (lqr, h2, h2-of), a shorter "
                "--duration or a lower --fs")
    # --max-time given wins over the scenario's [run] max_time
    limit = getattr(args, "max_time", None)
    if limit is None and sc is not None and getattr(sc, "max_time", None) is not None:
        limit = sc.max_time
        check_estimate(e, limit, field="[run] max_time", hint=hint)
    else:
        check_estimate(e, limit, hint=hint)
    if e.seconds > ANNOUNCE_S:
        _say(f"{args.command}: {e.describe()} (--max-time refuses long work)")
        if _REPORT_FD is not None:  # the supervisor shows the elapsed time against it
            try:
                os.write(_REPORT_FD, f"{e.seconds!r}\n".encode())
            except OSError:
                pass
    return e


def _scenario(args):
    """The scenario of ``--config`` with the flags given applied on top."""
    from .errors import ParameterError
    from .motion import ConstantAcceleration
    from .scenario import Scenario
    from .vehicles import vehicle_class

    sc = Scenario.from_toml(args.config) if getattr(args, "config", None) else Scenario()
    changes = {}
    accel, v0 = getattr(args, "accel", None), getattr(args, "v0", None)
    if accel is not None or v0 is not None:
        m = sc.motion
        if not isinstance(m, ConstantAcceleration):  # a speed table: both are needed
            if accel is None or v0 is None:
                raise ParameterError("--accel" if accel is not None else "--v0",
                                     accel if accel is not None else v0,
                                     "both --accel and --v0 when the config's motion is not a "
                                     f"constant acceleration (it is {m!r})")
        a = accel if accel is not None else getattr(m, "acc", None)
        v = v0 if v0 is not None else getattr(m, "v0", None)
        try:  # the motion's refusals named by the flag given
            sc = sc.replace(motion=ConstantAcceleration(a, v))
        except ParameterError as e:
            flag = "--v0" if (e.field == "v0" and v0 is not None) or accel is None else \
                "--accel"
            raise ConfigError(flag, v0 if flag == "--v0" else accel,
                              f"{e.allowed} ({e.field} = {e.value!r}: --accel {a:g}, "
                              f"--v0 {v:g})") from None
    for flag, key in (("duration", "duration"), ("fs", "fs"), ("road_class", "road_class"),
                      ("seed", "seed"), ("delay", "delay")):
        if getattr(args, flag, None) is not None:
            changes[key] = getattr(args, flag)
    if getattr(args, "vehicle", None) is not None and args.vehicle != sc.vehicle.kind:
        changes["vehicle"] = vehicle_class(args.vehicle)()
    return sc.replace(**changes) if changes else sc


def _band_arg(values):
    """--band F1 F2 | --band auto → (f1, f2), "auto", or None (not given)."""
    from .errors import ParameterError

    if values is None:
        return None
    if values == ["auto"]:
        return "auto"
    if len(values) != 2:
        raise ParameterError("--band", " ".join(values), "two frequencies F1 F2 in Hz, or 'auto'")
    try:
        band = (float(values[0]), float(values[1]))
    except ValueError:
        raise ParameterError("--band", " ".join(values), "numbers in Hz, or 'auto'") from None
    if not all(math.isfinite(f) for f in band):
        raise ParameterError("--band", " ".join(values), "two finite frequencies F1 F2 in Hz "
                             "(0 < F1 < F2 <= 50), or 'auto'")
    return band


def _print_json(obj) -> None:
    print(json.dumps(obj, default=_json_default))


def _out(args):
    """The command's output folder (made now, after the estimate), or None."""
    from .files import prepare_out

    return prepare_out(args.out) if getattr(args, "out", None) is not None else None


def _finish(args, result, out, *, text_with_json: bool = False, always: int = 0,
            after=()) -> int:
    """The end of every command: the result's lines (its ``lines``; with ``--json`` only
    the first ``always`` of them, or all when ``text_with_json``) on stderr, its files into
    ``out`` (its ``write``), the lines ``after``, and its JSON (its ``to_dict``) on
    stdout."""
    as_json = getattr(args, "json", False)
    lines = result.lines()
    for line in lines if text_with_json or not as_json else lines[:always]:
        _say(line)
    if out is not None:
        paths = result.write(out)
        _say(f"{args.command}: wrote {', '.join(p.name for p in paths)} to {out}")
    for line in after:
        _say(line)
    if as_json:
        _print_json(result.to_dict())
    return 0


# -- commands -------------------------------------------------------------------------------

def cmd_simulate(args) -> int:
    from .analyses import simulation_summary

    sc = _scenario(args)
    _budget(args, "simulate", sc)
    out = _out(args)
    _say(f"simulate: {sc.label()}")
    return _finish(args, simulation_summary(sc), out, always=1)


def cmd_validate(args) -> int:
    from . import beam
    from .errors import ParameterError

    try:
        n_modes = None if args.modes == "all" else int(args.modes)
    except ValueError:
        raise ParameterError("--modes", args.modes, "a number of modes or 'all'") from None
    _budget(args, "validate", None, load_hz=args.load_hz, dts=args.dt, duration=args.duration,
            n_elements=args.elements, n_modes=n_modes)
    out = _out(args)
    v = beam.validate(load_hz=args.load_hz, dts=args.dt, duration=args.duration,
                      n_elements=args.elements, n_modes=n_modes, damping=args.damping,
                      load_x=args.load_x, response_x=args.response_x, progress=_say)
    return _finish(args, v, out, text_with_json=True)


def cmd_rms(args) -> int:
    from .analyses import rms_cases

    sc = _scenario(args)
    for i, a in enumerate(args.accels):
        if a in args.accels[:i]:
            raise ConfigError("--accel", a, "each acceleration once")
        if not a > 0:
            raise ConfigError("--accel", a, "accelerations > 0, m/s²")
    _budget(args, "rms", sc, accels=args.accels, n_runs=args.runs, rms_method=args.method)
    out = _out(args)
    delay = args.delay or ("pade" if args.method == "covariance" else sc.delay)
    t0 = time.perf_counter()
    r = rms_cases(sc, args.accels, method=args.method, n_runs=args.runs, delay=delay)
    _say(f"rms: {len(args.accels)} accelerations by {args.method} ({delay} rear) in "
         f"{time.perf_counter() - t0:.2f} s")
    return _finish(args, r, out, text_with_json=True)


def cmd_dfd(args) -> int:
    from .analyses import dfd_analysis

    sc = _scenario(args)
    _budget(args, "dfd", sc)
    out = _out(args)
    a = dfd_analysis(sc, source=args.source, weighting=args.weighting, fmin=args.fmin,
                     fmax=args.fmax)
    return _finish(args, a, out, text_with_json=True)


def _preview_flags(args, sc) -> None:
    """The flags ``--method preview`` refuses, named as the command line's."""
    from .synthesis.preview import check_preview_size

    if args.export is not None or args.export_fs is not None:
        raise ConfigError("--export", args.export, "not with --method preview (a bank of "
                          "controllers by speed)")
    if args.band is not None:
        raise ConfigError("--band", " ".join(args.band), "no band with --method preview (an "
                          "LQ design: it has no design band)")
    if args.lookahead_noise and not args.lookahead:
        raise ConfigError("--lookahead-noise", args.lookahead_noise, "0 without --lookahead "
                          "(the wheelbase preview reads the road its front wheels met, exactly)")
    try:
        check_preview_size(sc.vehicle, args.lookahead, 0.025)
    except RidebandsError as e:  # named as the command line's flags
        raise type(e)("--lookahead", e.value, e.allowed) from None


def _design_flags(args) -> None:
    """The flags a design other than preview refuses, named as the command line's."""
    if args.lookahead:
        raise ConfigError("--lookahead", args.lookahead, "only with --method preview")
    if args.lookahead_noise:
        raise ConfigError("--lookahead-noise", args.lookahead_noise,
                          "only with --method preview")
    if args.export_fs is not None and args.export is None:
        raise ConfigError("--export-fs", args.export_fs, "only with --export FILE")
    if args.export is not None and not args.export.lower().endswith((".mat", ".json")):
        raise ConfigError("--export", args.export, "a file name ending in .mat or .json")
    if args.export is not None and args.method in ("scheduled", "passive-opt"):
        raise ConfigError("--export", args.export, "a method with one LTI controller (not "
                          "scheduled, a bank of gains, nor passive-opt, tuned dampers with "
                          "no controller)")
    if args.export is not None:
        _check_writable("--export", args.export)


def _check_writable(flag: str, name: str) -> None:
    """Before the work: ``name`` can be written as a file (missing folders are made, as
    for --out): not a folder, not under a file, in a folder this user may write."""
    from pathlib import Path

    p = Path(name)
    if p.is_dir():
        raise ConfigError(flag, name, "a file name (it is a folder)")
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(flag, name, f"a file in a folder ({parent} is a file)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(flag, name, f"a file in a folder you may write ({parent} is not "
                          "writable)")


def _cmd_preview(args, sc) -> int:
    from .analyses import preview_run

    _preview_flags(args, sc)
    _budget(args, "design", sc, method="preview", lookahead=args.lookahead)
    out = _out(args)
    r = preview_run(sc, lookahead=args.lookahead, lookahead_noise=args.lookahead_noise)
    return _finish(args, r, out, text_with_json=True)


def cmd_design(args) -> int:
    from .analyses import design_run

    sc = _scenario(args)
    if args.method == "preview":
        return _cmd_preview(args, sc)
    band = _band_arg(args.band)
    _design_flags(args)
    _budget(args, "design", sc, method=args.method,
            band=band if band is not None else sc.controllers["band"])
    out = _out(args)
    r = design_run(sc, args.method, band=band, progress=_say)
    after = [] if args.export is None else [_exported(_export(r.design, args), args)]
    return _finish(args, r, out, text_with_json=True, after=after)


def _export(design, args) -> dict:
    """``design.export`` with its errors named by the command line's flags."""
    try:
        return design.export(args.export, fs=args.export_fs)
    except ParameterError as e:
        flag = {"path": "--export", "fs": "--export-fs"}.get(e.field)
        if flag is None:
            raise
        raise ConfigError(flag, e.value, e.allowed) from None


def _exported(e: dict, args) -> str:
    disc = (f"; discrete at {args.export_fs:g} Hz, closed-loop largest |pole| "
            f"{e['discrete']['closed_loop_max_abs_pole']:.6f} < 1" if "discrete" in e else "")
    return (f"design: wrote the controller ({len(e['states'])} states, inputs "
            f"{', '.join(e['inputs'])}) to {args.export}{disc}")


class _Stages:
    """The study's progress callback: each line on stderr (bars for the stages), the stages
    done remembered for the interrupt message."""

    tqdm = True  # the stages' progress as bars on stderr (study._bar)

    def __init__(self):
        self.done = []

    def __call__(self, msg):
        self.done.append(msg.split(":", 1)[-1].strip().split(" [")[0])
        _say(msg)

    def interrupted(self, out) -> int:
        """Say what was done, and that ``out`` is as it was → exit status 130."""
        _say("ridebands study: interrupted; completed stages: " + ("; ".join(self.done)
             or "none") + f". {out} is as it was: the results are swapped in only when "
             "complete.")
        return 130


def _with_methods(sc, methods):
    """The scenario with ``--methods`` as its ``[controllers] methods`` (the estimate sees
    them)."""
    if methods is None:
        return sc
    for m in methods:  # a clipped law needs a design with a controller to clip
        if m == "clipped-passive-opt":
            raise ConfigError("--methods", m, "clipped-<a design method with a controller> "
                              "(passive-opt is tuned dampers: run passive-opt itself)")
    try:
        return sc.replace(controllers={**sc.controllers, "methods": list(methods)})
    except RidebandsError as e:  # named as the command line's flag
        raise type(e)("--methods", e.value, e.allowed) from None


def cmd_study(args) -> int:
    from .cache import DesignCache
    from .files import check_replaceable
    from .report import write_study
    from .study import run_study

    sc = _with_methods(_scenario(args), args.methods)
    _budget(args, "study", sc)
    check_replaceable(args.out)
    progress, t0, cache = _Stages(), time.perf_counter(), DesignCache(enabled=not args.no_cache)
    try:
        result = run_study(sc, progress=progress, cache=cache, realism=not args.no_realism)
        write_study(result, args.out, progress=progress, cache=cache,
                    command=" ".join(["ridebands", *(args.argv or [])]))
    except KeyboardInterrupt:
        return progress.interrupted(args.out)
    _say(f"study: done in {time.perf_counter() - t0:.1f} s — open {args.out}/report.html")
    if args.json:
        _print_json(result.to_dict())
    return 0


def cmd_bode(args) -> int:
    from .analyses import bode_figure
    from .files import prepare_out, save_figure

    sc = _scenario(args)
    for i, m in enumerate(args.controller):
        if m in args.controller[:i]:
            raise ConfigError("--controller", m, "each design once")
    _budget(args, "bode", sc, methods=args.controller)
    out = prepare_out(args.out)
    _say("bode: designing " + ", ".join(args.controller) + " …")
    fig = bode_figure(sc, args.controller, band=_band_arg(args.band))
    import matplotlib.pyplot as plt

    path = save_figure(fig, out / "bode.png")
    plt.close(fig)
    _say(f"bode: wrote {path}")
    return 0


def cmd_paper(args) -> int:
    from .paper import write_paper

    _budget(args, "paper", None)
    write_paper(args.out, progress=_say)
    return 0


def cmd_sweep(args) -> int:
    from .files import prepare_out
    from .sweep import describe_counts, run_sweep, sample_cases, write_heatmap

    cases, n_cases = sample_cases(args.file)
    _budget(args, "sweep", cases[0][0] if cases else None, cases=cases, n_cases=n_cases,
            workers=args.workers or os.cpu_count())
    out, t0 = prepare_out(args.out), time.perf_counter()
    counts = run_sweep(args.file, out, scheduler=args.scheduler, workers=args.workers,
                       resume=args.resume, progress=True)
    counts["wall_time_s"] = time.perf_counter() - t0
    paths = [] if counts.get("interrupted") else write_heatmap(args.file, out)
    for line in describe_counts(counts, out, paths):
        _say(line)
    if counts.get("interrupted"):
        return 130
    if args.json:
        _print_json(counts)
    return 0


# -- the parser -----------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``ridebands`` command.

    Examples
    --------
    >>> build_parser().parse_args(["simulate", "--json"]).json
    True
    """
    from . import __version__

    parser = _Parser(prog="ridebands", description="Ride dynamics and active-suspension "
                     "control of vehicles whose speed changes (defaults: the paper's case).")
    parser.add_argument("--version", action="version", version=f"ridebands {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("simulate", help="simulate the vehicle on a random road (paper Figs. 6-8)")
    _add_scenario_flags(p)
    p.add_argument("--out", metavar="DIR", help="write response.csv and PNGs of Figs. 6-8")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("validate", help="PTIM against Newmark, Wilson-θ and the analytic "
                       "solution on the paper's cantilever (Table 2, Figs. 4-5)")
    p.add_argument("--load-hz", type=_finite, nargs="+", default=[4.0, 23.9],
                   help="sinusoidal load frequencies, Hz (default 4 23.9)")
    p.add_argument("--dt", type=_finite, nargs="+", default=[1e-3, 5e-4, 1e-4],
                   help="time steps, s (default 1e-3 5e-4 1e-4)")
    p.add_argument("--duration", type=_finite, default=2.0, help="simulated time, s (default 2)")
    p.add_argument("--elements", type=int, default=20, help="finite elements (default 20)")
    p.add_argument("--modes", default="5",
                   help="modal coordinates integrated: a number (default 5, Table 2) or 'all'")
    p.add_argument("--damping", type=_finite, default=0.0,
                   help="damping ratio of modes 1 and 5, in [0, 1) (default 0: undamped)")
    p.add_argument("--load-x", type=_finite, default=0.3, help="load point, m (default 0.3)")
    p.add_argument("--response-x", type=_finite, default=0.7,
                   help="response point, m (default 0.7)")
    p.add_argument("--out", metavar="DIR", help="write errors.csv and PNGs of Figs. 4-5")
    _add_max_time(p)
    p.add_argument("--json", action="store_true", help="print the JSON result on stdout")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("rms", help="time-varying RMS of the body accelerations (Fig. 9) by "
                       "pseudo-excitation, covariance propagation or Monte Carlo")
    _add_scenario_flags(p, motion=False)
    p.add_argument("--duration", type=_finite, help="simulated time, s (paper: 14)")
    p.add_argument("--accel", dest="accels", type=_finite, nargs="+", default=[1.0, 2.0, 3.0],
                   help="accelerations from the scenario's initial speed, m/s² (default 1 2 3)")
    p.add_argument("--method", choices=("pem", "covariance", "montecarlo"), default="pem")
    p.add_argument("--runs", type=int, default=200, help="Monte Carlo runs (default 200)")
    p.add_argument("--out", metavar="DIR", help="write Fig. 9 PNGs, rms.csv, pade_error.csv")
    p.add_argument("--json", action="store_true", help="print the JSON result on stdout")
    p.set_defaults(func=cmd_rms)

    p = sub.add_parser("dfd", help="time-frequency analysis and the dynamic frequency domain "
                       "of the body acceleration (Fig. 10)")
    _add_scenario_flags(p)
    p.add_argument("--source", choices=("realisation", "epsd"), default="realisation",
                   help="one simulated realisation (spectrogram) or the evolutionary PSD (PEM)")
    p.add_argument("--weighting", choices=("Wk", "Wd", "We", "none"), default="Wk",
                   help="ISO 2631-1 weighting of the spectrum (default Wk)")
    p.add_argument("--fmin", type=_finite, default=0.5, help="lowest frequency tracked, Hz")
    p.add_argument("--fmax", type=_finite, default=20.0, help="highest frequency tracked, Hz")
    p.add_argument("--out", metavar="DIR", help="write Fig. 10 PNGs and dfd.csv")
    p.add_argument("--json", action="store_true", help="print the JSON result on stdout")
    p.set_defaults(func=cmd_dfd)

    p = sub.add_parser("design", help="an active-suspension design by LMIs (cvxpy + Clarabel), "
                       "verified on the scenario")
    _add_scenario_flags(p)
    p.add_argument("--method", choices=(*METHODS, "preview"), default="ffhinf")
    p.add_argument("--lookahead", type=float, default=0.0, metavar="M",
                   help="preview: look-ahead of a road sensor ahead of the front axle, m")
    p.add_argument("--lookahead-noise", type=float, default=0.0, metavar="R",
                   help="preview: the look-ahead sensor's error, RMS ratio to the previewed "
                        "road velocity (0: exact)")
    p.add_argument("--band", nargs="+", metavar="F",
                   help="design/report band F1 F2 in Hz, or 'auto' (the tracked DFD band; "
                   "default: the config's band, else auto)")
    p.add_argument("--export", metavar="K.mat|K.json",
                   help="write the controller (A, B, C, D, signal names, units, sample time) "
                   "for MATLAB (.mat) or as JSON")
    p.add_argument("--export-fs", type=_positive, metavar="HZ",
                   help="with --export: also a discrete controller at this rate, its closed "
                   "loop verified")
    p.add_argument("--out", metavar="DIR", help="write the Bode PNG and the design JSON")
    p.add_argument("--json", action="store_true", help="print the design as JSON on stdout")
    p.set_defaults(func=cmd_design)

    p = sub.add_parser("study", help="the main job: passive against the active designs on one "
                       "scenario, with a report")
    _add_scenario_flags(p)
    p.add_argument("--out", metavar="DIR", default="ridebands-study",
                   help="output folder (default ridebands-study)")
    p.add_argument("--json", action="store_true", help="print summary.json on stdout")
    p.add_argument("--no-cache", action="store_true",
                   help="redo every design (default: identical designs and their statistics "
                   "come from the cache in $RIDEBANDS_CACHE or ~/.cache/ridebands)")
    p.add_argument("--methods", nargs="+", metavar="M",
                   help="the controllers to compare (default: the config's [controllers] "
                   "methods; passive is always included)")
    p.add_argument("--no-realism", action="store_true",
                   help="skip the cost of realism (the h2 → h2-of → robust stages)")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("bode", help="frequency-response plots of chosen controllers")
    _add_scenario_flags(p)
    p.add_argument("--controller", nargs="+", default=["lqr", "ffhinf"], choices=METHODS)
    p.add_argument("--band", nargs="+", metavar="F", help="band F1 F2 in Hz, or 'auto'")
    p.add_argument("--out", metavar="DIR", default="ridebands-bode", help="output folder")
    p.set_defaults(func=cmd_bode)

    p = sub.add_parser("paper", help="every computable table and figure of the paper, with "
                       "paper.md comparing them with the paper's statements")
    p.add_argument("--out", metavar="DIR", default="ridebands-paper", help="output folder")
    _add_max_time(p)
    p.set_defaults(func=cmd_paper)

    p = sub.add_parser("sweep", help="parameter sweep of a scenario: a [grid] of cases on local "
                       "processes, threads or a Dask cluster, resumable")
    p.add_argument("file", metavar="SWEEP.toml", help="scenario TOML with a [grid] table")
    p.add_argument("--scheduler", default="processes",
                   help="processes (default), threads, or tcp://HOST:PORT of a Dask scheduler")
    p.add_argument("--workers", type=int, help="local workers (default: one per core)")
    p.add_argument("--out", metavar="DIR", default="ridebands-sweep", help="output folder")
    p.add_argument("--resume", action="store_true", help="skip cases already in results.csv")
    _add_max_time(p)
    p.add_argument("--json", action="store_true", help="print the counts as JSON")
    p.set_defaults(func=cmd_sweep)
    return parser


#: what makes each command's work large, for the out-of-memory message
_SIZE_HINTS = {
    "simulate": "a shorter --duration or a lower --fs",
    "rms": "a shorter --duration, a lower --fs or fewer --runs",
    "dfd": "a shorter --duration or a lower --fs",
    "design": "a shorter --duration, a lower --fs, a shorter --lookahead or a smaller "
              "--vehicle",
    "study": "a shorter --duration, a lower --fs or a smaller --vehicle",
    "bode": "a smaller --vehicle",
    "validate": "fewer --elements, larger --dt steps or a shorter --duration",
    "sweep": "a smaller grid, a shorter duration or a lower rate in the sweep file",
    "paper": "a larger --max-time (the paper's case is fixed: its figures take what they take)",
}


#: seconds a command is given to stop by itself after a SIGTERM before it is killed
GRACE_S = 1.5
#: the supervisor prints the elapsed time of a long command this often, s
HEARTBEAT_S = 30.0
_REPORT_FD = None  # in a supervised command: where it sends its estimate to the supervisor
_SUPERVISED = ("simulate", "validate", "rms", "dfd", "design", "study", "bode", "paper")


def _leftovers(out) -> set:
    """The staging folders and temporary files of ``out`` (files.py's names)."""
    if not out:
        return set()
    from pathlib import Path

    out = Path(out)
    try:
        return {p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")} | (
            {p for p in out.iterdir() if p.name.endswith(".tmp")} if out.is_dir() else set())
    except OSError:
        return set()


def _supervise(args) -> int | None:
    """Fork: the child returns None and runs the command; this process waits for it and
    returns its exit status (module docstring)."""
    parent = os.getpid()
    before = _leftovers(getattr(args, "out", None))
    sys.stdout.flush()
    sys.stderr.flush()
    report_r, report_w = os.pipe()
    pid = os.fork()
    if pid == 0:
        from .processes import die_with_parent

        global _REPORT_FD
        os.close(report_r)
        _REPORT_FD = report_w
        die_with_parent(parent)
        return None
    os.close(report_w)
    os.set_blocking(report_r, False)
    expected, t_start, beat = None, time.monotonic(), HEARTBEAT_S
    got: list[int] = []
    handlers = {}
    for sig in (signal.SIGTERM, signal.SIGINT):
        handlers[sig] = signal.signal(sig, lambda signum, frame: got.append(signum))
    try:
        start, forwarded_int, killed = None, False, False
        while True:
            wpid, status = os.waitpid(pid, os.WNOHANG)
            if wpid:
                break
            if expected is None:
                try:
                    text = os.read(report_r, 64)
                    expected = float(text.split()[0]) if text else math.nan
                except (BlockingIOError, ValueError, IndexError):
                    pass
            elapsed_all = time.monotonic() - t_start
            if expected is not None and math.isfinite(expected) and start is None and \
                    elapsed_all > beat:
                beat += HEARTBEAT_S
                lead = "\n" if sys.stderr.isatty() else ""  # below a progress bar
                print(f"{lead}{args.command}: still working after {elapsed_all:.0f} s "
                      f"(expected about {expected:.0f} s)", file=sys.stderr, flush=True)
            if got and start is None:
                start = time.monotonic()
                if got[0] != signal.SIGINT:  # a Ctrl-C reached the child's process group
                    os.kill(pid, signal.SIGTERM)
            if start is not None:
                elapsed = time.monotonic() - start
                if got[0] == signal.SIGINT and not forwarded_int and elapsed > 0.3:
                    forwarded_int = True  # sent to this process alone (kill -INT)
                    os.kill(pid, signal.SIGINT)
                if elapsed > GRACE_S:
                    os.kill(pid, signal.SIGKILL)
                    os.waitpid(pid, 0)
                    killed = True
                    break
            time.sleep(0.02)
    finally:
        os.close(report_r)
        for sig, h in handlers.items():
            signal.signal(sig, h)
    if killed:
        import shutil

        for p in _leftovers(getattr(args, "out", None)) - before:
            shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
        print(f"ridebands {args.command}: interrupted (stopped {GRACE_S:g} s after the signal, "
              "inside a native solve)", file=sys.stderr)
        return 130
    code = os.waitstatus_to_exitcode(status)
    if code < 0:
        if got:
            print(f"ridebands {args.command}: interrupted", file=sys.stderr)
            return 130
        print(f"ridebands {args.command}: error: the command died of signal {-code} "
              f"({signal.Signals(-code).name})", file=sys.stderr)
        return 128 - code
    return code


def _can_supervise() -> bool:
    return sys.platform.startswith("linux") and hasattr(os, "fork")


def main(argv=None, *, supervise: bool | None = None) -> int:
    """Run the ``ridebands`` command; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (``sys.argv[1:]`` by default).
    supervise : bool, optional
        Run the command in a child process that this one can stop (module docstring; Linux).
        Default: when ``argv`` is None (the ``ridebands`` and ``python -m ridebands``
        commands), not when called with arguments (in-process, as in tests). A supervised
        command ends this process with the command's status (it does not return).

    Examples
    --------
    >>> main(["simulate", "--duration", "1"])   # the summary goes to stderr
    0
    >>> main(["simulate", "--road-class", "Z"])   # bad input: one line, status 2
    2
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # the report's provenance
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    if supervise is None:
        supervise = argv is None
    if supervise and args.command in _SUPERVISED and _can_supervise():
        code = _supervise(args)
        if code is not None:  # leave at once: the interpreter's shutdown takes a second
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
        # the child: run the command, then leave without returning into the caller's code
        code = 1
        try:
            code = _run(args)
        except BaseException:  # a bug: the traceback, as an unsupervised run shows it
            import traceback

            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    return _run(args)


def _run(args) -> int:
    from .processes import sigterm_as_interrupt

    try:
        # SIGTERM is an interrupt like Ctrl-C, once: a second one while the command stops
        # or restores the handler is ignored (it raised a traceback from the restore)
        with sigterm_as_interrupt():
            try:
                return args.func(args)
            except RidebandsError as e:
                print(f"ridebands {args.command}: error: {e}", file=sys.stderr)
                return 2
            except MemoryError:
                print(f"ridebands {args.command}: error: out of memory; ask for a smaller "
                      f"case ({_SIZE_HINTS.get(args.command, 'a smaller scenario')})",
                      file=sys.stderr)
                return 2
    except KeyboardInterrupt:
        print(f"ridebands {args.command}: interrupted", file=sys.stderr)
        return 130
