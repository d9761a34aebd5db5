"""The active-suspension designs of the vehicle family on the engine (layer 6): LQR/H2,
entire-frequency H∞ and finite-frequency H∞ state feedback with the hard limits, each a
verified :class:`Design`.

* :func:`design_lqr` — the H2-optimal full-information gain of weighted outputs (LQR),
  through :func:`ridebands.synthesis.h2syn`, cross-checked against ``control.lqr``;
* :func:`design_hinf` — entire-frequency H∞ of road velocity → z̈ with the limits: the best
  verified of the classic family (one Lyapunov matrix shared with the limits) and the dilated
  family with Q̂ = 0 (FF-H∞'s structure);
* :func:`design_ffhinf` — finite-frequency H∞ on a band (generalized KYP, real gain).

Every design is verified on the closed loop (:func:`ridebands.synthesis.verify_design`) and,
when the caller passes a :class:`TimeDomainCheck`, in the time domain on its case: a broken
limit tightens the synthesis' energy-to-peak bounds (they must then hold for a disturbance
energy E larger by 1/0.6, so the gain each limited output is allowed falls) and designs again,
at most twice — the worst-case energy bound is a proxy for the road, the time-domain run is
the judge — and a design still breaking a limit raises :class:`ridebands.LimitViolation`.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import ClassVar

import control
import numpy as np

from ..checks import check_band, check_search, check_weights, renamed
from ..errors import DesignError, LimitViolation, ParameterError, ParameterTypeError
from ..vehicles import HalfCar, VehicleParameters, vehicle_model
from .controller import lti_statistics, signals
from .details import DesignDetails, HinfDetails, LQRDetails, _json
from .engine import SynthesisInfo, h2syn, hinfsyn
from .plants import (
    Constraints,
    control_inputs,
    limit_outputs,
    performance_outputs,
    road_velocity_inputs,
    suspension_plant,
)
from .verify import TimeDomainCheck, Verification, verify_design

__all__ = ["Design", "design_lqr", "design_hinf", "design_ffhinf", "state_feedback_loop",
           "DEFAULT_LQR_WEIGHTS", "with_tightening"]

#: LQR weights on the normalised outputs (the first performance output has weight 1)
DEFAULT_LQR_WEIGHTS = {"pitch": 0.5, "roll": 0.5, "stroke": 1.0, "load": 1.0, "force": 0.1}


@dataclass
class Design:
    """A verified active-suspension design: a time-invariant
    :class:`~ridebands.synthesis.controller.Controller` (``simulate`` runs its
    ``closed_loop``, ``statistics`` are exact by PEM).

    Attributes
    ----------
    method : str
        "lqr", "hinf", "ffhinf", "scheduled", "h2-of", … .
    vehicle : QuarterCar, HalfCar or FullCar
    controller : control.StateSpace
        u = K·y: static on the states for state feedback (``K`` gives the matrix), dynamic
        on the measurements for output feedback.
    closed_loop : control.StateSpace
        Inputs: the road velocities (and the sensor noises of an output-feedback design);
        outputs: the vehicle's outputs and the forces; ``closed_loop.wheels``.
    bound : float
        The certified bound of the synthesis (γ for H∞ designs, the H2 norm for LQR).
    band_hz : tuple or None
        Band the design aims at (FF-H∞) or is reported on.
    info : SynthesisInfo or dict
        The engine's account of the synthesis (solver statuses, times, scaling).
    verification : Verification
        Figures of :func:`ridebands.synthesis.verify_design` (``verified``: the same as a
        read-only mapping, for one release).
    details : DesignDetails
        What the method adds, typed (:mod:`ridebands.synthesis.details`: the weights, the
        verified γ, the bank of a scheduled design …; ``extra``: the same as a read-only
        string-keyed mapping, deprecated).

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design_lqr(rb.QuarterCar())
    >>> d.K.shape, d.closed_loop.input_labels, d.verification.max_real_eig < 0
    ((1, 4), ['q_dot'], True)
    """

    method: str
    vehicle: VehicleParameters
    controller: control.StateSpace
    closed_loop: control.StateSpace
    bound: float
    band_hz: tuple | None
    info: SynthesisInfo | dict
    verification: Verification = field(default_factory=Verification)
    details: DesignDetails = field(default_factory=DesignDetails)

    #: the controller interface (:mod:`ridebands.synthesis.controller`)
    time_invariant: ClassVar[bool] = True
    structure: ClassVar[str] = "a linear time-invariant controller"
    statistics_method: ClassVar[str | None] = "pem"

    def __post_init__(self):
        if not isinstance(self.verification, Verification):
            raise ParameterTypeError("verification", self.verification,
                                     "a ridebands.synthesis.verify.Verification")
        if not isinstance(self.details, DesignDetails):
            raise ParameterTypeError("details", self.details,
                                     "a ridebands.synthesis.details.DesignDetails")

    @property
    def name(self) -> str:
        """The method (:attr:`method`): the controller interface's name."""
        return self.method

    def simulate(self, inputs, timepts) -> dict:
        """The closed loop on wheel inputs (PTIM, :func:`ridebands.simulate`).

        Parameters
        ----------
        inputs : WheelInputs
            With the sensor noise of an output-feedback design (``with_noise``).
        timepts : array_like
            Evenly spaced times, s.

        Returns
        -------
        dict
            Signal name → samples: the vehicle's outputs and the forces.
        """
        from ..simulation import simulate

        return signals(simulate(self.closed_loop, timepts, inputs, gl3_form="product",
                                check_rate=False))

    def statistics(self, scenario, timepts=None):
        """RMS(t) of the performance outputs and the ISO 2631-1 comfort values of the closed
        loop on the scenario's random road, exact by PEM with the sensor noise's share
        (:func:`ridebands.synthesis.controller.lti_statistics`).

        Parameters
        ----------
        scenario : Scenario
        timepts : array_like, optional
            Default every 0.02 s over the scenario's duration.

        Returns
        -------
        (RMSResult, dict)
        """
        return lti_statistics(self.closed_loop, scenario, timepts)

    def frozen_loop(self, v: float | None = None) -> control.StateSpace:
        """The LTI closed loop at speed ``v``: :attr:`closed_loop` (a time-invariant design
        does not depend on the speed).

        Parameters
        ----------
        v : float, optional
            Speed, m/s.
        """
        return self.closed_loop

    @property
    def verified(self):
        """:attr:`verification` as a read-only mapping (``Verification.to_dict()``): the
        string-keyed view of earlier versions, kept for one release."""
        return MappingProxyType(self.verification.to_dict())

    @property
    def extra(self):
        """Deprecated: :attr:`details` as the read-only string-keyed mapping of earlier
        versions (``DesignDetails.legacy()``), kept for one release."""
        warnings.warn("Design.extra is deprecated: use the typed fields of Design.details "
                      f"({type(self.details).__name__})", DeprecationWarning, stacklevel=2)
        return MappingProxyType(self.details.legacy())

    @property
    def K(self) -> np.ndarray | None:
        """The gain matrix of a static state-feedback design (rows: forces, columns: states),
        None for a dynamic controller."""
        if self.controller.nstates:
            return None
        return np.asarray(self.controller.D, dtype=float)

    @property
    def states(self) -> list:
        """Columns of :attr:`K` (the vehicle's velocity-form states)."""
        return list(self.controller.input_labels)

    @property
    def inputs(self) -> list:
        """Rows of :attr:`K` (the forces)."""
        return list(self.controller.output_labels)

    @property
    def solver(self) -> dict:
        """Solver name, status (as Clarabel gave it) and time."""
        info = self.info
        if isinstance(info, SynthesisInfo):
            return {"name": "CLARABEL", "status": info.status, "time_s": info.time_s}
        return dict(info)

    def gain(self, v: float | None = None) -> np.ndarray | None:
        """The gain (for a scheduled design, interpolated at speed v).

        Parameters
        ----------
        v : float, optional
            Speed, m/s.
        """
        return self.K

    def to_dict(self) -> dict:
        """The JSON interface of ``ridebands design --json``."""
        info = self.info.to_dict() if isinstance(self.info, SynthesisInfo) else dict(self.info)
        d = {"method": self.method, "vehicle": self.vehicle.kind,
             "band_hz": list(self.band_hz) if self.band_hz else None,
             "bound": float(self.bound),
             "controller": {"states": self.controller.nstates,
                            "inputs": list(self.controller.input_labels),
                            "outputs": list(self.controller.output_labels)},
             "verified": {k: _json(v) for k, v in self.verification.to_dict().items()},
             "solve_time_s": float(info.get("time_s", 0.0)),
             "solver": {"name": "CLARABEL", "status": info.get("status")},
             "synthesis": _json(info)}
        if self.K is not None:
            d.update({"states": self.states, "inputs": self.inputs, "K": self.K.tolist()})
        d.update(self.details.to_dict())
        return d

    def export(self, path, *, fs: float | None = None, method: str = "tustin") -> dict:
        """Write the controller (A, B, C, D, signal names, units, sample time) to a ``.mat``
        or ``.json`` file, with a discrete version at ``fs`` Hz whose closed loop is verified
        (:func:`ridebands.synthesis.export.export_controller`).

        Parameters
        ----------
        path : str or Path
        fs : float, optional
            Sampling rate of the discrete controller, Hz.
        method : str
            ``control.sample_system`` method of the controller.
        """
        from .export import export_controller

        return export_controller(self, path, fs=fs, method=method)


