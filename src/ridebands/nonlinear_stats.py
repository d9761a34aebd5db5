"""Statistics of a nonlinear loop (layer 5): a Monte Carlo of
:func:`ridebands.simulate_nonlinear` — RMS(t) with its χ² confidence band, the ISO 2631-1
comfort values (a_w per axis, a_v, VDV) and the events a linear model cannot show: the
probabilities over the run of a wheel lift-off, of a bump-stop contact and of a saturated
command, and the time fraction in saturation — and the tuning of a law's gains on a fixed set
of realisations.

Examples
--------
>>> import numpy as np
>>> import ridebands as rb
>>> car = rb.QuarterCar()
>>> road = rb.RandomInputs("E", rb.ConstantSpeed(20.0), car, seed=2)
>>> nl = rb.Nonlinearities(tire_contact=rb.TireContact())
>>> s = nonlinear_statistics(car, np.arange(0, 2.0, 1e-3), road, n_runs=8, elements=nl)
>>> sorted(s.summary())[:3]
['a_v', 'a_w', 'airborne_fraction']
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from . import comfort
from .checks import check_int, check_real, renamed
from .errors import ParameterError, ParameterTypeError
from .excitation import RandomInputs
from .nonlinear_sim import simulate_nonlinear
from .stochastic import chi2_band

__all__ = ["NonlinearStatistics", "nonlinear_statistics", "tune_law", "probability_band"]


def probability_band(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Clopper–Pearson interval of a probability seen k times in n runs.

    Parameters
    ----------
    k, n : int
    confidence : float

    Examples
    --------
    >>> [round(x, 3) for x in probability_band(0, 100)]
    [0.0, 0.036]
    """
    import scipy.stats

    n = check_int("n", n, minimum=1)
    k = check_int("k", k, minimum=0, maximum=n)
    a = 1.0 - check_real("confidence", confidence, minimum=0.0, maximum=1.0)
    lo = 0.0 if k == 0 else float(scipy.stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(scipy.stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


@dataclass
class NonlinearStatistics:
    """A Monte Carlo of a nonlinear loop (see :func:`nonlinear_statistics`).

    Attributes
    ----------
    t : ndarray
        Times, s.
    rms, lower, upper : dict
        Output → ensemble RMS(t) and its χ² band.
    comfort : dict
        ``a_w`` (vertical, m/s²), the rotational axes' weighted RMS (``pitch_w``, ``roll_w``,
        rad/s² × factor), ``a_v`` and ``vdv`` (m/s^1.75; from the ensemble mean of ∫a_w⁴).
    peaks : dict
        ``stroke_peak_m`` and ``tire_load_ratio_peak`` (the largest over runs), and their
        means over runs.
    events : dict
        Per run arrays from :func:`ridebands.simulate_nonlinear`.
    n_runs, confidence : int, float
    info : dict
        The road seed.
    run_peaks : dict
        Per run (arrays (n_runs,)): ``stroke_m`` (the run's peak stroke) and
        ``tire_load_ratio`` (its peak abs(dynamic tire load) / static load; 1 when a wheel
        left the road) — what :meth:`exceedance` judges.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.QuarterCar()
    >>> road = rb.RandomInputs("C", rb.ConstantSpeed(20.0), car, seed=1)
    >>> s = nonlinear_statistics(car, np.arange(0, 1.0, 1e-3), road, n_runs=2)
    >>> s.probability("lift_off")
    0.0
    """

    t: np.ndarray
    rms: dict
    lower: dict
    upper: dict
    comfort: dict
    peaks: dict
    events: dict
    n_runs: int
    confidence: float
    info: dict = field(default_factory=dict)
    run_peaks: dict = field(default_factory=dict)

    def exceeding(self, stroke: float | None = None,
                  tire_load_ratio: float | None = None) -> np.ndarray:
        """Per run (bool (n_runs,)): whether the run broke a limit — its peak stroke above
        ``stroke``, its peak tire-load ratio at or above ``tire_load_ratio``, or (given a
        tire-load limit) a wheel that left the road.

        Parameters
        ----------
        stroke : float, optional
            Stroke limit, m.
        tire_load_ratio : float, optional
            Limit of abs(dynamic tire load) / static load (1: the wheel keeps the road).
        """
        out = np.zeros(self.n_runs, bool)
        if stroke is not None:
            out |= self.run_peaks["stroke_m"] > stroke
        if tire_load_ratio is not None:
            out |= self.run_peaks["tire_load_ratio"] >= tire_load_ratio
            out |= np.asarray(self.events["lift_off"], bool)
        return out

    def exceedance(self, stroke: float | None = None,
                   tire_load_ratio: float | None = None) -> float:
        """The share of runs that broke a limit (:meth:`exceeding`): the probability over the
        run that the stroke or the tire-load limit is exceeded (docs/nonlinear.md, "Within
        the limits").

        Parameters
        ----------
        stroke, tire_load_ratio : float, optional
            As :meth:`exceeding`.

        Examples
        --------
        >>> import numpy as np
        >>> import ridebands as rb
        >>> car = rb.QuarterCar()
        >>> road = rb.RandomInputs("F", rb.ConstantSpeed(25.0), car, seed=1)
        >>> s = nonlinear_statistics(car, np.arange(0, 1.0, 1e-3), road, n_runs=4,
        ...                          elements=rb.Nonlinearities(tire_contact=rb.TireContact()))
        >>> s.exceedance(tire_load_ratio=1.0) == s.probability("lift_off")
        True
        """
        return float(np.mean(self.exceeding(stroke, tire_load_ratio)))

    def probability(self, event: str) -> float:
        """The share of runs with ``event``.

        Parameters
        ----------
        event : {"lift_off", "bump_stop", "saturated"}
        """
        if event not in ("lift_off", "bump_stop", "saturated"):
            raise ParameterError("event", event, "'lift_off', 'bump_stop' or 'saturated'")
        return float(np.mean(self.events[event]))

    def summary(self) -> dict:
        """The figures of the study's ``nonlinear`` entry (probabilities over the run, with
        their Clopper–Pearson bands)."""
        out = {"a_v": self.comfort["a_v"], "a_w": self.comfort["a_w"],
               "vdv": self.comfort["vdv"],
               "lift_off_probability": self.probability("lift_off"),
               "bump_stop_probability": self.probability("bump_stop"),
               "saturation_probability": self.probability("saturated"),
               "saturation_fraction": float(np.mean(self.events["saturation_fraction"])),
               "airborne_fraction": float(np.mean(self.events["airborne_fraction"])),
               "n_runs": self.n_runs}
        for k in ("pitch_w", "roll_w"):
            if k in self.comfort:
                out[k] = self.comfort[k]
        out.update(self.peaks)
        for ev in ("lift_off", "bump_stop"):
            out[f"{ev}_probability_band"] = list(probability_band(
                int(np.sum(self.events[ev])), self.n_runs, self.confidence))
        return out


@renamed(car="vehicle")
def nonlinear_statistics(vehicle, timepts, road: RandomInputs, *, n_runs: int, law=None,
                         elements=None, confidence: float = 0.95, outputs=None,
                         chunk: int = 100) -> NonlinearStatistics:
    """Monte Carlo statistics of a car with nonlinear elements and a law.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    timepts : array_like
        Evenly spaced times from 0, s.
    road : RandomInputs
        Realisation j is the road of ``default_rng([seed, j])`` (the same roads for every
        law: a paired comparison).
    n_runs : int
        Realisations (>= 2).
    law, elements
        As :func:`ridebands.simulate_nonlinear`.
    confidence : float
        Of the RMS(t) and probability bands.
    outputs : list of str, optional
        Further outputs whose RMS(t) is wanted (the comfort axes, deflections and tire loads
        always are).
    chunk : int
        Runs simulated and weighted together (memory: the ISO weighting upsamples to 4 kHz).

    Returns
    -------
    NonlinearStatistics

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.HalfCar()
    >>> road = rb.RandomInputs("C", rb.ConstantSpeed(20.0), car, seed=1)
    >>> s = nonlinear_statistics(car, np.arange(0, 1.0, 1e-3), road, n_runs=4)
    >>> s.summary()["lift_off_probability"]
    0.0
    """
    if not isinstance(road, RandomInputs):
        raise ParameterTypeError("road", road, "a ridebands RandomInputs")
    n_runs = check_int("n_runs", n_runs, minimum=2)
    chunk = check_int("chunk", chunk, minimum=1)
    confidence = check_real("confidence", confidence)
    if not 0 < confidence < 1:
        raise ParameterError("confidence", confidence, "a probability in (0, 1)")
    axes = comfort.seat_axes(vehicle)
    suffix = [("_" + w if w else "") for w in vehicle.wheels.names]
    base = [o for o, _, _ in axes] + [f"defl{s}" for s in suffix] + [f"tire{s}" for s in suffix]
    names = base + [o for o in (outputs or []) if o not in base]
    t = np.asarray(timepts, dtype=float)
    fs = 1.0 / (t[1] - t[0])
    ms = None
    w2 = {o: 0.0 for o, _, _ in axes}
    w4 = 0.0
    stroke, ratio = [], []
    events: dict = {}
    static = np.asarray(vehicle.static_tire_loads, float)
    # the law's state (a dynamic controller) is reset by every simulation
    for first in range(0, n_runs, chunk):
        k = min(chunk, n_runs - first)
        r = simulate_nonlinear(vehicle, t, road, law=law, elements=elements, n_runs=k,
                               first=first, outputs=names)
        Y = r.y  # (p, k, T)
        part = np.einsum("prt,prt->pt", Y, Y)
        ms = part if ms is None else ms + part
        for i, (o, wname, fac) in enumerate(axes):
            wy = fac * comfort.weight(Y[names.index(o)], fs, wname)
            w2[o] += float(np.sum(wy ** 2))
            if i == 0:
                w4 += float(np.sum(wy ** 4))
        d = Y[[names.index(f"defl{s}") for s in suffix]]
        stroke.append(np.max(np.abs(d), axis=(0, 2)))
        L = Y[[names.index(f"tire{s}") for s in suffix]]
        ratio.append(np.max(np.abs(L) / static[:, None, None], axis=(0, 2)))
        for key, v in r.events.items():
            events.setdefault(key, []).append(np.asarray(v))
    events = {k: np.concatenate(v) for k, v in events.items()}
    ms = ms / n_runs
    rms = {nm: np.sqrt(ms[i]) for i, nm in enumerate(names)}
    lower, upper = chi2_band(rms, n_runs, confidence)
    T = t.size
    rot = {"phi_c_ddot": "pitch_w", "theta_c_ddot": "roll_w"}
    cvals = {}
    total = 0.0
    for j, (o, _, _) in enumerate(axes):
        val = math.sqrt(w2[o] / (n_runs * T))
        cvals["a_w" if j == 0 else rot[o]] = val
        total += val ** 2
    cvals["a_v"] = math.sqrt(total)
    cvals["vdv"] = (w4 / n_runs / fs) ** 0.25
    stroke, ratio = np.concatenate(stroke), np.concatenate(ratio)
    peaks = {"stroke_peak_m": float(stroke.max()), "stroke_peak_mean_m": float(stroke.mean()),
             "tire_load_ratio_peak": float(ratio.max()),
             "tire_load_ratio_peak_mean": float(ratio.mean())}
    return NonlinearStatistics(t, rms, lower, upper, cvals, peaks, events, n_runs, confidence,
                               info={"seed": road.seed},
                               run_peaks={"stroke_m": stroke, "tire_load_ratio": ratio})


@renamed(car="vehicle")
def tune_law(make, bounds: dict, vehicle, timepts, road: RandomInputs, *, n_runs: int = 8,
             elements=None, objective: str = "a_v", stroke: float | None = None,
             tire_load_ratio: float | None = None, exceedance: float = 0.05,
             x0: dict | None = None, maxiter: int = 40) -> dict:
    """Tune a law's gains for a comfort objective on a fixed set of realisations, within
    the limits (a penalty beyond them), by ``scipy.optimize`` (bounded scalar search for one
    gain, Nelder–Mead on the bounds' log scale for several).

    Within the limits means: the share of the runs that break a limit (a run's peak stroke
    above ``stroke``, its peak tire-load ratio at or above ``tire_load_ratio``, a wheel
    that leaves the road: :meth:`NonlinearStatistics.exceedance`) is at most
    ``exceedance``; and the (1 − exceedance)-quantile over the runs of
    max(peak stroke / stroke, peak ratio / tire_load_ratio) below 1 (the same criterion,
    continuous in the gains, for the search).

    Parameters
    ----------
    make : callable
        ``make(**gains) -> law``.
    bounds : dict
        Gain name → (low, high), both > 0.
    vehicle, timepts, road, elements
        As :func:`nonlinear_statistics`; the same ``n_runs`` realisations for every trial.
    n_runs : int
    objective : {"a_v", "a_w", "vdv"}
    stroke : float, optional
        Stroke limit, m.
    tire_load_ratio : float, optional
        Limit of a run's peak abs(dynamic tire load) / static load (1: the wheels keep the
        road).
    exceedance : float
        The largest share of runs allowed to break a limit (default 0.05; 0: none of the
        tuning's runs may).
    x0 : dict, optional
        Start (default: the geometric mean of the bounds).
    maxiter : int

    Returns
    -------
    dict
        ``gains``, ``value`` (the objective), ``summary`` (the statistics' summary, with
        ``limit_exceedance``: the share of the runs that broke a limit), ``evaluations``,
        ``feasible``.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.QuarterCar()
    >>> nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0))
    >>> road = rb.RandomInputs("C", rb.ConstantSpeed(20.0), car, seed=1)
    >>> r = tune_law(lambda c_sky: rb.semiactive.Skyhook(car, mode="linear", c_sky=c_sky),
    ...              {"c_sky": (0.5, 8.0)}, car, np.arange(0, 2.0, 1e-3), road, n_runs=2,
    ...              elements=nl, maxiter=6)
    >>> 0.5 <= r["gains"]["c_sky"] <= 8.0
    True
    """
    if not callable(make):
        raise ParameterTypeError("make", make, "a callable gains -> law")
    if not isinstance(bounds, dict) or not bounds:
        raise ParameterError("bounds", bounds, "a dict gain -> (low, high)")
    if objective not in ("a_v", "a_w", "vdv"):
        raise ParameterError("objective", objective, "'a_v', 'a_w' or 'vdv'")
    names = list(bounds)
    lo = np.array([float(bounds[k][0]) for k in names])
    hi = np.array([float(bounds[k][1]) for k in names])
    if not (np.all(lo > 0) and np.all(hi > lo)):
        raise ParameterError("bounds", bounds, "0 < low < high for every gain")
    p_ok = check_real("exceedance", exceedance, minimum=0.0, maximum=1.0)
    evals = []

    def run(g):
        gains = dict(zip(names, (float(v) for v in g), strict=True))
        st = nonlinear_statistics(vehicle, timepts, road, n_runs=n_runs, law=make(**gains),
                                  elements=elements)
        s = st.summary()
        share = st.exceedance(stroke, tire_load_ratio)
        s["limit_exceedance"] = share
        pen = 10.0 * max(0.0, share - p_ok)
        worst = np.zeros(st.n_runs)
        if stroke is not None:
            worst = np.maximum(worst, st.run_peaks["stroke_m"] / stroke)
        if tire_load_ratio is not None:
            worst = np.maximum(worst, st.run_peaks["tire_load_ratio"] / tire_load_ratio)
        q = float(np.quantile(worst, 1.0 - p_ok, method="lower"))
        if q >= 1.0:  # the share's search surface is flat between runs: this one is not
            pen += 10.0 * (q - 1.0) + 1e-3
        feasible = share <= p_ok + 1e-12
        val = s[objective] * (1.0 + pen)
        evals.append((gains, val, s, feasible))
        return val

    if len(names) == 1:
        scipy.optimize.minimize_scalar(lambda z: run([math.exp(z)]),
                                       bounds=(math.log(lo[0]), math.log(hi[0])),
                                       method="bounded",
                                       options={"maxiter": maxiter, "xatol": 0.02})
    else:
        start = np.sqrt(lo * hi) if x0 is None else np.array([x0[k] for k in names])
        scipy.optimize.minimize(lambda z: run(np.exp(np.clip(z, np.log(lo), np.log(hi)))),
                                np.log(start), method="Nelder-Mead",
                                options={"maxiter": maxiter, "xatol": 0.02, "fatol": 1e-4})
    best = min(evals, key=lambda e: e[1])
    return {"gains": best[0], "value": best[2][objective], "summary": best[2],
            "evaluations": len(evals), "feasible": best[3]}
