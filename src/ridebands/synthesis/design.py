"""One entry point for every design method (used by the CLI, the study and the sweeps)."""

from __future__ import annotations

from ..errors import ParameterError
from .hinf import design_ffhinf, design_hinf
from .lmi import Design
from .lqr import design_lqr
from .plant import Constraints
from .scheduled import design_scheduled

__all__ = ["METHODS", "design", "constraints_of"]

METHODS = ("lqr", "hinf", "ffhinf", "scheduled")


def constraints_of(scenario) -> Constraints:
    """The design limits of a scenario's ``[constraints]`` table."""
    return Constraints(**{k: scenario.constraints[k] for k in
                          ("stroke", "tire_load_ratio", "force")})


def design(method: str, scenario, band_hz, progress=None) -> Design:
    """Design ``method`` for a scenario's car and limits: LQR and EF-H∞ report on ``band_hz``,
    FF-H∞ aims at it, the scheduled bank tracks its own band per speed."""
    if method not in METHODS:
        raise ParameterError("method", method, "one of " + ", ".join(METHODS))
    car, c = scenario.vehicle, constraints_of(scenario)
    if method == "lqr":
        return design_lqr(car, c, report_band=band_hz)
    if method == "hinf":
        return design_hinf(car, c, report_band=band_hz)
    if method == "ffhinf":
        return design_ffhinf(car, c, band_hz=band_hz)
    return design_scheduled(car, c, scenario=scenario, progress=progress)
