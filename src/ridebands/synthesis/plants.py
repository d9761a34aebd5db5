"""Adapters from the vehicle family to generalized plants (layer 6), and the hard limits of an
active suspension.

The ideal plant (:func:`suspension_plant`) is the velocity-form vehicle with corner
actuators: disturbance w = the road velocities (white in time for an ISO road, which is why
they are the natural H∞/H2 input), control u = the corner forces (N), performance outputs the
body accelerations, and the limited outputs, each normalised by its limit so that abs(·) <= 1 is
allowed:

* ``stroke_<w> = defl_<w>/stroke``, ``load_<w> = tire_<w>/(ratio·static tire load)``,
  ``force_<w> = u_<w>/force``.

State feedback uses P's states; the realistic plants of :mod:`ridebands.synthesis.realistic`
add actuator dynamics, sensors with noise and comfort weights.

The full car's velocity form holds the kinematic warp mode (λ = 0, driven by the road's warp,
reached by no force, docs/model.md): no controller can stabilise it, so the synthesis plant
moves that one eigenvalue to −``warp_leak`` (a spectral shift A − ε·v·wᵀ/(wᵀv) with its right
and left eigenvectors; every other eigenvalue and eigenvector unchanged) — the road's warp
below ε/2π Hz is treated as quasi-static. The verification runs on the exact model.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import ClassVar

import control
import numpy as np

from ..checks import check_positive, renamed
from ..errors import ParameterError, ParameterTypeError
from ..vehicles import FullCar, VehicleParameters, vehicle_model
from ..vehicles.hardware import _suffixes
from .engine import OutputLimit

__all__ = ["Constraints", "suspension_plant", "tire_spring_load", "limit_outputs",
           "performance_outputs", "road_velocity_inputs", "control_inputs", "kinematic_modes",
           "WARP_LEAK"]

WARP_LEAK = 0.5  #: rad/s, where the full car's warp mode sits in the synthesis plant


@dataclass(frozen=True)
class Constraints:
    """Hard limits of an active design.

    Parameters
    ----------
    stroke : float
        Suspension stroke limit abs(defl) <= stroke, m (default 0.08).
    tire_load_ratio : float
        abs(dynamic tire load) <= ratio × static tire load (default 1.0: the tire never lifts).
    force : float
        Actuator force limit, N (default 2500).
    energy : float
        Disturbance energy ∫Σq̇²dt, m²/s, for which the energy-to-peak bounds of the synthesis
        must hold (default 0.01). A worst-case bound is conservative against a random road
        (the paper case's road velocity carries 8 m²/s, mostly above the wheel hop): with
        0.01 m²/s the passive car's bounds on its tire loads equal its simulated peaks on the
        paper case (docs/control.md). The time-domain check on the user's scenario is the
        judge.
    margin : float
        Required stability margin: every closed-loop eigenvalue has Re λ <= −margin, 1/s.

    Examples
    --------
    >>> Constraints(stroke=0.1).to_dict()["stroke"]
    0.1
    >>> Constraints.DEFAULTS["force"]
    2500.0
    """

    #: the range of each limit (the margin is checked by the design: a stable closed loop
    #: with Re λ <= −margin, or a DesignError saying which margin is reached)
    RANGES: ClassVar[dict] = {"stroke": (1e-3, 10.0, " m"), "tire_load_ratio": (1e-3, 1e3, ""),
                              "force": (1e-3, 1e9, " N"), "energy": (1e-12, 1e8, " m²/s")}

    stroke: float = 0.08
    tire_load_ratio: float = 1.0
    force: float = 2500.0
    energy: float = 0.01
    margin: float = 0.1

    def __post_init__(self):
        for name in ("stroke", "tire_load_ratio", "force", "energy", "margin"):
            x = check_positive(name, getattr(self, name))
            lo, hi, unit = self.RANGES.get(name, (0.0, math.inf, ""))
            if not lo <= x <= hi:
                raise ParameterError(name, x, f"a limit in [{lo:g}, {hi:g}]{unit}: the limits "
                                     "normalise the synthesis outputs, and beyond this range "
                                     "the normalised plant spans too many decades to solve")
            object.__setattr__(self, name, x)

    def to_dict(self) -> dict:
        """JSON-ready."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict, *, source: str = "constraints") -> Constraints:
        """From a dict such as a scenario's ``[constraints]`` table (unknown keys refused).

        Parameters
        ----------
        d : dict
        source : str
            Name of the table, for messages.
        """
        from ..config import from_table

        return from_table(cls, d, source)

    def limits(self, names) -> list[OutputLimit]:
        """Peak limits (bound 1, energy E) on the normalised outputs ``names``.

        Parameters
        ----------
        names : list of str
        """
        return [OutputLimit(n, 1.0, "peak", self.energy) for n in names]

    def physical(self, vehicle: VehicleParameters) -> dict:
        """Limit of every limited signal of a vehicle, in its own units (m, N).

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        out = {}
        for s, load in zip(_suffixes(vehicle), vehicle.static_tire_loads, strict=True):
            out[f"defl{s}"] = self.stroke
            out[f"tire{s}"] = self.tire_load_ratio * load
            out[f"u{s}"] = self.force
        return out


Constraints.DEFAULTS = {f: getattr(Constraints, f) for f in
                        ("stroke", "tire_load_ratio", "force", "energy", "margin")}


def tire_spring_load(sys: control.StateSpace, vehicle: VehicleParameters
                     ) -> control.StateSpace:
    """``sys`` with each dynamic tire-load output ``tire<w>`` replaced by its spring part
    k_t·(z_u − q), the stiffness times the tire-deflection state ``…tire_defl<w>``.

    With tire damping c_t > 0 the full dynamic load k_t·e + c_t·(ż_u − q̇) passes the road
    velocity straight through: under a white road velocity its variance and every energy
    bound on it are infinite for every controller. The limit the literature puts on the tire
    load is on the spring part, and so do the synthesis plants and the Gramian bounds; the
    time-domain check of a design stays on the full dynamic load of the realisation (what
    lifts a wheel). Without tire damping the two are the same signal.

    Parameters
    ----------
    sys : control.StateSpace
        A system whose states include the vehicle's tire deflections (the velocity-form
        model, a plant built on it, a closed loop made with ``control.interconnect``).
    vehicle : QuarterCar, HalfCar or FullCar

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.QuarterCar(c_t=300.0)
    >>> G = rb.vehicle_model(car, road_input="velocity")
    >>> float(G.D[2, 0]), float(tire_spring_load(G, car).D[2, 0])   # −c_t, then none
    (-300.0, 0.0)
    """
    kt = vehicle.mechanics().Kt
    C, D = np.array(sys.C, dtype=float), np.array(sys.D, dtype=float)
    outs, states = list(sys.output_labels), list(sys.state_labels)
    for s, k in zip(_suffixes(vehicle), kt, strict=True):
        if f"tire{s}" not in outs:
            continue
        at = [j for j, x in enumerate(states) if x == f"tire_defl{s}"
              or x.endswith(f"_tire_defl{s}")]
        if len(at) != 1:
            raise ParameterError("sys", sys.name, f"a system with one state tire_defl{s} "
                                 "(the velocity-form vehicle model's)")
        i = outs.index(f"tire{s}")
        C[i] = 0.0
        C[i, at[0]] = k
        D[i] = 0.0
    out = control.ss(sys.A, sys.B, C, D, states=states, inputs=sys.input_labels,
                     outputs=outs, name=sys.name)
    if getattr(sys, "wheels", None) is not None:
        out.wheels = sys.wheels
    return out


def performance_outputs(vehicle: VehicleParameters) -> list[str]:
    """The body accelerations of a vehicle (z̈ and the rotations).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar

    Examples
    --------
    >>> import ridebands as rb
    >>> performance_outputs(rb.FullCar())
    ['z_c_ddot', 'phi_c_ddot', 'theta_c_ddot']
    """
    return {"quarter": ["z_s_ddot"], "half": ["z_c_ddot", "phi_c_ddot"],
            "full": ["z_c_ddot", "phi_c_ddot", "theta_c_ddot"]}[_kind(vehicle)]


def limit_outputs(vehicle: VehicleParameters) -> list[str]:
    """Names of the normalised limited outputs: strokes, tire loads, forces per wheel.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar

    Examples
    --------
    >>> import ridebands as rb
    >>> limit_outputs(rb.HalfCar())
    ['stroke_f', 'stroke_r', 'load_f', 'load_r', 'force_f', 'force_r']
    """
    s = _suffixes(vehicle)
    return [f"stroke{x}" for x in s] + [f"load{x}" for x in s] + [f"force{x}" for x in s]


def road_velocity_inputs(vehicle: VehicleParameters) -> list[str]:
    """The road-velocity input names of a vehicle (w of its plants).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar

    Examples
    --------
    >>> from ridebands.vehicles import HalfCar
    >>> road_velocity_inputs(HalfCar())
    ['q_f_dot', 'q_r_dot']
    """
    return vehicle.wheels.inputs("velocity")


def control_inputs(vehicle: VehicleParameters) -> list[str]:
    """The actuator force names of a vehicle (u of its plants).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar

    Examples
    --------
    >>> from ridebands.vehicles import FullCar
    >>> control_inputs(FullCar())
    ['u_fl', 'u_fr', 'u_rl', 'u_rr']
    """
    return [f"u{s}" for s in _suffixes(vehicle)]


def _kind(vehicle) -> str:
    if not isinstance(vehicle, VehicleParameters):
        raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar or FullCar")
    return vehicle.kind


def kinematic_modes(A, B_u, tol: float = 1e-8):
    """A list of the right and left eigenvectors (v, w) of the eigenvalues at 0 that no
    control reaches (w·B_u = 0): the full car's warp mode. Empty for the quarter and half car.

    Parameters
    ----------
    A : array_like
    B_u : array_like
        Control input matrix.
    tol : float
        Relative size of an eigenvalue counted as 0.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 0.0], [0.0, -1.0]]); B = np.array([[0.0], [1.0]])
    >>> [(v, w)] = kinematic_modes(A, B)   # the first state drifts and no control reaches it
    >>> np.abs(v).round(6).tolist()
    [1.0, 0.0]
    """
    A = np.asarray(A, dtype=float)
    lam, V = np.linalg.eig(A)
    scale = max(float(np.max(np.abs(lam), initial=0.0)), 1e-300)
    out = []
    Wl = np.linalg.inv(V)  # rows: left eigenvectors
    for i in np.flatnonzero(np.abs(lam) <= tol * scale):
        v = V[:, i].real
        w = Wl[i].real
        if np.linalg.norm(w @ np.asarray(B_u)) <= 1e-9 * np.linalg.norm(w) * \
                max(np.linalg.norm(B_u), 1.0):
            out.append((v, w))
    return out


@renamed(car="vehicle")
def suspension_plant(vehicle: VehicleParameters, constraints: Constraints | None = None, *,
                     performance=None, warp_leak: float = WARP_LEAK) -> control.StateSpace:
    """The ideal generalized plant of a vehicle (module docstring) as a named StateSpace.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
        The limits that normalise the limited outputs.
    performance : list of str, optional
        Performance outputs (default: the body accelerations).
    warp_leak : float
        Full car: where the kinematic warp mode is placed, rad/s.

    Returns
    -------
    control.StateSpace
        Inputs: road velocities, then the forces; outputs: the performance outputs, then
        :func:`limit_outputs`; no measurements (state feedback); ``sys.wheels``.

    Examples
    --------
    >>> import ridebands as rb
    >>> P = suspension_plant(rb.HalfCar())
    >>> P.input_labels, P.output_labels[:2]
    (['q_f_dot', 'q_r_dot', 'u_f', 'u_r'], ['z_c_ddot', 'phi_c_ddot'])
    """
    c = Constraints() if constraints is None else constraints
    if not isinstance(c, Constraints):
        raise ParameterTypeError("constraints", c, "a ridebands.synthesis.Constraints")
    base = tire_spring_load(vehicle_model(vehicle, actuators=True, road_input="velocity"), vehicle)
    A, B = np.asarray(base.A), np.asarray(base.B)
    C, D = np.asarray(base.C), np.asarray(base.D)
    nw = len(vehicle.wheels.names)
    rows = {name: i for i, name in enumerate(base.output_labels)}
    perf = performance_outputs(vehicle) if performance is None else list(performance)
    for name in perf:
        if name not in rows:
            raise ParameterError("performance", name, "outputs of the vehicle: "
                                 + ", ".join(base.output_labels))
    s = _suffixes(vehicle)
    loads = vehicle.static_tire_loads
    Cz = [C[rows[p]] for p in perf]
    Dz = [D[rows[p]] for p in perf]
    for x in s:
        Cz.append(C[rows[f"defl{x}"]] / c.stroke)
        Dz.append(D[rows[f"defl{x}"]] / c.stroke)
    for x, load in zip(s, loads, strict=True):
        Cz.append(C[rows[f"tire{x}"]] / (c.tire_load_ratio * load))
        Dz.append(D[rows[f"tire{x}"]] / (c.tire_load_ratio * load))
    for j in range(nw):
        Cz.append(np.zeros(A.shape[0]))
        d = np.zeros(B.shape[1])
        d[nw + j] = 1.0 / c.force
        Dz.append(d)
    if isinstance(vehicle, FullCar):
        eps = check_positive("warp_leak", warp_leak)
        for v, w in kinematic_modes(A, B[:, nw:]):
            A = A - eps * np.outer(v, w) / float(w @ v)
    sys = control.ss(A, B, np.array(Cz), np.array(Dz), states=base.state_labels,
                     inputs=base.input_labels, outputs=perf + limit_outputs(vehicle),
                     name="generalized_plant")
    sys.wheels = vehicle.wheels
    return sys

