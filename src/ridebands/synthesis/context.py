"""The design context (layer 6): everything a design method may read about the case it is
designed for — vehicle, limits, band, the time-domain check, road, hardware, design speed,
motion and weights — in one frozen object, built once per scenario by
:meth:`ridebands.Scenario.design_context` and handed to :func:`ridebands.synthesis.design`.

A method reads the fields it uses (the registry, :mod:`ridebands.synthesis.methods`, says
which); the others are the rest of the scenario, not options it ignores.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..checks import check_band, check_positive
from ..errors import ParameterError, ParameterTypeError
from ..vehicles import HalfCar, VehicleParameters
from ..vehicles.hardware import Actuator, Payload, Sensors
from .comfort_plants import ComfortWeights
from .plants import Constraints
from .verify import TimeDomainCheck

__all__ = ["DesignContext", "DEFAULT_BAND"]

#: the band of a context that names none, Hz
DEFAULT_BAND = (4.0, 7.0)


@dataclass(frozen=True)
class DesignContext:
    """The case a design is made for (module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
        Table 1's half car by default.
    constraints : Constraints
    band_hz : (float, float)
        The band the band designs aim at and the others report on, Hz.
    check : TimeDomainCheck, optional
        The case every limit is checked on in the time domain (None: no time-domain check).
    road : str or ISORoad
        The road of the scheduled bank's bands, the realistic designs' road density and
        ``passive-opt``'s exact statistics.
    actuator : Actuator
    sensors : Sensors
    payload : Payload
    speed : float
        Design speed of the comfort H2 designs (and the noise scaling of the H∞ ones), m/s.
    motion : SpeedProfile, optional
        The speed history (``passive-opt``'s exact a_v; required there).
    delay : {"exact", "pade"}
        The rear-wheel delay of ``passive-opt``'s exact a_v.
    speed_range : (float, float), optional
        The lowest and highest speed of the run, m/s (the preview bank's speeds).
    lqr_weights : dict, optional
        Weights of ``lqr`` and ``preview`` (:data:`ridebands.synthesis.DEFAULT_LQR_WEIGHTS`).
    comfort_weights : ComfortWeights, optional
        Weights of the comfort designs (``h2``, ``h2-of``, ``hinf-of``, ``ffhinf-of``,
        ``robust``).
    robust_refine : bool
        ``robust``'s ``refine`` (``[controllers] robust_refine``): the fixed-order controller
        optimised over the payload vertices beside the LQG candidates.

    Examples
    --------
    >>> import ridebands as rb
    >>> ctx = DesignContext(rb.QuarterCar(), speed=15.0)
    >>> ctx.band_hz, ctx.replace(speed=10.0).speed
    ((4.0, 7.0), 10.0)
    """

    vehicle: VehicleParameters = field(default_factory=HalfCar)
    constraints: Constraints = field(default_factory=Constraints)
    band_hz: tuple = DEFAULT_BAND
    check: TimeDomainCheck | None = None
    road: object = "C"
    actuator: Actuator = field(default_factory=Actuator)
    sensors: Sensors = field(default_factory=Sensors)
    payload: Payload = field(default_factory=Payload)
    speed: float = 20.0
    motion: object = None
    delay: str = "exact"
    speed_range: tuple | None = None
    lqr_weights: dict | None = None
    comfort_weights: object = None
    robust_refine: bool = False

    def __post_init__(self):
        vehicle = HalfCar() if self.vehicle is None else self.vehicle
        constraints = Constraints() if self.constraints is None else self.constraints
        object.__setattr__(self, "vehicle", vehicle)
        object.__setattr__(self, "constraints", constraints)
        for name, cls, what in (
                ("vehicle", VehicleParameters, "a QuarterCar, HalfCar or FullCar"),
                ("constraints", Constraints, "a ridebands.synthesis.Constraints"),
                ("actuator", Actuator, "a ridebands.synthesis.Actuator"),
                ("sensors", Sensors, "a ridebands.synthesis.Sensors"),
                ("payload", Payload, "a ridebands.synthesis.Payload")):
            if not isinstance(getattr(self, name), cls):
                raise ParameterTypeError(name, getattr(self, name), what)
        if self.check is not None and not isinstance(self.check, TimeDomainCheck):
            raise ParameterTypeError("check", self.check, "a ridebands.synthesis.TimeDomainCheck")
        if not isinstance(self.robust_refine, bool):
            raise ParameterTypeError("robust_refine", self.robust_refine, "True or False")
        if self.comfort_weights is not None and not isinstance(self.comfort_weights,
                                                                ComfortWeights):
            raise ParameterTypeError("comfort_weights", self.comfort_weights,
                                     "a ridebands.synthesis.ComfortWeights")
        if self.lqr_weights is not None and not isinstance(self.lqr_weights, dict):
            raise ParameterTypeError("lqr_weights", self.lqr_weights, "a dict of LQR weights")
        object.__setattr__(self, "band_hz", check_band("band_hz", self.band_hz, fmax=50.0))
        object.__setattr__(self, "speed", check_positive("speed", self.speed))
        if self.delay not in ("exact", "pade"):
            raise ParameterError("delay", self.delay, "'exact' or 'pade'")
        if self.speed_range is not None:
            lo, hi = (check_positive("speed_range", v) for v in self.speed_range)
            if hi < lo:
                raise ParameterError("speed_range", self.speed_range, "(lowest, highest) m/s")
            object.__setattr__(self, "speed_range", (lo, hi))

    def replace(self, **changes) -> DesignContext:
        """A copy with some fields changed (validated).

        Parameters
        ----------
        **changes
            Field = value.
        """
        names = {f.name for f in dataclasses.fields(self)}
        for k in changes:
            if k not in names:
                raise ParameterError(k, changes[k], "a DesignContext field: "
                                     + ", ".join(sorted(names)))
        return dataclasses.replace(self, **changes)

    def preview_speeds(self, n: int = 8) -> list[float]:
        """``n`` speeds from the lowest to the highest of the run (one when it does not
        change), m/s: the preview bank's design speeds.

        Parameters
        ----------
        n : int

        Examples
        --------
        >>> DesignContext(speed_range=(1.0, 3.0)).preview_speeds(3)
        [1.0, 2.0, 3.0]
        """
        if self.speed_range is None:
            raise ParameterError("speeds", None, "the preview bank's design speeds (m/s), or a "
                                 "context with the run's speed_range")
        import numpy as np

        lo, hi = self.speed_range
        return [float(v) for v in np.linspace(lo, hi, n)] if hi > lo * (1 + 1e-9) else [hi]