@renamed(car="vehicle")
def state_feedback_loop(vehicle: VehicleParameters, K, name: str = "closed_loop"
                        ) -> control.StateSpace:
    """The closed loop u = K·x of a vehicle with ``control.interconnect`` (names kept).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    K : array_like or control.StateSpace
        Static gain on the velocity-form states (forces × states).
    name : str

    Returns
    -------
    control.StateSpace
        Inputs: the road velocities; outputs: the vehicle's outputs and the forces.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> cl = state_feedback_loop(rb.HalfCar(), np.zeros((2, 8)))
    >>> cl.output_labels[-2:]
    ['u_f', 'u_r']
    """
    base = vehicle_model(vehicle, actuators=True, road_input="velocity")
    if isinstance(K, control.StateSpace) and K.nstates:
        return _dynamic_state_feedback_loop(vehicle, base, K, name)
    Kd = np.asarray(K.D if isinstance(K, control.StateSpace) else K, dtype=float)
    n = base.nstates
    u = control_inputs(vehicle)
    if Kd.shape != (len(u), n):
        raise ParameterError("K", f"shape {Kd.shape}", f"shape ({len(u)}, {n}): forces × states")
    with_states = control.ss(base.A, base.B, np.vstack([base.C, np.eye(n)]),
                             np.vstack([base.D, np.zeros((n, base.ninputs))]),
                             states=base.state_labels, inputs=base.input_labels,
                             outputs=list(base.output_labels) + [f"x_{s}" for s in
                                                                  base.state_labels],
                             name="car")
    gain = control.ss([], [], [], Kd, inputs=[f"x_{s}" for s in base.state_labels], outputs=u,
                      name="K")
    w = road_velocity_inputs(vehicle)
    cl = control.interconnect([with_states, gain], inputs=w,
                              outputs=list(base.output_labels) + u, name=name,
                              check_unused=False)
    nw = len(w)
    A_ref = np.asarray(base.A) + np.asarray(base.B)[:, nw:] @ Kd
    if not np.allclose(np.asarray(cl.A), A_ref, rtol=1e-9, atol=1e-9 * np.abs(A_ref).max()):
        raise DesignError("closed loop from control.interconnect disagrees with A + B2·K")
    cl.wheels = vehicle.wheels
    return cl


