"""``passive-opt``: the best passive suspension within the same limits (layer 6) — the honest
baseline an active design is judged against.

The dampers (and, on request, the springs) of the car are tuned to the lowest ISO 2631-1
point vibration total value a_v over the scenario, computed exactly by PEM
(:func:`ridebands.stochastic.comfort_value`), subject to the scenario's limits checked in the
time domain on its road realisation (stroke and tire-load ratio;
:func:`ridebands.synthesis.verify.check_limits`). The search is a bounded Nelder–Mead on the
logarithms of the factors (scipy.optimize; a few parameters: one per axle), a broken limit
penalised by its excess so that the optimiser comes back inside. The result is a
:class:`~ridebands.synthesis.designs.Design` whose vehicle is the tuned car and whose
closed loop is that car's model: it goes through the study like any other loop.

The a_v over the run depends very little on the PEM's time grid (it is the run's mean square,
an integral): the search uses 36 times (measured within 2e-4 of the study's 701-point value
on the paper case), the returned design's figures are recomputed on the caller's grid.
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np

from ..checks import check_positive, renamed
from ..errors import DesignError, LimitViolation, ParameterError, ParameterTypeError
from ..vehicles import FullCar, HalfCar, QuarterCar, VehicleParameters, vehicle_model
from .designs import Design, _constraints, _vehicle
from .details import PassiveOptDetails
from .plants import Constraints, control_inputs
from .verify import TimeDomainCheck, Verification, time_domain_peaks, verify_design

__all__ = ["design_passive_opt", "passive_parameters"]

_SAFETY = 0.998  #: the search holds each limit with this factor (the final check: 1)


def passive_parameters(vehicle: VehicleParameters, springs: bool = False) -> list[str]:
    """The fields ``passive-opt`` tunes: the dampers (``c_s``; ``c_f``, ``c_r``), and the
    springs too with ``springs=True``.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    springs : bool
        Include the springs.

    Examples
    --------
    >>> import ridebands as rb
    >>> passive_parameters(rb.HalfCar()), passive_parameters(rb.QuarterCar(), springs=True)
    (['c_f', 'c_r'], ['c_s', 'k_s'])
    """
    if isinstance(vehicle, QuarterCar):
        c, k = ["c_s"], ["k_s"]
    elif isinstance(vehicle, HalfCar | FullCar):
        c, k = ["c_f", "c_r"], ["k_f", "k_r"]
    else:
        raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar or FullCar")
    return c + (k if springs else [])


def _loop(car: VehicleParameters, name: str) -> control.StateSpace:
    """The passive car in the form of the designs' closed loops: road velocities in, the
    vehicle's outputs and (zero) forces out."""
    G = vehicle_model(car, road_input="velocity")
    u = control_inputs(car)
    C = np.vstack([np.asarray(G.C), np.zeros((len(u), G.nstates))])
    D = np.vstack([np.asarray(G.D), np.zeros((len(u), G.ninputs))])
    cl = control.ss(G.A, G.B, C, D, states=G.state_labels, inputs=G.input_labels,
                    outputs=list(G.output_labels) + u, name=name)
    cl.wheels = car.wheels
    return cl


