"""The library behind each command (layer 7): one function per command returning a result
object with ``to_dict()`` (the command's JSON), ``plot()`` (its figures) and ``write(out)``
(its files). The command line, ``ridebands paper`` and the tests call these; the CLI only
parses, calls one of them, writes and prints.

* :func:`simulation_summary` — ``ridebands simulate`` (paper Figs. 6–8);
* :func:`rms_cases` — ``ridebands rms`` (Fig. 9 and the Padé-error table);
* :func:`dfd_analysis` — ``ridebands dfd`` (Fig. 10);
* :func:`design_for` — ``ridebands design`` (a design verified on the scenario);
* :func:`bode_figure` — ``ridebands bode``.

Examples
--------
>>> from ridebands.scenario import Scenario
>>> s = simulation_summary(Scenario(duration=2.0))
>>> sorted(s.to_dict())[:3]
['distance_m', 'duration_s', 'final_speed_mps']
"""

from __future__ import annotations

import csv
import io
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import stochastic, timefreq
from .checks import check_choice, check_int, check_positive, renamed
from .errors import ParameterError
from .motion import ConstantAcceleration
from .scenario import Scenario
from .simulation import simulate
from .synthesis import METHODS, REGISTRY, Design, design
from .synthesis.plants import performance_outputs
from .vehicles import modes_hz

__all__ = ["SimulationSummary", "simulation_summary", "RMSCases", "rms_cases",
           "DFDAnalysis", "dfd_analysis", "tracked_band", "design_for", "DesignRun",
           "design_run", "PreviewRun", "preview_run", "bode_figure", "PADE_SPEEDS"]

#: speeds of the Padé-error table, m/s
PADE_SPEEDS = (5.0, 10.0, 15.0, 20.0, 25.0)


def _check_scenario(scenario) -> Scenario:
    if not isinstance(scenario, Scenario):
        raise ParameterError("scenario", scenario, "a ridebands Scenario")
    return scenario


# -- simulate -------------------------------------------------------------------------------

@dataclass
class SimulationSummary:
    """One realisation of a scenario: response, inputs and summary figures.

    Attributes
    ----------
    scenario : Scenario
    t : ndarray
    response : control.TimeResponseData
    inputs : WheelInputs
    wall_time_s : float

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> s = simulation_summary(Scenario(duration=2.0))
    >>> s.to_dict()["n_samples"], sorted(s.plot())
    (2001, ['body_response', 'road', 'wheel_inputs'])
    """

    scenario: Scenario
    t: np.ndarray
    response: object
    inputs: object
    wall_time_s: float

    def to_dict(self) -> dict:
        """The JSON of ``ridebands simulate --json``."""
        sc, y = self.scenario, self.response.outputs
        labels = list(self.response.output_labels)
        return {
            "distance_m": float(sc.motion.s(sc.duration)),
            "final_speed_mps": float(sc.motion.v(sc.duration)),
            "duration_s": float(sc.duration), "fs_hz": float(sc.fs),
            "n_samples": int(self.t.size), "vehicle": sc.vehicle.kind,
            "rms": {k: float(np.sqrt(np.mean(y[i] ** 2))) for i, k in enumerate(labels)},
            "peak": {k: float(np.max(np.abs(y[i]))) for i, k in enumerate(labels)},
            "modes_hz": [float(f) for f in modes_hz(sc.model())],
        }

    def lines(self) -> list[str]:
        """What ``ridebands simulate`` prints."""
        d = self.to_dict()
        return [f"simulate: {self.t.size} samples in {self.wall_time_s:.3f} s",
                f"  distance {d['distance_m']:.1f} m, final speed {d['final_speed_mps']:.1f} m/s",
                *(f"  {k:12s} rms {d['rms'][k]:.4g}  peak {d['peak'][k]:.4g}" for k in d["rms"])]

    def plot(self) -> dict:
        """Paper Figs. 6–8: "road", "wheel_inputs", "body_response" → matplotlib Figure
        (:meth:`write` names their files)."""
        from . import plotting

        sc = self.scenario
        q = self.inputs.displacement(self.t)
        v = sc.motion.v(self.t)
        perf = performance_outputs(sc.vehicle)[:2]
        return {
            "road": plotting.plot_road(self.inputs.profile.realisation(0),
                                                x_range=(0, float(sc.motion.s(sc.duration))))[0],
            "wheel_inputs": plotting.plot_wheel_inputs(self.t, q,
                                                                self.inputs.wheels.names,
                                                                speed=v)[0],
            "body_response": plotting.plot_body_response(self.response, perf,
                                                                  speed=v)[0],
        }

    def write(self, out) -> list[Path]:
        """``response.csv`` and the figures into ``out``.

        Parameters
        ----------
        out : str or Path
        """
        import matplotlib.pyplot as plt

        from .files import prepare_out, save_figure, write_text

        out = prepare_out(out)
        labels = list(self.response.output_labels)
        q = self.inputs.displacement(self.t)
        v = self.scenario.motion.v(self.t)
        y = self.response.outputs
        buf = io.StringIO()
        w = csv.writer(buf)
        qn = self.inputs.wheels.inputs("displacement")
        w.writerow(["t", "speed", *qn, *labels])
        for k in range(self.t.size):
            w.writerow([f"{self.t[k]:.6g}", f"{v[k]:.8g}", *(f"{q[j, k]:.8g}" for j in
                                                              range(len(qn))),
                        *(f"{y[i, k]:.8g}" for i in range(len(labels)))])
        paths = [write_text(out / "response.csv", buf.getvalue())]
        files = {"road": "fig6_road.png", "wheel_inputs": "fig7_wheel_inputs.png",
                 "body_response": "fig8_body_response.png"}
        for name, fig in self.plot().items():
            paths.append(save_figure(fig, out / files[name]))
            plt.close(fig)
        return paths