def _dynamic_state_feedback_loop(car, base, K, name):
    """u = K(s)·x for a dynamic controller on the states (a Youla design), by
    :func:`ridebands.synthesis.lft` on the vehicle with its states as measurements."""
    from .engine import lft

    n, u, w = base.nstates, control_inputs(car), road_velocity_inputs(car)
    if list(K.input_labels) != list(base.state_labels) or list(K.output_labels) != u:
        raise ParameterError("K", f"{list(K.input_labels)} → {list(K.output_labels)}",
                             f"a controller {list(base.state_labels)} → {u}")
    G = control.ss(base.A, base.B, np.vstack([base.C, np.eye(n)]),
                   np.vstack([base.D, np.zeros((n, base.ninputs))]), states=base.state_labels,
                   inputs=base.input_labels,
                   outputs=list(base.output_labels) + list(base.state_labels), name="car")
    cl = lft(G, K, n, len(u), name)
    # the forces as outputs: u = C_K·x_K + D_K·x of the loop's states
    nk = K.nstates
    Cu = np.hstack([np.asarray(K.D), np.asarray(K.C)])
    keep = list(range(len(base.output_labels)))
    C = np.vstack([np.asarray(cl.C)[keep], Cu])
    D = np.vstack([np.asarray(cl.D)[keep], np.zeros((len(u), len(w)))])
    if cl.nstates != n + nk:
        raise DesignError("the dynamic state-feedback loop has an unexpected order")
    out = control.ss(cl.A, cl.B, C, D, states=cl.state_labels, inputs=w,
                     outputs=list(base.output_labels) + u, name=name)
    out.wheels = car.wheels
    return out


