"""How far a vehicle design is from the limit of performance of its own objective and limits
(layer 6; docs/control.md, "Limits of performance").

Each design method has an objective on a generalized plant — the plant it was synthesised on,
with the same limits — and :func:`~ridebands.synthesis.limits.performance_limit` brackets the
best any stabilising LTI controller can do there:

========== ==================================================== ==============================
method     objective (plant)                                    design's value
========== ==================================================== ==============================
lqr        H2 of the LQR-weighted outputs (``suspension_plant``  its H2 norm
           × the weights), state feedback, no limits
h2         comfort H2 (``comfort_plant``, ideal actuator), state its H2 norm
           feedback, its H2 limits
h2-of      comfort H2 (``comfort_plant`` with the actuator and   its H2 norm
           sensors), output feedback, its H2 limits
hinf       H∞ of road velocity → z̈ (``suspension_plant``),      verified H∞
           state feedback, the energy-to-peak limits
ffhinf     the same on the design band                          verified band peak
========== ==================================================== ==============================

The other methods (robust over vertex plants, the output-feedback H∞ designs on their
weighted plants, the scheduled and preview banks, passive-opt) have no single LTI objective
this module bounds: their entry says why. The design's own controller joins the Ritz basis
as its central element, so the upper bound is never above the design.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import ParameterError
from .designs import Design, _weighted_plant
from .limit_bounds import _lower_h2
from .limits import optimality, performance_limit
from .plants import Constraints, control_inputs, limit_outputs, performance_outputs
from .plants import suspension_plant as _suspension_plant
from .ritz import _split

__all__ = ["design_optimality", "BOUNDED_METHODS"]

_AT_OPTIMUM = 1e-6  #: a design within this of the lower bound is at the optimum (the
#: Riccati solutions' accuracy is ~1e-10 relative; the designs' verified norms ~1e-8)

#: the methods whose distance to the limit of performance is computed
BOUNDED_METHODS = ("lqr", "h2", "h2-of", "hinf", "ffhinf")


def design_optimality(design: Design, constraints: Constraints | None = None, *, road="C",
                      orders=(1, 2), lower: bool = True) -> dict:
    """The ``optimality`` entry of a design (module docstring):
    ``{"objective", "value", "limit_upper", "limit_lower", "gap", "gap_lower", "lower_kind",
    "basis_size", "settled", "time_s"}``, or ``{"objective": None, "reason": ...}`` for a
    method it does not bound.

    Parameters
    ----------
    design : Design
    constraints : Constraints, optional
        The limits the design was made with.
    road : str or ISORoad
        The road of a comfort plant (``h2``, ``h2-of``).
    orders : sequence of int
        Laguerre orders of the Ritz basis (the value's settling is reported).
    lower : bool
        Compute the lower bound.

    Returns
    -------
    dict

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.synthesis import design_hinf
    >>> o = design_optimality(design_hinf(rb.QuarterCar()))
    >>> round(o["limit_lower"], 4), bool(o["gap_lower"] < 1e-3)   # the invariant point
    (3.4894, True)
    """
    if not isinstance(design, Design):
        raise ParameterError("design", design, "a ridebands.synthesis.Design")
    c = Constraints() if constraints is None else constraints
    x = design.details
    if getattr(x, "energy", None) is not None:  # the limits as the design met them (a broken
        # limit in the time domain tightens the energy bound: the same limits are the tightened)
        c = dataclasses.replace(c, energy=x.energy)
    m, car = design.method, design.vehicle
    if m not in BOUNDED_METHODS:
        return {"objective": None, "reason": _REASONS.get(m, "no single LTI objective")}
    nu = len(control_inputs(car))
    kw = {"margin": c.margin, "orders": tuple(orders), "lower": lower}
    if m == "lqr":
        P, _ = _weighted_plant(car, c, x.lqr_weights)
        args = (P, 0, nu, "h2", list(P.output_labels), (), None, x.h2_norm)
    elif m in ("hinf", "ffhinf"):
        P = _suspension_plant(car, c)
        args = (P, 0, nu, "hinf", performance_outputs(car)[:1], c.limits(limit_outputs(car)),
                design.band_hz if m == "ffhinf" else None,
                design.verification.band_peak if m == "ffhinf" else design.verification.hinf)
    else:
        from . import realistic as rl

        wts, speed = x.comfort_weights, x.design_speed
        if m == "h2":
            P, _, ncon, limits = rl.comfort_plant(car, c, actuator=rl.Actuator(math.inf),
                                                  comfort_weights=wts, speed=speed, road=road,
                                                  state_feedback=True)
            args = (P, 0, ncon, "h2", None, limits, None, x.h2_norm)
        else:
            P, nmeas, ncon, limits = rl.comfort_plant(car, c, actuator=x.actuator,
                                                      sensors=x.sensors,
                                                      comfort_weights=wts, speed=speed,
                                                      road=road)
            if np.any(np.asarray(P.D)[-nmeas:, -ncon:]):
                return {"objective": "h2", "value": x.h2_norm,
                        "reason": "the plant has D22 ≠ 0 (an ideal actuator seen by the "
                                  "accelerometers): not bounded in this version"}
            args = (P, nmeas, ncon, "h2", None, limits, None, x.h2_norm)
    P, nmeas, ncon, objective, outputs, limits, band, value = args
    if objective == "h2" and lower:
        # the Riccati (or Lagrangian) optimum first: a design that reaches it is optimal,
        # and is itself the verified controller of the upper bound
        t0 = time.perf_counter()
        pr, obj, _, _, nz, nw, sf, _ = _split(P, nmeas, ncon, outputs, limits, None)
        lo, kind = _lower_h2(P, nmeas, ncon, obj, limits, sf, nz, nw)
        if lo > 0 and value <= lo * (1 + _AT_OPTIMUM):
            return {"objective": "h2", "value": value, "limit_upper": value,
                    "limit_lower": lo, "gap": 0.0, "gap_lower": value / lo - 1,
                    "lower_kind": kind, "upper_kind": "the design (it reaches the lower "
                    "bound)", "basis_size": None, "settled": True,
                    "time_s": time.perf_counter() - t0, "band_hz": None}
    lim = performance_limit(P, nmeas, ncon, objective=objective, outputs=outputs,
                            constraints=limits, band_hz=band, central=design.controller
                            if design.controller.ninputs == (nmeas or P.nstates) else None,
                            **kw)
    out = optimality(value, lim)
    out.update({"lower_kind": lim.lower_kind, "upper_kind": "Ritz (Youla) controller, "
                f"{lim.basis_size} basis functions", "basis_size": lim.basis_size,
                "settled": lim.settled, "time_s": lim.time_s,
                "band_hz": list(lim.band_hz) if lim.band_hz else None})
    if out["limit_lower"] is not None and out["limit_lower"] <= 0:
        out["limit_lower"] = None  # the trivial bound says nothing
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in out.items()}


_REASONS = {
    "robust": "a controller for every payload vertex at once (its worst vertex is the "
              "measure; the limit of one LTI plant does not bound it)",
    "hinf-of": "output-feedback H∞ on its noise-weighted plant (not bounded in this version)",
    "ffhinf-of": "output-feedback band H∞ on its noise-weighted plant (not bounded in this "
                 "version)",
    "scheduled": "a speed-scheduled bank (time-varying): no single LTI objective",
    "preview": "preview uses the road ahead (not causal in the plant's road input)",
    "passive-opt": "a passive car (its a_v is the baseline, not a controller's objective)",
}