def simulation_summary(scenario: Scenario) -> SimulationSummary:
    """One road realisation of a scenario simulated by PTIM.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    SimulationSummary

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> round(simulation_summary(Scenario(duration=2.0)).to_dict()["distance_m"], 3)
    4.0
    """
    sc = _check_scenario(scenario)
    t = sc.time_grid()
    t0 = time.perf_counter()
    inputs = sc.wheel_inputs()
    r = simulate(sc.model(), t, inputs)
    return SimulationSummary(sc, t, r, inputs, time.perf_counter() - t0)


# -- rms ------------------------------------------------------------------------------------

@dataclass
class RMSCases:
    """RMS(t) of the body accelerations for several accelerations, and the Padé error.

    Attributes
    ----------
    method : str
    delay : str
    results : dict
        Label ("2 m/s²") → RMSResult.
    pade_rows : list of dict
        ``accel``, ``speed`` and the relative error of the Padé rear against the exact delay
        per output, each at the exact time the speed is reached.
    outputs : list of str
    accels : list of float
        The accelerations, m/s², in the order of ``results``.

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> r = rms_cases(Scenario(duration=4.0), [2.0])
    >>> list(r.results), r.to_dict()["delay"]
    (['2 m/s²'], 'exact')
    """

    method: str
    delay: str
    results: dict
    pade_rows: list
    outputs: list
    accels: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The JSON of ``ridebands rms --json``."""
        cases = []
        for a, r in zip(self.accels, self.results.values(), strict=True):
            d = r.to_dict(200)
            cases.append({"accel": a, "t": d["t"], "speed": d["speed"], "rms": d["rms"]})
        return {"method": self.method, "delay": self.delay, "cases": cases,
                "pade_error": self.pade_rows}

    def lines(self) -> list[str]:
        """What ``ridebands rms`` prints: the Padé rear's error at each speed."""
        return ["rms: Padé rear against the exact delay (relative RMS error, PEM, at the time "
                "each speed is reached):"] + [
            f"   a = {row['accel']:g}, v = {row['speed']:4.1f} m/s: " + ", ".join(
                f"{k} {100 * row[k]:+.1f} %" for k in self.outputs) for row in self.pade_rows]

    def plot(self) -> dict:
        """Fig. 9 against time and against speed: "time", "speed" → Figure (:meth:`write`
        names their files)."""
        from . import plotting

        return {x: plotting.plot_rms(self.results, self.outputs, x=x)[0]
                for x in ("time", "speed")}

    def write(self, out) -> list[Path]:
        """The figures, ``rms.csv`` and ``pade_error.csv`` into ``out``.

        Parameters
        ----------
        out : str or Path
        """
        import matplotlib.pyplot as plt

        from .files import prepare_out, save_figure, write_text

        out = prepare_out(out)
        paths = []
        for x, fig in self.plot().items():
            paths.append(save_figure(fig, out / f"fig9_rms_{x}.png"))
            plt.close(fig)
        lines = ["accel_mps2,speed_mps," + ",".join(f"pade_error_{k}" for k in self.outputs)]
        lines += [f"{r['accel']:g},{r['speed']:g}," + ",".join(f"{r[k]:.4f}" for k in
                                                               self.outputs)
                  for r in self.pade_rows]
        paths.append(write_text(out / "pade_error.csv", "\n".join(lines) + "\n"))
        rows = [",".join(["accel_mps2", "t_s", "speed_mps", *self.outputs])]
        for a, r in zip(self.accels, self.results.values(), strict=True):
            rows += [f"{a:g},{r.t[k]:.6g},{r.speed[k]:.6g}," + ",".join(
                f"{r.rms[o][k]:.6g}" for o in self.outputs) for k in range(r.t.size)]
        paths.append(write_text(out / "rms.csv", "\n".join(rows) + "\n"))
        return paths