def _youla_family(method, car, c, band, report_band, check, central=None):
    """The Youla (Q) parametrization's controller of the band H∞ objective under the same
    limits (:func:`ridebands.synthesis.performance_limit`, the dilated design as its central
    element), its balanced truncation when that is within 1 %."""
    from .limits import performance_limit

    P = suspension_plant(car, c)
    nu = len(control_inputs(car))
    lim = performance_limit(P, 0, nu, objective="hinf", outputs=performance_outputs(car)[:1],
                            constraints=c.limits(limit_outputs(car)), band_hz=band,
                            margin=c.margin, central=central, orders=(1, 2), lower=False,
                            name=f"K_{method}")
    K = lim.reduced if lim.reduced is not None else lim.controller
    value = lim.reduced_value if lim.reduced is not None else lim.limit_upper
    K = control.ss(K.A, K.B, K.C, K.D, inputs=list(P.state_labels),
                   outputs=control_inputs(car), name=f"K_{method}")
    info = {"status": "optimal", "time_s": lim.time_s, "family": "youla",
            "basis_size": lim.basis_size, "controller_order": K.nstates,
            "full_order": lim.controller.nstates}
    cl = state_feedback_loop(car, K, name=method)
    return finish_design(method, car, c, K, cl, value, report_band, info, check,
                         HinfDetails(gamma_verified=value, family="youla",
                                     controller_order=K.nstates))


def _vehicle(vehicle) -> VehicleParameters:
    vehicle = HalfCar() if vehicle is None else vehicle
    if not isinstance(vehicle, VehicleParameters):
        raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar or FullCar")
    return vehicle


def _constraints(c) -> Constraints:
    c = Constraints() if c is None else c
    if not isinstance(c, Constraints):
        raise ParameterTypeError("constraints", c, "a ridebands.synthesis.Constraints")
    return c


def with_tightening(design_once, constraints: Constraints, check, attempts: int = 3):
    """Run ``design_once(constraints)``; on a :class:`LimitViolation` in the time-domain
    check, tighten the limits — the energy E for which the energy-to-peak bounds must hold
    raised by 1/0.6 (a bound that holds for more energetic disturbances allows a smaller
    gain) — and design again (at most ``attempts`` designs). The last violation is raised
    with the last design attached (``e.design``).

    Parameters
    ----------
    design_once : callable
        ``design_once(constraints) -> Design``.
    constraints : Constraints
    check : TimeDomainCheck or None
    attempts : int

    Examples
    --------
    >>> import types
    >>> from ridebands.errors import LimitViolation
    >>> from ridebands.synthesis.plants import Constraints
    >>> from ridebands.synthesis.details import HinfDetails
    >>> seen = []
    >>> def once(c):
    ...     seen.append(c.energy)
    ...     if len(seen) == 1:
    ...         raise LimitViolation("too much stroke", broken={"stroke": 0.1})
    ...     return types.SimpleNamespace(details=HinfDetails())
    >>> d = with_tightening(once, Constraints(), check=object())
    >>> d.details.energy_tightened, round(seen[1] / seen[0], 3)
    (1, 1.667)
    """
    energy = constraints.energy
    last = None
    why = f"after tightening the energy bound {attempts - 1} times"
    for attempt in range(attempts):
        c = dataclasses.replace(constraints, energy=energy)
        try:
            d = design_once(c)
            d.details = d.details.replace(energy=energy, energy_tightened=attempt)
            return d
        except LimitViolation as e:
            last = e
            if check is None:
                raise
            energy /= 0.6  # more energy to hold the limits for: tighter
        except DesignError:
            if last is None:
                raise
            # the tighter bounds are infeasible: the broken design is the last word
            why = (f"the LMIs are infeasible once the energy bound is tightened {attempt} "
                   f"time{'s' if attempt > 1 else ''}")
            break
    limits = ", ".join(f"{k.replace('_', '-')} (reached {v:.3g}, limit {lim:g})"
                       for k, (v, lim) in last.broken.items())
    raise LimitViolation(f"{last} — {why}; relax {limits} or choose another design",
                         last.broken, last.peaks, design=last.design)


