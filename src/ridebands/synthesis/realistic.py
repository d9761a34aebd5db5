"""Designs an engineer could build (layer 6): measured outputs with noise, actuator dynamics,
ISO 2631-1 comfort objectives and payload robustness, on the engine (docs/control.md,
"Realistic designs").

The hardware (:class:`Actuator`, :class:`Sensors`, :class:`Payload`,
:func:`physical_plant`) lives beside the vehicles (:mod:`ridebands.vehicles.hardware`), the
comfort plants and their weights in :mod:`ridebands.synthesis.comfort_plants`, the payload
certificates in :mod:`ridebands.synthesis.robustness`; all are re-exported here.

A broken limit in the time-domain check on the caller's case doubles the weight of its family
(at most twice) before the design is reported as failing.

**Designs** (each a :class:`~ridebands.synthesis.Design` with the controller as a
``control.StateSpace``):

* ``h2`` — comfort-weighted H2 *state* feedback, ideal actuator, no noise: the upper bound of
  what feedback can do on the comfort measure (a dynamic controller: the weights' states);
* ``h2-of`` — comfort-weighted H2 output feedback from the sensors, with the actuator;
* ``hinf-of`` / ``ffhinf-of`` — output-feedback H∞ on the body accelerations (entire band /
  the tracked DFD band) with the energy-to-peak limits of the state-feedback designs;
* ``robust`` — ``h2-of`` made robust over the payload: the LQG of the nominal car, of the
  interval's centre in 1/m and of each vertex, and the nominal LQG with loop transfer
  recovery (a fictitious input noise at four levels) are candidates; the one with the best
  worst-vertex H2 objective among those certified stable (with the margin) over the whole
  payload interval exactly, by the guardian map (:func:`payload_stability`), is kept (they
  are certified in the order of that objective until one is).
  Every vertex is verified (limits in the time domain, norms). The engine's robust V–K
  iteration (a common Lyapunov matrix) took 455 s on the half car and ended in a solver
  failure, and a common quadratic Lyapunov function (:func:`quadratic_stability`) was not
  found for loops the guardian map certifies: both are conservative where the exact test
  is not. ``refine=True`` then optimises a controller of the same order directly over the
  vertices (:mod:`~ridebands.synthesis.vertex_refine`), kept when it is certified, holds the
  limits and beats the LQG on the vertices' a_v (paper case: 0.571× against 0.677× at the
  worst vertex).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import control
import numpy as np

from ..checks import WEIGHT_RANGE, check_band, check_bool, check_callable, check_choice, renamed
from ..errors import DesignError, LimitViolation, ParameterTypeError
from ..excitation import SensorNoise
from ..parallel import map_processes
from ..vehicles import VehicleParameters
from ..vehicles.hardware import MAX_BANDWIDTH, Actuator, Payload, Sensors, physical_plant
from .comfort_plants import (
    ComfortWeights,
    _design_speed,
    _sf_comfort_controller,
    _sf_comfort_loop,
    band_weight,
    comfort_plant,
    hinf_plant,
    output_feedback_loop,
    road_velocity_density,
)
from .designs import Design, _check, _constraints, _vehicle, finish_design
from .details import H2Details, HinfDetails, RobustDetails
from .engine import h2syn, hinfsyn, lft
from .plants import Constraints, performance_outputs
from .robustness import payload_stability, quadratic_stability
from .verify import TimeDomainCheck, verify_design
from .vertex_refine import (
    MAXITER,
    limit_bounds,
    refine_controller,
    stationary_av,
    vertex_problem,
)

__all__ = ["Actuator", "Sensors", "Payload", "ComfortWeights", "physical_plant",
           "comfort_plant", "hinf_plant", "band_weight", "output_feedback_loop",
           "road_velocity_density", "design_h2", "design_h2_of", "design_hinf_of",
           "design_robust", "quadratic_stability", "payload_stability", "REALISTIC_METHODS",
           "MAX_BANDWIDTH"]

#: the realistic design methods
REALISTIC_METHODS = ("h2", "h2-of", "hinf-of", "ffhinf-of", "robust")


def _with_weight_tightening(once, weights: ComfortWeights, check, attempts: int = 3,
                            factor: float = 2.0):
    """Run ``once(weights)``; a broken limit in the time-domain check multiplies the weight of
    its family (stroke, tire load, force) by ``factor`` and designs again."""
    family = {"stroke": "stroke", "tire_load_ratio": "load", "force": "force"}
    wts = weights
    last, why = None, []
    for attempt in range(attempts):
        try:
            d = once(wts)
            d.details = d.details.replace(comfort_weights=wts, weights_tightened=attempt,
                                          tightened_because=why)
            return d
        except LimitViolation as e:
            last = e
            why.append(str(e))
            if check is None or attempt == attempts - 1:
                break
            wts = dataclasses.replace(wts, **{family[k]: min(factor * getattr(wts, family[k]),
                                                             WEIGHT_RANGE[1]) for k in e.broken})
    limits = ", ".join(f"{k.replace('_', '-')} (reached {v:.3g}, limit {lim:g})"
                       for k, (v, lim) in last.broken.items())
    how = "doubling" if factor == 2.0 else f"multiplying by {factor:g}"
    design = getattr(last, "design", None)
    if design is not None and design.details.comfort_weights is None:
        # the weights it was made with (its limit of performance)
        design.details = design.details.replace(comfort_weights=wts)
    raise LimitViolation(f"{last} — after {how} the weights of the broken limits "
                         f"{attempts - 1} times; relax {limits} or choose another design",
                         last.broken, last.peaks, design=design)


def _noisy_check(check: TimeDomainCheck | None, channels: dict):
    """The check with the sensors' noise attached (a seeded realisation when the caller's
    inputs carry none, or carry other sensors)."""
    if check is None or not channels:
        return check
    have = check.inputs.noise
    if have is not None and all(k in have.asd and abs(have.asd[k] - a) <= 1e-12 * a
                                for k, a in channels.items()):
        return check
    t = check.timepts
    noise = SensorNoise(channels, float(t[-1]), 1.0 / float(t[1] - t[0]),
                        seed=have.seed if have is not None else 0, t0=float(t[0]))
    return TimeDomainCheck(check.inputs.with_noise(noise), t, check.label)


def _options(actuator, sensors, weights, speed):
    actuator = Actuator() if actuator is None else actuator
    sensors = Sensors() if sensors is None else sensors
    weights = ComfortWeights() if weights is None else weights
    for name, v, cls in (("actuator", actuator, Actuator), ("sensors", sensors, Sensors),
                         ("comfort_weights", weights, ComfortWeights)):
        if not isinstance(v, cls):
            raise ParameterTypeError(name, v, f"a ridebands.synthesis.{cls.__name__}")
    return actuator, sensors, weights, _design_speed(speed)


@renamed(car="vehicle", report_band="report_band_hz", weights="comfort_weights")
def design_h2(vehicle: VehicleParameters | None = None, constraints: Constraints | None = None, *,
              comfort_weights: ComfortWeights | None = None, report_band_hz=(4.0, 7.0),
              check: TimeDomainCheck | None = None, speed: float = 20.0, road="C") -> Design:
    """``h2``: comfort-weighted H2 state feedback, ideal actuator, no noise — the upper bound
    of what feedback can do on the comfort measure (module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    comfort_weights : ComfortWeights, optional
    report_band_hz : (float, float)
        Band of the reported in-band peak, Hz.
    check : TimeDomainCheck, optional
    speed : float
        Design speed, m/s.
    road : str or ISORoad

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_h2(rb.QuarterCar())
    >>> d.controller.nstates, d.verification.max_real_eig < 0   # Wk's states
    (6, True)
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    band = check_band("report_band_hz", report_band_hz)
    _, _, comfort_weights, speed = _options(None, None, comfort_weights, speed)

    def once(wts):
        P, _, ncon, limits = comfort_plant(vehicle, c, actuator=Actuator(math.inf),
                                           comfort_weights=wts, speed=speed, road=road,
                                           state_feedback=True)
        Kx, _, norm, info = h2syn(P, 0, ncon, constraints=limits, state_feedback=True,
                                  margin=c.margin, name="K_h2")
        K = _sf_comfort_controller(P, Kx, vehicle)
        cl = _sf_comfort_loop(vehicle, K, "h2")
        return finish_design("h2", vehicle, c, K, cl, norm, band, info, check,
                             H2Details(design_speed=speed, h2_norm=norm))

    return _with_weight_tightening(once, comfort_weights, check)


@renamed(car="vehicle", report_band="report_band_hz", weights="comfort_weights")
def design_h2_of(vehicle: VehicleParameters | None = None, constraints: Constraints | None = None,
                 *, actuator: Actuator | None = None, sensors: Sensors | None = None,
                 comfort_weights: ComfortWeights | None = None, report_band_hz=(4.0, 7.0),
                 check: TimeDomainCheck | None = None, speed: float = 20.0,
                 road="C") -> Design:
    """``h2-of``: comfort-weighted H2 output feedback from the sensors, with the actuator and
    the H2 limits (the LQG optimum when no limit is active, :func:`h2syn`).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    actuator : Actuator, optional
    sensors : Sensors, optional
    comfort_weights : ComfortWeights, optional
    report_band_hz : (float, float)
    check : TimeDomainCheck, optional
        The case of the time-domain check; the sensors' noise is attached to it.
    speed : float
        Design speed, m/s.
    road : str or ISORoad

    Returns
    -------
    Design
        ``closed_loop`` inputs: road velocities and sensor noises.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_h2_of(rb.HalfCar())
    >>> d.controller.input_labels, d.controller.nstates
    (['acc_f_m', 'acc_r_m', 'defl_f_m', 'defl_r_m'], 20)
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    band = check_band("report_band_hz", report_band_hz)
    actuator, sensors, comfort_weights, speed = _options(actuator, sensors, comfort_weights, speed)
    check = _noisy_check(check, sensors.channels(vehicle))

    def once(wts):
        return _h2_of_once(vehicle, c, actuator, sensors, wts, speed, road, band, check, "h2-of")

    return _with_weight_tightening(once, comfort_weights, check)


def _shift_d22(P, nmeas, ncon):
    """P with D22 removed (the controller measures y − D22·u: it knows its own command) and
    the D22 taken out; an ideal force reaches the accelerometers directly."""
    D = np.array(P.D, dtype=float)  # a copy: P is left as it is
    D22 = D[-nmeas:, -ncon:].copy()
    if not np.any(D22):
        return P, None
    D[-nmeas:, -ncon:] = 0.0
    Q = control.ss(P.A, P.B, P.C, D, states=P.state_labels, inputs=P.input_labels,
                   outputs=P.output_labels, name=P.name)
    Q.wheels = getattr(P, "wheels", None)
    return Q, D22


def _unshift(K, D22):
    """u = K'·(y − D22·u) as a controller on y."""
    if D22 is None:
        return K
    F = control.ss([], [], [], D22, inputs=list(K.output_labels),
                   outputs=list(K.input_labels))
    out = control.feedback(K, F, sign=-1)
    return control.ss(out.A, out.B, out.C, out.D, states=out.nstates,
                      inputs=list(K.input_labels), outputs=list(K.output_labels),
                      name=K.name)


def _with_input_noise(P, nmeas, ncon, sigma):
    """P with a fictitious white disturbance of intensity σ² beside each command (loop
    transfer recovery, Doyle & Stein 1979): it enters the states and the measurements as the
    command does, so the Kalman filter learns to trust the model less where the payload
    changes it; it is kept out of the objective rows (the cost is of the real inputs)."""
    if sigma <= 0:
        return P
    B, D = np.asarray(P.B, dtype=float), np.asarray(P.D, dtype=float)
    nw = P.ninputs - ncon
    Bf = sigma * B[:, nw:]
    Df = np.zeros((P.noutputs, ncon))
    Df[-nmeas:] = sigma * D[-nmeas:, nw:]
    ins = list(P.input_labels)
    Q = control.ss(P.A, np.hstack([B[:, :nw], Bf, B[:, nw:]]), P.C,
                   np.hstack([D[:, :nw], Df, D[:, nw:]]), states=P.state_labels,
                   inputs=ins[:nw] + [f"ltr_{x}" for x in ins[nw:]] + ins[nw:],
                   outputs=P.output_labels, name=P.name)
    Q.wheels = getattr(P, "wheels", None)
    return Q


def _plant_of(car, c, actuator, sensors, wts, speed, road):
    """:func:`comfort_plant`, built once per process for the same arguments (the robust
    design's candidates and vertex checks ask for the same four plants over and over; every
    user of the result copies before changing it)."""
    args = (car, c, actuator, sensors, wts, speed, road)
    try:
        hash(args)
    except TypeError:  # an unhashable argument (a user's road class): no memo
        return comfort_plant(car, c, actuator=actuator, sensors=sensors, comfort_weights=wts,
                             speed=speed, road=road)
    return _plant_memo(*args)


@functools.lru_cache(maxsize=16)
def _plant_memo(car, c, actuator, sensors, wts, speed, road):
    return comfort_plant(car, c, actuator=actuator, sensors=sensors, comfort_weights=wts,
                         speed=speed, road=road)


def _h2_of_controller(car, c, actuator, sensors, wts, speed, road, method, ltr=0.0,
                      riccati=True):
    P, nmeas, ncon, limits = _plant_of(car, c, actuator, sensors, wts, speed, road)
    P = _with_input_noise(P, nmeas, ncon, ltr)
    P, D22 = _shift_d22(P, nmeas, ncon)
    K, _, norm, info = h2syn(P, nmeas, ncon, constraints=limits, margin=c.margin,
                             riccati=riccati, name=f"K_{method}")
    return _unshift(K, D22), norm, info


def _h2_of_once(car, c, actuator, sensors, wts, speed, road, band, check, method):
    K, norm, info = _h2_of_controller(car, c, actuator, sensors, wts, speed, road, method)
    cl = output_feedback_loop(car, K, actuator, sensors, method)
    return finish_design(method, car, c, K, cl, norm, band, info, check,
                         H2Details(design_speed=speed, h2_norm=norm, actuator=actuator,
                                   sensors=sensors))


def _comfort_norm(v, K, c, actuator, sensors, wts, speed, road):
    """The H2 objective of controller K on vehicle v's comfort plant."""
    P, nmeas, ncon, _ = _plant_of(v, c, actuator, sensors, wts, speed, road)
    cl = lft(P, K, nmeas, ncon)
    z = [o for o in cl.output_labels if not o.startswith("lim_")]
    from .norms import h2_norm

    return h2_norm(cl, outputs=z)


@renamed(car="vehicle", report_band="report_band_hz", weights="comfort_weights")
def design_hinf_of(vehicle: VehicleParameters | None = None,
                   constraints: Constraints | None = None, *, band_hz=None,
                   actuator: Actuator | None = None, sensors: Sensors | None = None,
                   comfort_weights: ComfortWeights | None = None, report_band_hz=(4.0, 7.0),
                   check: TimeDomainCheck | None = None, speed: float = 20.0,
                   road="C") -> Design:
    """``hinf-of`` (``band_hz=None``) and ``ffhinf-of`` (aimed at ``band_hz``): output-feedback
    H∞ of the road velocities and sensor noises to the body accelerations, with energy-to-peak
    limits (:func:`hinf_plant`), in the engine's classic family.

    ``ffhinf-of`` weights the objective by the band-pass :func:`band_weight`: the engine's
    exact finite-frequency output feedback (generalized KYP, the dilated family) took 187 s
    for one solve of the 10-state half car and ended "optimal_inaccurate" (docs/control.md),
    so the design aims at the band through the weight, and its in-band peak is verified
    exactly (Hamiltonian test on the band).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    band_hz : (float, float), optional
        The design band (FF-H∞).
    actuator, sensors, comfort_weights : optional
    report_band_hz : (float, float)
        Band of the reported in-band peak (the design band for FF-H∞).
    check : TimeDomainCheck, optional
    speed : float
        The speed that scales the noise against the road, m/s.
    road : str or ISORoad

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_hinf_of(rb.QuarterCar())
    >>> d.method, d.controller.nstates
    ('hinf-of', 5)
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    actuator, sensors, comfort_weights, speed = _options(actuator, sensors, comfort_weights, speed)
    method = "hinf-of" if band_hz is None else "ffhinf-of"
    band = check_band("band_hz", band_hz, fmax=50.0) if band_hz is not None else None
    rep = band if band is not None else check_band("report_band_hz", report_band_hz)
    check = _noisy_check(check, sensors.channels(vehicle))

    def once(cc):
        P, nmeas, ncon, limits = hinf_plant(vehicle, cc, actuator=actuator, sensors=sensors,
                                            comfort_weights=comfort_weights, speed=speed, road=road,
                                            band_hz=band)
        nobj = len(performance_outputs(vehicle))
        # an ideal force reaches the accelerometers directly (D22 ≠ 0): design on y − D22·u,
        # which the controller knows, and close that loop inside it (the same closed loop)
        P, D22 = _shift_d22(P, nmeas, ncon)
        K, _, gamma, info = hinfsyn(P, nmeas, ncon, objective=list(P.output_labels[:nobj]),
                                    constraints=limits, margin=cc.margin, family="classic",
                                    name=f"K_{method}")
        K = _unshift(K, D22)
        cl = output_feedback_loop(vehicle, K, actuator, sensors, method)
        return finish_design(method, vehicle, cc, K, cl, info.certificate, rep, info, check,
                             HinfDetails(gamma_verified=gamma, design_speed=speed,
                                         actuator=actuator, sensors=sensors))

    from .designs import with_tightening

    return with_tightening(once, c, check)



@renamed(car="vehicle", report_band="report_band_hz", weights="comfort_weights")
def design_robust(vehicle: VehicleParameters | None = None,
                  constraints: Constraints | None = None, *, payload: Payload | None = None,
                  actuator: Actuator | None = None, sensors: Sensors | None = None,
                  comfort_weights: ComfortWeights | None = None, report_band_hz=(4.0, 7.0),
                  check: TimeDomainCheck | None = None, speed: float = 20.0, road="C",
                  refine: bool = False, refine_rotations: str | None = None,
                  progress=None) -> Design:
    """``robust``: the comfort H2 output feedback made robust over the payload interval
    (module docstring): of the LQG controllers of the nominal car, the interval's centre in
    1/m and the two vertices, and with loop transfer recovery the nominal car (four levels)
    and each vertex (the two lightest), those certified
    stable over the whole interval by the guardian map, the best on its worst-vertex H2
    objective; every vertex passes the time-domain check.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    payload : Payload, optional
    actuator, sensors, comfort_weights : optional
    report_band_hz : (float, float)
    check : TimeDomainCheck, optional
    speed : float
    road : str or ISORoad
    refine : bool
        Then optimise a controller of the LQG's order directly over the two vertices
        (:func:`~ridebands.synthesis.vertex_refine.refine_controller`, warm-started from the
        nominal car's LQG): the worst vertex's stationary a_v at the design speed against its
        passive car, every limit row's H2 value at every vertex within a bound (0.95,
        lowered by 5 % for a family the time-domain check finds broken); kept when it is
        certified over the interval, holds every limit at every vertex and beats the LQG
        kept on that a_v (``details.refinement`` says what it gave). Some 10–20 s on the
        half car.
    refine_rotations : {"free", "lqg"}, optional
        With ``refine``: the body's pitch (and roll) enter only through a_v (``"free"``, the
        default: ISO 2631-1 weighs them by 0.40 and 0.63, and the a_v optimum may trade them
        for heave), or each stays at every vertex within the LQG kept's H2 value (``"lqg"``).
    progress : callable, optional

    Returns
    -------
    Design
        ``details`` (:class:`~ridebands.synthesis.details.RobustDetails`): ``vertices``, per
        vertex its sprung mass and verified figures; ``certificate``, how robustness was
        established; ``candidates``, what each candidate gave.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_robust(rb.QuarterCar())
    >>> d.details.certificate["kind"], len(d.details.vertices)
    ('guardian map (exact over the payload interval)', 2)
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    band = check_band("report_band_hz", report_band_hz)
    actuator, sensors, comfort_weights, speed = _options(actuator, sensors, comfort_weights, speed)
    payload = Payload() if payload is None else payload
    if not isinstance(payload, Payload):
        raise ParameterTypeError("payload", payload, "a ridebands.synthesis.Payload")
    refine = check_bool("refine", refine)
    check_callable("progress", progress)
    if refine_rotations is not None and not refine:
        raise ParameterTypeError("refine_rotations", refine_rotations,
                                 "None without refine=True (only the refinement uses it)")
    rotations = check_choice("refine_rotations", refine_rotations or "free", ("free", "lqg"))
    check = _noisy_check(check, sensors.channels(vehicle))
    verts = payload.vehicles(vehicle)

    def once(wts):
        # candidates: the LQG of the nominal car, of the payload interval's centre in 1/m
        # (the loop is affine in 1/m) and of each vertex; each certified exactly over the
        # interval (guardian map); the one with the best worst-vertex objective is kept
        s_mid = 2.0 / (1.0 / (1.0 - payload.mass) + 1.0 / (1.0 + payload.mass))
        mid = Payload(abs(s_mid - 1.0)).vehicles(vehicle)[0 if s_mid < 1 else 1] \
            if abs(s_mid - 1.0) > 1e-12 else vehicle
        cands = [("nominal car", vehicle, 0.0),
                 (f"sprung mass × {s_mid:.3f} (centre in 1/m)", mid, 0.0),
                 ("light vertex", verts[0], 0.0), ("heavy vertex", verts[1], 0.0)]
        # loop transfer recovery on the nominal car, and its two lightest levels on each
        # vertex (the heavy vertex's is the paper case's best: worst-vertex a_v 0.677× its
        # passive car against 0.697× for the nominal car's; benchmarks/README.md)
        cands += [(f"{name}, LTR input noise {f * c.force:g} N/√Hz", vc, f * c.force)
                  for name, vc, levels in (("nominal car", vehicle, _LTR),
                                           ("light vertex", verts[0], _LTR[:2]),
                                           ("heavy vertex", verts[1], _LTR[:2]))
                  for f in levels]
        # the candidates are independent: on worker processes (ridebands.parallel); then
        # certified in the order of their worst-vertex objective until one is (the same
        # choice as certifying all and keeping the best certified, without the guardian maps
        # of the candidates it beats)
        results = map_processes(_robust_candidate, [
            (vehicle, design_car, ltr, c, actuator, sensors, wts, comfort_weights, speed, road,
             verts)
            for _, design_car, ltr in cands])
        notes = [note for note, _ in results]
        # in the order of their worst-vertex objective, the first candidate certified stable
        # over the interval (guardian map) whose loop holds every limit at every vertex on
        # the scenario is kept (the nominal car's is the h2-of controller itself)
        best, first_break = None, None
        for i in sorted((i for i, (_, f) in enumerate(results) if f is not None),
                        key=lambda i: results[i][1][0]):
            worst, K, norm, info = results[i][1]
            if best is not None:
                notes[i] = (f"worst-vertex objective {worst:.4g} (not needed: a better "
                            "candidate holds)")
                continue
            cert = payload_stability(vehicle, K, actuator, sensors, payload, c.margin)
            if not cert["certified"]:
                notes[i] = cert["status"]
                continue
            rows, broken = _vertex_rows(vehicle, K, verts, actuator, sensors, c, band, check)
            if broken is not None:
                notes[i] = f"certified, but {broken}"
                first_break = first_break or broken
                continue
            notes[i] = f"certified and within the limits, worst-vertex objective {worst:.4g}"
            best = (worst, cands[i][0], K, norm, info, cert, rows)
        tried = [f"{label}: {note}" for (label, _, _), note in zip(cands, notes, strict=True)]
        if best is None:
            if first_break is not None:  # certified candidates break a limit: tighten
                raise first_break
            raise DesignError("robust: no candidate controller is stable over the payload "
                              f"(±{100 * payload.mass:g} %): " + "; ".join(tried)
                              + "; narrow the payload range")
        worst, label, K, norm, info, cert, vrows = best
        _say(progress, f"robust: the LQG of the {label} kept ({'; '.join(tried)})")
        cl = output_feedback_loop(vehicle, K, actuator, sensors, "robust")
        return finish_design(
            "robust", vehicle, c, K, cl, norm, band, info, check,
            RobustDetails(design_speed=speed, h2_norm=norm, worst_vertex_h2=worst,
                          designed_for=label, candidates=tried, actuator=actuator,
                          sensors=sensors, vertices=vrows, payload=payload,
                          certificate={"kind": "guardian map (exact over the payload "
                                               "interval)", **cert}))

    # a broken limit at a vertex raises its family's weight by 25 % a round (doubling
    # overshoots: on the paper case it made every LQG but the LTR ones unstable at a vertex)
    d = _with_weight_tightening(once, comfort_weights, check, attempts=6, factor=1.25)
    if not refine:
        return d
    return _refined(d, vehicle, verts, payload, c, actuator, sensors, comfort_weights, speed,
                    road, band, check, rotations, progress)


