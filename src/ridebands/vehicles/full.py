"""The 7-DOF full car: heave, pitch, roll and four wheels, as a ``control.StateSpace``.

Coordinates g = [z_c, phi_c, theta_c, z_fl, z_fr, z_rl, z_rr]: body heave z_c (m, up),
pitch phi_c (rad, nose up, as in the half car), roll theta_c (rad, left side up), and the
wheel heights. Corners i at (x_i, y_i) = (a, +t_f/2), (a, −t_f/2), (−b, +t_r/2), (−b, −t_r/2)
(x forward, y to the left); the body point above corner i is z_c + x_i·phi_c + y_i·theta_c
and its suspension deflection d_i = z_c + x_i·phi_c + y_i·theta_c − z_ui.

An anti-roll bar of roll stiffness K (N·m/rad) on an axle of track t adds the potential
½·(K/t²)·(d_left − d_right)²: a spring K/t² on the left–right difference of the deflections.

Inputs ``q_fl, q_fr, q_rl, q_rr`` (or ``_dot``), actuators ``u_fl …`` (N, positive pushing
body and wheel apart). Outputs: ``z_c_ddot, phi_c_ddot, theta_c_ddot``, the body
accelerations above the corners ``z_fl_ddot …`` (seat points), ``defl_fl …`` and the dynamic
tire loads ``tire_fl …``.

The velocity form carries one kinematic mode at λ = 0: the warp of the four deflections,
w·(d + e) = −w·q for the warp pattern w of the road, which no force changes (a rigid body on
four springs over a warped road keeps static warp loads). It is exact; the synthesis treats
it as described in docs/control.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..checks import renamed
from ..errors import ParameterTypeError
from ._base import G, RoadInput, VehicleParameters, Wheels, _Mechanics, assemble
from .half import HalfCar

__all__ = ["FullCar", "full_car_model", "CORNERS"]

CORNERS = ("fl", "fr", "rl", "rr")


@dataclass(frozen=True)
class FullCar(VehicleParameters):
    """Full-car parameters, SI units; corner values are per wheel.

    The defaults are two Table 1 half-cars side by side (body mass and pitch inertia doubled,
    each corner the half-car's axle), 1.5 m tracks, a roll inertia of 460 kg·m² and no
    anti-roll bars: :meth:`from_half_car` of the paper's car.

    Parameters
    ----------
    m_c : float
        Body mass, kg.
    J_pitch, J_roll : float
        Pitch and roll inertia of the body, kg·m².
    a, b : float
        Barycenter to front and rear axle, m.
    track_f, track_r : float
        Front and rear track widths, m.
    m_tf, m_tr : float
        Unsprung mass of each front and rear wheel, kg.
    k_f, k_r : float
        Suspension stiffness of each front and rear corner, N/m.
    c_f, c_r : float
        Damping of each front and rear corner, N·s/m (may be zero).
    k_tf, k_tr : float
        Tire stiffness front and rear, N/m.
    k_arb_f, k_arb_r : float
        Anti-roll bar roll stiffness of each axle, N·m/rad (0: none).

    Examples
    --------
    >>> car = FullCar()
    >>> car.wheels.names, car.wheels.tracks
    (('fl', 'fr', 'rl', 'rr'), (0.75, -0.75))
    >>> round(sum(car.static_tire_loads), 1) == round((1360 + 2 * 39.5 + 2 * 44.4) * 9.81, 1)
    True
    """

    m_c: float = 1360.0
    J_pitch: float = 2240.0
    J_roll: float = 460.0
    a: float = 1.3
    b: float = 1.5
    track_f: float = 1.5
    track_r: float = 1.5
    m_tf: float = 39.5
    m_tr: float = 44.4
    k_f: float = 10_000.0
    k_r: float = 9_500.0
    c_f: float = 1_050.0
    c_r: float = 1_110.0
    k_tf: float = 106_420.0
    k_tr: float = 115_270.0
    k_arb_f: float = 0.0
    k_arb_r: float = 0.0

    _ZERO_OK = ("c_f", "c_r", "k_arb_f", "k_arb_r")
    kind = "full"

    @classmethod
    def from_half_car(cls, half: HalfCar | None = None, *, track_f: float = 1.5,
                      track_r: float = 1.5, J_roll: float = 460.0, k_arb_f: float = 0.0,
                      k_arb_r: float = 0.0) -> FullCar:
        """Two copies of a half car side by side: doubled body mass and pitch inertia, each
        corner the half car's axle. With identical left and right roads it moves exactly
        like the half car (tested to 1e-10)."""
        half = HalfCar() if half is None else half
        if not isinstance(half, HalfCar):
            raise ParameterTypeError("half", half, "a ridebands.HalfCar")
        return cls(m_c=2 * half.m_c, J_pitch=2 * half.J_c, J_roll=J_roll, a=half.a, b=half.b,
                   track_f=track_f, track_r=track_r, m_tf=half.m_tf, m_tr=half.m_tr,
                   k_f=half.k_f, k_r=half.k_r, c_f=half.c_f, c_r=half.c_r, k_tf=half.k_tf,
                   k_tr=half.k_tr, k_arb_f=k_arb_f, k_arb_r=k_arb_r)

    @property
    def wheelbase(self) -> float:
        """Wheelbase L = a + b, m."""
        return self.a + self.b

    @property
    def corners(self) -> np.ndarray:
        """(x, y) of the corners fl, fr, rl, rr relative to the barycenter, m."""
        tf, tr = self.track_f / 2, self.track_r / 2
        return np.array([[self.a, tf], [self.a, -tf], [-self.b, tr], [-self.b, -tr]])

    @property
    def wheels(self) -> Wheels:
        """Front wheels at 0, rear wheels L behind, left and right tracks at ±track/2."""
        xy = self.corners
        return Wheels(CORNERS, tuple(xy[:, 0] - self.a), tuple(xy[:, 1]))

    @property
    def static_tire_loads(self) -> tuple[float, float, float, float]:
        """Static contact force of each tire (a laterally symmetric body), N."""
        L = self.wheelbase
        f = self.m_c * G * self.b / L / 2 + self.m_tf * G
        r = self.m_c * G * self.a / L / 2 + self.m_tr * G
        return (f, f, r, r)

    def mechanics(self) -> _Mechanics:
        """M, E, K_s (with anti-roll bars), C_s, K_t for g = [z_c, phi_c, theta_c, z_u…]."""
        xy = self.corners
        E = np.zeros((4, 7))
        E[:, 0] = 1.0
        E[:, 1] = xy[:, 0]
        E[:, 2] = xy[:, 1]
        E[:, 3:] = -np.eye(4)
        Ks = np.diag([self.k_f, self.k_f, self.k_r, self.k_r])
        bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
        Ks[:2, :2] += self.k_arb_f / self.track_f**2 * bar
        Ks[2:, 2:] += self.k_arb_r / self.track_r**2 * bar
        acc = [("z_c_ddot", [1.0, 0, 0]), ("phi_c_ddot", [0, 1.0, 0]),
               ("theta_c_ddot", [0, 0, 1.0])]
        acc += [(f"z_{c}_ddot", [1.0, x, y]) for c, (x, y) in zip(CORNERS, xy, strict=True)]
        return _Mechanics(
            M=np.diag([self.m_c, self.J_pitch, self.J_roll, self.m_tf, self.m_tf, self.m_tr,
                       self.m_tr]),
            E=E, Ks=Ks, Cs=np.diag([self.c_f, self.c_f, self.c_r, self.c_r]),
            Kt=np.array([self.k_tf, self.k_tf, self.k_tr, self.k_tr]), Ct=np.zeros(4),
            coords=["z_c", "phi_c", "theta_c"] + [f"z_{c}" for c in CORNERS],
            wheels=self.wheels,
            accel_outputs=[(n, np.concatenate([r, np.zeros(4)])) for n, r in acc],
            name="full_car")


@renamed(car="vehicle")
def full_car_model(vehicle: FullCar | None = None, *, actuators: bool = False,
                   road_input: RoadInput = "displacement") -> control.StateSpace:
    """State-space model of the full car with named signals (see the module docstring).

    Parameters
    ----------
    vehicle : FullCar, optional
        Parameters (defaults: :class:`FullCar`).
    actuators : bool
        Add the corner forces ``u_fl, u_fr, u_rl, u_rr`` (N).
    road_input : {"displacement", "velocity"}
        Road heights (m) or road velocities (m/s) at the four wheels as inputs.

    Returns
    -------
    control.StateSpace
        14 states (displacement form) or 15 (velocity form), with ``sys.wheels``.

    Examples
    --------
    >>> sys = full_car_model()
    >>> sys.nstates, sys.input_labels
    (14, ['q_fl', 'q_fr', 'q_rl', 'q_rr'])
    >>> full_car_model(road_input="velocity").nstates
    15
    """
    vehicle = FullCar() if vehicle is None else vehicle
    if not isinstance(vehicle, FullCar):
        raise ParameterTypeError("vehicle", vehicle, "a ridebands.FullCar")
    return assemble(vehicle.mechanics(), actuators, road_input)
