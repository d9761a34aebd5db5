"""What every vehicle model shares (layer 2): parameter dataclasses with validation and TOML,
the wheel geometry that travels with a model, and one assembly of the equations of motion
into the displacement and velocity forms.

Equations of motion (every vehicle of the family): generalized coordinates
``g = [body coordinates, wheel heights z_u]``, suspension deflections ``d = E·g`` (body point
above the wheel minus the wheel), tire deflections ``e = z_u − q``,

    M·g̈ = −Eᵀ·(K_s·d + C_s·ḋ) − Sᵀ·(K_t·e + C_t·ė) + Eᵀ·u,

with ``S`` selecting the wheel heights, K_s the suspension springs (anti-roll bars add
off-diagonal terms) and u the actuator forces (positive pushing body and wheel apart).

* displacement form: states ``(g_i, ġ_i)`` interleaved, inputs the road heights ``q``;
* velocity form: states ``[d, e, ġ]``, inputs the road velocities ``q̇``. Same dynamics:
  ``G_disp(s) = G_vel(s)·s``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import control
import numpy as np

from ..checks import check_choice, check_positive
from ..config import from_table, read_toml
from ..errors import ConfigError, ParameterError, ParameterTypeError

__all__ = ["G", "Wheels", "VehicleParameters", "wheels_of", "RoadInput", "read_toml"]

G = 9.81  #: gravitational acceleration, m/s²

RoadInput = Literal["displacement", "velocity"]


@dataclass(frozen=True)
class Wheels:
    """Where the wheels of a model meet the road.

    Parameters
    ----------
    names : tuple of str
        Wheel suffixes in input order (``("f", "r")``; the quarter car's single wheel is
        ``("",)``); the road inputs are ``q_<name>`` (``q`` for ``""``) or ``q_<name>_dot``.
    x : tuple of float
        Longitudinal position of each wheel relative to the front axle, m (front 0, rear −L).
    y : tuple of float
        Lateral position of each wheel, m (positive to the left); wheels with the same y run
        in the same track.

    Examples
    --------
    >>> w = Wheels(("f", "r"), (0.0, -2.8), (0.0, 0.0))
    >>> w.inputs("velocity"), w.wheelbase, w.tracks
    (['q_f_dot', 'q_r_dot'], 2.8, (0.0,))
    """

    names: tuple
    x: tuple
    y: tuple

    def __post_init__(self):
        n = len(self.names)
        if n == 0 or len(self.x) != n or len(self.y) != n:
            raise ParameterError("wheels", f"{n} names, {len(self.x)} x, {len(self.y)} y",
                                 "as many positions as wheel names (at least one)")
        object.__setattr__(self, "names", tuple(str(s) for s in self.names))
        object.__setattr__(self, "x", tuple(float(v) for v in self.x))
        object.__setattr__(self, "y", tuple(float(v) for v in self.y))
        if max(self.x) != 0.0 or not all(math.isfinite(v) for v in self.x + self.y):
            raise ParameterError("wheels.x", self.x, "finite positions with the front axle "
                                 "at 0 and the others behind it (<= 0)")

    def inputs(self, road_input: RoadInput = "displacement") -> list[str]:
        """Road input names of the model form (``q_f`` … or ``q_f_dot`` …)."""
        check_choice("road_input", road_input, ("displacement", "velocity"))
        suffix = "" if road_input == "displacement" else "_dot"
        return [("q_" + n if n else "q") + suffix for n in self.names]

    @property
    def lags(self) -> np.ndarray:
        """Distance (m) each wheel runs behind the front axle: −x."""
        return -np.asarray(self.x)

    @property
    def wheelbase(self) -> float:
        """Largest distance between wheels along the road, m (0 for one axle)."""
        return float(max(self.x) - min(self.x))

    @property
    def tracks(self) -> tuple:
        """Lateral positions of the distinct tracks, m, left first."""
        return tuple(sorted(set(self.y), reverse=True))

    @property
    def track_index(self) -> np.ndarray:
        """Index into :attr:`tracks` of every wheel."""
        return np.array([self.tracks.index(v) for v in self.y])

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"names": list(self.names), "x": list(self.x), "y": list(self.y)}


def wheels_of(sys, wheels=None, *, field: str = "wheels") -> Wheels:
    """The wheel geometry of ``sys``, checked against an explicit ``wheels``.

    A model made by ridebands carries its geometry (``sys.wheels``); a system built by the
    user (an interconnection) does not, and then ``wheels`` must be given — a
    :class:`Wheels`, a vehicle (its geometry) or, for a two-axle system, the wheelbase in m.
    A geometry given and carried that disagree is an error.

    Examples
    --------
    >>> import ridebands as rb
    >>> wheels_of(rb.half_car_model(rb.HalfCar(a=1.0, b=1.2))).wheelbase
    2.2
    >>> wheels_of(rb.half_car_model(), 2.2)
    Traceback (most recent call last):
    ...
    ridebands.errors.ParameterError: wheels = 2.2 is not allowed: the geometry the system \
