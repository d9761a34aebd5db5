"""Nonlinear hardware around the linear car (layer 3): semi-active dampers, actuator force and
rate limits, bump stops and tire contact, as frozen, validated dataclasses (docs/reference.md §14).

Each element is off unless given; :class:`Nonlinearities` groups them (all off by default,
and then :func:`ridebands.simulate_nonlinear` equals :func:`ridebands.simulate`). Sign
conventions are the vehicles' (:mod:`ridebands.vehicles`): ``defl = z_body − z_wheel`` (> 0 in
rebound, < 0 in compression), the relative velocity ``v = ż_body − ż_wheel``, a suspension
force ``u`` positive pushing body and wheel apart, the dynamic tire load positive when the
contact force falls below its static value.

* :class:`SemiActiveDamper` — the damper of every corner becomes a controlled one: its force
  ``−c·v`` with ``c`` in [c_min, c_max] × the corner's passive damping, following its command
  through a first-order valve lag; ``compression_ratio`` scales ``c`` in compression
  (v < 0) for an asymmetric damper. Dissipative by construction: ``u·v <= 0``.
* :class:`ActuatorLimits` — a force actuator's force and rate limits (``inf``: none).
* :class:`BumpStop` — a spring of ``stiffness`` beyond a free stroke in compression and in
  rebound (measured from the static position).
* :class:`TireContact` — the tire pushes only: the total contact force ``F_static − L`` (L the
  dynamic load) is clipped at zero, so the wheel flies when L exceeds the static load.

Examples
--------
>>> nl = Nonlinearities(damper=SemiActiveDamper(0.2, 3.0, valve_hz=15.0),
...                     tire_contact=TireContact())
>>> nl.active, nl.names()
(True, ['semi-active damper', 'tire contact'])
>>> Nonlinearities().active
False
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .checks import check_bool, check_positive, check_real, renamed
from .config import from_table
from .errors import ParameterError, ParameterTypeError
from .vehicles import VehicleParameters

__all__ = ["SemiActiveDamper", "ActuatorLimits", "BumpStop", "TireContact", "Nonlinearities",
           "corner_damping"]


@renamed(car="vehicle")
def corner_damping(vehicle: VehicleParameters) -> np.ndarray:
    """The passive damping of every corner, N·s/m (the diagonal of the car's C_s).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar

    Examples
    --------
    >>> import ridebands as rb
    >>> corner_damping(rb.HalfCar()).tolist()
    [1050.0, 1110.0]
    """
    if not isinstance(vehicle, VehicleParameters):
        raise ParameterTypeError("vehicle", vehicle, "a ridebands QuarterCar, HalfCar or FullCar")
    return np.diag(vehicle.mechanics().Cs).astype(float).copy()


@dataclass(frozen=True)
class SemiActiveDamper:
    """A controlled damper at every corner (CDC valve or MR damper without its yield force).

    Parameters
    ----------
    c_min, c_max : float
        Range of the damping coefficient, as multiples of each corner's passive damping
        (0 <= c_min <= c_max; e.g. 0.2 and 3).
    valve_hz : float
        Bandwidth of the first-order valve lag between the command and the coefficient, Hz
        (``inf``: the coefficient follows its command at once). CDC valves: 10–20 Hz.
    compression_ratio : float
        Coefficient in compression (v < 0) relative to rebound (default 1: symmetric).

    Examples
    --------
    >>> d = SemiActiveDamper(0.2, 3.0, valve_hz=15.0)
    >>> import ridebands as rb
    >>> d.limits(rb.QuarterCar())
    (array([219.]), array([3285.]))
    >>> SemiActiveDamper(2.0, 1.0)
    Traceback (most recent call last):
    ...
    ridebands.errors.ParameterError: c_max = 1 is not allowed: a number >= c_min = 2
    """

    c_min: float = 0.2
    c_max: float = 3.0
    valve_hz: float = math.inf
    compression_ratio: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "c_min", check_positive("c_min", self.c_min, allow_zero=True))
        c_max = check_positive("c_max", self.c_max)
        if c_max < self.c_min:
            raise ParameterError("c_max", self.c_max, f"a number >= c_min = {self.c_min:g}")
        object.__setattr__(self, "c_max", c_max)
        v = check_real("valve_hz", self.valve_hz, allow_inf=True)
        if not v > 0:
            raise ParameterError("valve_hz", self.valve_hz, "a bandwidth > 0 Hz (inf: no lag)")
        object.__setattr__(self, "valve_hz", v)
        object.__setattr__(self, "compression_ratio",
                           check_positive("compression_ratio", self.compression_ratio))

    @renamed(car="vehicle")
    def limits(self, vehicle: VehicleParameters) -> tuple[np.ndarray, np.ndarray]:
        """(c_min, c_max) of every corner of ``vehicle``, N·s/m.

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        c = corner_damping(vehicle)
        return self.c_min * c, self.c_max * c

    def valve_factor(self, dt: float) -> float:
        """exp(−2π·valve_hz·dt): the share of the coefficient's error left after a step of dt
        s with the command held (0 without a lag).

        Parameters
        ----------
        dt : float
            Step, s.
        """
        return 0.0 if math.isinf(self.valve_hz) else math.exp(-2 * math.pi * self.valve_hz * dt)

    @classmethod
    def from_dict(cls, data, source: str = "semiactive"):
        """From a ``[semiactive]`` table (unknown keys are errors; ``valve_hz = "ideal"``:
        no lag)."""
        if isinstance(data, dict) and data.get("valve_hz") == "ideal":
            data = {**data, "valve_hz": math.inf}
        return from_table(cls, data, source)

    def to_dict(self) -> dict:
        """JSON-ready (an infinite bandwidth is ``"ideal"``)."""
        d = dataclasses.asdict(self)
        if math.isinf(d["valve_hz"]):
            d["valve_hz"] = "ideal"
        return d


@dataclass(frozen=True)
class ActuatorLimits:
    """Force and rate limits of force actuators (one per corner).

    Parameters
    ----------
    force_max : float
        abs(force) <= force_max, N (``inf``: none).
    rate_max : float
        abs(dforce/dt) <= rate_max, N/s (``inf``: none).

    Examples
    --------
    >>> ActuatorLimits(2500.0).rate_max
    inf
    """

    force_max: float = math.inf
    rate_max: float = math.inf

    def __post_init__(self):
        for name in ("force_max", "rate_max"):
            x = check_real(name, getattr(self, name), allow_inf=True)
            if not x > 0:
                raise ParameterError(name, getattr(self, name), "a limit > 0 (inf: none)")
            object.__setattr__(self, name, x)

    @property
    def active(self) -> bool:
        """Whether either limit is finite."""
        return math.isfinite(self.force_max) or math.isfinite(self.rate_max)


@dataclass(frozen=True)
class BumpStop:
    """A linear stop spring beyond a free stroke (the same at every corner).

    Parameters
    ----------
    stiffness : float
        Stop stiffness, N/m (typically 5–20 × the suspension spring).
    compression : float
        Free stroke in compression from the static position, m.
    rebound : float, optional
        Free stroke in rebound, m (default: the compression stroke).

    Examples
    --------
    >>> BumpStop(2e5, 0.05).rebound
    0.05
    """

    stiffness: float
    compression: float
    rebound: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "stiffness", check_positive("stiffness", self.stiffness))
        object.__setattr__(self, "compression", check_positive("compression",
                                                               self.compression))
        r = self.compression if self.rebound is None else check_positive("rebound",
                                                                         self.rebound)
        object.__setattr__(self, "rebound", r)

    def force(self, defl) -> np.ndarray:
        """The stop force u (N, positive pushing body and wheel apart) at deflections
        ``defl`` (m).

        Parameters
        ----------
        defl : array_like
            Suspension deflections, m.

        Examples
        --------
        >>> [round(f, 6) for f in BumpStop(1e5, 0.05).force([-0.06, 0.0, 0.07]).tolist()]
        [1000.0, 0.0, -2000.0]
        """
        d = np.asarray(defl, dtype=float)
        return 0.0 - self.stiffness * (np.maximum(d - self.rebound, 0.0)
                                       + np.minimum(d + self.compression, 0.0))