def _finish(method, car, c, K, info, band, check, bound, details):
    cl = state_feedback_loop(car, K, name=method)
    return finish_design(method, car, c, K, cl, bound, band, info, check, details)


def finish_design(method, car, c, K, cl, bound, band, info, check,
                  details: DesignDetails) -> Design:
    """The :class:`Design` of a closed loop, verified on ``check``; a broken limit raises the
    :class:`LimitViolation` with the design (its peaks in ``verification``)."""
    try:
        verification = verify_design(cl, car, c, band_hz=band, check=check)
    except LimitViolation as e:
        broken = Verification.of_violation(e, check)
        design = Design(method, car, K, cl, bound, band, info, broken, details)
        raise LimitViolation(str(e), e.broken, e.peaks, design=design) from None
    return Design(method, car, K, cl, bound, band, info, verification, details)


def _lqr_weight_table(weights: dict | None) -> dict:
    """:data:`DEFAULT_LQR_WEIGHTS` updated by ``weights`` (an unknown name is an error)."""
    return {**DEFAULT_LQR_WEIGHTS,
            **check_weights("lqr_weights", weights, tuple(DEFAULT_LQR_WEIGHTS))}


def _check(check):
    if check is not None and not isinstance(check, TimeDomainCheck):
        raise ParameterTypeError("check", check, "a ridebands.synthesis.TimeDomainCheck")
    return check