carries (wheelbase 2.8 m); pass wheels only for a system without one
    """
    carried = getattr(sys, "wheels", None)
    given = None
    if wheels is not None:
        if isinstance(wheels, Wheels):
            given = wheels
        elif isinstance(wheels, VehicleParameters):
            given = wheels.wheels
        elif isinstance(wheels, bool) or not isinstance(wheels, int | float | np.floating):
            raise ParameterTypeError(field, wheels, "a ridebands Wheels, a vehicle, or a "
                                     "wheelbase in m")
        else:
            L = check_positive(field, wheels)
            given = Wheels(("f", "r"), (0.0, -L), (0.0, 0.0))
    if carried is not None and given is not None and not _same(carried, given):
        raise ParameterError(field, wheels, f"the geometry the system carries (wheelbase "
                             f"{carried.wheelbase:g} m); pass {field} only for a system "
                             "without one")
    w = carried if carried is not None else given
    if w is None:
        names = list(getattr(sys, "input_labels", []))
        for cand in (("f", "r"), ("fl", "fr", "rl", "rr")):
            if any(n in names for n in (f"q_{c}" for c in cand)) or \
                    any(n in names for n in (f"q_{c}_dot" for c in cand)):
                raise ParameterError(field, None, "the wheel geometry of this system (a "
                                     "Wheels, the vehicle, or the wheelbase in m): it carries "
                                     "none, and its front and rear inputs need it")
        return Wheels(("",), (0.0,), (0.0,))
    return w


def _same(a: Wheels, b: Wheels) -> bool:
    if len(a.names) != len(b.names):
        return False
    return bool(np.allclose(a.x, b.x, rtol=0, atol=1e-12)
                and np.allclose(a.y, b.y, rtol=0, atol=1e-12))


#: the plausible range of a vehicle parameter by its kind (its name's start): from a 1:10
#: model car to a mining truck, wide on purpose; outside it a parameter is a typo (1e-300 kg,
#: a 1000 km wheelbase) whose modes would be refused later as "fs too low" without naming it
PLAUSIBLE = {"m_": (1e-3, 1e6, "kg"), "J": (1e-6, 1e8, "kg·m²"), "k_": (1.0, 1e9, "N/m"),
             "c_": (1e-3, 1e8, "N·s/m"), "length": (1e-3, 100.0, "m")}


def _plausible(name: str) -> tuple:
    for start, bounds in PLAUSIBLE.items():
        if name.startswith(start):
            return bounds
    return PLAUSIBLE["length"]  # a, b, track_f, track_r


class VehicleParameters:
    """Base of the vehicle parameter dataclasses: validation, ``replace``, dict and TOML.

    Subclasses are frozen dataclasses of floats; the fields in ``_ZERO_OK`` may be zero, all
    others must be > 0.
    """

    _ZERO_OK: tuple = ()
    kind: str = ""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            x = check_positive(f.name, value, allow_zero=f.name in self._ZERO_OK)
            lo, hi, unit = _plausible(f.name)
            if x != 0 and not lo <= x <= hi:
                raise ParameterError(f.name, x, f"a value in [{lo:g}, {hi:g}] {unit} (beyond "
                                     "it no road vehicle, and modes no simulation rate can "
                                     "follow)")
            object.__setattr__(self, f.name, x)

    @classmethod
    def field_names(cls) -> list[str]:
        """Names of the parameters, in order."""
        return [f.name for f in dataclasses.fields(cls)]

    def replace(self, **changes):
        """A copy with some fields changed (validated like a new instance)."""
        unknown = set(changes) - set(self.field_names())
        if unknown:
            name = sorted(unknown)[0]
            raise ParameterError(name, changes[name], f"a {type(self).__name__} field: "
                                 + ", ".join(self.field_names()))
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """Parameters as a plain dict (JSON- and TOML-ready)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict, *, source: str = "vehicle"):
        """Build from a dict such as a scenario's ``[vehicle]`` table
        (:func:`ridebands.config.from_table`: unknown keys refused, errors named by their TOML
        path)."""
        return from_table(cls, data, source, allowed=cls.field_names())

    @classmethod
    def from_toml(cls, path: str | Path):
        """Read parameters from a TOML file: fields at its top level, or in a ``[vehicle]``
        table (a scenario file; its ``kind`` key, if any, must name this model)."""
        data = read_toml(path)
        if "vehicle" in data and isinstance(data["vehicle"], dict):
            data = dict(data["vehicle"])
            kind = data.pop("kind", cls.kind)
            if kind != cls.kind:
                raise ConfigError(f"{path}: vehicle.kind", kind, f"{cls.kind!r} for a "
                                  f"{cls.__name__}")
        return cls.from_dict(data, source=str(path))

    # -- to be provided by subclasses -----------------------------------------------------
    @property
    def wheels(self) -> Wheels:  # pragma: no cover - interface
        raise NotImplementedError

    @property
    def static_tire_loads(self) -> tuple:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class _Mechanics:
    """The matrices of the equations of motion (see the module docstring)."""

    M: np.ndarray  # (n, n) diagonal mass matrix
    E: np.ndarray  # (c, n) suspension deflections d = E·g
    Ks: np.ndarray  # (c, c) suspension stiffness (with anti-roll bars)
    Cs: np.ndarray  # (c, c)
    Kt: np.ndarray  # (c,) tire stiffness
    Ct: np.ndarray  # (c,) tire damping
    coords: list  # names of g
    wheels: Wheels
    accel_outputs: list  # [(name, row vector on g̈)] acceleration outputs
    name: str