def _speed_times(motion, speeds, t_end):
    """The first time each speed is reached within [0, t_end] (bisection on v(t))."""
    out = {}
    tt = np.linspace(0.0, t_end, 4001)
    vv = motion.v(tt)
    for v in speeds:
        idx = np.flatnonzero(vv >= v)
        if idx.size == 0 or (idx[0] == 0 and vv[0] != v):
            continue
        i = idx[0]
        lo, hi = (tt[i - 1], tt[i]) if i > 0 else (tt[0], tt[0])
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if motion.v(mid) >= v:
                hi = mid
            else:
                lo = mid
        out[v] = hi
    return out


@renamed(runs="n_runs")
def rms_cases(scenario: Scenario, accels=(1.0, 2.0, 3.0), *, method: str = "pem",
              n_runs: int = 200, delay: str | None = None) -> RMSCases:
    """Paper Fig. 9: RMS(t) of the body accelerations for constant accelerations from the
    scenario's initial speed, and the Padé rear's error against the exact delay at given
    speeds, each computed at the exact time that speed is reached.

    Parameters
    ----------
    scenario : Scenario
        Vehicle, road, duration and initial speed.
    accels : sequence of float
        Accelerations, m/s².
    method : {"pem", "covariance", "montecarlo"}
    n_runs : int
        Monte Carlo runs.
    delay : {"exact", "pade"}, optional
        Rear-wheel model (default the scenario's; covariance needs "pade").

    Returns
    -------
    RMSCases

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> r = rms_cases(Scenario(duration=6.0), [2.0])
    >>> [(row["speed"], round(row["z_c_ddot"], 2)) for row in r.pade_rows]
    [(5.0, -0.58), (10.0, -0.37)]
    """
    sc = _check_scenario(scenario)
    check_choice("method", method, ("pem", "covariance", "montecarlo"))
    delay = sc.delay if delay is None else check_choice("delay", delay, ("exact", "pade"))
    if method == "covariance" and delay != "pade":
        raise ParameterError("delay", delay, "'pade' with the covariance method (an exact "
                             "delay is infinite-dimensional; use pem for it)")
    n_runs = check_int("n_runs", n_runs, minimum=2)
    v0 = float(sc.motion.v(0.0))
    accels = [check_positive("accel", a) for a in accels]
    for i, a in enumerate(accels):
        if a in accels[:i]:  # one result per acceleration: a repeat would be lost
            raise ParameterError("accel", a, "each acceleration once")
    model = sc.model()
    outputs = performance_outputs(sc.vehicle)[:2]
    t_curve = np.linspace(0.0, sc.duration, 701)
    results, rows = {}, []
    for a in accels:
        motion = ConstantAcceleration(a, v0)
        case = sc.replace(motion=motion, delay=delay)
        targets = _speed_times(motion, PADE_SPEEDS, sc.duration)
        t = np.unique(np.concatenate([t_curve, list(targets.values())]))
        if method == "covariance":
            r = stochastic.covariance(model, sc.road_class, motion, case.time_grid(),
                                      outputs=outputs)
        elif method == "montecarlo":
            r = stochastic.monte_carlo(model, sc.road, motion, case.time_grid(), n_runs=n_runs,
                                       seed=sc.seed, delay=delay, outputs=outputs)
        # the Padé table: two PEM runs, at the exact times of the speeds
        exact = stochastic.pem(model, sc.road, motion, t, outputs=outputs, delay="exact",
                               keep_spectrum=False)
        pade = stochastic.pem(model, sc.road, motion, t, outputs=outputs, delay="pade",
                              keep_spectrum=False)
        if method == "pem":
            pick = exact if delay == "exact" else pade
            keep = np.isin(t, t_curve)
            r = stochastic.RMSResult(t[keep], pick.speed[keep],
                                     {k: v[keep] for k, v in pick.rms.items()}, "pem", delay,
                                     info=pick.info)
        results[f"{a:g} m/s²"] = r
        for v, tv in targets.items():
            k = int(np.argmin(np.abs(t - tv)))
            rows.append({"accel": a, "speed": v, **{o: float(pade.rms[o][k] / exact.rms[o][k]
                                                             - 1) for o in outputs}})
    return RMSCases(method, delay, results, rows, outputs, accels)


