"""One scenario, passive against active: ``run_study`` composes the library — DFD tracking,
the four designs, one road realisation for every closed loop, exact RMS(t), ISO 2631-1
metrics — and ``write_study`` writes the tables, figures and the report.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import comfort, ptim, stochastic, timefreq
from .errors import ParameterError
from .scenario import Scenario
from .simulate import simulate
from .vehicle import half_car_model

__all__ = ["StudyResult", "run_study", "write_study", "controller_metrics", "METRIC_KEYS"]

METRIC_KEYS = ["a_w", "a_w_exact", "pitch_w", "vdv", "mtvv", "stroke_peak_f_m", "stroke_peak_r_m",
               "tire_load_ratio_peak", "force_peak_n", "force_rms_n", "band_peak", "hinf"]
_OUT = ["z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r", "u_f", "u_r"]


@dataclass
class StudyResult:
    """Everything a study computed (see :func:`run_study`)."""

    scenario: Scenario
    band_hz: tuple
    designs: dict
    metrics: dict
    responses: dict
    rms: dict
    dfd: dict
    timings: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The content of ``summary.json``."""
        return {"scenario": self.scenario.to_dict(), "band_hz": list(self.band_hz),
                "controllers": {k: dict(v) for k, v in self.metrics.items()},
                "timings_s": dict(self.timings)}

    def best_active(self) -> str:
        """The active controller with the lowest a_w."""
        active = {k: v for k, v in self.metrics.items() if k != "passive"}
        return min(active, key=lambda k: active[k]["a_w"])


def controller_metrics(t, y: dict, car, band_peak: float, hinf: float,
                       a_w_exact: float | None) -> dict:
    """The study's metrics of one controller from its time series ``y`` (name → samples)."""
    fs = 1.0 / (t[1] - t[0])
    zw = comfort.weight(y["z_c_ddot"], fs, "Wk")
    pw = comfort.PITCH_SEAT_FACTOR * comfort.weight(y["phi_c_ddot"], fs, "We")
    sf, sr = car.static_tire_loads
    u = np.stack([y["u_f"], y["u_r"]])
    return {
        "a_w": float(np.sqrt(np.mean(zw**2))),
        "a_w_exact": None if a_w_exact is None else float(a_w_exact),
        "pitch_w": float(np.sqrt(np.mean(pw**2))),
        "vdv": comfort.vdv(zw, fs),
        "mtvv": comfort.mtvv(zw, fs),
        "stroke_peak_f_m": float(np.max(np.abs(y["defl_f"]))),
        "stroke_peak_r_m": float(np.max(np.abs(y["defl_r"]))),
        "tire_load_ratio_peak": float(max(np.max(np.abs(y["tire_f"])) / sf,
                                          np.max(np.abs(y["tire_r"])) / sr)),
        "force_peak_n": float(np.max(np.abs(u))),
        "force_rms_n": float(np.sqrt(np.mean(u**2))),
        "band_peak": float(band_peak),
        "hinf": float(hinf),
    }


def _say(progress, msg):
    if progress:
        progress(msg)