@renamed(car="vehicle", report_band="report_band_hz", weights="lqr_weights")
def design_lqr(vehicle: VehicleParameters | None = None, constraints: Constraints | None = None,
               *, lqr_weights: dict | None = None, report_band_hz=(4.0, 7.0),
               check: TimeDomainCheck | None = None) -> Design:
    """LQR/H2 state feedback through the engine's H2 LMI, cross-checked against
    ``control.lqr``.

    Performance output (the normalised outputs of :func:`suspension_plant` with weights):
    ``z = [z̈, ρ_φ·φ̈, ρ_θ·θ̈, ρ_s·stroke, ρ_t·load, ρ_u·force]``; the H2-optimal full-information
    gain is the LQR gain for Q = C1ᵀC1, R = D12ᵀD12, N = C1ᵀD12 whatever the disturbance.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
        Table 1's half car by default.
    constraints : Constraints, optional
        The limits that normalise the outputs (and are checked).
    lqr_weights : dict, optional
        ``pitch``, ``roll``, ``stroke``, ``load``, ``force`` (defaults
        :data:`DEFAULT_LQR_WEIGHTS`).
    report_band_hz : (float, float)
        Band of the reported in-band peak, Hz.
    check : TimeDomainCheck, optional
        The case the limits are checked on in the time domain.

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_lqr(rb.HalfCar())
    >>> d.info.family, d.details.lqr_relative_difference < 1e-3   # the engine's Riccati path
    ('riccati', True)
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    band = check_band("report_band_hz", report_band_hz)
    w = _lqr_weight_table(lqr_weights)

    def once(cc):
        P, rho = _weighted_plant(vehicle, cc, w)
        nu = len(control_inputs(vehicle))
        K, _, norm, info = h2syn(P, 0, nu, state_feedback=True, name="K_lqr")
        # an independent reference: python-control's Riccati solution (u = −K_lqr·x)
        A, B2 = np.asarray(P.A), np.asarray(P.B)[:, -nu:]
        C1 = np.asarray(P.C)
        D12 = np.asarray(P.D)[:, -nu:]
        K_lqr, _, _ = control.lqr(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12)
        rel = float(np.linalg.norm(K.D + K_lqr) / np.linalg.norm(K_lqr))
        if rel > 1e-3:
            raise DesignError(f"the H2 LMI gain differs from control.lqr by {rel:.2e} "
                              "(relative): the solver result is not trustworthy")
        return _finish("lqr", vehicle, cc, K, info, band, check, info.certificate,
                       LQRDetails(lqr_weights=w, lqr_relative_difference=rel, h2_norm=norm))

    try:
        return with_tightening(once, c, check)
    except LimitViolation:
        raise
    except DesignError as e:  # an extreme weight is the likelier cause: name it
        far = [f"lqr_weights.{k} = {v:g} ({v / DEFAULT_LQR_WEIGHTS[k]:.3g} × its default)"
               for k, v in w.items() if not 1e-2 <= v / DEFAULT_LQR_WEIGHTS[k] <= 1e2]
        if not far:
            raise
        raise DesignError(f"{e} — with {', '.join(far)}: a weight far from its default makes "
                          "the weighted plant ill-conditioned; bring it nearer") from None


def _weighted_plant(car, c, w):
    P = suspension_plant(car, c)
    perf = performance_outputs(car)
    rho = {"phi_c_ddot": w["pitch"], "theta_c_ddot": w["roll"]}
    scale = [1.0 if i == 0 else rho.get(p, 1.0) for i, p in enumerate(perf)]
    for name in limit_outputs(car):
        scale.append(w[name.split("_")[0]])
    # the LQR plant: every output weighted, the road velocities as disturbance (H2 = LQR)
    Pw = control.ss(P.A, P.B, np.asarray(P.C) * np.array(scale)[:, None],
                    np.asarray(P.D) * np.array(scale)[:, None], states=P.state_labels,
                    inputs=P.input_labels, outputs=P.output_labels, name="lqr_plant")
    return Pw, scale


def _sf_hinf(method, car, c, band, report_band, check, search, time_scale,
             family="dilated"):
    P = suspension_plant(car, c)
    nu = len(control_inputs(car))
    perf = performance_outputs(car)[:1]
    opts = {"search": search} if family == "dilated" else {}
    K, _, gamma, info = hinfsyn(P, 0, nu, band_hz=band, objective=perf,
                                constraints=c.limits(limit_outputs(car)),
                                state_feedback=True, margin=c.margin, family=family,
                                time_scale=time_scale, name=f"K_{method}", **opts)
    return _finish(method, car, c, K, info, report_band, check, info.certificate,
                   HinfDetails(gamma_verified=gamma, family=family))


def _best_of_families(method, car, c, check, families, key="hinf"):
    """Design with each LMI family (``families``: name → ``once(constraints, family)``) and
    keep the one with the lowest verified H∞ norm among those within the limits; the others'
    verified γ (or why they failed) are kept in ``details.families``. A family that fails
    is not hidden: if every one fails, the first family's error is raised."""
    results, errors = {}, {}
    for fam, once in families.items():
        try:
            results[fam] = with_tightening(lambda cc, once=once: once(cc), c, check)
        except (LimitViolation, DesignError) as e:
            errors[fam] = e
    if not results:
        raise next(iter(errors.values()))
    best = min(results, key=lambda f: getattr(results[f].verification, key))
    d = results[best]
    d.details = d.details.replace(families={
        **{f: {"gamma_verified": float(getattr(r.verification, key)), "bound": float(r.bound)}
           for f, r in results.items()},
        **{f: {"error": str(e)} for f, e in errors.items()}})
    return d