@renamed(car="vehicle", report_band="report_band_hz")
def design_passive_opt(vehicle: VehicleParameters | None = None,
                       constraints: Constraints | None = None, *, road="C", motion=None,
                       check: TimeDomainCheck | None = None, delay: str = "exact",
                       springs: bool = False, bounds=(0.2, 5.0), report_band_hz=(4.0, 7.0),
                       timepts=None, max_evaluations: int = 40) -> Design:
    """The passive car with its dampers (and optionally springs) tuned to the lowest exact
    a_v within the limits (module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
        The car whose passive elements are the starting point (Table 1's half car).
    constraints : Constraints, optional
        Its stroke and tire-load limits are checked on ``check``.
    road : str or ISORoad
        The road of the exact statistics.
    motion : SpeedProfile
        The speed history of the exact statistics (required).
    check : TimeDomainCheck, optional
        The realisation the limits are checked on; without it the design is unconstrained.
    delay : {"exact", "pade"}
    springs : bool
        Tune the springs too (a spring also changes the static stroke and ride height, which
        the linear model does not see: off by default).
    bounds : (float, float)
        Each factor's range, × the car's value.
    report_band_hz : (float, float)
        Band of the reported in-band peak, Hz.
    timepts : array_like, optional
        Times of the final exact statistics (default: 36 over the check's duration, or 14 s).
    max_evaluations : int
        Budget of exact a_v evaluations of the search.

    Returns
    -------
    Design
        ``vehicle`` is the tuned car, ``bound`` its exact a_v, m/s²; ``details``
        (:class:`~ridebands.synthesis.details.PassiveOptDetails`): ``parameters`` (name →
        value), ``factors`` (× the starting car), ``a_v`` and ``a_v_start`` (exact, over the
        run), ``evaluations``.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_passive_opt(rb.QuarterCar(), motion=rb.ConstantSpeed(20.0),
    ...                        max_evaluations=20)
    >>> bool(d.details.a_v <= d.details.a_v_start)
    True
    """
    from scipy.optimize import minimize

    from ..comfort import seat_axes
    from ..stochastic import comfort_value

    vehicle, c = _vehicle(vehicle), _constraints(constraints)
    if motion is None:
        raise ParameterError("motion", None, "the speed history of the exact statistics "
                             "(a ridebands SpeedProfile)")
    if check is not None and not isinstance(check, TimeDomainCheck):
        raise ParameterTypeError("check", check, "a ridebands.synthesis.TimeDomainCheck")
    if not isinstance(springs, bool):
        raise ParameterTypeError("springs", springs, "True or False")
    lo, hi = (check_positive("bounds[0]", bounds[0]), check_positive("bounds[1]", bounds[1]))
    if not lo < 1.0 < hi:
        raise ParameterError("bounds", bounds, "(lo, hi) with lo < 1 < hi (× the car's value)")
    if not isinstance(max_evaluations, int) or isinstance(max_evaluations, bool) \
            or max_evaluations < 4:
        raise ParameterError("max_evaluations", max_evaluations, "a whole number >= 4")
    names = passive_parameters(vehicle, springs)
    start = np.array([getattr(vehicle, n) for n in names], dtype=float)
    if np.any(start <= 0):
        bad = names[int(np.argmin(start))]
        raise ParameterError(bad, getattr(vehicle, bad), "> 0 to be tuned (a factor of zero)")
    duration = float(check.timepts[-1]) if check is not None else 14.0
    t_search = np.linspace(0.0, duration, 36)
    axes = seat_axes(vehicle)

    def tuned(x):
        return dataclasses.replace(vehicle, **dict(zip(names, start * np.exp(x), strict=True)))

    def a_v(v, t):
        sys = vehicle_model(v, road_input="velocity")
        return float(comfort_value(sys, axes, road, motion, t, delay=delay)["a_v"])

    def excess(v):
        """How far the realisation's peaks pass the limits less a 0.2 % margin (the optimum
        sits on a limit; the margin keeps it on the right side of the final check)."""
        if check is None:
            return 0.0
        pk = time_domain_peaks(v, _response(v, check))
        return sum(max(0.0, pk[k] / (_SAFETY * lim) - 1.0) for k, lim in
                   (("stroke_peak_m", c.stroke), ("tire_load_ratio_peak", c.tire_load_ratio)))

    seen = {}

    def cost(x):
        x = np.clip(x, math.log(lo), math.log(hi))
        key = tuple(np.round(x, 12))
        if key not in seen:
            v = tuned(x)
            seen[key] = a_v(v, t_search) * (1.0 + 100.0 * excess(v))
        return seen[key]

    a0 = cost(np.zeros(len(names)))
    res = minimize(cost, np.zeros(len(names)), method="Nelder-Mead",
                   bounds=[(math.log(lo), math.log(hi))] * len(names),
                   options={"maxfev": max_evaluations, "xatol": 5e-3, "fatol": 1e-5,
                            "initial_simplex": np.vstack([np.zeros(len(names)),
                                                          0.3 * np.eye(len(names))])})
    x = np.clip(res.x, math.log(lo), math.log(hi))
    if cost(x) > a0:  # never worse than the car it started from
        x = np.zeros(len(names))
    best = tuned(x)
    if excess(best) > 0 and excess(vehicle) == 0:
        raise DesignError("passive-opt: the search ended outside the limits although the "
                          "starting car is inside them")
    cl = _loop(best, "passive-opt")
    t_final = np.linspace(0.0, duration, 36) if timepts is None else np.asarray(timepts)
    a_best = a_v(best, t_final)
    K = control.ss([], [], [], np.zeros((len(control_inputs(vehicle)), cl.nstates)),
                   inputs=[f"x_{s}" for s in cl.state_labels], outputs=control_inputs(vehicle),
                   name="K_passive_opt")
    info = {"status": "converged" if res.success else
            f"search budget used ({len(seen)} exact a_v evaluations; Nelder–Mead: "
            f"{res.message.rstrip('.').lower()})",
            "time_s": math.nan, "evaluations": len(seen)}
    details = PassiveOptDetails(
        parameters={n: float(getattr(best, n)) for n in names},
        factors={n: float(math.exp(v)) for n, v in zip(names, x, strict=True)},
        a_v=a_best, a_v_start=a_v(vehicle, t_final), evaluations=len(seen),
        springs_tuned=springs)
    try:
        verification = verify_design(cl, best, c, band_hz=report_band_hz, check=check)
    except LimitViolation as e:
        broken = Verification.of_violation(e, check)
        raise LimitViolation(str(e), e.broken, e.peaks, design=Design(
            "passive-opt", best, K, cl, a_best, report_band_hz, info, broken, details)) from None
    return Design("passive-opt", best, K, cl, a_best, report_band_hz, info, verification,
                  details)


def _response(v, check) -> dict:
    from ..simulation import simulate

    r = simulate(vehicle_model(v, road_input="velocity"), check.timepts, check.inputs)
    lab = list(r.output_labels)
    return {k: r.outputs[lab.index(k)] for k in lab}