def run_study(scenario: Scenario | None = None, progress=None, methods=None,
              mc_runs: int = 100) -> StudyResult:
    """Passive against active on one scenario.

    Stages: (1) the passive car's DFD from its evolutionary PSD (PEM) — the band the
    controllers target unless the scenario fixes one; (2) the designs (LQR, EF-H∞, FF-H∞ on
    the band, speed-scheduled FF-H∞), each verified; (3) every closed loop on the same road
    realisation (PTIM; the scheduled one as an LTV loop); (4) exact RMS(t) of z̈_c and φ̈_c
    and the exact Wk-weighted a_w by PEM for the LTI loops, a Monte Carlo of ``mc_runs``
    realisations for the scheduled loop (PEM needs a time-invariant system); (5) ISO 2631-1
    metrics. ``progress`` is called with a line per stage.
    """
    from . import synthesis
    from .scenario import CONTROLLER_METHODS

    sc = Scenario() if scenario is None else scenario
    methods = list(sc.controllers["methods"] if methods is None else methods)
    for m in methods:
        if m not in CONTROLLER_METHODS:
            raise ParameterError("methods", m, "one of " + ", ".join(CONTROLLER_METHODS))
    if "passive" not in methods:
        methods.insert(0, "passive")
    car = sc.vehicle
    timings = {}

    t0 = time.perf_counter()
    t_pem = np.linspace(0.0, sc.duration, int(round(sc.duration / 0.1)) + 1)
    passive = half_car_model(car, road_input="velocity")
    epsd = stochastic.pem(passive, sc.road_class, sc.motion, t_pem, ["z_c_ddot"],
                          delay=sc.delay, wheelbase=car.wheelbase).epsd
    tfr = timefreq.from_epsd(epsd, "z_c_ddot", np.arange(0.05, 25.0 + 1e-9, 0.05))
    dband = timefreq.track_band(tfr)
    s = dband.summary()
    band = tuple(sc.controllers["band"]) if sc.controllers["band"] != "auto" else \
        (round(s["f_lo"], 2), round(s["f_hi"], 2))
    band = synthesis.lmi.check_band(band)
    timings["dfd"] = time.perf_counter() - t0
    _say(progress, f"study: DFD of the passive car {s['f_lo']:.2f}-{s['f_hi']:.2f} Hz "
                   f"(centre {s['f_center']:.2f} Hz); design band {band[0]}-{band[1]} Hz "
                   f"[{timings['dfd']:.1f} s]")

    designs = {}
    for m in methods:
        if m == "passive":
            continue
        t0 = time.perf_counter()
        designs[m] = synthesis.design(m, sc, band)
        timings[f"design_{m}"] = time.perf_counter() - t0
        v = designs[m].verified
        _say(progress, f"study: {m} designed and verified: in-band peak {v['band_peak']:.3f}, "
                       f"H∞ {v['hinf']:.3f} [{timings[f'design_{m}']:.1f} s]")

    # one road realisation for every loop
    t0 = time.perf_counter()
    t = sc.time_grid()
    profile = sc.road_profile()
    w = sc.wheel_inputs(profile)
    responses = {}
    r = simulate(passive, w, t)
    lab = list(r.output_labels)
    responses["passive"] = {k: r.outputs[lab.index(k)] for k in lab}
    responses["passive"]["u_f"] = responses["passive"]["u_r"] = np.zeros(t.size)
    for m, d in designs.items():
        if m == "scheduled":
            _, y, names = synthesis.scheduled.scheduled_response(car, d, sc, profile)
            responses[m] = {k: y[names.index(k)] for k in _OUT}
        else:
            r = simulate(d.closed_loop, w, t)
            lab = list(r.output_labels)
            responses[m] = {k: r.outputs[lab.index(k)] for k in _OUT}
    timings["simulate"] = time.perf_counter() - t0
    _say(progress, f"study: {len(responses)} loops on one class {sc.road_class} realisation "
                   f"[{timings['simulate']:.1f} s]")

    # exact statistics
    t0 = time.perf_counter()
    rms, aw_exact = {}, {}
    t_rms = np.linspace(0.0, sc.duration, int(round(sc.duration / 0.02)) + 1)
    loops = {"passive": passive, **{m: d.closed_loop for m, d in designs.items()
                                    if m != "scheduled"}}
    for m, sys_ in loops.items():
        rms[m] = stochastic.pem(sys_, sc.road_class, sc.motion, t_rms, ["z_c_ddot", "phi_c_ddot"],
                                delay=sc.delay, wheelbase=car.wheelbase, keep_spectrum=False)
        aw_exact[m] = stochastic.weighted_rms(sys_, "z_c_ddot", "Wk", sc.road_class, sc.motion,
                                              t_rms, delay=sc.delay,
                                              wheelbase=car.wheelbase)["overall"]
    if "scheduled" in designs:
        rms["scheduled"], aw_exact["scheduled"] = _scheduled_ensemble(car, designs["scheduled"],
                                                                      sc, mc_runs)
    timings["statistics"] = time.perf_counter() - t0
    _say(progress, "study: RMS(t) by PEM" + (f" (scheduled: {mc_runs}-run Monte Carlo)"
                                              if "scheduled" in designs else "")
         + f" [{timings['statistics']:.1f} s]")

    passive_peak = synthesis.band_peak(passive, band)[0]
    metrics = {"passive": controller_metrics(t, responses["passive"], car, passive_peak,
                                             synthesis.hinf_norm(passive), aw_exact["passive"])}
    for m, d in designs.items():
        metrics[m] = controller_metrics(t, responses[m], car, d.verified["band_peak"],
                                        d.verified["hinf"], aw_exact.get(m))
    dfd = {"band": dband, "summary": s, "tfr": tfr}
    return StudyResult(sc, band, designs, metrics, responses, rms, dfd, timings)


