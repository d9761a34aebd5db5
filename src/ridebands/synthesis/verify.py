"""Verification of a vehicle design on the case the caller runs (layer 6): closed-loop
stability, frequency-domain figures against the passive car, energy-to-peak bounds, and the
hard limits in the time domain on the inputs the caller passes (its road, car, seed, motion
and delay) — the engine never builds a scenario itself.

A broken limit raises :class:`ridebands.LimitViolation` with every limit, the value reached
and the limit, so a caller can re-design (tighten) or report the design as failing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import control
import numpy as np

from ..errors import LimitViolation, ParameterTypeError
from ..excitation import WheelInputs
from ..vehicles import VehicleParameters, vehicle_model
from .norms import band_peak, hinf_norm, peak_gains
from .plants import Constraints, performance_outputs, road_velocity_inputs, tire_spring_load

__all__ = ["TimeDomainCheck", "Verification", "check_limits", "verify_design",
           "time_domain_peaks", "deflate_kinematic"]


@dataclass(frozen=True)
class Verification:
    """The figures of a design's closed loop, verified independently of its certificate
    (:func:`verify_design`); a field is None where it was not computed (no band, no
    time-domain check, a loop that broke a limit before its norms, a scheduled bank).

    Attributes
    ----------
    max_real_eig : float or None
        Max Re λ of the closed loop (the full car's kinematic mode set aside), 1/s.
    band_peak, band_peak_hz : float or None
        Peak gain of road velocity → first performance output on the band, and where, Hz
        (NaN without a band).
    passive_band_peak : float or None
        The passive car's on the same band.
    hinf : float or None
        H∞ norm of road velocity → first performance output.
    gramian_bound_ratio : mapping or None
        Limited signal → energy-to-peak bound / limit.
    stroke_peak_m, tire_load_ratio_peak, force_peak_n : float or None
        The limit peaks of the time-domain check.
    time_domain : str or None
        The case the limits were checked on (None: not checked in the time domain).
    broken : mapping or None
        Limit → (value reached, limit) of a design that breaks its limits there.

    Examples
    --------
    >>> v = Verification(max_real_eig=-1.0, hinf=2.0, time_domain="the road",
    ...                  stroke_peak_m=0.1, broken={"stroke": (0.1, 0.08)})
    >>> v.within_limits, v.to_dict()["broken"]
    (False, {'stroke': [0.1, 0.08]})
    """

    max_real_eig: float | None = None
    band_peak: float | None = None
    band_peak_hz: float | None = None
    passive_band_peak: float | None = None
    hinf: float | None = None
    gramian_bound_ratio: Mapping | None = None
    time_domain: str | None = None
    stroke_peak_m: float | None = None
    tire_load_ratio_peak: float | None = None
    force_peak_n: float | None = None
    broken: Mapping | None = None

    def __post_init__(self):
        for name in ("gramian_bound_ratio", "broken"):
            v = getattr(self, name)
            if v is not None:  # a copy (a plain dict: a Design is pickled to workers)
                object.__setattr__(self, name, dict(v))

    @property
    def within_limits(self) -> bool | None:
        """Whether the time-domain check held every limit (None: no check)."""
        if self.time_domain is None and not self.broken:
            return None
        return not self.broken

    def to_dict(self) -> dict:
        """The figures computed (``time_domain`` always), JSON-ready; the mapping of
        ``Design.verified``."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.name != "time_domain":
                continue
            if f.name == "broken":
                v = {k: list(x) for k, x in v.items()}
            elif isinstance(v, Mapping):
                v = dict(v)
            out[f.name] = v
        return out

    @classmethod
    def of_violation(cls, error: LimitViolation, check=None) -> Verification:
        """The figures of a design that broke a limit in the time-domain check: its peaks,
        the broken limits and the case.

        Parameters
        ----------
        error : LimitViolation
        check : TimeDomainCheck, optional

        Examples
        --------
        >>> e = LimitViolation("stroke", {"stroke": (0.1, 0.08)}, {"stroke_peak_m": 0.1})
        >>> Verification.of_violation(e).within_limits
        False
        """
        return cls(time_domain=check.label if check is not None else None, **error.peaks,
                   broken=error.broken)

    @classmethod
    def from_dict(cls, d: Mapping) -> Verification:
        """From :meth:`to_dict` (an unknown key is an error).

        Parameters
        ----------
        d : mapping

        Examples
        --------
        >>> Verification.from_dict({"hinf": 2.0, "time_domain": None}).hinf
        2.0
        """
        names = {f.name for f in fields(cls)}
        for k in d:
            if k not in names:
                raise ParameterTypeError(k, d[k], "a Verification field: " + ", ".join(names))
        kw = dict(d)
        if kw.get("broken") is not None:
            kw["broken"] = {k: tuple(v) for k, v in kw["broken"].items()}
        return cls(**kw)


@dataclass(frozen=True)
class TimeDomainCheck:
    """The inputs a design is checked against in the time domain.

    Parameters
    ----------
    inputs : WheelInputs
        The road the caller runs (its profile, motion, geometry and delay).
    timepts : array_like
        Evenly spaced times, s.
    label : str
        What the case is, for messages ("class E, seed 3, from rest at 2 m/s²").

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car, m = rb.HalfCar(), rb.ConstantSpeed(20.0)
    >>> w = rb.RandomInputs("D", m, car, seed=2).realise(2.0)
    >>> TimeDomainCheck(w, np.arange(0, 2.0, 1e-3), "class D at 20 m/s").label
    'class D at 20 m/s'
    """

    inputs: WheelInputs
    timepts: np.ndarray
    label: str = "the scenario"

    def __post_init__(self):
        if not isinstance(self.inputs, WheelInputs):
            raise ParameterTypeError("check.inputs", self.inputs, "a ridebands.WheelInputs")
        object.__setattr__(self, "timepts", np.asarray(self.timepts, dtype=float))


def check_limits(vehicle: VehicleParameters, constraints: Constraints, y: dict,
                 what: str) -> dict:
    """Peak stroke, tire-load ratio and force of time series ``y`` (defl_*, tire_*, u_*);
    :class:`ridebands.LimitViolation` naming every broken limit with its value.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints
    y : dict
        Signal name → samples.
    what : str
        The case, for the message.

    Returns
    -------
    dict
        ``stroke_peak_m``, ``tire_load_ratio_peak``, ``force_peak_n``.

    Examples
    --------
    >>> import numpy as np
    >>> from ridebands.vehicles import QuarterCar
    >>> from ridebands.synthesis.plants import Constraints
    >>> y = {"defl": np.array([0.01, -0.09]), "tire": np.array([0.0]), "u": np.array([0.0])}
    >>> check_limits(QuarterCar(), Constraints(), y, "passive")
    Traceback (most recent call last):
    ...
    ridebands.errors.LimitViolation: passive: stroke 0.09 m > 0.08 m
    """
    peaks = time_domain_peaks(vehicle, y)
    broken = {}
    if peaks["stroke_peak_m"] > constraints.stroke:
        broken["stroke"] = (peaks["stroke_peak_m"], constraints.stroke)
    if peaks["tire_load_ratio_peak"] > constraints.tire_load_ratio:
        broken["tire_load_ratio"] = (peaks["tire_load_ratio_peak"],
                                     constraints.tire_load_ratio)
    if peaks["force_peak_n"] > constraints.force:
        broken["force"] = (peaks["force_peak_n"], constraints.force)
    if broken:
        units = {"stroke": " m", "tire_load_ratio": "", "force": " N"}
        text = "; ".join(f"{k.replace('_', '-')} {v:.4g}{units[k]} > {lim:g}{units[k]}"
                         for k, (v, lim) in broken.items())
        raise LimitViolation(f"{what}: {text}", broken, peaks)
    return peaks


def time_domain_peaks(vehicle: VehicleParameters, y: dict) -> dict:
    """Peak stroke (m), tire-load ratio and force (N) over the corners of time series ``y``.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    y : dict
        Signal name → samples (forces absent: 0).

    Examples
    --------
    >>> import numpy as np
    >>> from ridebands.vehicles import QuarterCar
    >>> y = {"defl": np.array([0.01, -0.03]), "tire": np.array([500.0]), "u": np.array([-20.0])}
    >>> p = time_domain_peaks(QuarterCar(), y)
    >>> p["stroke_peak_m"], p["force_peak_n"]
    (0.03, 20.0)
    """
    suffix = [("_" + w if w else "") for w in vehicle.wheels.names]
    loads = vehicle.static_tire_loads
    stroke = max(float(np.max(np.abs(y[f"defl{s}"]))) for s in suffix)
    ratio = max(float(np.max(np.abs(y[f"tire{s}"]))) / L for s, L in zip(suffix, loads,
                                                                        strict=True))
    force = max((float(np.max(np.abs(y[f"u{s}"]))) for s in suffix if f"u{s}" in y),
                default=0.0)
    return {"stroke_peak_m": stroke, "tire_load_ratio_peak": ratio, "force_peak_n": force}


def deflate_kinematic(sys: control.StateSpace, eps: float = 0.5) -> control.StateSpace:
    """``sys`` with every eigenvalue at 0 moved to −eps (a spectral shift that leaves the
    transfer to any output that does not see the mode unchanged): the full car's warp mode,
    for norms and Gramians. Systems without a zero eigenvalue are returned as they are.

    Parameters
    ----------
    sys : control.StateSpace
    eps : float
        rad/s.

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.synthesis.norms import max_real_eig
    >>> sys = rb.full_car_model(road_input="velocity")   # the warp mode: λ = 0
    >>> abs(max_real_eig(sys.A)) < 1e-9, max_real_eig(deflate_kinematic(sys).A) < 0
    (True, True)
    """
    A = np.asarray(sys.A, dtype=float)
    if A.size == 0:
        return sys
    lam, V = np.linalg.eig(A)
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    zero = np.flatnonzero(np.abs(lam) <= 1e-9 * scale)
    if zero.size == 0:
        return sys
    W = np.linalg.inv(V)
    for i in zero:
        v, w = V[:, i].real, W[i].real
        A = A - eps * np.outer(v, w) / float(w @ v)
    out = control.ss(A, sys.B, sys.C, sys.D, states=sys.state_labels, inputs=sys.input_labels,
                     outputs=sys.output_labels, name=sys.name)
    if getattr(sys, "wheels", None) is not None:
        out.wheels = sys.wheels
    return out


def verify_design(cl: control.StateSpace, vehicle: VehicleParameters,
                  constraints: Constraints, *, band_hz=None, check: TimeDomainCheck | None = None,
                  simulate_fn=None) -> Verification:
    """Figures of a vehicle design's closed loop, independent of its certificate.

    Parameters
    ----------
    cl : control.StateSpace
        Closed loop with the road-velocity inputs, the vehicle's outputs and the forces.
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints
    band_hz : (float, float), optional
        Band of the in-band peak (of road velocity → first performance output).
    check : TimeDomainCheck, optional
        The case the limits are checked on in the time domain; without it the limits are
        only bounded by the Gramian (``time_domain`` is None).
    simulate_fn : callable, optional
        ``simulate_fn(check) -> dict`` of signals, for loops that are not LTI (a scheduled
        bank).

    Returns
    -------
    Verification
        ``max_real_eig``, ``band_peak``, ``band_peak_hz``, ``passive_band_peak``, ``hinf``,
        ``gramian_bound_ratio`` (per limited signal) and, with a check, the peaks and
        ``time_domain`` (its label).

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.synthesis import design
    >>> from ridebands.synthesis.plants import Constraints
    >>> car = rb.QuarterCar()
    >>> d = design("lqr", car, check=None)
    >>> v = verify_design(d.closed_loop, car, Constraints(), band_hz=(1.0, 3.0))
    >>> v.max_real_eig < 0, v.band_peak <= v.hinf
    (True, True)
    """
    from ..simulation import simulate

    ex = deflate_kinematic(cl)
    worst = float(np.max(np.linalg.eigvals(np.asarray(ex.A)).real))
    if worst > -constraints.margin * (1 - 1e-6):
        from ..errors import DesignError

        raise DesignError(f"closed loop not stable with the margin: max Re λ = {worst:.3g} 1/s "
                          f"(required <= {-constraints.margin:g})")
    perf = performance_outputs(vehicle)[0]
    w = road_velocity_inputs(vehicle)
    passive = deflate_kinematic(vehicle_model(vehicle, road_input="velocity"))
    out = {"max_real_eig": worst}
    if band_hz is not None:
        out["band_peak"], out["band_peak_hz"] = band_peak(ex, band_hz, inputs=w, outputs=[perf])
        out["passive_band_peak"], _ = band_peak(passive, band_hz, inputs=w, outputs=[perf])
    else:
        out["band_peak"] = out["band_peak_hz"] = out["passive_band_peak"] = math.nan
    out["hinf"] = hinf_norm(ex, inputs=w, outputs=[perf])
    lim = constraints.physical(vehicle)
    # the tire loads' bound on their spring part, as in the synthesis plants (with tire
    # damping the full load passes the road velocity through: no finite bound)
    spring = tire_spring_load(ex, vehicle)
    gains = peak_gains(spring, inputs=w, outputs=[k for k in lim if k in ex.output_labels])
    out["gramian_bound_ratio"] = {k: math.sqrt(constraints.energy) * g / lim[k]
                                  for k, g in gains.items()}
    out["time_domain"] = None
    if check is not None:
        if simulate_fn is not None:
            y = simulate_fn(check)
        else:
            # a closed loop may have modes far above the sampling rate (a fast estimator):
            # the product-form GL3 kernels integrate them exactly (no 10× rule needed)
            r = simulate(cl, check.timepts, check.inputs, gl3_form="product",
                         check_rate=False)
            lab = list(r.output_labels)
            y = {k: r.outputs[lab.index(k)] for k in lab}
        out.update(check_limits(vehicle, constraints, y,
                                f"time-domain check on {check.label}"))
        out["time_domain"] = check.label
    return Verification(**out)
