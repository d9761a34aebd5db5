"""The 2-DOF quarter car of every suspension textbook as a ``control.StateSpace``.

Equations (docs/reference.md §11), body z_s, wheel z_u, road q, actuator force u between them
(positive pushing them apart):

    m_s·z̈_s = −k_s·(z_s − z_u) − c_s·(ż_s − ż_u) + u
    m_u·z̈_u =  k_s·(z_s − z_u) + c_s·(ż_s − ż_u) − k_t·(z_u − q) − c_t·(ż_u − q̇) − u

Displacement form: states ``z_s, z_s_dot, z_u, z_u_dot``, input ``q`` (needs c_t = 0: the
tire damping force needs q̇). Velocity form: states ``defl, tire_defl, z_s_dot, z_u_dot``,
input ``q_dot``. Outputs ``z_s_ddot`` (m/s²), ``defl = z_s − z_u`` (m) and the dynamic tire
load ``tire = k_t·(z_u − q) + c_t·(ż_u − q̇)`` (N, positive when the contact force drops).

Invariant points (any force between the masses; tested in closed form): the body
acceleration at the tire-hop frequency ω = sqrt(k_t/m_u) and the suspension deflection at the
rattle-space frequency ω = sqrt(k_t/(m_s + m_u)) do not depend on the controller (c_t = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from ..checks import renamed
from ..errors import ParameterTypeError
from ._base import G, RoadInput, VehicleParameters, Wheels, _Mechanics, assemble

__all__ = ["QuarterCar", "quarter_car_model", "invariant_points"]


@dataclass(frozen=True)
class QuarterCar(VehicleParameters):
    """Quarter-car parameters, SI units.

    The defaults are the quarter car of Sun, Gao & Kaynak, "Finite frequency H∞ control for
    vehicle active suspension systems", IEEE TCST 19(2), 2011 (also Gao, Lam & Wang 2006),
    the benchmark of the LMI suspension literature.

    Parameters
    ----------
    m_s : float
        Sprung (body) mass, kg.
    m_u : float
        Unsprung (wheel) mass, kg.
    k_s : float
        Suspension spring stiffness, N/m.
    c_s : float
        Suspension damping, N·s/m (may be zero).
    k_t : float
        Tire stiffness, N/m.
    c_t : float
        Tire damping, N·s/m (default 0).

    Examples
    --------
    >>> car = QuarterCar()
    >>> round(car.static_tire_loads[0])
    10663
    >>> [round(f, 2) for f in invariant_points(car)]
    [4.74, 1.54]
    """

    m_s: float = 973.0
    m_u: float = 114.0
    k_s: float = 42_720.0
    c_s: float = 1_095.0
    k_t: float = 101_115.0
    c_t: float = 0.0

    _ZERO_OK = ("c_s", "c_t")
    kind = "quarter"

    @property
    def wheels(self) -> Wheels:
        """One wheel, at the origin."""
        return Wheels(("",), (0.0,), (0.0,))

    @property
    def wheelbase(self) -> float:
        """0: a single axle."""
        return 0.0

    @property
    def static_tire_loads(self) -> tuple[float]:
        """Static contact force of the tire, (m_s + m_u)·g, N."""
        return ((self.m_s + self.m_u) * G,)

    def mechanics(self) -> _Mechanics:
        """M, E, K_s, C_s, K_t, C_t for g = [z_s, z_u]."""
        return _Mechanics(
            M=np.diag([self.m_s, self.m_u]), E=np.array([[1.0, -1.0]]),
            Ks=np.array([[self.k_s]]), Cs=np.array([[self.c_s]]),
            Kt=np.array([self.k_t]), Ct=np.array([self.c_t]),
            coords=["z_s", "z_u"], wheels=self.wheels,
            accel_outputs=[("z_s_ddot", np.array([1.0, 0.0]))], name="quarter_car")


@renamed(car="vehicle")
def quarter_car_model(vehicle: QuarterCar | None = None, *, actuators: bool = False,
                      road_input: RoadInput = "displacement") -> control.StateSpace:
    """State-space model of the quarter car with named signals (see the module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, optional
        Parameters (defaults: :class:`QuarterCar`).
    actuators : bool
        Add the force input ``u`` (N).
    road_input : {"displacement", "velocity"}
        Road height ``q`` (m) or road velocity ``q_dot`` (m/s) as input.

    Returns
    -------
    control.StateSpace
        With ``sys.wheels`` (one wheel).

    Examples
    --------
    >>> sys = quarter_car_model(actuators=True, road_input="velocity")
    >>> sys.state_labels, sys.input_labels
    (['defl', 'tire_defl', 'z_s_dot', 'z_u_dot'], ['q_dot', 'u'])
    """
    vehicle = QuarterCar() if vehicle is None else vehicle
    if not isinstance(vehicle, QuarterCar):
        raise ParameterTypeError("vehicle", vehicle, "a ridebands.QuarterCar")
    return assemble(vehicle.mechanics(), actuators, road_input)


@renamed(car="vehicle")
def invariant_points(vehicle: QuarterCar | None = None) -> tuple[float, float]:
    """The tire-hop and rattle-space invariant frequencies sqrt(k_t/m_u) and
    sqrt(k_t/(m_s + m_u)) of a quarter car, Hz (docs/reference.md §11).

    Parameters
    ----------
    vehicle : QuarterCar, optional
        Default: the quarter car of Sun, Gao & Kaynak.

    Examples
    --------
    >>> [round(f, 2) for f in invariant_points(QuarterCar())]
    [4.74, 1.54]
    """
    vehicle = QuarterCar() if vehicle is None else vehicle
    return (math.sqrt(vehicle.k_t / vehicle.m_u) / (2 * math.pi),
            math.sqrt(vehicle.k_t / (vehicle.m_s + vehicle.m_u)) / (2 * math.pi))