def _scheduled_ensemble(car, design, sc, n_runs: int):
    """RMS(t) and Wk-weighted a_w of the LTV scheduled loop from a batched Monte Carlo."""
    base = half_car_model(car, actuators=True, road_input="velocity")
    A, B = np.asarray(base.A), np.asarray(base.B)
    t = sc.time_grid()
    vm = sc.motion.v(0.5 * (t[1:] + t[:-1]))
    Hs = A[None] + B[:, 2:][None] @ np.stack([design.gain(v) for v in vm])
    Bs = np.broadcast_to(B[:, :2], (vm.size, 8, 2))
    Kt = np.stack([design.gain(v) for v in sc.motion.v(t)])
    out = list(base.output_labels)
    C, D = np.asarray(base.C), np.asarray(base.D)[:, 2:]
    rows = [out.index("z_c_ddot"), out.index("phi_c_ddot")]
    tg = ptim.gauss_times(t)
    ys = []
    for first in range(0, n_runs, 25):
        k = min(25, n_runs - first)
        w = sc.wheel_inputs(sc.road_profile(n_realisations=k, first=first))
        ug = w.velocity(tg.ravel()).reshape(k, 2, *tg.shape)
        X = ptim.ltv_gl3(Hs, Bs, t, ug)  # (k, 8, T)
        u = np.einsum("tij,rjt->rit", Kt, X)
        ys.append(np.einsum("pj,rjt->rpt", C[rows], X) + np.einsum("pj,rjt->rpt", D[rows], u))
    Y = np.concatenate(ys)  # (R, 2, T)
    fs = 1.0 / (t[1] - t[0])
    zw = np.stack([comfort.weight(Y[i, 0], fs, "Wk") for i in range(Y.shape[0])])
    ms = np.mean(Y**2, axis=0)
    import scipy.stats

    lo_q, hi_q = scipy.stats.chi2.ppf([0.995, 0.005], n_runs)
    rms = {"z_c_ddot": np.sqrt(ms[0]), "phi_c_ddot": np.sqrt(ms[1])}
    r = stochastic.RMSResult(t, sc.motion.v(t), rms, "montecarlo", sc.delay,
                             lower={k: v * math.sqrt(n_runs / lo_q) for k, v in rms.items()},
                             upper={k: v * math.sqrt(n_runs / hi_q) for k, v in rms.items()},
                             info={"n_runs": n_runs})
    return r, float(np.sqrt(np.mean(zw**2)))



def write_study(result: StudyResult, out, progress=None) -> dict:
    """Write ``summary.json``, ``table.csv``, the PNGs and ``report.html`` (last) into ``out``.

    Every file is written atomically; the report only once everything it embeds exists.
    Returns the paths written.
    """
    import json

    import matplotlib.pyplot as plt

    from . import plotting
    from .files import prepare_out, save_figure, write_text
    from .report import render_report

    out = prepare_out(out)
    paths = {}
    paths["summary"] = write_text(out / "summary.json", json.dumps(result.to_dict(), indent=2))
    lines = ["controller," + ",".join(METRIC_KEYS)]
    for name, m in result.metrics.items():
        lines.append(name + "," + ",".join("" if m[k] is None else f"{m[k]:.6g}"
                                           for k in METRIC_KEYS))
    paths["table"] = write_text(out / "table.csv", "\n".join(lines) + "\n")
    sc = result.scenario
    figures = {}
    passive = half_car_model(sc.vehicle, road_input="velocity")
    loops = {k: d.closed_loop for k, d in result.designs.items()}
    fig, _ = plotting.plot_design_bode(loops, passive, band=result.band_hz,
                                       title="Frequency responses (scheduled: gain at the mean "
                                             "speed); design band shaded")
    figures["Bode magnitudes of every controller, design band shaded"] = \
        save_figure(fig, out / "bode.png")
    plt.close(fig)
    fig, _ = plotting.plot_rms(result.rms, x="time")
    figures["RMS(t) of body and pitch acceleration (PEM; scheduled: Monte Carlo, 99 % band)"] = \
        save_figure(fig, out / "rms.png")
    plt.close(fig)
    best = result.best_active() if len(result.metrics) > 1 else "passive"
    tf = {k: timefreq.spectrogram(result.responses[k]["z_c_ddot"], sc.fs, speed=sc.motion.v)
          for k in {"passive", best}}
    bands = {k: timefreq.track_band(v) for k, v in tf.items()}
    fig, _ = plotting.plot_spectrogram_pair(tf["passive"].weighted("Wk"), bands["passive"],
                                            tf[best].weighted("Wk"), bands[best],
                                            labels=("passive", best))
    figures[f"Spectrograms of the realisation, passive and best active ({best}), with the "
            "tracked DFD"] = save_figure(fig, out / "spectrograms.png")
    plt.close(fig)
    fig, _ = plotting.plot_metrics(result.metrics)
    figures["Metrics relative to the passive car"] = save_figure(fig, out / "metrics.png")
    plt.close(fig)
    fig, _ = plotting.plot_dfd(result.dfd["tfr"].weighted("Wk"), result.dfd["band"],
                               title="Passive car: evolutionary PSD (Wk) and its DFD")
    figures["Dynamic frequency domain of the passive car (evolutionary PSD)"] = \
        save_figure(fig, out / "dfd.png")
    plt.close(fig)
    paths.update({p.stem: p for p in figures.values()})
    paths["report"] = write_text(out / "report.html", render_report(result, figures))
    _say(progress, f"study: wrote summary.json, table.csv, {len(figures)} figures and "
                   f"report.html to {out}")
    return paths

