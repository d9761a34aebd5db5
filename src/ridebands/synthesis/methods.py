"""One entry point for every design method (layer 6), used by the command line, the study
and the sweeps: ``design(method, car, constraints, ...)``."""

from __future__ import annotations

from ..checks import check_choice
from ..errors import ParameterError
from .designs import Design, design_ffhinf, design_hinf, design_lqr
from .passive import design_passive_opt
from .plants import Constraints
from .realistic import (
    REALISTIC_METHODS,
    design_h2,
    design_h2_of,
    design_hinf_of,
    design_robust,
)
from .scheduled import design_scheduled
from .verify import TimeDomainCheck

__all__ = ["METHODS", "IDEAL_METHODS", "design"]

#: the ideal state-feedback designs (every state measured, ideal actuators, no noise)
IDEAL_METHODS = ("lqr", "hinf", "ffhinf", "scheduled", "h2")
#: the design methods, in the order a study lists them
METHODS = ("passive-opt", "lqr", "hinf", "ffhinf", "scheduled") + REALISTIC_METHODS


def design(method: str, car, constraints: Constraints | None = None, *, band_hz=None,
           check: TimeDomainCheck | None = None, road="C", progress=None, actuator=None,
           sensors=None, payload=None, weights=None, speed: float = 20.0, motion=None,
           delay: str = "exact") -> Design:
    """Design ``method`` for a vehicle and its limits.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`: the ideal state feedback ``lqr``, ``hinf``, ``ffhinf``,
        ``scheduled`` and ``h2`` (comfort-weighted), the realistic ``h2-of``, ``hinf-of``,
        ``ffhinf-of`` and ``robust`` (:mod:`ridebands.synthesis.realistic`). LQR, the
        entire-band designs and the H2 designs report their in-band peak on ``band_hz``;
        FF-H∞ aims at it; the scheduled bank tracks its own band per speed on ``road``.
    car : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
    band_hz : (float, float), optional
        The design (FF-H∞) or report band, Hz (default 4–7 Hz).
    check : TimeDomainCheck, optional
        The case every limit is checked on in the time domain.
    road : str or ISORoad
        For the scheduled bank's bands and the realistic designs' road density.
    progress : callable, optional
    actuator, sensors, payload, weights : optional
        Realistic designs: :class:`~ridebands.synthesis.realistic.Actuator`,
        :class:`~ridebands.synthesis.realistic.Sensors`,
        :class:`~ridebands.synthesis.realistic.Payload`,
        :class:`~ridebands.synthesis.realistic.ComfortWeights`.
    speed : float
        Design speed of the H2 designs (and the noise scaling of the H∞ ones), m/s.
    motion : SpeedProfile, optional
        ``passive-opt`` only (required there): the speed history of its exact a_v.
    delay : {"exact", "pade"}
        ``passive-opt`` only: the rear-wheel delay of its exact a_v.

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> design("lqr", rb.QuarterCar()).method
    'lqr'
    >>> design("h2-of", rb.QuarterCar()).controller.input_labels
    ['acc_m', 'defl_m']
    """
    check_choice("method", method, METHODS)
    band = (4.0, 7.0) if band_hz is None else band_hz
    if method == "passive-opt":
        return design_passive_opt(car, constraints, road=road, motion=motion, check=check,
                                  delay=delay, report_band=band)
    if motion is not None or delay != "exact":
        raise ParameterError("motion" if motion is not None else "delay",
                             motion if motion is not None else delay,
                             f"not an option of {method!r} (only of 'passive-opt')")
    if method == "lqr":
        return design_lqr(car, constraints, report_band=band, check=check)
    if method == "hinf":
        return design_hinf(car, constraints, report_band=band, check=check)
    if method == "ffhinf":
        return design_ffhinf(car, constraints, band_hz=band, check=check)
    if method == "scheduled":
        return design_scheduled(car, constraints, road=road, check=check, progress=progress)
    common = {"report_band": band, "check": check, "speed": speed, "road": road,
              "weights": weights}
    if method == "h2":
        return design_h2(car, constraints, **common)
    real = {"actuator": actuator, "sensors": sensors, **common}
    if method == "h2-of":
        return design_h2_of(car, constraints, **real)
    if method == "hinf-of":
        return design_hinf_of(car, constraints, **real)
    if method == "ffhinf-of":
        return design_hinf_of(car, constraints, band_hz=band, **real)
    return design_robust(car, constraints, payload=payload, progress=progress, **real)