# -- dfd ------------------------------------------------------------------------------------

@dataclass
class DFDAnalysis:
    """The dynamic frequency domain of a scenario's passive car.

    Attributes
    ----------
    source : str
        "realisation" or "epsd".
    weighting : str
    tfr : TimeFrequency
    band : DynamicBand
    fmax : float
        Upper frequency of the analysis, Hz.
    wall_time_s : float

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> a = dfd_analysis(Scenario(), source="epsd")
    >>> sorted(a.plot())
    ['dfd', 'surface']
    """

    source: str
    weighting: str
    tfr: object
    band: object
    fmax: float = 20.0
    wall_time_s: float = 0.0

    def to_dict(self) -> dict:
        """The JSON of ``ridebands dfd --json``."""
        return {"source": self.source, "weighting": self.weighting, **self.band.to_dict(200)}

    def lines(self) -> list[str]:
        """What ``ridebands dfd`` prints."""
        s = self.band.summary()
        return [f"dfd: band over the manoeuvre {s['f_lo']:.2f}-{s['f_hi']:.2f} Hz, centre "
                f"{s['f_center']:.2f} Hz ({self.weighting}-weighted, {self.source}) in "
                f"{self.wall_time_s:.2f} s"]

    def plot(self) -> dict:
        """Fig. 10, the surface and the heat map with the band: "surface", "dfd" → Figure
        (:meth:`write` names their files)."""
        from . import plotting

        w = None if self.weighting == "none" else self.weighting
        wt = self.tfr.weighted(w)
        label = f"{self.weighting}-weighted body acceleration ({self.source})"
        return {"surface": plotting.plot_tf_surface(wt, fmax=self.fmax, title=label)[0],
                "dfd": plotting.plot_dfd(wt, self.band, fmax=self.fmax, title=label)[0]}

    def write(self, out) -> list[Path]:
        """The figures and ``dfd.csv`` into ``out``.

        Parameters
        ----------
        out : str or Path
        """
        import matplotlib.pyplot as plt

        from .files import prepare_out, save_figure, write_text

        out = prepare_out(out)
        paths = []
        files = {"surface": "fig10a_surface.png", "dfd": "fig10b_dfd.png"}
        for name, fig in self.plot().items():
            paths.append(save_figure(fig, out / files[name]))
            plt.close(fig)
        d = self.band.to_dict(max_points=10**9)
        sp = self.band.speed if self.band.speed is not None else np.full(len(d["t"]), np.nan)
        rows = ["t_s,speed_mps,f_peak_hz,f_lo_hz,f_hi_hz"] + [
            f"{d['t'][k]:.4g},{sp[k]:.4g},{d['f_peak'][k]},{d['f_lo'][k]},{d['f_hi'][k]}"
            for k in range(len(d["t"]))]
        paths.append(write_text(out / "dfd.csv", "\n".join(rows) + "\n"))
        return paths


