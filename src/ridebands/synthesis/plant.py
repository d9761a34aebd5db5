"""The generalized plant of the active half-car (velocity form) and its hard limits.

States (foundation's velocity form): ``defl_f, defl_r, tire_defl_f, tire_defl_r, z_c_dot,
phi_c_dot, z_tf_dot, z_tr_dot``. Disturbance w = (q_f_dot, q_r_dot), m/s; control
u = (u_f, u_r), N. Outputs:

* performance: ``z_c_ddot`` (m/s²) and ``phi_c_ddot`` (rad/s²);
* constrained, each normalised by its limit so that |·| <= 1 is allowed:
  ``stroke_f = defl_f/stroke``, ``stroke_r``, ``load_f = tire_f/(ratio·static_f)``, ``load_r``,
  ``force_f = u_f/force``, ``force_r``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import control
import numpy as np

from ..errors import DesignError, ParameterError, check_positive
from ..vehicle import VELOCITY_STATES, HalfCar, half_car_model

__all__ = ["Constraints", "plant", "PERFORMANCE", "CONSTRAINED", "W_INPUTS", "U_INPUTS"]

PERFORMANCE = ["z_c_ddot", "phi_c_ddot"]
CONSTRAINED = ["stroke_f", "stroke_r", "load_f", "load_r", "force_f", "force_r"]
W_INPUTS = ["q_f_dot", "q_r_dot"]
U_INPUTS = ["u_f", "u_r"]


@dataclass(frozen=True)
class Constraints:
    """Hard limits of an active design.

    Parameters
    ----------
    stroke : float
        Suspension stroke limit |defl| <= stroke, m (default 0.08).
    tire_load_ratio : float
        |dynamic tire load| <= ratio × static tire load (default 1.0: the tire never lifts).
    force : float
        Actuator force limit, N (default 2500).
    energy : float
        Disturbance energy ∫(q̇_f² + q̇_r²)dt, m²/s, for which the energy-to-peak bounds of the
        synthesis must hold (default 0.01). A worst-case bound is conservative against a random
        road (the paper case's road velocity carries 8 m²/s, mostly above the wheel hop): with
        0.01 m²/s the passive car's bounds on its tire loads equal its simulated peaks on the
        paper case (docs/control.md). The time-domain check is the real test.
    margin : float
        Required stability margin: every closed-loop eigenvalue has Re λ <= −margin, 1/s.
    """

    stroke: float = 0.08
    tire_load_ratio: float = 1.0
    force: float = 2500.0
    energy: float = 0.01
    margin: float = 0.1

    def __post_init__(self):
        for name in ("stroke", "tire_load_ratio", "force", "energy", "margin"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> Constraints:
        known = {"stroke", "tire_load_ratio", "force", "energy", "margin"}
        for k in d:
            if k not in known:
                raise ParameterError(f"constraints.{k}", d[k], "one of " + ", ".join(sorted(known)))
        return cls(**d)


def plant(car: HalfCar | None = None, constraints: Constraints | None = None
          ) -> control.StateSpace:
    """The generalized plant as a named ``control.StateSpace``.

    Inputs ``q_f_dot, q_r_dot, u_f, u_r``; outputs :data:`PERFORMANCE` + :data:`CONSTRAINED`
    (see the module docstring); states as the velocity-form half-car.
    """
    car = HalfCar() if car is None else car
    c = Constraints() if constraints is None else constraints
    if not isinstance(c, Constraints):
        raise ParameterError("constraints", c, "a ridebands.synthesis.Constraints")
    base = half_car_model(car, actuators=True, road_input="velocity")
    A, B = np.asarray(base.A), np.asarray(base.B)
    C, D = np.asarray(base.C), np.asarray(base.D)
    rows = {name: i for i, name in enumerate(base.output_labels)}
    sf, sr = car.static_tire_loads
    scale = [1.0, 1.0, 1 / c.stroke, 1 / c.stroke, 1 / (c.tire_load_ratio * sf),
             1 / (c.tire_load_ratio * sr)]
    names = ["z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r"]
    Cz = np.array([C[rows[n]] * s for n, s in zip(names, scale, strict=True)])
    Dz = np.array([D[rows[n]] * s for n, s in zip(names, scale, strict=True)])
    Cu = np.zeros((2, 8))
    Du = np.zeros((2, 4))
    Du[0, 2] = Du[1, 3] = 1.0 / c.force
    sys = control.ss(A, B, np.vstack([Cz, Cu]), np.vstack([Dz, Du]),
                     states=list(VELOCITY_STATES), inputs=W_INPUTS + U_INPUTS,
                     outputs=PERFORMANCE + CONSTRAINED, name="generalized_plant")
    if np.any(np.abs(Dz[:, :2]) > 0):
        raise DesignError("the plant has feedthrough from the road velocity to an output")
    return sys