@renamed(car="vehicle", report_band="report_band_hz")
def design_hinf(vehicle: VehicleParameters | None = None, constraints: Constraints | None = None,
                *, report_band_hz=(4.0, 7.0), check: TimeDomainCheck | None = None,
                search: dict | None = None) -> Design:
    """Entire-frequency H∞ state feedback (road velocity → z̈) with the hard limits.

    Both LMI families are solved and the design with the lower verified norm within the
    limits is returned (``details.family``; ``details.families`` has both): on the default
    quarter car the classic family reaches the tire-hop invariant point √(k_t·m_u)/m_s
    (γ = 3.4894, the floor no controller passes) where the dilated one stops at 7.5, its
    shared slack tying the limits to the objective's normalisation; on the half car the
    classic family is also the better (4.02 against 4.25). The dilated family's scalar search
    is wider than FF-H∞'s (its real LMI is cheaper).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    report_band_hz : (float, float)
        Band of the reported in-band peak, Hz.
    check : TimeDomainCheck, optional
    search : dict, optional
        ``sigmas``, ``deltas``, ``budget`` of the scalar search (default 0.3, 1, 3 each and
        14 solves).

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_hinf(rb.QuarterCar())
    >>> bool(d.verification.hinf <= d.bound * 1.002)
    True
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    rb_ = check_band("report_band_hz", report_band_hz)
    search = {"sigmas": (0.3, 1.0, 3.0), "deltas": (0.3, 1.0, 3.0), "budget": 14,
              **check_search("search", search)}
    ws = 2 * math.pi * 5.0
    return _best_of_families("hinf", vehicle, c, check, {
        "classic": lambda cc: _sf_hinf("hinf", vehicle, cc, None, rb_, check, None, ws,
                                       family="classic"),
        "dilated": lambda cc: _sf_hinf("hinf", vehicle, cc, None, rb_, check, search, ws)})


@renamed(car="vehicle")
def design_ffhinf(vehicle: VehicleParameters | None = None, constraints: Constraints | None = None,
                  *, band_hz=(4.0, 7.0), check: TimeDomainCheck | None = None,
                  search: dict | None = None, family: str = "dilated") -> Design:
    """Finite-frequency H∞ state feedback on ``band_hz`` (generalized KYP, real gain) with the
    hard limits; σ and δ searched from a small grid by a pattern search.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    band_hz : (float, float)
        Design band, Hz.
    check : TimeDomainCheck, optional
    search : dict, optional
        ``sigmas``, ``deltas``, ``budget`` (default (1, 3), (1,), 8 solves).
    family : {"dilated", "best"}
        "dilated" (default): the static gain of the dilated LMIs. "best": also the
        Youla-parametrization design under the same limits with that gain as its central
        element (a dynamic state feedback, reduced by balanced truncation), the lower
        verified band peak kept (``details.family``, both in ``details.families``). Not
        the default: the Youla loop repeats the car's modes almost exactly (eigenvector
        condition ~1e10 on the paper case), which the study's exact statistics (PEM, modal)
        refuse.

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_ffhinf(rb.QuarterCar(), band_hz=(1.0, 3.0))
    >>> bool(d.verification.band_peak < d.verification.passive_band_peak)
    True
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    band = check_band("band_hz", band_hz, fmax=50.0)
    search = {"sigmas": (1.0, 3.0), "deltas": (1.0,), "budget": 8,
              **check_search("search", search)}
    if family not in ("best", "dilated"):
        raise ParameterError("family", family, "'best' or 'dilated'")
    dilated = with_tightening(lambda cc: _sf_hinf("ffhinf", vehicle, cc, band, band, check,
                                                  search, None), c, check)
    if family == "dilated":
        return dilated
    try:
        youla = with_tightening(lambda cc: _youla_family("ffhinf", vehicle, cc, band, band, check,
                                                         central=dilated.controller), c, check)
    except (DesignError, ParameterError, np.linalg.LinAlgError) as e:
        dilated.details = dilated.details.replace(
            family="dilated",
            families={"dilated": {"gamma_verified": float(dilated.verification.band_peak)},
                      "youla": {"error": str(e)}})
        return dilated
    best = youla if youla.verification.band_peak < dilated.verification.band_peak \
        else dilated
    best.details = best.details.replace(
        family="youla" if best is youla else "dilated",
        families={f: {"gamma_verified": float(d.verification.band_peak),
                      "controller_order": d.controller.nstates}
                  for f, d in (("dilated", dilated), ("youla", youla))})
    return best