_FAMILY = {"stroke": "stroke", "tire_load_ratio": "load", "force": "force"}
def _refined(d, vehicle, verts, payload, c, actuator, sensors, wts, speed, road, band, check,
             rotations, progress):
    """``refine=True``: the fixed-order controller optimised over the vertices from the
    nominal LQG; the better of it and the LQG design ``d`` on the vertices' stationary a_v."""
    av = dataclasses.replace(wts, pitch=1.0, roll=1.0)  # the seat rows with the ISO factors
    plants = [_plant_of(v, c, actuator, sensors, av, speed, road) for v in verts]
    nmeas, ncon = plants[0][1], plants[0][2]
    obj = [f"{o}_w" for o in performance_outputs(vehicle)]
    # rotations="lqg": the body's rotations are limits too, at every vertex no worse than the
    # LQG kept (the a_v optimum alone trades pitch for heave on the paper case: pitch 0.84×
    # passive against the LQG's 0.43×, a_v 0.571× against 0.605× with the rotations held)
    turns = obj[1:] if rotations == "lqg" else []
    lim_names = [o for o in plants[0][0].output_labels if o.startswith("lim_")] + turns
    K0, _, _ = _h2_of_controller(vehicle, c, actuator, sensors, wts, speed, road, "robust",
                                 riccati="only")
    ratio0, passive = stationary_av(K0, verts, actuator, sensors, road, speed)
    probs = []
    for (P, *_), r in zip(plants, ratio0, strict=True):
        p = vertex_problem(P, nmeas, ncon, obj, lim_names)
        p.scale = p.values(*(np.asarray(x, dtype=float) for x in (K0.A, K0.B, K0.C)),
                           c.margin)[0][0] / r ** 2  # J/scale = the stationary a_v ratio²
        probs.append(p)
    models = [(np.asarray(P.A, float), np.asarray(P.B, float)[:, -ncon:],
               np.asarray(P.C, float)[-nmeas:]) for P, *_ in plants]
    inv = [1.0 / _mass_ratio(v, vehicle) for v in verts]
    theta = (inv[0] - 1.0) / (inv[0] - inv[1])  # the nominal car's place between the vertices
    # each vertex's bounds from K0's time-domain peaks against its H2 values (peak / H2 per
    # limit family), with a 2 % margin; a family still broken has its margin raised by 3 %
    margin = {"stroke": 0.98, "load": 0.98, "force": 0.98}
    note, rounds, tightened = "not run", [], set()
    kept = [dict(zip(p.limit_names, np.sqrt(p.values(*(np.asarray(x, dtype=float) for x in (
        d.controller.A, d.controller.B, d.controller.C)), 0.0)[0][1:]), strict=True))
        for p in probs]
    for _ in range(3):
        bounds = [{**limit_bounds(K0, p, v, c, band, check, margin, tightened, actuator,
                                  sensors), **{n: k[n] for n in turns}}
                  for p, v, k in zip(probs, verts, kept, strict=True)]
        # the vertices' loops kept 10 % beyond the margin: the optimum pushes an eigenvalue
        # of a vertex onto its bound, and the guardian map then finds the margin reached
        Kr, info = refine_controller(K0, probs, models, theta, bounds, 1.1 * c.margin,
                                     MAXITER)
        rounds.append({**info, "margins": dict(margin)})
        if Kr is None:
            note = "no point within the bounds met"
            break
        cert = payload_stability(vehicle, Kr, actuator, sensors, payload, c.margin)
        if not cert["certified"]:
            note = f"not certified over the interval: {cert['status']}"
            break
        rows, broken = _vertex_rows(vehicle, Kr, verts, actuator, sensors, c, band, check)
        if broken is None:
            note = None
            break
        note = f"certified, but {broken}"
        for k in broken.broken:
            margin[_FAMILY[k]] *= 0.97
            tightened.add(_FAMILY[k])
    lqg, _ = stationary_av(d.controller, verts, actuator, sensors, road, speed, passive)
    summary = {"lqg_worst_stationary_av": max(lqg), "rounds": rounds, "rotations": rotations}
    if note is None:
        ref, _ = stationary_av(Kr, verts, actuator, sensors, road, speed, passive)
        summary["worst_stationary_av"] = max(ref)
        if max(ref) >= max(lqg):
            note = f"worst-vertex a_v {max(ref):.4g}, not better than the LQG's {max(lqg):.4g}"
    label = "fixed-order refinement over the vertices of the nominal car's LQG"
    if note is None:
        norms = [_comfort_norm(v, Kr, c, actuator, sensors, wts, speed, road)
                 for v in [vehicle, *verts]]
        cl = output_feedback_loop(vehicle, Kr, actuator, sensors, "robust")
        try:
            out = finish_design(
                "robust", vehicle, c, Kr, cl, norms[0], band, d.info, check,
                d.details.replace(
                    h2_norm=norms[0], worst_vertex_h2=max(norms), designed_for=label,
                    candidates=[*d.details.candidates,
                                f"{label}: certified and within the limits, worst-vertex "
                                f"stationary a_v {max(ref):.4g} × passive (the LQG kept: "
                                f"{max(lqg):.4g})"],
                    vertices=rows, refinement=summary,
                    certificate={"kind": "guardian map (exact over the payload interval)",
                                 **cert}))
        except LimitViolation as e:
            note = f"the nominal car breaks a limit ({e})"
    summary["kept"] = note is None
    summary["note"] = note or "kept"
    if note is not None:
        d.details = d.details.replace(refinement=summary)
        _say(progress, f"robust: the refinement is not kept ({note})")
        return d
    _say(progress, f"robust: {label} kept (worst-vertex a_v {max(ref):.4g} against "
                   f"{max(lqg):.4g})")
    return out


