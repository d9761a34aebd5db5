"""The ``ridebands`` command.

Every command reproduces the paper's case by default, takes ``--config FILE`` (a scenario
TOML), ``--out DIR`` for files and ``--json`` for one JSON object on stdout. Human text and
progress go to stderr. Bad input prints one line and exits with status 2.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time

import numpy as np

from .errors import RidebandsError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _add_scenario_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="scenario TOML (defaults: the paper's case)")
    p.add_argument("--accel", type=float, help="constant acceleration, m/s² (paper: 2)")
    p.add_argument("--v0", type=float, help="initial speed, m/s (paper: 0)")
    p.add_argument("--duration", type=float, help="simulated time, s (paper: 14)")
    p.add_argument("--fs", type=float, help="sampling rate, Hz (paper: 1000)")
    p.add_argument("--road-class", help="ISO 8608 class A..H (paper: C)")
    p.add_argument("--seed", type=int, help="road seed (default 0)")
    p.add_argument("--delay", choices=("exact", "pade"),
                   help="rear-wheel model: exact spatial delay (default) or the paper's Padé")


def _scenario(args):
    from .motion import ConstantAcceleration
    from .scenario import Scenario

    sc = Scenario.from_toml(args.config) if args.config else Scenario()
    if getattr(args, "accel_list", False):  # commands that take several accelerations
        return sc
    changes = {}
    if args.accel is not None or args.v0 is not None:
        m = sc.motion
        a = args.accel if args.accel is not None else getattr(m, "acc", 2.0)
        v0 = args.v0 if args.v0 is not None else getattr(m, "v0", 0.0)
        changes["motion"] = ConstantAcceleration(a, v0)
    for flag, key in (("duration", "duration"), ("fs", "fs"), ("road_class", "road_class"),
                      ("seed", "seed"), ("delay", "delay")):
        if getattr(args, flag) is not None:
            changes[key] = getattr(args, flag)
    return sc.replace(**changes) if changes else sc


def cmd_simulate(args) -> int:
    from . import plotting
    from .files import prepare_out, save_figure, write_text
    from .simulate import simulate
    from .vehicle import half_car_model, modes_hz

    sc = _scenario(args)
    out = prepare_out(args.out) if args.out else None
    sys_ = half_car_model(sc.vehicle)
    t = sc.time_grid()
    _say(f"simulate: class {sc.road_class} road, {sc.motion!r}, {sc.duration} s at {sc.fs} Hz, "
         f"{sc.delay} rear delay")
    t0 = time.perf_counter()
    profile = sc.road_profile()
    inputs = sc.wheel_inputs(profile)
    resp = simulate(sys_, inputs, t)
    _say(f"simulate: {t.size} samples in {time.perf_counter() - t0:.3f} s")
    y = resp.outputs
    labels = list(resp.output_labels)
    summary = {
        "distance_m": float(sc.motion.s(sc.duration)),
        "final_speed_mps": float(sc.motion.v(sc.duration)),
        "duration_s": float(sc.duration),
        "fs_hz": float(sc.fs),
        "n_samples": int(t.size),
        "rms": {k: float(np.sqrt(np.mean(y[i] ** 2))) for i, k in enumerate(labels)},
        "peak": {k: float(np.max(np.abs(y[i]))) for i, k in enumerate(labels)},
        "modes_hz": [float(f) for f in modes_hz(sys_)],
    }
    if out is not None:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["t", "speed", "q_f", "q_r", *labels])
        q = inputs.displacement(t)
        v = sc.motion.v(t)
        for k in range(t.size):
            w.writerow([f"{t[k]:.6g}", f"{v[k]:.8g}", f"{q[0, k]:.8g}", f"{q[1, k]:.8g}",
                        *(f"{y[i, k]:.8g}" for i in range(len(labels)))])
        write_text(out / "response.csv", buf.getvalue())
        import matplotlib.pyplot as plt

        for name, (fig, _) in {
            "fig6_road.png": plotting.plot_road(profile, x_range=(0, summary["distance_m"])),
            "fig7_wheel_inputs.png": plotting.plot_wheel_inputs(t, q[0], q[1], speed=v),
            "fig8_body_response.png": plotting.plot_body_response(resp, speed=v),
        }.items():
            save_figure(fig, out / name)
            plt.close(fig)
        _say(f"simulate: wrote response.csv and 3 figures to {out}")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _say("  distance {distance_m:.1f} m, final speed {final_speed_mps:.1f} m/s".format(
            **summary))
        for k in labels:
            _say(f"  {k:11s} rms {summary['rms'][k]:.4g}  peak {summary['peak'][k]:.4g}")
    return 0


def cmd_validate(args) -> int:
    from . import beam, plotting
    from .files import prepare_out, save_figure, write_text

    out = prepare_out(args.out) if args.out else None
    n_modes = None if args.modes == "all" else _int_arg("--modes", args.modes)
    v = beam.validate(load_hz=args.load_hz, dts=args.dt, duration=args.duration,
                      n_elements=args.elements, n_modes=n_modes, damping=args.damping,
                      load_x=args.load_x, response_x=args.response_x, progress=_say)
    fr = v.natural_frequencies_hz
    _say("validate: natural frequencies (Hz)   FE        continuous   paper")
    for i in range(5):
        _say(f"   mode {i + 1}                     {fr['fe'][i]:9.3f}  {fr['analytic'][i]:9.3f}"
             f"  {fr['paper'][i]:9.2f}")
    _say(f"validate: observed orders at {v.order_load_hz:g} Hz: " + ", ".join(
        f"{m} {o:.2f}" if o is not None else f"{m} n/a (at the rounding floor)"
        for m, o in v.orders.items()))
    _say(f"validate: {v.wall_time_s:.2f} s")
    if out is not None:
        cols = [*beam.METHODS, "ptim_gl3_product"]
        lines = ["load_hz,dt," + ",".join(cols)]
        lines += [f"{c['load_hz']:g},{c['dt']:g}," + ",".join(f"{c['errors'][m]:.3e}" for m in cols)
                  for c in v.cases]
        write_text(out / "errors.csv", "\n".join(lines) + "\n")
        import matplotlib.pyplot as plt

        paper_windows = {4.0: ((0.0, 2.0), (0.275, 0.345)), 23.9: ((0.0, 0.8), (0.21, 0.26))}
        for hz in v.responses:
            full, window = paper_windows.get(hz, (None, None))
            t_end = v.responses[hz]["t"][-1]
            full = (full[0], min(full[1], t_end)) if full else None
            window = window if window and window[1] <= t_end else None
            fig, _ = plotting.plot_beam_validation(v, hz, full=full, window=window)
            save_figure(fig, out / f"beam_response_{hz:g}hz.png")
            plt.close(fig)
        _say(f"validate: wrote errors.csv and {len(v.responses)} figures to {out}")
    if args.json:
        print(json.dumps(v.to_dict(), indent=2))
    return 0


def cmd_rms(args) -> int:
    from . import plotting, stochastic
    from .errors import ParameterError
    from .files import prepare_out, save_figure, write_text
    from .motion import ConstantAcceleration
    from .vehicle import half_car_model

    sc = _scenario(args)
    delay = args.delay or ("pade" if args.method == "covariance" else "exact")
    if args.method == "covariance" and delay != "pade":
        raise ParameterError("--delay", delay, "'pade' with --method covariance (an exact delay "
                             "is infinite-dimensional; use --method pem for it)")
    if args.runs < 2:
        raise ParameterError("--runs", args.runs, "an integer >= 2")
    out = prepare_out(args.out) if args.out else None
    sys_ = half_car_model(sc.vehicle)
    outputs = ["z_c_ddot", "phi_c_ddot"]
    v0 = getattr(sc.motion, "v0", 0.0)
    t = np.linspace(0.0, sc.duration, 701)
    results, pade_rows = {}, []
    for a in args.accel:
        motion = ConstantAcceleration(a, v0)
        case = sc.replace(motion=motion, delay=delay)
        t0 = time.perf_counter()
        if args.method == "pem":
            r = stochastic.pem(sys_, sc.road_class, motion, t, outputs, delay=delay,
                               wheelbase=sc.vehicle.wheelbase)
        elif args.method == "covariance":
            r = stochastic.covariance(sc.vehicle, sc.road_class, motion, case.time_grid(),
                                      outputs, sys=sys_)
        else:
            r = stochastic.monte_carlo(sys_, case, args.runs, outputs=outputs)
        _say(f"rms: a = {a:g} m/s², {args.method} ({delay} rear) in "
             f"{time.perf_counter() - t0:.2f} s")
        results[f"{a:g} m/s²"] = r
        exact = stochastic.pem(sys_, sc.road_class, motion, t, outputs, delay="exact",
                               wheelbase=sc.vehicle.wheelbase, keep_spectrum=False)
        pade = stochastic.pem(sys_, sc.road_class, motion, t, outputs, delay="pade",
                              wheelbase=sc.vehicle.wheelbase, keep_spectrum=False)
        for v in (5.0, 10.0, 15.0, 20.0, 25.0):
            if exact.speed[0] <= v <= exact.speed[-1]:
                row = {"accel": a, "speed": v}
                for k in outputs:
                    e = np.interp(v, exact.speed, exact.rms[k])
                    row[k] = np.interp(v, pade.speed, pade.rms[k]) / e - 1
                pade_rows.append(row)
    if out is not None:
        import matplotlib.pyplot as plt

        for x in ("time", "speed"):
            fig, _ = plotting.plot_rms(results, outputs, x=x)
            save_figure(fig, out / f"fig9_rms_{x}.png")
            plt.close(fig)
        lines = ["accel_mps2,speed_mps," + ",".join(f"pade_error_{k}" for k in outputs)]
        lines += [f"{r['accel']:g},{r['speed']:g}," + ",".join(f"{r[k]:.4f}" for k in outputs)
                  for r in pade_rows]
        write_text(out / "pade_error.csv", "\n".join(lines) + "\n")
        head = ["accel_mps2", "t_s", "speed_mps", *outputs]
        rows = [",".join(head)]
        for label, r in results.items():
            a = label.split()[0]
            rows += [f"{a},{r.t[k]:.6g},{r.speed[k]:.6g}," + ",".join(
                f"{r.rms[o][k]:.6g}" for o in outputs) for k in range(r.t.size)]
        write_text(out / "rms.csv", "\n".join(rows) + "\n")
        _say(f"rms: wrote fig9_rms_time.png, fig9_rms_speed.png, rms.csv, pade_error.csv to {out}")
    _say("rms: Padé rear against the exact delay (relative RMS error, PEM):")
    for r in pade_rows:
        _say(f"   a = {r['accel']:g}, v = {r['speed']:4.1f} m/s: " + ", ".join(
            f"{k} {100 * r[k]:+.1f} %" for k in outputs))
    if args.json:
        cases = []
        for a, r in zip(args.accel, results.values(), strict=True):
            d = r.to_dict(200)
            cases.append({"accel": a, "t": d["t"], "speed": d["speed"], "rms": d["rms"]})
        print(json.dumps({"method": args.method, "delay": delay, "cases": cases}))
    return 0


def cmd_dfd(args) -> int:
    from . import plotting, stochastic, timefreq
    from .files import prepare_out, save_figure, write_text
    from .simulate import simulate
    from .vehicle import half_car_model

    sc = _scenario(args)
    out = prepare_out(args.out) if args.out else None
    weighting = None if args.weighting == "none" else args.weighting
    sys_ = half_car_model(sc.vehicle)
    t0 = time.perf_counter()
    if args.source == "realisation":
        resp = simulate(sys_, sc.wheel_inputs(), sc.time_grid())
        _say(f"dfd: simulated one realisation in {time.perf_counter() - t0:.2f} s")
        t1 = time.perf_counter()
        tfr = timefreq.spectrogram(resp.outputs[0], sc.fs, speed=sc.motion.v)
    else:
        t_pem = np.linspace(0.0, sc.duration, int(round(sc.duration / 0.1)) + 1)
        r = stochastic.pem(sys_, sc.road_class, sc.motion, t_pem, ["z_c_ddot"], delay=sc.delay,
                           wheelbase=sc.vehicle.wheelbase)
        _say(f"dfd: evolutionary spectrum by PEM in {time.perf_counter() - t0:.2f} s")
        t1 = time.perf_counter()
        tfr = timefreq.from_epsd(r.epsd, "z_c_ddot", np.arange(0.05, 25.0 + 1e-9, 0.05))
    band = timefreq.track_band(tfr, weighting=weighting, fmin=args.fmin, fmax=args.fmax)
    _say(f"dfd: analysis in {time.perf_counter() - t1:.2f} s")
    s = band.summary()
    _say(f"dfd: band over the manoeuvre {s['f_lo']:.2f}-{s['f_hi']:.2f} Hz, centre "
         f"{s['f_center']:.2f} Hz ({args.weighting}-weighted z_c_ddot, {args.source})")
    if out is not None:
        import matplotlib.pyplot as plt

        wt = tfr.weighted(weighting)
        label = f"{args.weighting}-weighted body acceleration ({args.source})"
        for name, (fig, _) in {
            "fig10a_surface.png": plotting.plot_tf_surface(wt, fmax=args.fmax, title=label),
            "fig10b_dfd.png": plotting.plot_dfd(wt, band, fmax=args.fmax, title=label),
        }.items():
            save_figure(fig, out / name)
            plt.close(fig)
        d = band.to_dict(max_points=10**9)
        rows = ["t_s,speed_mps,f_peak_hz,f_lo_hz,f_hi_hz"] + [
            f"{d['t'][k]:.4g},{band.speed[k]:.4g},{d['f_peak'][k]},{d['f_lo'][k]},{d['f_hi'][k]}"
            for k in range(len(d["t"]))]
        write_text(out / "dfd.csv", "\n".join(rows) + "\n")
        _say(f"dfd: wrote fig10a_surface.png, fig10b_dfd.png, dfd.csv to {out}")
    if args.json:
        print(json.dumps({"source": args.source, "weighting": args.weighting,
                          **band.to_dict(200)}))
    return 0


def _band_arg(values):
    """--band F1 F2 | --band auto → (f1, f2) or "auto"."""
    from .errors import ParameterError

    if values is None or values == ["auto"]:
        return "auto"
    if len(values) != 2:
        raise ParameterError("--band", " ".join(values), "two frequencies F1 F2 in Hz, or 'auto'")
    try:
        return (float(values[0]), float(values[1]))
    except ValueError:
        raise ParameterError("--band", " ".join(values), "numbers in Hz, or 'auto'") from None


def cmd_design(args) -> int:
    from . import plotting, synthesis
    from .files import prepare_out, save_figure, write_text
    from .vehicle import half_car_model

    sc = _scenario(args)
    out = prepare_out(args.out) if args.out else None
    band = _band_arg(args.band)
    if band == "auto" and sc.controllers.get("band", "auto") != "auto":
        band = tuple(sc.controllers["band"])
    if band == "auto" and args.method != "scheduled":
        band = synthesis.tracked_band(sc)
        _say(f"design: band from the tracked DFD of the scenario: {band[0]}-{band[1]} Hz")
    t0 = time.perf_counter()
    d = synthesis.design(args.method, sc, band, progress=_say)
    v = d.verified
    _say(f"design: {args.method} in {time.perf_counter() - t0:.1f} s; bound {d.bound:.4g}; "
         f"in-band peak {v['band_peak']:.4g} (passive {v['passive_band_peak']:.4g}) over "
         f"{d.band_hz[0]:.2f}-{d.band_hz[1]:.2f} Hz; H∞ {v['hinf']:.4g}")
    _say(f"design: paper case peaks: stroke {v['stroke_peak_m']:.4f} m, tire-load ratio "
         f"{v['tire_load_ratio_peak']:.3f}, force {v['force_peak_n']:.0f} N; "
         f"max Re λ {v['max_real_eig']:.3g} 1/s")
    if out is not None:
        import matplotlib.pyplot as plt

        fig, _ = plotting.plot_design_bode({args.method: d.closed_loop},
                                           half_car_model(sc.vehicle, road_input="velocity"),
                                           band=d.band_hz, title=f"{args.method} design")
        save_figure(fig, out / f"bode_{args.method}.png")
        plt.close(fig)
        write_text(out / f"design_{args.method}.json", json.dumps(d.to_dict(), indent=2))
        _say(f"design: wrote bode_{args.method}.png and design_{args.method}.json to {out}")
    if args.json:
        print(json.dumps(d.to_dict()))
    return 0


def cmd_study(args) -> int:
    from . import study

    sc = _scenario(args)
    done = []

    def progress(msg):
        done.append(msg.split(":", 1)[-1].strip().split(" [")[0])
        _say(msg)

    from .files import prepare_out

    out = prepare_out(args.out)
    t0 = time.perf_counter()
    try:
        result = study.run_study(sc, progress=progress)
        study.write_study(result, out, progress=progress)
    except KeyboardInterrupt:
        _say("ridebands study: interrupted; completed stages: " + ("; ".join(done) or "none")
             + f". Nothing half-written: {out}/report.html is only written at the end.")
        return 130
    _say(f"study: done in {time.perf_counter() - t0:.1f} s — open {out / 'report.html'}")
    if args.json:
        print(json.dumps(result.to_dict()))
    return 0


def cmd_bode(args) -> int:
    from . import plotting, synthesis
    from .files import prepare_out, save_figure
    from .vehicle import half_car_model

    sc = _scenario(args)
    out = prepare_out(args.out)
    band = _band_arg(args.band)
    if band == "auto":
        band = synthesis.tracked_band(sc)
    loops = {}
    for c in args.controller:
        _say(f"bode: designing {c} …")
        loops[c] = synthesis.design(c, sc, band).closed_loop
    import matplotlib.pyplot as plt

    fig, _ = plotting.plot_design_bode(loops, half_car_model(sc.vehicle, road_input="velocity"),
                                       band=band, title="Frequency responses; band shaded")
    path = save_figure(fig, out / "bode.png")
    plt.close(fig)
    _say(f"bode: wrote {path}")
    return 0


def cmd_paper(args) -> int:
    from . import paper

    paper.write_paper(args.out, progress=_say)
    return 0


def cmd_sweep(args) -> int:
    from . import sweep
    from .files import prepare_out, save_figure

    if args.workers is not None and args.workers < 1:
        from .errors import ParameterError

        raise ParameterError("--workers", args.workers, "an integer >= 1")
    out = prepare_out(args.out)
    t0 = time.perf_counter()
    counts = sweep.run_sweep(args.file, out, scheduler=args.scheduler, workers=args.workers,
                             resume=args.resume, progress=True)
    wall = time.perf_counter() - t0
    _say(f"sweep: {counts['ok']} ok, {counts['error']} failed, {counts['skipped']} already done, "
         f"{wall:.1f} s; results in {counts['results']}")
    if counts.get("interrupted"):
        _say(f"sweep: interrupted with {counts['remaining']} cases left; run again with --resume")
        return 130
    base, grid = sweep.load_sweep(args.file)
    rows = sweep.read_results(out / "results.csv")
    numeric = [k for k, v in grid.items() if all(isinstance(x, int | float) and
                                                 not isinstance(x, bool) for x in v)]
    if len(numeric) >= 2:
        import matplotlib.pyplot as plt

        fig, _ = sweep.plot_heatmap(rows, grid, "a_w")
        save_figure(fig, out / "heatmap_a_w.png")
        plt.close(fig)
        _say(f"sweep: wrote heatmap_a_w.png to {out}")
    if args.json:
        print(json.dumps({**counts, "wall_time_s": wall}))
    return 0


def _int_arg(flag: str, value: str) -> int:
    from .errors import ParameterError

    try:
        return int(value)
    except ValueError:
        raise ParameterError(flag, value, "an integer number of modes or 'all'") from None


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ridebands", description="Ride dynamics and active-suspension "
                     "control of vehicles whose speed changes (defaults: the paper's case).")
    from . import __version__

    parser.add_argument("--version", action="version", version=f"ridebands {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    p = sub.add_parser("simulate", help="simulate the half-car on a random road (paper Figs. 6-8)")
    _add_scenario_flags(p)
    p.add_argument("--out", metavar="DIR", help="write response.csv and PNGs of Figs. 6-8")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("validate", help="PTIM against Newmark, Wilson-θ and the analytic "
                       "solution on the paper's cantilever (Table 2, Figs. 4-5)")
    p.add_argument("--load-hz", type=float, nargs="+", default=[4.0, 23.9],
                   help="sinusoidal load frequencies, Hz (default 4 23.9)")
    p.add_argument("--dt", type=float, nargs="+", default=[1e-3, 5e-4, 1e-4],
                   help="time steps, s (default 1e-3 5e-4 1e-4)")
    p.add_argument("--duration", type=float, default=2.0, help="simulated time, s (default 2)")
    p.add_argument("--elements", type=int, default=20, help="finite elements (default 20)")
    p.add_argument("--modes", default="5",
                   help="modal coordinates integrated: a number (default 5, Table 2) or 'all'")
    p.add_argument("--damping", type=float, default=0.0,
                   help="Rayleigh damping ratio at modes 1 and 5 (default 0: undamped)")
    p.add_argument("--load-x", type=float, default=0.3, help="load point, m (default 0.3)")
    p.add_argument("--response-x", type=float, default=0.7,
                   help="response point, m (default 0.7)")
    p.add_argument("--out", metavar="DIR", help="write errors.csv and PNGs of Figs. 4-5")
    p.add_argument("--json", action="store_true", help="print the JSON result on stdout")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("rms", help="time-varying RMS of body and pitch acceleration (Fig. 9) by "
                       "pseudo-excitation, covariance propagation or Monte Carlo")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (vehicle, road, duration)")
    p.add_argument("--accel", type=float, nargs="+", default=[1.0, 2.0, 3.0],
                   help="accelerations from rest, m/s² (default 1 2 3)")
    p.add_argument("--method", choices=("pem", "covariance", "montecarlo"), default="pem")
    p.add_argument("--delay", choices=("exact", "pade"),
                   help="rear-wheel model (default: exact; pade for covariance)")
    p.add_argument("--runs", type=int, default=200, help="Monte Carlo runs (default 200)")
    p.add_argument("--out", metavar="DIR", help="write Fig. 9 PNGs, rms.csv, pade_error.csv")
    p.add_argument("--json", action="store_true", help="print the JSON result on stdout")
    p.set_defaults(func=cmd_rms, accel_list=True)

    p = sub.add_parser("dfd", help="time-frequency analysis and the dynamic frequency domain "
                       "of the body acceleration (Fig. 10)")
    _add_scenario_flags(p)
    p.add_argument("--source", choices=("realisation", "epsd"), default="realisation",
                   help="one simulated realisation (spectrogram) or the evolutionary PSD (PEM)")
    p.add_argument("--weighting", choices=("Wk", "Wd", "We", "none"), default="Wk",
                   help="ISO 2631-1 weighting of the spectrum (default Wk)")
    p.add_argument("--fmin", type=float, default=0.5, help="lowest frequency tracked, Hz")
    p.add_argument("--fmax", type=float, default=20.0, help="highest frequency tracked, Hz")
    p.add_argument("--out", metavar="DIR", help="write Fig. 10 PNGs and dfd.csv")
    p.add_argument("--json", action="store_true", help="print the JSON result on stdout")
    p.set_defaults(func=cmd_dfd)

    p = sub.add_parser("design", help="active-suspension state feedback by LMIs (cvxpy + "
                       "Clarabel), verified on the paper's case")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (vehicle, constraints)")
    p.add_argument("--method", choices=("lqr", "hinf", "ffhinf", "scheduled"), default="ffhinf")
    p.add_argument("--band", nargs="+", metavar="F",
                   help="design/report band F1 F2 in Hz, or 'auto' (the tracked DFD band)")
    p.add_argument("--out", metavar="DIR", help="write Bode-magnitude PNGs and the design JSON")
    p.add_argument("--json", action="store_true", help="print the design as JSON on stdout")
    p.set_defaults(func=cmd_design, accel_list=True)

    p = sub.add_parser("study", help="the main job: passive against LQR, EF-H∞, FF-H∞ on the "
                       "tracked band and the scheduled controller, with a report")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (defaults: the paper's case)")
    p.add_argument("--out", metavar="DIR", default="ridebands-study",
                   help="output folder (default ridebands-study)")
    p.add_argument("--json", action="store_true", help="print summary.json on stdout")
    p.set_defaults(func=cmd_study, accel_list=True)

    p = sub.add_parser("bode", help="frequency-response plots of chosen controllers")
    p.add_argument("--config", metavar="FILE", help="scenario TOML")
    p.add_argument("--controller", nargs="+", default=["lqr", "ffhinf"],
                   choices=("lqr", "hinf", "ffhinf", "scheduled"))
    p.add_argument("--band", nargs="+", metavar="F", help="band F1 F2 in Hz, or 'auto'")
    p.add_argument("--out", metavar="DIR", default="ridebands-bode", help="output folder")
    p.set_defaults(func=cmd_bode, accel_list=True)

    p = sub.add_parser("paper", help="every computable table and figure of the paper, with "
                       "paper.md comparing them with the paper's statements")
    p.add_argument("--out", metavar="DIR", default="ridebands-paper", help="output folder")
    p.set_defaults(func=cmd_paper)

    p = sub.add_parser("sweep", help="parameter sweep of a scenario: a [grid] of cases on local "
                       "processes, threads or a Dask cluster, resumable")
    p.add_argument("file", metavar="SWEEP.toml", help="scenario TOML with a [grid] table")
    p.add_argument("--scheduler", default="processes",
                   help="processes (default), threads, or tcp://HOST:PORT of a Dask scheduler")
    p.add_argument("--workers", type=int, help="local workers (default: one per core)")
    p.add_argument("--out", metavar="DIR", default="ridebands-sweep", help="output folder")
    p.add_argument("--resume", action="store_true", help="skip cases already in results.csv")
    p.add_argument("--json", action="store_true", help="print the counts as JSON")
    p.set_defaults(func=cmd_sweep)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return args.func(args)
    except RidebandsError as e:
        print(f"ridebands {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ridebands {args.command}: interrupted", file=sys.stderr)
        return 130