@dataclass(frozen=True)
class TireContact:
    """Unilateral tire contact: the road pushes the wheel, never pulls it.

    Parameters
    ----------
    enabled : bool
        Switch (default True; ``Nonlinearities()`` has none).

    Examples
    --------
    >>> TireContact().enabled
    True
    """

    enabled: bool = True

    def __post_init__(self):
        object.__setattr__(self, "enabled", check_bool("enabled", self.enabled))


@dataclass(frozen=True)
class Nonlinearities:
    """The nonlinear elements of a simulation (each None or off by default).

    Parameters
    ----------
    damper : SemiActiveDamper, optional
    actuator : ActuatorLimits, optional
        Limits of force actuators (for a force law).
    bump_stop : BumpStop, optional
    tire_contact : TireContact, optional

    Examples
    --------
    >>> Nonlinearities(bump_stop=BumpStop(1e5, 0.05)).names()
    ['bump stop']
    """

    damper: SemiActiveDamper | None = None
    actuator: ActuatorLimits | None = None
    bump_stop: BumpStop | None = None
    tire_contact: TireContact | None = None

    def __post_init__(self):
        for name, cls in (("damper", SemiActiveDamper), ("actuator", ActuatorLimits),
                          ("bump_stop", BumpStop), ("tire_contact", TireContact)):
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise ParameterTypeError(name, v, f"a ridebands {cls.__name__} or None")
        if self.damper is not None and self.actuator is not None:
            raise ParameterError("actuator", self.actuator, "None with a semi-active damper "
                                 "(its limits are c_min and c_max)")

    @property
    def contact(self) -> bool:
        """Whether the tire contact is unilateral."""
        return self.tire_contact is not None and self.tire_contact.enabled

    @property
    def active(self) -> bool:
        """Whether any element is on."""
        return bool(self.damper is not None or (self.actuator is not None
                                                and self.actuator.active)
                    or self.bump_stop is not None or self.contact)

    def names(self) -> list[str]:
        """The elements that are on, in words."""
        out = []
        if self.damper is not None:
            out.append("semi-active damper")
        if self.actuator is not None and self.actuator.active:
            out.append("actuator limits")
        if self.bump_stop is not None:
            out.append("bump stop")
        if self.contact:
            out.append("tire contact")
        return out