def _vertex_rows(car, K, verts, actuator, sensors, c, band, check):
    """Each payload vertex's verified figures with controller K → (rows, None), or
    (rows so far, the LimitViolation naming the vertex) when one breaks a limit."""
    rows = []
    for i, v in enumerate(verts):
        loop = output_feedback_loop(v, K, actuator, sensors, f"robust_{i}")
        try:
            fig = verify_design(loop, v, c, band_hz=band, check=check)
        except LimitViolation as e:
            err = LimitViolation(f"payload vertex (sprung mass × {_mass_ratio(v, car):.2f}): "
                                 f"{e}", e.broken, e.peaks)
            return rows, err
        rows.append({"mass_ratio": _mass_ratio(v, car), **fig.to_dict()})
    return rows, None


_LTR = (0.01, 0.03, 0.1, 0.3)  #: LTR input-noise levels of the robust candidates (× force limit)


def _robust_candidate(args):
    """One robust candidate: its LQG by Riccati equations (designed with the weights ``wts``
    of this round) and its worst-vertex objective under the caller's weights ``base`` (the
    same measure in every round, so that candidates of rounds with tightened weights compare
    with the first) → (note, (worst, K, norm, info) or None); infinite when a vertex's loop
    is unstable."""
    car, design_car, ltr, c, actuator, sensors, wts, base, speed, road, verts = args
    try:
        # a candidate is one Riccati solve; one outside that path is dropped, not handed to
        # the LMIs (a full car's comfort plant would take many minutes)
        K, norm, info = _h2_of_controller(design_car, c, actuator, sensors, wts, speed, road,
                                          "robust", ltr, riccati="only")
    except DesignError as e:
        return str(e), None
    norms = [_comfort_norm(v, K, c, actuator, sensors, base, speed, road)
             for v in [car, *verts]]
    bad = [f"sprung mass × {_mass_ratio(v, car):.2f}" for v, x in zip([car, *verts], norms,
                                                                     strict=True)
           if not math.isfinite(x)]
    if bad:
        return "the loop is unstable at " + " and ".join(bad), None
    worst = max(norms)
    return f"worst-vertex objective {worst:.4g}", (worst, K, norm, info)


def _mass_ratio(v, car):
    f = "m_s" if car.kind == "quarter" else "m_c"
    return getattr(v, f) / getattr(car, f)


def _say(progress, line):
    if progress is not None:
        progress(line)