def _wheel_cols(mech: _Mechanics) -> list[int]:
    n, c = mech.M.shape[0], mech.E.shape[0]
    return list(range(n - c, n))


def assemble(mech: _Mechanics, actuators: bool, road_input: RoadInput) -> control.StateSpace:
    """The named StateSpace of ``mech`` in either form (see the module docstring)."""
    check_choice("road_input", road_input, ("displacement", "velocity"))
    if not isinstance(actuators, bool | np.bool_):
        raise ParameterTypeError("actuators", actuators, "True or False")
    n, c = mech.M.shape[0], mech.E.shape[0]
    Minv = np.diag(1.0 / np.diag(mech.M))
    S = np.zeros((c, n))
    S[:, _wheel_cols(mech)] = np.eye(c)
    Kt, Ct = np.diag(mech.Kt), np.diag(mech.Ct)
    Fu = mech.E.T  # generalized forces of u
    suffix = [("_" + w if w else "") for w in mech.wheels.names]
    u_names = [f"u{s}" for s in suffix] if actuators else []
    acc_names = [a for a, _ in mech.accel_outputs]
    Racc = np.array([r for _, r in mech.accel_outputs])
    if road_input == "displacement":
        if np.any(mech.Ct > 0):
            raise ParameterError("road_input", road_input, "'velocity' for a model with tire "
                                 "damping (its tire force needs the road velocity)")
        # M g̈ = −(EᵀK_sE + SᵀK_tS) g − EᵀC_sE ġ + SᵀK_t q + Eᵀu
        K = mech.E.T @ mech.Ks @ mech.E + S.T @ Kt @ S
        C = mech.E.T @ mech.Cs @ mech.E
        pos, vel = list(range(0, 2 * n, 2)), list(range(1, 2 * n, 2))
        A = np.zeros((2 * n, 2 * n))
        A[pos, vel] = 1.0
        A[np.ix_(vel, pos)] = -Minv @ K
        A[np.ix_(vel, vel)] = -Minv @ C
        F = np.hstack([S.T @ Kt] + ([Fu] if actuators else []))
        B = np.zeros((2 * n, F.shape[1]))
        B[vel] = Minv @ F
        rows_C, rows_D = [], []
        for r in Racc:  # accelerations: r·g̈ = r·(A_vel·x + B_vel·u)
            rows_C.append(r @ A[vel])
            rows_D.append(r @ B[vel])
        for i in range(c):  # deflections d_i
            row = np.zeros(2 * n)
            row[pos] = mech.E[i]
            rows_C.append(row)
            rows_D.append(np.zeros(F.shape[1]))
        for i in range(c):  # tire loads k_t (z_u − q)
            row = np.zeros(2 * n)
            row[pos] = Kt[i, i] * S[i]
            d = np.zeros(F.shape[1])
            d[i] = -Kt[i, i]
            rows_C.append(row)
            rows_D.append(d)
        states = [s for g in mech.coords for s in (g, g + "_dot")]
        inputs = mech.wheels.inputs("displacement") + u_names
    else:
        # x = [d, e, ġ]: ḋ = E ġ, ė = S ġ − q̇,
        # M g̈ = −Eᵀ(K_s d + C_s E ġ) − Sᵀ(K_t e + C_t (S ġ − q̇)) + Eᵀ u
        N = 2 * c + n
        A = np.zeros((N, N))
        A[0:c, 2 * c:] = mech.E
        A[c:2 * c, 2 * c:] = S
        A[2 * c:, 0:c] = -Minv @ mech.E.T @ mech.Ks
        A[2 * c:, c:2 * c] = -Minv @ S.T @ Kt
        A[2 * c:, 2 * c:] = -Minv @ (mech.E.T @ mech.Cs @ mech.E + S.T @ Ct @ S)
        m = c + (c if actuators else 0)
        B = np.zeros((N, m))
        B[c:2 * c, 0:c] = -np.eye(c)
        B[2 * c:, 0:c] = Minv @ S.T @ Ct
        if actuators:
            B[2 * c:, c:] = Minv @ Fu
        rows_C, rows_D = [], []
        for r in Racc:
            rows_C.append(r @ A[2 * c:])
            rows_D.append(r @ B[2 * c:])
        for i in range(c):
            row = np.zeros(N)
            row[i] = 1.0
            rows_C.append(row)
            rows_D.append(np.zeros(m))
        for i in range(c):  # k_t e + c_t ė
            row = np.zeros(N)
            row[c + i] = Kt[i, i]
            row[2 * c:] += Ct[i, i] * S[i]
            d = np.zeros(m)
            d[i] = -Ct[i, i]
            rows_C.append(row)
            rows_D.append(d)
        states = ([f"defl{s}" for s in suffix] + [f"tire_defl{s}" for s in suffix]
                  + [g + "_dot" for g in mech.coords])
        inputs = mech.wheels.inputs("velocity") + u_names
    outputs = acc_names + [f"defl{s}" for s in suffix] + [f"tire{s}" for s in suffix]
    sys = control.ss(A, B, np.array(rows_C), np.array(rows_D), states=states, inputs=inputs,
                     outputs=outputs,
                     name=mech.name + ("" if road_input == "displacement" else "_velocity"))
    sys.wheels = mech.wheels
    return sys