def dfd_analysis(scenario: Scenario, *, source: str = "realisation", weighting: str = "Wk",
                 fmin: float = 0.5, fmax: float = 20.0) -> DFDAnalysis:
    """Time–frequency analysis and the DFD of the scenario's passive body acceleration, from
    one simulated realisation (spectrogram) or from the evolutionary PSD (PEM).

    Parameters
    ----------
    scenario : Scenario
    source : {"realisation", "epsd"}
    weighting : {"Wk", "Wd", "We", "none"}
    fmin, fmax : float
        Tracked range, Hz (fmax at most Nyquist for a realisation).

    Returns
    -------
    DFDAnalysis

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> s = dfd_analysis(Scenario(), source="epsd").band.summary()
    >>> round(s["f_lo"], 2), round(s["f_hi"], 2)
    (6.55, 9.25)
    """
    t0 = time.perf_counter()
    sc = _check_scenario(scenario)
    check_choice("source", source, ("realisation", "epsd"))
    check_choice("weighting", weighting, ("Wk", "Wd", "We", "none"))
    w = None if weighting == "none" else weighting
    model = sc.model()
    z = performance_outputs(sc.vehicle)[0]
    if source == "realisation":
        if fmax > sc.fs / 2:
            raise ParameterError("fmax", fmax, f"<= {sc.fs / 2:g} Hz, the Nyquist frequency of "
                                 f"fs = {sc.fs:g} Hz")
        r = simulate(model, sc.time_grid(), sc.wheel_inputs())
        y = r.outputs[list(r.output_labels).index(z)]
        tfr = timefreq.spectrogram(y, sc.fs, speed=sc.motion.v)
    else:
        if fmax > 25.0:
            raise ParameterError("fmax", fmax, "<= 25 Hz for the evolutionary PSD")
        t = np.linspace(0.0, sc.duration, max(3, int(round(sc.duration / 0.1))) + 1)
        r = stochastic.pem(model, sc.road, sc.motion, t, outputs=[z], delay=sc.delay)
        tfr = timefreq.from_epsd(r.epsd, z, np.arange(0.05, 25.0 + 1e-9, 0.05))
    band = timefreq.track_band(tfr, weighting=w, fmin=fmin, fmax=fmax)
    return DFDAnalysis(source, weighting, tfr, band, fmax, time.perf_counter() - t0)


# -- design and bode ------------------------------------------------------------------------

def tracked_band(scenario: Scenario) -> tuple[float, float]:
    """The DFD summary band (Hz, rounded to 0.01) of the scenario's passive car: what
    ``band = "auto"`` means everywhere (study, design, bode, sweeps).

    Parameters
    ----------
    scenario : Scenario

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> tracked_band(Scenario())
    (6.55, 9.25)
    """
    from .scenario import _tracked_band

    return _tracked_band(_check_scenario(scenario))


def _context(scenario, band, check=None):
    """The scenario's design context with the band of ``band`` (None: the scenario's;
    "auto": the tracked DFD band)."""
    return scenario.design_context(band_hz=band, check=check)


def _design(context, method, progress=None):
    """``synthesis.design`` on a context, with the progress callback where the method takes
    one."""
    opts = {"progress": progress} if progress is not None and \
        "progress" in REGISTRY[method].options else {}
    return design(method, context, **opts)


def design_for(scenario: Scenario, method: str, *, band=None, progress=None) -> Design:
    """A design for the scenario's vehicle and limits, verified on the scenario (its road
    realisation, motion and delay).

    Parameters
    ----------
    scenario : Scenario
    method : str
        One of :data:`ridebands.synthesis.METHODS`.
    band : (float, float) or "auto", optional
        The band; None takes the scenario's ``[controllers] band``; "auto" the tracked DFD.
    progress : callable, optional

    Returns
    -------
    Design

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> d = design_for(Scenario(duration=6.0), "lqr", band=(4.0, 7.0))
    >>> d.verified["time_domain"].startswith("class C road")
    True
    """
    sc = _check_scenario(scenario)
    check_choice("method", method, METHODS)
    check = sc.check()  # a bad time grid fails here, before the band's PEM and the design
    return _design(_context(sc, band, check), method, progress)


