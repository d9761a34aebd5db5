"""The 4-DOF half-car of paper §2.2 (Table 1, Eq. 15–19) as a ``control.StateSpace``.

Two forms are offered:

* ``road_input="displacement"`` — the paper's own form. States (Eq. 17)
  ``z_c, z_c_dot, phi_c, phi_c_dot, z_tf, z_tf_dot, z_tr, z_tr_dot``; A is the
  paper's H, inputs are the road heights ``q_f, q_r``.
* ``road_input="velocity"`` — the synthesis form: states are the suspension and
  tire deflections and the four velocities; inputs are the road velocities
  ``q_f_dot, q_r_dot``. Same dynamics: ``G_disp(s) = G_vel(s)·s``.

Outputs (both forms): ``z_c_ddot, phi_c_ddot, defl_f, defl_r`` (Eq. 18, with
``defl_f = z_a − z_tf`` and ``defl_r = z_b − z_tr``) and the dynamic tire loads
``tire_f = k_tf·(z_tf − q_f)``, ``tire_r = k_tr·(z_tr − q_r)`` in N (positive when
the tire is extended, i.e. the contact force falls below its static value).
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from .errors import ConfigError, ParameterError, check_choice, check_positive

__all__ = ["HalfCar", "half_car_model", "modes_hz", "G", "STATES", "VELOCITY_STATES", "OUTPUTS"]

G = 9.81  #: gravitational acceleration, m/s²

STATES = ["z_c", "z_c_dot", "phi_c", "phi_c_dot", "z_tf", "z_tf_dot", "z_tr", "z_tr_dot"]
VELOCITY_STATES = [
    "defl_f", "defl_r", "tire_defl_f", "tire_defl_r",
    "z_c_dot", "phi_c_dot", "z_tf_dot", "z_tr_dot",
]
OUTPUTS = ["z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r"]

_DAMPINGS = ("c_f", "c_r")


@dataclass(frozen=True)
class HalfCar:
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

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool):
                raise ParameterError(f.name, value, "a real number, not a boolean")
            x = check_positive(f.name, value, allow_zero=f.name in _DAMPINGS)
            object.__setattr__(self, f.name, x)

    @property
    def wheelbase(self) -> float:
        """Wheelbase L = a + b, m."""
        return self.a + self.b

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

    def replace(self, **changes) -> HalfCar:
        """Return a copy with some fields changed (validated like a new instance)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            name = sorted(unknown)[0]
            raise ParameterError(name, changes[name], "a HalfCar field: " + ", ".join(_fields()))
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """Parameters as a plain dict (JSON- and TOML-ready)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict, *, source: str = "vehicle") -> HalfCar:
        """Build from a dict, rejecting unknown keys with a :class:`ConfigError`."""
        allowed = _fields()
        for key in data:
            if key not in allowed:
                raise ConfigError(f"{source}.{key}", data[key], "a HalfCar field: " +
                                  ", ".join(allowed))
        try:
            return cls(**data)
        except ConfigError:
            raise
        except ParameterError as e:
            raise ConfigError(f"{source}.{e.field}", e.value, e.allowed) from None

    @classmethod
    def from_toml(cls, path: str | Path) -> HalfCar:
        """Read parameters from a TOML file.

        The file holds HalfCar fields at its top level, or in a ``[vehicle]``
        table (a scenario file; its other tables are left to the scenario reader).
        """
        data = _read_toml(path)
        if "vehicle" in data and isinstance(data["vehicle"], dict):
            data = data["vehicle"]
        return cls.from_dict(data, source=str(path))


def _fields() -> list[str]:
    return [f.name for f in dataclasses.fields(HalfCar)]


def _read_toml(path: str | Path) -> dict:
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError("config", str(path), "an existing TOML file") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("config", str(path), f"valid TOML ({e})") from None


def _mass_stiffness(car: HalfCar):
    """M, C, K of Eq. 15 for q = [z_c, phi_c, z_tf, z_tr] and the input maps."""
    a, b = car.a, car.b
    M = np.diag([car.m_c, car.J_c, car.m_tf, car.m_tr])
    # suspension deflections: defl_f = z_c + a·phi_c − z_tf, defl_r = z_c − b·phi_c − z_tr
    E = np.array([[1.0, a, -1.0, 0.0], [1.0, -b, 0.0, -1.0]])
    K = E.T @ np.diag([car.k_f, car.k_r]) @ E + np.diag([0, 0, car.k_tf, car.k_tr])
    C = E.T @ np.diag([car.c_f, car.c_r]) @ E
    return M, C, K, E


def half_car_model(car: HalfCar | None = None, actuators: bool = False,
                   road_input: str = "displacement") -> control.StateSpace:
    """State-space model of the half-car with named signals.

    Parameters
    ----------
    car : HalfCar, optional
        Parameters; the paper's Table 1 by default.
    actuators : bool
        Add force inputs ``u_f, u_r`` (N), acting between body and wheel,
        positive pushing them apart.
    road_input : {"displacement", "velocity"}
        ``"displacement"``: the paper's form, inputs ``q_f, q_r`` (m), A = H.
        ``"velocity"``: the synthesis form, inputs ``q_f_dot, q_r_dot`` (m/s).

    Returns
    -------
    control.StateSpace
        Named states, inputs and outputs (see the module docstring).
    """
    car = HalfCar() if car is None else car
    if not isinstance(car, HalfCar):
        raise ParameterError("car", car, "a ridebands.HalfCar")
    check_choice("road_input", road_input, ("displacement", "velocity"))
    if road_input == "displacement":
        return _displacement_form(car, actuators)
    return _velocity_form(car, actuators)


def _actuator_map(car: HalfCar) -> np.ndarray:
    """Generalized forces of u = [u_f, u_r] on [z_c, phi_c, z_tf, z_tr]."""
    return np.array([[1.0, 1.0], [car.a, -car.b], [-1.0, 0.0], [0.0, -1.0]])


def _displacement_form(car: HalfCar, actuators: bool) -> control.StateSpace:
    M, C, K, E = _mass_stiffness(car)
    Minv = np.diag(1.0 / np.diag(M))
    n = 8
    pos, vel = [0, 2, 4, 6], [1, 3, 5, 7]  # Eq. 17 ordering
    A = np.zeros((n, n))
    A[pos, vel] = 1.0
    A[np.ix_(vel, pos)] = -Minv @ K
    A[np.ix_(vel, vel)] = -Minv @ C
    Fq = np.array([[0, 0], [0, 0], [car.k_tf, 0], [0, car.k_tr]])  # road forces
    F = np.hstack([Fq, _actuator_map(car)]) if actuators else Fq
    B = np.zeros((n, F.shape[1]))
    B[vel, :] = Minv @ F
    # outputs: y = C·v̇ + D·v (Eq. 18–19) → y = (C_p·H + D_p)·v + C_p·B·u
    Cy = np.zeros((6, n))
    Dy = np.zeros((6, F.shape[1]))
    Cy[0:2] = A[[1, 3]]
    Dy[0:2] = B[[1, 3]]
    Cy[2, [0, 2, 4]] = [1.0, car.a, -1.0]
    Cy[3, [0, 2, 6]] = [1.0, -car.b, -1.0]
    Cy[4, 4] = car.k_tf
    Dy[4, 0] = -car.k_tf
    Cy[5, 6] = car.k_tr
    Dy[5, 1] = -car.k_tr
    inputs = ["q_f", "q_r"] + (["u_f", "u_r"] if actuators else [])
    return control.ss(A, B, Cy, Dy, states=list(STATES), inputs=inputs,
                      outputs=list(OUTPUTS), name="half_car")


def _velocity_form(car: HalfCar, actuators: bool) -> control.StateSpace:
    M, C, K, E = _mass_stiffness(car)
    Minv = np.diag(1.0 / np.diag(M))
    # x = [d (2: suspension defl), e (2: tire defl), w (4: velocities of z_c, phi_c, z_tf, z_tr)]
    # ḋ = E·w, ė = [w_tf, w_tr] − q̇, M·ẇ = −Eᵀ(K_s·d + C_s·E·w) − diag(0,0,k_t)·e + F_u·u
    Ks, Cs = np.diag([car.k_f, car.k_r]), np.diag([car.c_f, car.c_r])
    Et = np.array([[0, 0, 1.0, 0], [0, 0, 0, 1.0]])  # picks the wheel velocities
    Kt = np.diag([car.k_tf, car.k_tr])
    A = np.zeros((8, 8))
    A[0:2, 4:8] = E
    A[2:4, 4:8] = Et
    A[4:8, 0:2] = -Minv @ E.T @ Ks
    A[4:8, 2:4] = -Minv @ Et.T @ Kt
    A[4:8, 4:8] = -Minv @ E.T @ Cs @ E
    m = 4 if actuators else 2
    B = np.zeros((8, m))
    B[2:4, 0:2] = -np.eye(2)
    if actuators:
        B[4:8, 2:4] = Minv @ _actuator_map(car)
    Cy = np.zeros((6, 8))
    Dy = np.zeros((6, m))
    Cy[0:2] = A[[4, 5]]
    Dy[0:2] = B[[4, 5]]
    Cy[2, 0] = Cy[3, 1] = 1.0
    Cy[4, 2] = car.k_tf
    Cy[5, 3] = car.k_tr
    inputs = ["q_f_dot", "q_r_dot"] + (["u_f", "u_r"] if actuators else [])
    return control.ss(A, B, Cy, Dy, states=list(VELOCITY_STATES), inputs=inputs,
                      outputs=list(OUTPUTS), name="half_car_velocity")


def modes_hz(sys: control.StateSpace) -> np.ndarray:
    """Distinct undamped mode frequencies |λ|/2π of a system, Hz, ascending."""
    lam = np.linalg.eigvals(np.asarray(sys.A))
    lam = lam[lam.imag >= 0] if np.any(lam.imag > 0) else lam
    return np.sort(np.abs(lam)) / (2 * np.pi)
