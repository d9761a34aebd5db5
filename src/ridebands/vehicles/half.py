"""The 4-DOF half-car of paper §2.2 (Table 1, Eq. 15–19) as a ``control.StateSpace``.

Two forms (see :mod:`ridebands.vehicles`):

* ``road_input="displacement"`` — the paper's own form. States (Eq. 17)
  ``z_c, z_c_dot, phi_c, phi_c_dot, z_tf, z_tf_dot, z_tr, z_tr_dot``; A is the paper's H,
  inputs are the road heights ``q_f, q_r``.
* ``road_input="velocity"`` — the synthesis form: states ``defl_f, defl_r, tire_defl_f,
  tire_defl_r`` and the four velocities; inputs the road velocities ``q_f_dot, q_r_dot``.

Outputs (both forms): ``z_c_ddot, phi_c_ddot, defl_f, defl_r`` (Eq. 18, ``defl_f = z_a − z_tf``,
``defl_r = z_b − z_tr``) and the dynamic tire loads ``tire_f = k_tf·(z_tf − q_f)``,
``tire_r = k_tr·(z_tr − q_r)`` in N (positive when the tire extends, i.e. the contact force
falls below its static value).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..checks import renamed
from ..errors import ParameterTypeError
from ._base import G, RoadInput, VehicleParameters, Wheels, _Mechanics, assemble

__all__ = ["HalfCar", "half_car_model", "STATES", "VELOCITY_STATES", "OUTPUTS"]

STATES = ["z_c", "z_c_dot", "phi_c", "phi_c_dot", "z_tf", "z_tf_dot", "z_tr", "z_tr_dot"]
VELOCITY_STATES = ["defl_f", "defl_r", "tire_defl_f", "tire_defl_r",
                   "z_c_dot", "phi_c_dot", "z_tf_dot", "z_tr_dot"]
OUTPUTS = ["z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r"]


@dataclass(frozen=True)
class HalfCar(VehicleParameters):
    """Half-car parameters (paper Table 1 defaults), SI units.

    Parameters
    ----------
    m_tf, m_tr : float
        Unsprung masses front and rear, kg.
    m_c : float
        Body mass of the half vehicle, kg.
    J_c : float
        Pitch inertia, kg·m².
    k_tf, k_tr : float
        Tire stiffness front and rear, N/m.
    k_f, k_r : float
        Suspension spring stiffness front and rear, N/m.
    c_f, c_r : float
        Suspension damping front and rear, N·s/m (may be zero).
    a, b : float
        Distance from the barycenter to the front and rear axle, m.

    Examples
    --------
    >>> car = HalfCar()
    >>> car.wheelbase
    2.8
    >>> [round(f, 1) for f in car.static_tire_loads]
    [3961.1, 3532.7]
    >>> HalfCar(a=1.0, b=1.2).wheels.x
    (0.0, -2.2)
    """

    m_tf: float = 39.5
    m_tr: float = 44.4
    m_c: float = 680.0
    J_c: float = 1120.0
    k_tf: float = 106_420.0
    k_tr: float = 115_270.0
    k_f: float = 10_000.0
    k_r: float = 9_500.0
    c_f: float = 1_050.0
    c_r: float = 1_110.0
    a: float = 1.3
    b: float = 1.5

    _ZERO_OK = ("c_f", "c_r")
    kind = "half"

    @property
    def wheelbase(self) -> float:
        """Wheelbase L = a + b, m."""
        return self.a + self.b

    @property
    def wheels(self) -> Wheels:
        """Front wheel at 0, rear wheel L behind it, one track."""
        return Wheels(("f", "r"), (0.0, -self.wheelbase), (0.0, 0.0))

    @property
    def static_axle_loads(self) -> tuple[float, float]:
        """Static body load carried by the front and rear suspension, N."""
        L = self.wheelbase
        return (self.m_c * G * self.b / L, self.m_c * G * self.a / L)

    @property
    def static_tire_loads(self) -> tuple[float, float]:
        """Static contact force of the front and rear tire (body share + unsprung mass), N."""
        fa, ra = self.static_axle_loads
        return (fa + self.m_tf * G, ra + self.m_tr * G)

    def mechanics(self) -> _Mechanics:
        """M, E, K_s, C_s, K_t of Eq. 15 for g = [z_c, phi_c, z_tf, z_tr]."""
        a, b = self.a, self.b
        # defl_f = z_c + a·phi_c − z_tf, defl_r = z_c − b·phi_c − z_tr
        E = np.array([[1.0, a, -1.0, 0.0], [1.0, -b, 0.0, -1.0]])
        return _Mechanics(
            M=np.diag([self.m_c, self.J_c, self.m_tf, self.m_tr]), E=E,
            Ks=np.diag([self.k_f, self.k_r]), Cs=np.diag([self.c_f, self.c_r]),
            Kt=np.array([self.k_tf, self.k_tr]), Ct=np.zeros(2),
            coords=["z_c", "phi_c", "z_tf", "z_tr"], wheels=self.wheels,
            accel_outputs=[("z_c_ddot", np.array([1.0, 0, 0, 0])),
                           ("phi_c_ddot", np.array([0, 1.0, 0, 0]))],
            name="half_car")


@renamed(car="vehicle")
def half_car_model(vehicle: HalfCar | None = None, *, actuators: bool = False,
                   road_input: RoadInput = "displacement") -> control.StateSpace:
    """State-space model of the half-car with named signals.

    Parameters
    ----------
    vehicle : HalfCar, optional
        Parameters; the paper's Table 1 by default.
    actuators : bool
        Add force inputs ``u_f, u_r`` (N), acting between body and wheel, positive pushing
        them apart.
    road_input : {"displacement", "velocity"}
        ``"displacement"``: the paper's form, inputs ``q_f, q_r`` (m), A = H.
        ``"velocity"``: the synthesis form, inputs ``q_f_dot, q_r_dot`` (m/s).

    Returns
    -------
    control.StateSpace
        Named states, inputs and outputs (see the module docstring); ``sys.wheels`` holds
        the wheel geometry (:class:`ridebands.vehicles.Wheels`).

    Examples
    --------
    >>> import ridebands as rb
    >>> sys = rb.half_car_model()
    >>> sys.input_labels, sys.output_labels[:2]
    (['q_f', 'q_r'], ['z_c_ddot', 'phi_c_ddot'])
    >>> [round(float(f), 3) for f in rb.modes_hz(sys)]
    [0.822, 0.911, 8.309, 8.537]
    """
    vehicle = HalfCar() if vehicle is None else vehicle
    if not isinstance(vehicle, HalfCar):
        raise ParameterTypeError("vehicle", vehicle, "a ridebands.HalfCar")
    return assemble(vehicle.mechanics(), actuators, road_input)