@dataclass
class DesignRun:
    """``ridebands design``: a design made for a scenario, what it prints and writes.

    Attributes
    ----------
    scenario : Scenario
    design : Design
    wall_time_s : float

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> r = design_run(Scenario(duration=2.0), "lqr", band=(4.0, 7.0))
    >>> r.lines()[1].startswith("design: on class C road")
    True
    """

    scenario: Scenario
    design: Design
    wall_time_s: float

    def lines(self) -> list[str]:
        """The design's verified figures, as ``ridebands design`` prints them."""
        d, m = self.design, self.design.method
        v = d.verified
        line = f"design: {m} in {self.wall_time_s:.1f} s; bound {d.bound:.4g}"
        if d.band_hz:
            line += (f"; in-band peak {v['band_peak']:.4g} (passive "
                     f"{v['passive_band_peak']:.4g}) over {d.band_hz[0]:.2f}-"
                     f"{d.band_hz[1]:.2f} Hz; H∞ {v['hinf']:.4g}")
        return [line, f"design: on {v['time_domain']}: stroke {v['stroke_peak_m']:.4f} m, "
                f"tire-load ratio {v['tire_load_ratio_peak']:.3f}, force "
                f"{v['force_peak_n']:.0f} N; max Re λ {v['max_real_eig']:.3g} 1/s; solver "
                f"{d.solver['status']}"]

    def write(self, out) -> list[Path]:
        """``bode_<method>.png`` and ``design_<method>.json`` into ``out``.

        Parameters
        ----------
        out : str or Path
        """
        import json

        import matplotlib.pyplot as plt

        from . import plotting
        from .files import json_default, prepare_out, save_figure, write_text

        out, m = prepare_out(out), self.design.method
        fig, _ = plotting.plot_design_bode({m: self.design.closed_loop},
                                           self.scenario.model(road_input="velocity"),
                                           band=self.design.band_hz, title=f"{m} design")
        paths = [save_figure(fig, out / f"bode_{m}.png")]
        plt.close(fig)
        paths.append(write_text(out / f"design_{m}.json",
                                json.dumps(self.to_dict(), indent=2, default=json_default)))
        return paths

    def to_dict(self) -> dict:
        """The JSON of ``ridebands design --json``."""
        return self.design.to_dict()


def design_run(scenario: Scenario, method: str, *, band=None, progress=None) -> DesignRun:
    """:func:`design_for`, timed, as the result ``ridebands design`` prints and writes.

    Parameters
    ----------
    scenario : Scenario
    method : str
    band : (float, float) or "auto", optional
    progress : callable, optional

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> design_run(Scenario(duration=2.0), "lqr", band=(4.0, 7.0)).design.method
    'lqr'
    """
    t0 = time.perf_counter()
    d = design_for(scenario, method, band=band, progress=progress)
    return DesignRun(scenario, d, time.perf_counter() - t0)




