"""One entry point for every design method (layer 6), used by the command line, the study
and the sweeps: ``design(method, car, constraints, ...)``."""

from __future__ import annotations

from ..checks import check_choice
from .designs import Design, design_ffhinf, design_hinf, design_lqr
from .plants import Constraints
from .scheduled import design_scheduled
from .verify import TimeDomainCheck

__all__ = ["METHODS", "design"]

#: the design methods, in the order a study lists them
METHODS = ("lqr", "hinf", "ffhinf", "scheduled")


def design(method: str, car, constraints: Constraints | None = None, *, band_hz=None,
           check: TimeDomainCheck | None = None, road="C", progress=None) -> Design:
    """Design ``method`` for a vehicle and its limits.

    Parameters
    ----------
    method : {"lqr", "hinf", "ffhinf", "scheduled"}
        LQR and EF-H∞ report their in-band peak on ``band_hz``; FF-H∞ aims at it; the
        scheduled bank tracks its own band per speed on ``road``.
    car : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
    band_hz : (float, float), optional
        The design (FF-H∞) or report band, Hz (default 4–7 Hz).
    check : TimeDomainCheck, optional
        The case every limit is checked on in the time domain.
    road : str or ISORoad
        For the scheduled bank's bands.
    progress : callable, optional

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> design("lqr", rb.QuarterCar()).method
    'lqr'
    """
    check_choice("method", method, METHODS)
    band = (4.0, 7.0) if band_hz is None else band_hz
    if method == "lqr":
        return design_lqr(car, constraints, report_band=band, check=check)
    if method == "hinf":
        return design_hinf(car, constraints, report_band=band, check=check)
    if method == "ffhinf":
        return design_ffhinf(car, constraints, band_hz=band, check=check)
    return design_scheduled(car, constraints, road=road, check=check, progress=progress)
