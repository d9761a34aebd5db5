"""One scenario, passive against active (layer 7): ``run_study`` composes the library — the
passive car's DFD, the designs (each verified on this scenario), one road realisation for
every closed loop, exact RMS(t) and ISO 2631-1 comfort values — into a :class:`StudyResult`.
The report (``ridebands.report.write_study``) turns it into files.

A design that breaks a limit on this scenario (after the synthesis' own tightening) or fails
is kept in the result with its status and the limit and value it broke; it is never the
recommended design. Where the passive car itself lifts a wheel (tire-load ratio > 1) the
result says that the linear model does not hold for the case.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import comfort, stochastic, timefreq
from .checks import check_int, renamed
from .errors import (
    DesignError,
    LimitViolation,
    ParameterError,
    ParameterTypeError,
    SimulationError,
)
from .parallel import map_calls, map_processes
from .scenario import CONTROLLER_METHODS, Scenario, is_method
from .synthesis import band_peak, hinf_norm
from .synthesis.controller import LTILoop, loop_noise, statistics_times
from .synthesis.gap import design_optimality
from .synthesis.plants import performance_outputs, road_velocity_inputs
from .synthesis.verify import deflate_kinematic, time_domain_peaks
from .vehicles import vehicle_model

__all__ = ["StudyResult", "run_study", "controller_metrics", "metric_keys", "design_band",
           "loop_noise", "realism_costs", "loop_margins_of", "dfd_stage", "design_stage",
           "optimality_stage", "simulate_stage", "statistics_stage", "metrics_stage"]


def metric_keys(vehicle) -> list[str]:
    """The study's metric names for a vehicle, in table order.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar

    Examples
    --------
    >>> import ridebands as rb
    >>> metric_keys(rb.QuarterCar())[:4]
    ['a_v', 'a_v_exact', 'a_w', 'a_w_exact']
    """
    axes = comfort.seat_axes(vehicle)
    rot = {"phi_c_ddot": "pitch_w", "theta_c_ddot": "roll_w"}
    keys = ["a_v", "a_v_exact", "a_w", "a_w_exact"]
    for out, _, _ in axes[1:]:
        keys += [rot[out], rot[out] + "_exact"]
    keys += ["vdv", "mtvv"]
    keys += [f"stroke_peak{('_' + w) if w else ''}_m" for w in vehicle.wheels.names]
    keys += ["tire_load_ratio_peak", "force_peak_n", "force_rms_n", "band_peak", "hinf"]
    return keys


def controller_metrics(t, y: dict, vehicle, *, band_peak_value=None, hinf_value=None,
                       exact: dict | None = None) -> dict:
    """The study's metrics of one controller from its time series ``y`` (name → samples).

    Parameters
    ----------
    t : array_like
        Times, s.
    y : dict
        Output name → samples (forces may be absent: passive).
    vehicle : QuarterCar, HalfCar or FullCar
    band_peak_value, hinf_value : float, optional
        Frequency-domain figures (None where they do not apply: a scheduled bank).
    exact : dict, optional
        Exact (ensemble) weighted RMS per comfort axis and ``a_v`` (PEM or Monte Carlo).

    Returns
    -------
    dict

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> t = np.linspace(0, 10, 10001)
    >>> y = {"z_s_ddot": np.sin(2 * np.pi * t), "defl": 0.01 * np.ones_like(t),
    ...      "tire": 100.0 * np.ones_like(t), "u": np.zeros_like(t)}
    >>> m = controller_metrics(t, y, rb.QuarterCar())
    >>> round(m["a_w"], 3), m["stroke_peak_m"]   # Wk(1 Hz) = 0.48 on an RMS of 0.707
    (0.338, 0.01)
    """
    fs = 1.0 / (t[1] - t[0])
    axes = comfort.seat_axes(vehicle)
    rot = {"phi_c_ddot": "pitch_w", "theta_c_ddot": "roll_w"}
    out = {}
    weighted = {}
    for name, wname, k in axes:
        weighted[name] = k * comfort.weight(y[name], fs, wname)
    z = axes[0][0]
    out["a_w"] = float(np.sqrt(np.mean(weighted[z] ** 2)))
    out["a_v"] = comfort.point_vibration_total(
        float(np.sqrt(np.mean(w**2))) for w in weighted.values())
    ex = exact or {}
    out["a_w_exact"] = ex.get(z)
    out["a_v_exact"] = ex.get("a_v")
    for name, _, _ in axes[1:]:
        out[rot[name]] = float(np.sqrt(np.mean(weighted[name] ** 2)))
        out[rot[name] + "_exact"] = ex.get(name)
    out["vdv"] = comfort.vdv(weighted[z], fs)
    out["mtvv"] = comfort.mtvv(weighted[z], fs)
    for w in vehicle.wheels.names:
        s = ("_" + w) if w else ""
        out[f"stroke_peak{s}_m"] = float(np.max(np.abs(y[f"defl{s}"])))
    peaks = time_domain_peaks(vehicle, y)
    out["tire_load_ratio_peak"] = peaks["tire_load_ratio_peak"]
    out["force_peak_n"] = peaks["force_peak_n"]
    us = [np.asarray(y[k]) for k in y if k.startswith("u")]
    out["force_rms_n"] = float(np.sqrt(np.mean(np.square(us)))) if us else 0.0
    out["band_peak"] = None if band_peak_value is None or not math.isfinite(band_peak_value) \
        else float(band_peak_value)
    out["hinf"] = None if hinf_value is None or not math.isfinite(hinf_value) \
        else float(hinf_value)
    return out


@dataclass
class StudyResult:
    """Everything a study computed (see :func:`run_study`).

    Attributes
    ----------
    scenario : Scenario
    band_hz : tuple
        The design band.
    dfd : dict
        ``band`` (DynamicBand), ``summary``, ``tfr`` of the passive car.
    designs : dict
        Method → Design (also for a design that broke a limit, when one was made).
    status : dict
        Controller → {"status": "ok" abs("breaks limits") "failed", "message", "broken"}.
    metrics : dict
        Controller → metrics (:func:`controller_metrics`).
    responses : dict
        Controller → time series of the shared realisation.
    rms : dict
        Controller → RMSResult.
    timings : dict
    notes : list of str
    linear_model_valid : bool
        False where the passive car lifts a wheel (tire-load ratio > 1).
    realism : list of dict
        The cost of realism, stage by stage (:func:`realism_costs`).
    from_cache : list of str
        What came from the design cache.
    optimality : dict
        Per design, how far it is from the limit of performance of its own objective and
        limits (:func:`ridebands.synthesis.gap.design_optimality`).
    nonlinear : dict
        Controller → the Monte Carlo of its loop with the scenario's nonlinear elements
        (:func:`nonlinear_check`), None where a loop has no linear controller to run.
    margins : dict
        Design → the margins of its loop at the plant input and its poles
        (:func:`ridebands.synthesis.export.loop_margins`), or ``{"reason"}`` where there is no
        single LTI feedback loop.
    controllers : dict
        Method → every designed controller (:class:`ridebands.synthesis.controller.Controller`):
        the ``designs`` and those not verified at design time (a preview bank).

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0,
    ...                  controllers={"methods": ["passive"], "band": [1.0, 3.0]})
    >>> r = run_study(sc)
    >>> r.band_hz, sorted(r.to_dict())[:3]
    ((1.0, 3.0), ['band_hz', 'best_ideal', 'controllers'])
    """

    scenario: Scenario
    band_hz: tuple
    dfd: dict
    designs: dict
    status: dict
    metrics: dict
    responses: dict
    rms: dict
    timings: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    linear_model_valid: bool = True
    realism: list = field(default_factory=list)
    from_cache: list = field(default_factory=list)
    optimality: dict = field(default_factory=dict)
    nonlinear: dict = field(default_factory=dict)
    margins: dict = field(default_factory=dict)
    controllers: dict = field(default_factory=dict)

    def _within_limits(self, *, buildable: bool) -> dict:
        return {k: v for k, v in self.metrics.items()
                if k != "passive" and self.status[k]["status"] == "ok"
                and is_buildable(k) == buildable}

    @staticmethod
    def _lowest(ok: dict) -> str | None:
        if not ok:
            return None
        # one measure for all: the exact a_v where every candidate has it, else the
        # realisation's (a loop without ensemble statistics is judged on it only)
        key = "a_v_exact" if all(v.get("a_v_exact") is not None for v in ok.values()) \
            else "a_v"
        return min(ok, key=lambda k: ok[k][key])

    def recommended(self) -> str | None:
        """The **buildable** controller (measured outputs with the scenario's sensors, its
        actuator: :func:`is_buildable`) with the lowest comfort value a_v (exact when every
        candidate has it, else the realisation's) among those within every limit on this
        scenario; None if none is. The ideal designs (every state measured, ideal
        actuators) are bounds, never the recommendation: :meth:`best_ideal`."""
        return self._lowest(self._within_limits(buildable=True))

    def best_ideal(self) -> str | None:
        """The ideal design (a bound on what sensing and actuation could add) with the lowest
        a_v within every limit; None if none is."""
        return self._lowest(self._within_limits(buildable=False))

    def dominated(self) -> dict:
        """Designs a buildable design (or the passive car) within its limits beats on every
        reported figure (:data:`DOMINANCE_KEYS` and the stroke peaks, lower is better; at
        least one strictly): name → the first design that dominates it."""
        # only what can be built dominates: an ideal design beating a buildable one on
        # every figure is what a bound does, not news
        ok = {k: v for k, v in self.metrics.items()
              if k == "passive" or (self.status[k]["status"] == "ok" and is_buildable(k))}
        out = {}
        for k, m in self.metrics.items():
            if k == "passive":
                continue
            for j, o in ok.items():
                if j == k:
                    continue
                pairs = [(o.get(f), m.get(f)) for f in _dominance_figures(m)]
                pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
                if pairs and all(a <= b for a, b in pairs) and any(a < b for a, b in pairs):
                    out[k] = j
                    break
        return out

    def a_v_ratio(self, method: str, baseline: str = "passive") -> float | None:
        """a_v of ``method`` over the baseline's (``passive``: the scenario's car;
        ``passive-opt``: its dampers tuned within the same limits), exact where both have it;
        None when either is missing.

        Parameters
        ----------
        method, baseline : str
        """
        m, b = self.metrics.get(method), self.metrics.get(baseline)
        if m is None or b is None:
            return None
        key = "a_v_exact" if m.get("a_v_exact") is not None and \
            b.get("a_v_exact") is not None else "a_v"
        return float(m[key] / b[key])

    def to_dict(self) -> dict:
        """The content of ``summary.json``."""
        controllers = {}
        dominated = self.dominated()
        for k, m in self.metrics.items():
            controllers[k] = {**self.status[k], **m}
        for k, s in self.status.items():
            controllers.setdefault(k, dict(s))
        for k, c in controllers.items():
            c["buildable"] = k == "passive" or is_buildable(k)
            c["dominated_by"] = dominated.get(k)
            for base in ("passive", "passive-opt"):
                c[f"a_v_ratio_{base.replace('-', '_')}"] = self.a_v_ratio(k, base)
            if k in self.optimality:
                c["optimality"] = dict(self.optimality[k])
            c["nonlinear"] = self.nonlinear.get(k)
            if k in self.margins:  # the poles as [re, im] pairs
                c["margins"] = {n: ([[float(z.real), float(z.imag)] for z in v]
                                    if n.endswith("poles") else v)
                                for n, v in self.margins[k].items()}
        return {"scenario": self.scenario.to_dict(), "label": self.scenario.label(),
                "band_hz": list(self.band_hz), "dfd": dict(self.dfd["summary"]),
                "controllers": controllers, "recommended": self.recommended(),
                "best_ideal": self.best_ideal(),
                "linear_model_valid": self.linear_model_valid, "notes": list(self.notes),
                "realism": [dict(r) for r in self.realism],
                "from_cache": list(self.from_cache),
                "timings_s": dict(self.timings)}


#: the figures a design must beat on all to dominate another (lower is better), with every
#: ``stroke_peak*`` of the vehicle's wheels
DOMINANCE_KEYS = ("a_v", "a_w", "pitch_w", "roll_w", "tire_load_ratio_peak", "force_peak_n")


def _dominance_figures(m: dict) -> list:
    return [f for f in m if f in DOMINANCE_KEYS or f.startswith("stroke_peak")]


def is_buildable(method: str) -> bool:
    """Whether a study method can be built as it is designed: it measures outputs through the
    scenario's sensors (with their noise) and drives the scenario's actuator — ``h2-of``,
    ``hinf-of``, ``ffhinf-of``, ``robust``, the passive cars and the semi-active laws
    (``clipped-<method>`` as its method). The ideal designs (``lqr``,
    ``h2``, ``hinf``, ``ffhinf``, ``scheduled``, ``preview``: every state measured without
    noise, ideal actuators) are bounds.

    Examples
    --------
    >>> is_buildable("h2-of"), is_buildable("h2"), is_buildable("clipped-lqr")
    (True, False, False)
    """
    from .synthesis import IDEAL_METHODS

    if method.startswith("clipped-"):  # a semi-active damper driven by a linear design
        return is_buildable(method[len("clipped-"):])
    return method not in (*IDEAL_METHODS, "preview")


def _say(progress, msg):
    if progress:
        progress(msg)


def _bar(progress, items, desc: str, total: int | None = None):
    """``items`` (or ``total`` steps: ``.update()``) with progress: a tqdm bar on stderr when
    ``progress`` asks for one (its ``tqdm`` attribute: the command line), otherwise a line
    ``"<desc>: n/total"`` to the callback at each step (a Python caller's callback replaces
    the bar); nothing without ``progress``. The total is known before the bar starts."""
    total = len(items) if total is None and items is not None else total
    if progress and getattr(progress, "tqdm", False):
        from tqdm import tqdm

        return tqdm(items, desc=desc, total=total, leave=False,
                    bar_format="{desc}: {n}/{total} [{elapsed}<{remaining}]")
    return _Steps(progress, items, desc, total)


class _Steps:
    """The bar of :func:`_bar` for a callback: one line a step."""

    def __init__(self, progress, items, desc, total):
        self.progress, self.items, self.desc, self.total, self.n = \
            progress, items, desc, total, 0

    def __iter__(self):
        for x in self.items:
            yield x
            self.update()

    def update(self, k: int = 1):
        self.n += k
        if self.progress:
            self.progress(f"{self.desc}: {self.n}/{self.total}")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def design_band(scenario: Scenario, tracked: dict) -> tuple[float, float]:
    """The band the designs aim at: the scenario's ``[controllers] band``, or ("auto") the
    summary of the passive car's tracked DFD, rounded to 0.01 Hz.

    Parameters
    ----------
    scenario : Scenario
    tracked : dict
        ``DynamicBand.summary()`` of the passive car.

    Examples
    --------
    >>> import ridebands as rb
    >>> design_band(rb.Scenario(controllers={"methods": ["passive"], "band": [4.0, 7.0]}), {})
    (4.0, 7.0)
    """
    band = scenario.controllers["band"]
    if band != "auto":
        return (float(band[0]), float(band[1]))
    return (round(tracked["f_lo"], 2), round(tracked["f_hi"], 2))


@renamed(mc_runs="n_runs")
def run_study(scenario: Scenario | None = None, *, methods=None, progress=None,
              n_runs: int = 100, cache=None, realism: bool = True) -> StudyResult:
    """Passive against active on one scenario.

    Stages, each a function over the controller interface
    (:class:`ridebands.synthesis.controller.Controller`; none asks for a controller's type):
    (1) :func:`dfd_stage` — the passive car's DFD from its evolutionary PSD (PEM), the band
    the designs target unless the scenario fixes one; (2) :func:`design_stage` — the
    designs, each verified on this scenario (its road realisation, car, motion, delay);
    :func:`optimality_stage` and :func:`loop_margins_of` for the time-invariant ones;
    (3) :func:`simulate_stage` — every loop on the same road realisation
    (``Controller.simulate``: PTIM, a scheduled bank as an LTV loop); (4)
    :func:`statistics_stage` — ``Controller.statistics``: exact RMS(t) and ISO 2631-1
    comfort values by PEM for the time-invariant loops, a Monte Carlo of ``n_runs``
    realisations for a time-varying one; (5) :func:`metrics_stage` — the metrics, and the
    limits of a controller not verified at design time on the realisation; then the
    nonlinear check and the cost of realism.

    Parameters
    ----------
    scenario : Scenario, optional
        The paper's case by default.
    methods : list of str, optional
        Controllers (the scenario's by default); "passive" is always included.
    progress : callable, optional
        Called with a line per stage.
    n_runs : int
        Monte Carlo runs of a scheduled loop.
    cache : DesignCache, optional
        Designs, their exact statistics and the cost of realism are taken from it when the
        scenario, method, band and package version match, and stored in it otherwise
        (:mod:`ridebands.cache`); ``StudyResult.from_cache`` lists what came from it.
        Default: none (the command line uses one unless ``--no-cache``).
    realism : bool
        Compute the cost of realism (when the methods include ``h2-of`` or ``robust``);
        False skips it (``ridebands study --no-realism``).

    Returns
    -------
    StudyResult

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=4.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> r = run_study(sc)
    >>> r.recommended(), r.best_ideal(), r.status["lqr"]["status"]   # LQR is ideal: a bound
    (None, 'lqr', 'ok')
    """
    sc = Scenario() if scenario is None else scenario
    if not isinstance(sc, Scenario):
        raise ParameterError("scenario", sc, "a ridebands Scenario")
    methods = list(sc.controllers["methods"] if methods is None else methods)
    for m in methods:
        if not is_method(m):
            raise ParameterError("methods", m, "one of " + ", ".join(CONTROLLER_METHODS)
                                 + ", a semi-active law or clipped-<design method>")
    if "passive" not in methods:
        methods.insert(0, "passive")
    n_runs = check_int("n_runs", n_runs, minimum=2)
    if not isinstance(realism, bool):
        raise ParameterTypeError("realism", realism, "True or False")
    do_realism = realism
    from .cache import DesignCache

    cache = DesignCache(enabled=False) if cache is None else cache
    if not isinstance(cache, DesignCache):
        raise ParameterTypeError("cache", cache, "a ridebands.cache.DesignCache or None")
    timings: dict = {}
    notes: list = []

    t0 = time.perf_counter()
    passive, dband, tfr, s, band = dfd_stage(sc, timings, progress)

    t = sc.time_grid()
    profile = sc.road_profile()
    check = sc.check(profile)
    # the one design context of the study: every design (and the realism stages, the
    # nonlinear check's clipped designs) reads the scenario's blocks from it
    ctx = sc.design_context(band_hz=band, check=check)
    # the cache key: the scenario without its [run] table (a time limit changes no result)
    base = {"scenario": {k: v for k, v in sc.to_dict().items() if k != "run"},
            "band": list(band)}
    controllers, status = design_stage(ctx, methods, cache, base, timings, progress)
    # the designs verified at design time (their limits, norms, margins and optimality);
    # the others (a preview bank) are judged on the realisation
    designs = {m: c for m, c in controllers.items() if c.verification is not None}
    controllers = {**designs, **{m: c for m, c in controllers.items() if m not in designs}}
    optimality = optimality_stage(sc, designs, cache, base, timings, progress)

    # the loops' margins at the plant input and their poles (frequency domain, #26)
    t1 = time.perf_counter()
    key = cache.key(kind="margins", methods=list(designs), **base)  # the designs' own key
    margins = cache.get(key, "margins", expect=dict)
    if margins is None:
        margins = loop_margins_of(designs)
        cache.put(key, margins)
    if margins:
        timings["margins"] = time.perf_counter() - t1
        _say(progress, f"study: disk and classical margins of {len(margins)} loops "
                       f"[{timings['margins']:.1f} s]")

    w = check.inputs
    responses = simulate_stage(sc, passive, controllers, w, t, timings, progress)
    t_rms = statistics_times(sc)
    rms, exact = statistics_stage(sc, passive, controllers, t_rms, n_runs, cache, base,
                                  timings, progress)
    metrics = metrics_stage(sc, passive, controllers, t, responses, exact, band, status)
    nonlinear = {}
    if sc.nonlinear.check or any(m not in CONTROLLER_METHODS for m in methods):
        t1 = time.perf_counter()
        nonlinear = nonlinear_check(sc, designs, methods, t, w, check, metrics, responses,
                                    status, progress=progress, context=ctx)
        timings["nonlinear"] = time.perf_counter() - t1
    linear = metrics["passive"]["tire_load_ratio_peak"] <= 1.0
    if not linear:
        notes.append(f"The passive car lifts a wheel on this road (tire-load ratio "
                     f"{metrics['passive']['tire_load_ratio_peak']:.2f} > 1): the linear model "
                     "does not hold for this case, and no figure of this study should be "
                     "trusted beyond that point.")
    for m, st in status.items():
        if st["status"] != "ok":
            notes.append(f"{m}: {st['status']} — {st['message']}")
    realism = []
    if do_realism and any(m in methods for m in ("h2-of", "robust")):
        t1 = time.perf_counter()
        key = cache.key(kind="realism", **base)
        realism = cache.get(key, "cost of realism")
        if realism is None:
            realism = realism_costs(sc, band=band, check=check, t_rms=t_rms, context=ctx,
                                    designs=designs, passive_exact=exact["passive"],
                                    exact=exact, progress=progress, status=status)
            cache.put(key, realism)
        timings["realism"] = time.perf_counter() - t1
        _say(progress, f"study: cost of realism, {len(realism)} stages "
                       f"[{timings['realism']:.1f} s]")
    timings["total"] = time.perf_counter() - t0
    if cache.hits:
        notes.append("From the design cache (same scenario, band and ridebands version): "
                     + ", ".join(cache.hits) + ".")
    return StudyResult(sc, band, {"band": dband, "summary": s, "tfr": tfr}, designs, status,
                       metrics, responses, rms, timings, notes, linear, realism,
                       list(cache.hits), optimality, nonlinear, margins, controllers)


# -- the stages of run_study: each over the controller interface
# (ridebands.synthesis.controller), none asks for a controller's type -----------------------

def dfd_stage(sc: Scenario, timings: dict, progress=None):
    """Stage 1: the passive car (an :class:`LTILoop`) and its DFD from its evolutionary PSD
    (PEM); the band the designs target unless the scenario fixes one.

    Parameters
    ----------
    sc : Scenario
    timings : dict
        Completed with the stage's time (``"dfd"``).
    progress : callable, optional

    Returns
    -------
    (LTILoop, DynamicBand, tfr, dict, (float, float))
        The passive car, its band, its time-frequency representation, the band's summary and
        the design band.

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.cache import DesignCache
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> timings = {}
    >>> passive, _, _, _, band = dfd_stage(sc, timings)
    >>> ctx = sc.design_context(band_hz=band, check=sc.check())
    >>> cache, base = DesignCache(enabled=False), {"scenario": sc.to_dict(), "band": band}
    >>> controllers, status = design_stage(ctx, ["lqr"], cache, base, timings)
    >>> passive.name, band
    ('passive', (1.0, 3.0))
    """
    t0 = time.perf_counter()
    passive = sc.model(road_input="velocity")
    dband, tfr = timefreq.dfd_band(passive, sc.road, sc.motion, sc.duration,
                                   output=performance_outputs(sc.vehicle)[0], delay=sc.delay)
    s = dband.summary()
    band = design_band(sc, s)
    timings["dfd"] = time.perf_counter() - t0
    _say(progress, f"study: DFD of the passive car {s['f_lo']:.2f}-{s['f_hi']:.2f} Hz "
                   f"(centre {s['f_center']:.2f} Hz); design band {band[0]}-{band[1]} Hz "
                   f"[{timings['dfd']:.1f} s]")
    return LTILoop("passive", passive), dband, tfr, s, band


def design_stage(ctx, methods, cache, base: dict, timings: dict, progress=None):
    """Stage 2: every controller method's design on the study's context (from the cache when
    it has it). A design that breaks a limit is kept with its status; a failed one (a
    :class:`DesignError` or a :class:`ParameterError` of the method on this case) has only
    its status.

    Parameters
    ----------
    ctx : DesignContext
        The study's (``Scenario.design_context``).
    methods : list of str
        The study's methods (``passive`` and the semi-active ones are skipped).
    cache : DesignCache
    base : dict
        The cache key's scenario and band.
    timings : dict
        Completed with each design's time.
    progress : callable, optional

    Returns
    -------
    (dict, dict)
        Method → Controller, and controller → status (``passive`` included).

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.cache import DesignCache
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> timings = {}
    >>> passive, _, _, _, band = dfd_stage(sc, timings)
    >>> ctx = sc.design_context(band_hz=band, check=sc.check())
    >>> cache, base = DesignCache(enabled=False), {"scenario": sc.to_dict(), "band": band}
    >>> controllers, status = design_stage(ctx, ["lqr"], cache, base, timings)
    >>> controllers["lqr"].time_invariant, status["lqr"]["status"]
    (True, 'ok')
    """
    from . import synthesis

    controllers, status = {}, {"passive": {"status": "ok", "message": ""}}
    for m in _bar(progress, methods, "study: designs"):
        if m == "passive" or m not in CONTROLLER_METHODS:  # semi-active: nonlinear_check
            continue
        t1 = time.perf_counter()
        key = cache.key(kind="design", method=m, **base)
        hit = cache.get(key, f"design {m}")
        if hit is not None:
            d, status[m] = hit
            if d is not None:
                controllers[m] = d
            timings[f"design_{m}"] = time.perf_counter() - t1
            _say(progress, f"study: {m} from the cache ({status[m]['status']})")
            continue
        try:
            d = controllers[m] = synthesis.design(m, ctx)
            status[m] = {"status": "ok", "message": ""}
            msg = "designed and verified" if d.verification is not None else \
                f"designed ({d.structure})"
        except LimitViolation as e:
            status[m] = {"status": "breaks limits", "message": str(e),
                         "broken": {k: list(v) for k, v in e.broken.items()}}
            if e.design is not None:
                controllers[m] = e.design
            msg = f"breaks its limits on this scenario ({e})"
        except (DesignError, ParameterError) as e:
            status[m] = {"status": "failed", "message": str(e)}
            msg = f"failed ({e})"
        cache.put(key, (controllers.get(m), status[m]))
        timings[f"design_{m}"] = time.perf_counter() - t1
        _say(progress, f"study: {m} {msg} [{timings[f'design_{m}']:.1f} s]")
    return controllers, status


def optimality_stage(sc: Scenario, designs: dict, cache, base: dict, timings: dict,
                     progress=None) -> dict:
    """Stage 3: how far each time-invariant design is from the limit of performance of its
    own objective (:func:`ridebands.synthesis.gap.design_optimality`); a time-varying one
    has no single LTI objective.

    Parameters
    ----------
    sc : Scenario
    designs : dict
        Method → Design.
    cache : DesignCache
    base : dict
        The cache key's scenario and band.
    timings : dict
    progress : callable, optional

    Returns
    -------
    dict
        Method → the optimality entry.

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.cache import DesignCache
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> timings = {}
    >>> passive, _, _, _, band = dfd_stage(sc, timings)
    >>> ctx = sc.design_context(band_hz=band, check=sc.check())
    >>> cache, base = DesignCache(enabled=False), {"scenario": sc.to_dict(), "band": band}
    >>> controllers, status = design_stage(ctx, ["lqr"], cache, base, timings)
    >>> optimality_stage(sc, controllers, cache, base, timings)["lqr"]["objective"] is not None
    True
    """
    t1 = time.perf_counter()
    optimality = {}
    for m, d in designs.items():
        if not d.time_invariant:
            optimality[m] = {"objective": None, "reason": f"{d.structure} (time-varying): "
                             "no single LTI objective"}
            continue
        key = cache.key(kind="optimality", method=m, **base)
        hit = cache.get(key, f"optimality {m}")
        if hit is None:
            try:
                hit = design_optimality(d, sc.constraints, road=sc.road)
            except (DesignError, ParameterError) as e:
                hit = {"objective": None, "reason": f"not computed: {e}"}
            cache.put(key, hit)
        optimality[m] = hit
    if designs:
        timings["optimality"] = time.perf_counter() - t1
        _say(progress, f"study: distance to the limit of performance "
                       f"[{timings['optimality']:.1f} s]")
    return optimality


def simulate_stage(sc: Scenario, passive, controllers: dict, inputs, t, timings: dict,
                   progress=None) -> dict:
    """Stage 4: the passive car and every controller on one road realisation
    (``Controller.simulate``): controller → signal name → samples.

    Parameters
    ----------
    sc : Scenario
    passive : LTILoop
    controllers : dict
        Method → Controller.
    inputs : WheelInputs
        The realisation (with the sensor noise).
    t : ndarray
        Times, s.
    timings : dict
    progress : callable, optional

    Returns
    -------
    dict

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.cache import DesignCache
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> timings = {}
    >>> passive, _, _, _, band = dfd_stage(sc, timings)
    >>> ctx = sc.design_context(band_hz=band, check=sc.check())
    >>> cache, base = DesignCache(enabled=False), {"scenario": sc.to_dict(), "band": band}
    >>> controllers, status = design_stage(ctx, ["lqr"], cache, base, timings)
    >>> y = simulate_stage(sc, passive, controllers, ctx.check.inputs, sc.time_grid(), timings)
    >>> sorted(y), y["lqr"]["u"].shape
    (['lqr', 'passive'], (1001,))
    """
    t1 = time.perf_counter()
    responses = {"passive": passive.simulate(inputs, t)}
    for m, c in controllers.items():
        responses[m] = c.simulate(inputs, t)
    timings["simulate"] = time.perf_counter() - t1
    _say(progress, f"study: {len(responses)} loops on one class {sc.road_class} realisation "
                   f"[{timings['simulate']:.1f} s]")
    return responses


def _exact_statistics(args):
    """``Controller.statistics`` of one exact (PEM) loop, on a worker process."""
    c, sc, t_rms = args
    return c.statistics(sc, t_rms)


def statistics_stage(sc: Scenario, passive, controllers: dict, t_rms, n_runs: int, cache,
                     base: dict, timings: dict, progress=None):
    """Stage 5: ``Controller.statistics`` of every loop that has them — exact RMS(t) and ISO
    2631-1 comfort values by PEM (``statistics_method == "pem"``: on worker processes, from
    the cache when it has them), a Monte Carlo of ``n_runs`` realisations otherwise.

    Parameters
    ----------
    sc : Scenario
    passive : LTILoop
    controllers : dict
        Method → Controller.
    t_rms : ndarray
        Times of the exact statistics, s.
    n_runs : int
        Realisations of a Monte Carlo.
    cache : DesignCache
    base : dict
        The cache key's scenario and band.
    timings : dict
    progress : callable, optional

    Returns
    -------
    (dict, dict)
        Controller → RMSResult, controller → comfort values.

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.cache import DesignCache
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> timings = {}
    >>> passive, _, _, _, band = dfd_stage(sc, timings)
    >>> ctx = sc.design_context(band_hz=band, check=sc.check())
    >>> cache, base = DesignCache(enabled=False), {"scenario": sc.to_dict(), "band": band}
    >>> controllers, status = design_stage(ctx, ["lqr"], cache, base, timings)
    >>> rms, exact = statistics_stage(sc, passive, controllers, statistics_times(sc), 100,
    ...                               cache, base, timings)
    >>> sorted(exact), rms["lqr"].method
    (['lqr', 'passive'], 'pem')
    """
    t1 = time.perf_counter()
    rms, exact = {}, {}
    todo = []
    for c in (passive, *controllers.values()):
        if c.statistics_method != "pem":
            continue
        key = cache.key(kind="statistics", method=c.name, **base)
        hit = cache.get(key, f"statistics {c.name}")
        if hit is not None:
            rms[c.name], exact[c.name] = hit
        else:
            todo.append((c.name, key, (c, sc, t_rms)))
    # the largest loops first: the workers take the calls in order, so the last ones to
    # finish are small (the PEM's cost grows with the states)
    todo.sort(key=lambda item: -item[2][0].closed_loop.nstates)
    # the loops' statistics are independent: on worker processes (ridebands.parallel)
    with _bar(progress, None, "study: exact statistics (PEM)", total=len(todo)) as bar:

        def done(i, result):
            m, key, _ = todo[i]
            rms[m], exact[m] = result
            cache.put(key, result)
            bar.update()

        map_processes(_exact_statistics, [args for _, _, args in todo], done=done)
    sampled = [m for m, c in controllers.items() if c.statistics_method == "montecarlo"]
    for m in sampled:
        rms[m], exact[m] = controllers[m].statistics(sc, n_runs=n_runs)
    # the controllers' order (results arrive as the workers finish): figures and tables
    order = ["passive", *controllers]
    rms = {m: rms[m] for m in order if m in rms}
    exact = {m: exact[m] for m in order if m in exact}
    timings["statistics"] = time.perf_counter() - t1
    _say(progress, "study: RMS(t) and comfort by PEM"
         + (f" ({', '.join(sampled)}: {n_runs}-run Monte Carlo)" if sampled else "")
         + f" [{timings['statistics']:.1f} s]")
    return rms, exact


def metrics_stage(sc: Scenario, passive, controllers: dict, t, responses: dict, exact: dict,
                  band, status: dict) -> dict:
    """Stage 6: the metrics of every loop (:func:`controller_metrics`: the realisation's
    figures, the exact ones, the verified band peak and H∞ norm); a controller not verified
    at design time (``verification`` None) is judged against the limits on the realisation
    (its ``status`` completed in place).

    Parameters
    ----------
    sc : Scenario
    passive : LTILoop
    controllers : dict
        Method → Controller.
    t : ndarray
        Times of the realisation, s.
    responses : dict
        :func:`simulate_stage`'s.
    exact : dict
        :func:`statistics_stage`'s comfort values.
    band : (float, float)
        The design band, Hz.
    status : dict

    Returns
    -------
    dict
        Controller → :func:`controller_metrics`.

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.cache import DesignCache
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0,
    ...                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    >>> timings = {}
    >>> passive, _, _, _, band = dfd_stage(sc, timings)
    >>> ctx = sc.design_context(band_hz=band, check=sc.check())
    >>> cache, base = DesignCache(enabled=False), {"scenario": sc.to_dict(), "band": band}
    >>> controllers, status = design_stage(ctx, ["lqr"], cache, base, timings)
    >>> t = sc.time_grid()
    >>> y = simulate_stage(sc, passive, controllers, ctx.check.inputs, t, timings)
    >>> _, exact = statistics_stage(sc, passive, controllers, statistics_times(sc), 100,
    ...                             cache, base, timings)
    >>> m = metrics_stage(sc, passive, controllers, t, y, exact, band, status)
    >>> m["lqr"]["a_v_exact"] == exact["lqr"]["a_v"]
    True
    """
    car = sc.vehicle
    perf = performance_outputs(car)
    w_in = road_velocity_inputs(car)
    pdefl = deflate_kinematic(passive.closed_loop)
    metrics = {"passive": controller_metrics(
        t, responses["passive"], car,
        band_peak_value=band_peak(pdefl, band, inputs=w_in, outputs=[perf[0]])[0],
        hinf_value=hinf_norm(pdefl, inputs=w_in, outputs=[perf[0]]), exact=exact["passive"])}
    for m, c in controllers.items():
        v = c.verification
        metrics[m] = controller_metrics(t, responses[m], car,
                                        band_peak_value=None if v is None else v.band_peak,
                                        hinf_value=None if v is None else v.hinf,
                                        exact=exact.get(m))
        if v is not None:
            continue
        broken = _broken_limits(metrics[m], car, sc.constraints)
        if broken:
            status[m] = {"status": "breaks limits", "message": "on this scenario: "
                         + ", ".join(f"{k} {val:.3g} > {lim:g}"
                                     for k, (val, lim) in broken.items()),
                         "broken": {k: list(pair) for k, pair in broken.items()}}
    return metrics


def loop_margins_of(designs: dict) -> dict:
    """Design → :func:`ridebands.synthesis.export.loop_margins` of its loop, or ``{"reason":
    ...}`` where it has none (a scheduled bank, a passive car's zero controller).

    Parameters
    ----------
    designs : dict
        Method → Design (a time-varying one has no single LTI loop).

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design_lqr(rb.QuarterCar(), check=None)
    >>> m = loop_margins_of({"lqr": d})["lqr"]
    >>> 0 < m["disk_margin"] < 2
    True
    """
    # the loops are independent: on worker processes (ridebands.parallel)
    items = list(designs.items())
    return dict(zip((m for m, _ in items), map_processes(_margins_of, [d for _, d in items]),
                    strict=True))


def _margins_of(d) -> dict:
    from .synthesis.export import loop_margins

    if not d.time_invariant:
        return {"reason": f"{d.structure}: no single LTI loop"}
    try:
        return loop_margins(d)
    except DesignError as e:
        return {"reason": str(e)}


def realism_costs(scenario: Scenario, *, band, check=None, t_rms=None, designs=None,
                  passive_exact=None, exact=None, progress=None, context=None,
                  status=None) -> list[dict]:
    """The cost of realism: the comfort H2 design from the ideal to the one an engineer can
    build, one step at a time, each verified on the scenario (time-domain limits) and judged
    by its exact comfort values (PEM, plus the noise's share).

    Stages: (1) ideal — every state, ideal actuator, no noise (``h2``); (2) measured
    outputs — the scenario's sensors with 1 % of their noise (a noise-free measurement makes
    the H2 problem singular), ideal actuator; (3) + the actuator lag; (4) + the sensor noise
    (``h2-of``); (5) + robust over the payload (``robust``; its row gives the worst vertex,
    each vertex against the passive car at that payload).

    Parameters
    ----------
    scenario : Scenario
    band : (float, float)
        Report band, Hz.
    check : TimeDomainCheck, optional
        Default: the scenario's.
    t_rms : array_like, optional
        Times of the exact statistics (default every 0.02 s).
    designs : dict, optional
        Designs already made ("h2", "h2-of", "robust" are reused).
    passive_exact : dict, optional
        The passive car's exact comfort values.
    exact : dict, optional
        Method → exact comfort values (with the noise's share) of the ``designs`` given, on
        the same times: reused for the stages those designs fill.
    progress : callable, optional
        When given, a progress bar of the stages (with an ETA) is shown on stderr.
    status : dict, optional
        Method → the verdict of the design in ``designs`` (``{"status", "message"}``, as
        :func:`run_study` gives it): a reused design keeps its verdict (a design that breaks
        its limits is not an "ok" row), and a method whose design failed on this context is
        not designed again.
    context : DesignContext, optional
        The scenario's design context (default: ``scenario.design_context`` with ``band``
        and ``check``); each stage changes its actuator and sensors only.

    Returns
    -------
    list of dict
        ``stage``, ``method``, ``status``, ``a_v``, ``a_v_ratio``, ``pitch_w``,
        ``pitch_ratio`` (and ``roll_w``), peaks, ``message``.

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=3.0)
    >>> rows = realism_costs(sc, band=(1.0, 2.0))
    >>> [r["stage"] for r in rows][:2]
    ['ideal (all states, ideal actuator, no noise)', 'measured outputs (1 % noise)']
    """
    import math as _m

    from .synthesis import design
    from .synthesis import realistic as rl

    sc = scenario
    car = sc.vehicle
    axes = comfort.seat_axes(car)
    check = sc.check() if check is None else check
    ctx = (sc.design_context(band_hz=band, check=check) if context is None
           else context.replace(band_hz=band, check=check))
    if t_rms is None:
        t_rms = statistics_times(sc)
    designs = designs or {}
    exact = exact or {}
    quiet = ctx.sensors.scaled(0.01)
    ideal_act = rl.Actuator(_m.inf)
    status = status or {}

    def own(method):
        """The study's design of a method on this very context: reused with the study's
        verdict (a design that breaks its limits is not an "ok" row), or, where the study
        could make none, that verdict without a second attempt."""
        def make():
            if method in designs:
                return designs[method]
            if method in status:
                return None
            return design(method, ctx)
        return make

    stages = [
        ("ideal (all states, ideal actuator, no noise)", "h2", own("h2"), None),
        ("measured outputs (1 % noise)", "h2-of",
         lambda: design("h2-of", ctx, actuator=ideal_act, sensors=quiet), quiet),
        (f"+ actuator lag ({ctx.actuator.bandwidth:g} rad/s)", "h2-of",
         lambda: design("h2-of", ctx, sensors=quiet), quiet),
        ("+ sensor noise", "h2-of", own("h2-of"), ctx.sensors),
        (f"+ robust over ±{100 * ctx.payload.mass:g} % payload (worst vertex)", "robust",
         own("robust"), ctx.sensors),
    ]
    if passive_exact is None:
        passive_exact = stochastic.comfort_value(sc.model(road_input="velocity"), axes, sc.road,
                                                 sc.motion, t_rms, delay=sc.delay)
    rot = {"phi_c_ddot": "pitch_w", "theta_c_ddot": "roll_w"}

    def ratios(ex, pv):
        """A case's comfort values against its passive car's."""
        r = {"a_v": ex["a_v"], "a_v_ratio": ex["a_v"] / pv["a_v"]}
        for name, _, _ in axes[1:]:
            r[rot[name]] = ex[name]
            r[rot[name].replace("_w", "_ratio")] = ex[name] / pv[name]
        return r

    def loop_value(loop, sensors, v=car):
        noise = {} if sensors is None else {f"n_{s}": a for s, a in sensors.channels(
            v).items() if f"n_{s}" in loop.input_labels}
        return stochastic.comfort_value(loop, axes, sc.road, sc.motion, t_rms,
                                        delay=sc.delay, noise=noise)

    def passive_value(v):
        return stochastic.comfort_value(vehicle_model(v, road_input="velocity"), axes,
                                        sc.road, sc.motion, t_rms, delay=sc.delay)

    def vertex_calls(d, sensors):
        """Per payload vertex, the calls of its loop's and its passive car's comfort values."""
        return [(functools.partial(loop_value, rl.output_feedback_loop(
                    v, d.controller, sc.actuator, sc.sensors, "vertex"), sensors, v),
                 functools.partial(passive_value, v)) for v in sc.payload.vehicles(car)]

    def worst_vertex(values):
        """The robust row's figures: the vertex whose a_v gains least on its passive car."""
        return max((ratios(ex, pv) for ex, pv in values), key=lambda r: r["a_v_ratio"])

    def finish(row, d, r):
        row.update(r)
        for k in ("stroke_peak_m", "tire_load_ratio_peak", "force_peak_n"):
            row[k] = getattr(d.verification, k)
        return row

    def verdict(method, d):
        """The study's verdict of its own design d (nothing for a design made here)."""
        st = status.get(method)
        if st is None or designs.get(method) is not d:
            return {}
        return {"status": st["status"], "message": st.get("message", "")}

    def evaluate(stage, method, make, sensors):
        """One stage's row: its design, judged by its exact comfort values."""
        row = {"stage": stage, "method": method, "status": "ok", "message": ""}
        try:
            d = make()
            row.update(verdict(method, d))
        except LimitViolation as e:
            d = e.design
            row.update(status="breaks limits", message=str(e))
        except DesignError as e:
            return {**row, "status": "failed", "message": str(e)}
        if d is None:
            return row
        known = exact.get(method) if designs.get(method) is d and method != "robust" else None
        if known is not None:
            return finish(row, d, ratios(known, passive_exact))
        if method != "robust":
            return finish(row, d, ratios(loop_value(d.closed_loop, sensors), passive_exact))
        return finish(row, d, worst_vertex([(lv(), pv()) for lv, pv in vertex_calls(d, sensors)]))

    # the stages are independent: on worker processes (ridebands.parallel); a robust
    # design already made is judged vertex by vertex, each vertex's loop and passive car a
    # call of its own (the longest stage otherwise: four PEMs of the largest loops)
    calls, plan, cost = [], [], []
    for st in stages:
        d = designs.get("robust") if st[1] == "robust" else None
        if d is None:
            plan.append(("row", st, len(calls)))
            calls.append(functools.partial(evaluate, *st))
            reused = st[1] != "robust" and st[1] in designs and st[1] in exact
            cost.append(3 if reused else 0)  # a design and a PEM, or a look-up
            continue
        at = len(calls)
        for pair in vertex_calls(d, st[3]):
            calls += pair
            cost += [1, 2]  # the loop's PEM, then the smaller passive car's
        plan.append(("vertices", st, d, at, len(calls)))
    # the longest calls first (the workers take them in order)
    order = sorted(range(len(calls)), key=cost.__getitem__)
    with _bar(progress, None, "study: cost of realism", total=len(calls)) as bar:
        got = map_calls([calls[i] for i in order], done=lambda i, r: bar.update())
    out = [None] * len(calls)
    for j, i in enumerate(order):
        out[i] = got[j]
    rows = []
    for item in plan:
        if item[0] == "row":
            rows.append(out[item[2]])
            continue
        _, st, d, a, b = item
        rows.append(finish({"stage": st[0], "method": st[1], "status": "ok", "message": "",
                            **verdict(st[1], d)},
                           d, worst_vertex(zip(out[a:b:2], out[a + 1:b:2], strict=True))))
    for row in rows:
        if row["method"] == "robust" and row["status"] == "ok":
            row["note"] = robust_note(designs.get("robust"))
    return rows


def robust_note(d) -> str:
    """Why the robust row costs what it does: the nominal ``h2-of`` controller already robust
    (then robustness costs nothing), or what it broke at a payload vertex."""
    if d is None:
        return ""
    x = d.details
    if x.designed_for == "nominal car" and not x.weights_tightened:
        return ("the nominal h2-of controller is already robust (certified stable over the "
                "payload interval and within every limit at every vertex): robustness costs "
                "nothing here")
    why = x.tightened_because or []
    first = why[0].split(" — ")[0] if why else "its worst-vertex objective is not the lowest"
    return (f"the nominal h2-of controller is not robust here ({first}); kept: the LQG of the "
            f"{x.designed_for}"
            + (f", after raising the broken limit's weight {x.weights_tightened} "
               "times by 25 %" if x.weights_tightened else ""))


def _broken_limits(metrics: dict, car, c) -> dict:
    """Limit name → (value, limit) of the time-domain peaks that exceed the constraints."""
    strokes = [v for k, v in metrics.items() if k.startswith("stroke_peak")]
    out = {}
    if max(strokes) > c.stroke:
        out["stroke"] = (max(strokes), c.stroke)
    if metrics["tire_load_ratio_peak"] > c.tire_load_ratio:
        out["tire_load_ratio"] = (metrics["tire_load_ratio_peak"], c.tire_load_ratio)
    if metrics["force_peak_n"] > c.force:
        out["force"] = (metrics["force_peak_n"], c.force)
    return out


def nonlinear_check(sc: Scenario, designs: dict, methods, t, inputs, check, metrics: dict,
                    responses: dict, status: dict, progress=None, context=None) -> dict:
    """The nonlinear check (a stage of :func:`run_study` when the study has a semi-active method
    or ``[nonlinear] check = true``; #27): every loop again with the
    scenario's nonlinear elements (``[nonlinear]``: unilateral tire contact, bump stops, the
    actuators' force and rate limits) and the semi-active methods (``[semiactive]``:
    ``skyhook`` — the linear skyhook with gain ``c_sky`` —, ``groundhook``, ``add``,
    ``mixed-sh-add``, ``hybrid`` (``[semiactive.hybrid]``), ``clipped-<method>``) by
    :func:`ridebands.simulate_nonlinear`.

    Each loop gets a Monte Carlo of ``[nonlinear] n_runs`` realisations of the scenario's road
    (a_w, a_v, the probabilities of a wheel lift-off, a bump-stop contact and a saturated
    command over the run, the time fraction in saturation), beside its linear prediction.
    A semi-active method also gets its row of the study's table (``metrics``, ``responses``
    and ``status`` are completed in place): the realisation's metrics, its ensemble a_w and a_v
    as the "exact" values, and its status against the limits. A design's actuator model and
    sensor noise are not part of the nonlinear loop (its controller drives the force
    directly, from noise-free measurements).

    Parameters
    ----------
    sc : Scenario
    designs : dict
        Method → Design (linear designs; a ``clipped-<method>`` without its design gets one).
    methods : list of str
    t : ndarray
        The study's times, s.
    inputs : WheelInputs
        The shared road realisation.
    check : TimeDomainCheck
    metrics, responses, status : dict
        The study's tables, completed with the semi-active rows.
    progress : callable, optional
    context : DesignContext, optional
        The study's design context (a ``clipped-<method>`` without its design is designed on
        it; default: ``sc.design_context(check=check)``).

    Returns
    -------
    dict
        Controller → ``{"a_v", "a_w", "lift_off_probability", "bump_stop_probability",
        "saturation_fraction", …, "a_v_linear"}`` or None.
    """
    from . import semiactive, synthesis
    from .nonlinear_sim import simulate_nonlinear
    from .nonlinear_stats import nonlinear_statistics, probability_band

    car, nlt, sat = sc.vehicle, sc.nonlinear, sc.semiactive
    damper = sat.damper
    road = sc.random_inputs()
    axes = comfort.seat_axes(car)
    z, out = axes[0][0], {}
    t0 = time.perf_counter()

    def design_of(m):  # the design of clipped-<m> (made here when the study has none)
        if m in designs:
            return designs[m]
        ctx = sc.design_context(check=check) if context is None else context
        return synthesis.design(m, ctx)

    loops = {"passive": (None, nlt.elements())}
    for m, d in designs.items():
        try:
            loops[m] = (semiactive.force_law(d), nlt.elements(force_max=sc.constraints.force,
                                                              active=True))
        except ParameterTypeError:
            out[m] = None  # a scheduled or preview loop: no linear controller to run
    floor = damper.c_min if sat.floor is None else sat.floor
    semi = {"skyhook": lambda: semiactive.Skyhook(car, mode="linear", c_sky=sat.c_sky,
                                                  c_min=floor, c_max=damper.c_max),
            "groundhook": lambda: semiactive.Groundhook(car, c_min=damper.c_min,
                                                        c_max=damper.c_max),
            "add": lambda: semiactive.ADD(car, c_min=damper.c_min, c_max=damper.c_max),
            "mixed-sh-add": lambda: semiactive.MixedSHADD(car, alpha=sat.alpha,
                                                          c_min=damper.c_min,
                                                          c_max=damper.c_max),
            "hybrid": lambda: sat.hybrid_law(car)}
    for m in methods:
        if m in CONTROLLER_METHODS:
            continue
        try:
            law = semi[m]() if m in semi else semiactive.Clipped(
                semiactive.force_law(design_of(m[len("clipped-"):])))
        except (DesignError, ParameterError, ParameterTypeError) as e:
            status[m] = {"status": "failed", "message": str(e)}
            continue
        loops[m] = (law, nlt.elements(damper))
    cons = sc.constraints
    allowed = nlt.exceedance  # raised to the passive car's share below (passive runs first)
    for m, (law, el) in loops.items():
        try:
            st = nonlinear_statistics(car, t, road, n_runs=nlt.n_runs, law=law, elements=el)
            s = st.summary()
            s["limit_exceedance"] = st.exceedance(cons.stroke, cons.tire_load_ratio)
            s["limit_exceedance_band"] = list(probability_band(
                int(np.sum(st.exceeding(cons.stroke, cons.tire_load_ratio))), st.n_runs,
                st.confidence))
            if m == "passive":
                allowed = max(allowed, s["limit_exceedance"])
            s["limit_exceedance_allowed"] = allowed
        except SimulationError as e:  # e.g. a clipped unstable controller that diverges
            out[m] = None
            if m not in metrics:
                status[m] = {"status": "failed", "message": f"the nonlinear loop: {e}"}
            continue
        lin = metrics.get(m, {})
        s["a_v_linear"] = lin.get("a_v_exact")
        s["a_w_linear"] = lin.get("a_w_exact")
        s["elements"] = el.names()
        out[m] = s
        if m in metrics:
            continue
        # a semi-active row: the shared realisation, and its ensemble values as "exact"
        r = simulate_nonlinear(car, t, inputs, law=law, elements=el)
        y = {k: r.outputs[i] for i, k in enumerate(r.output_labels)}
        ex = {z: s["a_w"], "a_v": s["a_v"]}
        rot = {"phi_c_ddot": "pitch_w", "theta_c_ddot": "roll_w"}
        for o, _, _ in axes[1:]:
            ex[o] = s.get(rot[o])
        metrics[m] = controller_metrics(t, y, car, exact=ex)
        responses[m] = y
        broken = _broken_limits(metrics[m], car, sc.constraints)
        if s["limit_exceedance"] > allowed + 1e-12:  # judged over the Monte Carlo's runs
            broken["limit_exceedance"] = (s["limit_exceedance"], allowed)
        status[m] = {"status": "ok", "message": ""} if not broken else {
            "status": "breaks limits", "message": "on this scenario: " + ", ".join(
                f"{k} {v:.3g} > {lim:g}" for k, (v, lim) in broken.items()),
            "broken": {k: list(v) for k, v in broken.items()}}
    _say(progress, f"study: nonlinear check of {len(loops)} loops, {nlt.n_runs} realisations "
                   f"each ({', '.join(nlt.elements(damper).names())}) "
                   f"[{time.perf_counter() - t0:.1f} s]")
    return out