@dataclass
class PreviewRun:
    """``ridebands design --method preview``: the figures of :func:`preview_for`, what it
    prints and writes.

    Attributes
    ----------
    scenario : Scenario
    result : dict
        :func:`preview_for`'s result without its time series.
    responses : dict
        Per loop its time series.
    wall_time_s : float

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> r = preview_run(Scenario(duration=2.0))
    >>> r.lines()[-1].startswith("design: done in"), sorted(r.responses)[0]
    (True, 'constant tau')
    """

    scenario: Scenario
    result: dict
    responses: dict
    wall_time_s: float

    def lines(self) -> list[str]:
        """The bank and each loop's figures, as ``ridebands design`` prints them."""
        r, sc = self.result, self.scenario
        st, ell, noise_ = r["stationary"], r["lookahead"], r["lookahead_noise"]
        noise = f", sensor noise {noise_:g}×" if noise_ else ""
        pitch = f", pitch {st['phi_c_ddot_ratio']:.3f}×" if "phi_c_ddot_ratio" in st else ""
        out = [f"design: preview bank of {len(r['speeds'])} speeds "
               f"({r['speeds'][0]:.1f}-{r['speeds'][-1]:.1f} m/s, look-ahead {ell:g} m"
               f"{noise}) in {r['bank_time_s']:.1f} s; at {st['speed']:.1f} m/s the H2 cost is "
               f"{st['cost_ratio']:.3f}× the same-weight LQ without preview; rear stroke RMS "
               f"{st['rear_stroke_ratio']:.3f}×, rear tire load {st['rear_load_ratio']:.3f}×"
               f"{pitch}"]
        for label, lp in r["loops"].items():
            pitch = "" if sc.vehicle.kind == "quarter" else \
                f", pitch a_w {lp['pitch_a_w']:.4f} m/s²"
            out.append(f"design: {label} on {sc.label()}: a_w {lp['a_w']:.4f} m/s²{pitch}, "
                       f"stroke {max(lp['stroke_peak_m']):.4f} m, tire-load ratio "
                       f"{max(lp['tire_load_ratio_peak']):.3f}, force {lp['force_peak_n']:.0f} N"
                       + ("" if lp["within_limits"] else " — breaks a limit"))
        return out + [f"design: done in {self.wall_time_s:.1f} s"]

    def write(self, out) -> list[Path]:
        """``preview.png`` and ``design_preview.json`` into ``out``.

        Parameters
        ----------
        out : str or Path
        """
        import json

        import matplotlib.pyplot as plt

        from . import plotting
        from .files import json_default, prepare_out, save_figure, write_text

        out = prepare_out(out)
        fig, _ = plotting.plot_preview(self.responses, self.scenario.vehicle, self.scenario.fs)
        paths = [save_figure(fig, out / "preview.png")]
        plt.close(fig)
        paths.append(write_text(out / "design_preview.json",
                                json.dumps(self.result, indent=2, default=json_default)))
        return paths

    def to_dict(self) -> dict:
        """The JSON of ``ridebands design --method preview --json``."""
        return self.result


def preview_run(scenario: Scenario, *, lookahead: float = 0.0,
                lookahead_noise: float = 0.0) -> PreviewRun:
    """:func:`preview_for`, timed, as the result ``ridebands design --method preview``
    prints and writes.

    Parameters
    ----------
    scenario : Scenario
    lookahead, lookahead_noise : float

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> sorted(preview_run(Scenario(duration=2.0)).to_dict()["loops"])
    ['constant tau', 'lqr (no preview)', 'preview']
    """
    t0 = time.perf_counter()
    r = preview_for(scenario, lookahead=lookahead, lookahead_noise=lookahead_noise)
    responses = r.pop("responses")
    return PreviewRun(scenario, r, responses, time.perf_counter() - t0)


def preview_for(scenario: Scenario, *, lookahead: float = 0.0, n_speeds: int = 8,
                dx: float = 0.025, lookahead_noise: float = 0.0) -> dict:
    """Wheelbase (and look-ahead) preview on the scenario: a speed-scheduled bank from the
    lowest to the highest speed of the case, its stationary figures at the highest speed, and
    the scenario simulated with the exact τ(t), with a constant τ at the mean speed, and with
    the same-weight LQR without preview, each judged on the limits in the time domain.

    Parameters
    ----------
    scenario : Scenario
        Any car (the quarter car with a look-ahead: it has one axle).
    lookahead : float
        m.
    n_speeds : int
    dx : float
        Tap spacing, m.
    lookahead_noise : float
        The look-ahead sensor's error / the previewed road velocity, RMS ratio.

    Returns
    -------
    dict
        ``bank_time_s``, ``stationary`` (cost ratio and each output's RMS ratio at the top
        speed; ``rear_stroke_ratio``, ``rear_load_ratio``: the worst rear wheel, or the one
        wheel of a quarter car), ``loops``: per loop a_w, pitch a_w (0 on a quarter car),
        peaks and ``within_limits``, and ``responses``: per loop its time series (not for
        JSON).

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> r = preview_for(Scenario(duration=3.0), n_speeds=2, dx=0.1)
    >>> sorted(r["loops"])
    ['constant tau', 'lqr (no preview)', 'preview']
    """
    import time

    from . import comfort
    from .checks import check_int
    from .synthesis import design_lqr
    from .synthesis.plants import control_inputs
    from .synthesis.preview_bank import design_preview_bank, simulate_preview

    sc = _check_scenario(scenario)
    n = check_int("n_speeds", n_speeds, minimum=1)
    t = sc.time_grid()
    v = np.asarray(sc.motion.v(t), dtype=float)
    vmin, vmax = max(float(v.min()), 1.0), max(float(v.max()), 1.0)
    speeds = list(np.linspace(vmin, vmax, n)) if vmax > vmin * (1 + 1e-9) else [vmax]
    t0 = time.perf_counter()
    bank = design_preview_bank(sc.vehicle, sc.constraints, speeds=speeds, lookahead=lookahead,
                               dx=dx, road=sc.road, lookahead_noise=lookahead_noise)
    bank_time = time.perf_counter() - t0
    car = sc.vehicle
    wheels = car.wheels
    names = [("_" + w) if w else "" for w in wheels.names]
    rear = [i for i, lag in enumerate(wheels.lags) if lag == max(wheels.lags)]
    top = bank[-1]
    ratios = {f"{k}_ratio": top.rms[k] / top.reference_rms[k] for k in top.rms}
    stationary = {"speed": top.speed, "cost_ratio": top.cost_ratio, **ratios,
                  "rear_stroke_ratio": max(ratios[f"stroke{names[i]}_ratio"] for i in rear),
                  "rear_load_ratio": max(ratios[f"load{names[i]}_ratio"] for i in rear)}
    lqr = design_lqr(car, sc.constraints)
    Kx = np.asarray(lqr.controller.D)
    no_preview = [type(b)(**{**b.__dict__, "Kp": np.zeros_like(b.Kp), "Kx": Kx})
                  for b in bank]
    # the scenario's road, longer by the look-ahead when that exceeds its 1 m margin
    profile = sc.random_inputs().profile(sc.duration, ahead=lookahead)
    c = sc.constraints
    loads = car.static_tire_loads
    fs = sc.fs
    body = "z_c_ddot" if car.kind != "quarter" else "z_s_ddot"
    loops, responses = {}, {}
    for label, b, const in (("lqr (no preview)", no_preview, False), ("preview", bank, False),
                            ("constant tau", bank, True)):
        out = simulate_preview(b, profile, sc.motion, t, constant_tau=const, seed=sc.seed)
        responses[label] = out
        stroke = [float(np.abs(out["defl" + w]).max()) for w in names]
        tire = [float(np.abs(out["tire" + w]).max()) / ld
                for w, ld in zip(names, loads, strict=True)]
        force = max(float(np.abs(out[u]).max()) for u in control_inputs(car))
        loops[label] = {"a_w": comfort.a_w(out[body], fs, "Wk"),
                        "pitch_a_w": comfort.a_w(out["phi_c_ddot"], fs, "We", factor=0.40)
                        if "phi_c_ddot" in out else 0.0,
                        "stroke_peak_m": stroke, "tire_load_ratio_peak": tire,
                        "force_peak_n": force,
                        "within_limits": bool(max(stroke) <= c.stroke
                                              and max(tire) <= c.tire_load_ratio
                                              and force <= c.force)}
    return {"lookahead": lookahead, "lookahead_noise": lookahead_noise, "speeds": speeds,
            "bank_time_s": bank_time, "stationary": stationary, "loops": loops,
            "responses": responses}


def bode_figure(scenario: Scenario, controllers, *, band=None):
    """Frequency responses of chosen controllers against the passive car.

    Parameters
    ----------
    scenario : Scenario
    controllers : sequence of str
    band : (float, float) or "auto", optional

    Returns
    -------
    matplotlib Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from ridebands.scenario import Scenario
    >>> fig = bode_figure(Scenario(duration=4.0), ["lqr"], band=(4.0, 7.0))
    >>> len(fig.axes)   # gain and phase of 2 accelerations per 2 road inputs
    8
    >>> plt.close(fig)
    """
    from . import plotting

    sc = _check_scenario(scenario)
    for c in controllers:
        check_choice("controllers", c, METHODS)
    ctx = _context(sc, band)
    loops = {c: _design(ctx, c).closed_loop for c in controllers}
    fig, _ = plotting.plot_design_bode(loops, sc.model(road_input="velocity"), band=ctx.band_hz,
                                       title="Body accelerations per road velocity; band shaded")
    return fig
