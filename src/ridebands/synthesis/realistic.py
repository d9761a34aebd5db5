"""Designs an engineer could build (layer 6): measured outputs with noise, actuator dynamics,
ISO 2631-1 comfort objectives and payload robustness, on the engine (docs/control.md,
"Realistic designs").

**Plant blocks** (named ``control.StateSpace`` systems joined by ``control.interconnect``):

* :class:`Actuator` — per corner u = ω/(s + ω)·u_cmd (default ω = 60 rad/s, a hydraulic
  class; ``bandwidth=inf``: an ideal force), an optional transport delay by a first-order
  Padé section (in the synthesis and in the simulation);
* :class:`Sensors` — body accelerometers above every wheel, suspension deflection sensors,
  optional wheel accelerometers and pitch/roll-rate gyros, each with a white noise of the
  given one-sided amplitude spectral density (a density of 0: sensor not fitted);
* comfort objective — Wk on z̈ and We on pitch (× 0.40 m/rad) and roll (× 0.63 m/rad) as
  balanced rational weights (:func:`ridebands.synthesis.weights.comfort_weight`), so that the
  H2 norm of the synthesis plant *is* the stationary comfort measure at the design speed;
* :class:`Payload` — the sprung mass and its inertias scaled together by 1 ± ``mass``: the
  closed loop of a strictly proper controller is affine in 1/m, so a quadratic certificate
  at the two vertices covers every payload between them.

**The disturbance in physical units.** The road velocity of an ISO road is white in time at
constant speed (waviness 2): one-sided density S_q̇ = 4π²·G_d(n0)·n0²·v. The synthesis scales
each road input by √(S_q̇/2) and each noise input by a/√2 (a its amplitude density), so a
unit-intensity white disturbance stands for the real road and sensors, and an H2 norm² is a
variance. The design speed is the highest speed of the case (the limits bind there, and the
road dominates the noise least there).

**Weights** (:class:`ComfortWeights`): the H2 objective is
z = [Wk·z̈, ρ_p·0.40·We·φ̈, ρ_r·0.63·We·θ̈, ρ_s·c·defl/stroke, ρ_t·c·tire/static load,
ρ_u·c·u/force, ρ_c·c·u_cmd/force] (c the crest factor, 3): pitch carries its own weight
because a_v barely sees it (0.40·We is small beside Wk). The hard limits enter as H2 bounds,
RMS·c <= limit; the time-domain check on the caller's case is the judge, and a broken limit
doubles the weight of its family (at most twice) before the design is reported as failing.

**Designs** (each a :class:`~ridebands.synthesis.Design` with the controller as a
``control.StateSpace``):

* ``h2`` — comfort-weighted H2 *state* feedback, ideal actuator, no noise: the upper bound of
  what feedback can do on the comfort measure (a dynamic controller: the weights' states);
* ``h2-of`` — comfort-weighted H2 output feedback from the sensors, with the actuator;
* ``hinf-of`` / ``ffhinf-of`` — output-feedback H∞ on the body accelerations (entire band /
  the tracked DFD band) with the energy-to-peak limits of the state-feedback designs;
* ``robust`` — ``h2-of`` made robust over the payload: the LQG of the nominal car, of the
  interval's centre in 1/m and of each vertex, and the nominal LQG with loop transfer
  recovery (a fictitious input noise at four levels) are candidates; the one with the best
  worst-vertex H2 objective among those certified stable (with the margin) over the whole
  payload interval exactly, by the guardian map (:func:`payload_stability`), is kept (they
  are certified in the order of that objective until one is).
  Every vertex is verified (limits in the time domain, norms). The engine's robust V–K
  iteration (a common Lyapunov matrix) took 455 s on the half car and ended in a solver
  failure, and a common quadratic Lyapunov function (:func:`quadratic_stability`) was not
  found for loops the guardian map certifies: both are conservative where the exact test
  is not.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import control
import cvxpy as cp
import numpy as np

from ..checks import check_band, check_positive
from ..errors import ConfigError, DesignError, LimitViolation, ParameterError, ParameterTypeError
from ..excitation import SensorNoise
from ..parallel import map_processes
from ..road import N0, ISORoad, as_road
from ..vehicles import VehicleParameters, vehicle_model
from .designs import Design, _check, _constraints, _vehicle, finish_design
from .engine import OutputLimit, h2syn, hinfsyn, lft
from .lmi import solve
from .plants import (
    WARP_LEAK,
    Constraints,
    control_inputs,
    kinematic_modes,
    performance_outputs,
    road_velocity_inputs,
    tire_spring_load,
)
from .verify import TimeDomainCheck, verify_design
from .weights import comfort_weight

__all__ = ["Actuator", "Sensors", "Payload", "ComfortWeights", "physical_plant",
           "comfort_plant", "hinf_plant", "output_feedback_loop", "road_velocity_density",
           "design_h2", "design_h2_of", "design_hinf_of", "design_robust",
           "quadratic_stability", "payload_stability", "REALISTIC_METHODS"]

#: the realistic design methods
REALISTIC_METHODS = ("h2", "h2-of", "hinf-of", "ffhinf-of", "robust")

_SEAT = {"phi_c_ddot": 0.40, "theta_c_ddot": 0.63}  # ISO 2631-1 §8.2 multiplying factors


# -- the blocks ---------------------------------------------------------------------------------

#: the fastest finite actuator lag, rad/s (16 kHz: beyond, use an ideal actuator)
MAX_BANDWIDTH = 1e5


@dataclass(frozen=True)
class Actuator:
    """Corner actuators: first-order lag and optional transport delay.

    Parameters
    ----------
    bandwidth : float
        ω of u = ω/(s + ω)·u_cmd, rad/s (default 60, a hydraulic class); ``math.inf``: an
        ideal force actuator.
    delay : float
        Transport delay, s (first-order Padé section, in the synthesis and the simulation).

    Examples
    --------
    >>> Actuator().to_dict(), Actuator(math.inf).ideal
    ({'bandwidth': 60.0, 'delay': 0.0}, True)
    """

    bandwidth: float = 60.0
    delay: float = 0.0

    def __post_init__(self):
        try:  # a number (not a string, a bool or None), 0 < ω <= MAX_BANDWIDTH, or inf
            bw = check_positive("actuator.bandwidth", self.bandwidth, allow_inf=True,
                                maximum=MAX_BANDWIDTH)
        except ParameterError:
            raise ParameterError("actuator.bandwidth", self.bandwidth, "a bandwidth > 0 rad/s, "
                                 f"at most {MAX_BANDWIDTH:g} (inf or 'ideal': an ideal "
                                 "actuator; faster lags only make the synthesis "
                                 "ill-conditioned)") from None
        object.__setattr__(self, "bandwidth", bw)
        object.__setattr__(self, "delay", check_positive("actuator.delay", self.delay,
                                                         allow_zero=True))
        if self.delay > 0.1:
            raise ParameterError("actuator.delay", self.delay, "a delay <= 0.1 s (a first-"
                                 "order Padé section is not valid beyond)")

    @property
    def ideal(self) -> bool:
        """An ideal force actuator (no lag, no delay)."""
        return math.isinf(self.bandwidth) and self.delay == 0

    def to_dict(self) -> dict:
        """The ``[actuator]`` table of a scenario."""
        return {"bandwidth": self.bandwidth, "delay": self.delay}

    @classmethod
    def from_dict(cls, d: dict, *, source: str = "actuator") -> Actuator:
        """From a scenario's ``[actuator]`` table (``bandwidth = "ideal"`` allowed).

        Parameters
        ----------
        d : dict
        source : str
        """
        return _from_table(cls, d, source, {"bandwidth": lambda v: math.inf if v == "ideal"
                                            else v})


@dataclass(frozen=True)
class Sensors:
    """The measured outputs and their noise (one-sided amplitude spectral densities; 0: the
    sensor is not fitted — a fitted sensor without noise is not physical and would make the
    H2 problem singular).

    Parameters
    ----------
    body_accel : float
        Body accelerometers above each wheel, m/s²/√Hz (default 0.01, an automotive MEMS
        part).
    deflection : float
        Suspension deflection (stroke) sensors at each corner, m/√Hz (default 5e-4).
    wheel_accel : float
        Wheel (unsprung-mass) accelerometers, m/s²/√Hz (default 0: not fitted).
    pitch_rate, roll_rate : float
        Body rate gyros, rad/s/√Hz (default 0: not fitted).

    Examples
    --------
    >>> from ridebands.vehicles import HalfCar
    >>> Sensors().channels(HalfCar())
    {'acc_f': 0.01, 'acc_r': 0.01, 'defl_f': 0.0005, 'defl_r': 0.0005}
    """

    body_accel: float = 0.01
    deflection: float = 5e-4
    wheel_accel: float = 0.0
    pitch_rate: float = 0.0
    roll_rate: float = 0.0

    def __post_init__(self):
        for f in ("body_accel", "deflection", "wheel_accel", "pitch_rate", "roll_rate"):
            object.__setattr__(self, f, check_positive(f"sensors.{f}", getattr(self, f),
                                                       allow_zero=True))
        if self.body_accel == 0 and self.deflection == 0 and self.wheel_accel == 0:
            raise ParameterError("sensors", self.to_dict(), "at least one fitted sensor per "
                                 "corner (body or wheel accelerometers, or deflection)")

    def channels(self, vehicle: VehicleParameters) -> dict:
        """Sensor name → amplitude density, for a vehicle.

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        out = {}
        sfx = _suffixes(vehicle)
        for kind, asd in (("acc", self.body_accel), ("defl", self.deflection),
                          ("wacc", self.wheel_accel)):
            if asd > 0:
                out.update({f"{kind}{s}": asd for s in sfx})
        if self.pitch_rate > 0 and vehicle.kind != "quarter":
            out["gyro_pitch"] = self.pitch_rate
        if self.roll_rate > 0 and vehicle.kind == "full":
            out["gyro_roll"] = self.roll_rate
        return out

    def scaled(self, factor: float) -> Sensors:
        """Every noise density × ``factor``.

        Parameters
        ----------
        factor : float
        """
        f = check_positive("factor", factor)
        return Sensors(*(getattr(self, k) * f for k in ("body_accel", "deflection",
                                                           "wheel_accel", "pitch_rate",
                                                           "roll_rate")))

    def to_dict(self) -> dict:
        """The ``[sensors]`` table of a scenario."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict, *, source: str = "sensors") -> Sensors:
        """From a scenario's ``[sensors]`` table.

        Parameters
        ----------
        d : dict
        source : str
        """
        return _from_table(cls, d, source)


@dataclass(frozen=True)
class Payload:
    """The payload polytope: the sprung mass and its inertias scaled together by 1 ± mass.

    Parameters
    ----------
    mass : float
        Relative half-range (default 0.2: ±20 %).

    Examples
    --------
    >>> from ridebands.vehicles import HalfCar
    >>> [c.m_c for c in Payload().vehicles(HalfCar())]
    [544.0, 816.0]
    """

    mass: float = 0.2

    def __post_init__(self):
        m = check_positive("payload.mass", self.mass)
        if m >= 0.9:
            raise ParameterError("payload.mass", m, "a fraction below 0.9")

    def vehicles(self, vehicle: VehicleParameters) -> list:
        """The two vertex vehicles (light, heavy).

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        fields = {"quarter": ("m_s",), "half": ("m_c", "J_c"),
                  "full": ("m_c", "J_pitch", "J_roll")}[vehicle.kind]
        return [dataclasses.replace(vehicle, **{f: getattr(vehicle, f) * s for f in fields})
                for s in (1 - self.mass, 1 + self.mass)]

    def to_dict(self) -> dict:
        """The ``[payload]`` table of a scenario."""
        return {"mass": self.mass}

    @classmethod
    def from_dict(cls, d: dict, *, source: str = "payload") -> Payload:
        """From a scenario's ``[payload]`` table.

        Parameters
        ----------
        d : dict
        source : str
        """
        return _from_table(cls, d, source)


@dataclass(frozen=True)
class ComfortWeights:
    """Weights of the realistic designs' objective (module docstring).

    Parameters
    ----------
    pitch, roll : float
        ρ_p, ρ_r on the seat-factored We-weighted pitch and roll.
    stroke, load, force : float
        ρ_s, ρ_t, ρ_u on the strokes, tire loads and forces (normalised by their limits ×
        the crest factor).
    command : float
        ρ_c on the actuator commands.
    crest : float
        Crest factor c of the H2 limits RMS·c <= limit.

    Examples
    --------
    >>> ComfortWeights().pitch
    6.0
    """

    pitch: float = 6.0
    roll: float = 6.0
    stroke: float = 0.3
    load: float = 0.3
    force: float = 0.1
    command: float = 0.01
    crest: float = 3.0

    def __post_init__(self):
        for f in ("pitch", "roll", "stroke", "load", "force", "command", "crest"):
            object.__setattr__(self, f, check_positive(f"weights.{f}", getattr(self, f)))

    def to_dict(self) -> dict:
        """JSON-ready."""
        return dataclasses.asdict(self)


def _from_table(cls, d, source, convert=None):
    if not isinstance(d, dict):
        raise ConfigError(source, d, "a table")
    names = [f.name for f in dataclasses.fields(cls)]
    for k in d:
        if k not in names:
            raise ConfigError(f"{source}.{k}", d[k], "one of " + ", ".join(names))
    kw = {k: (convert or {}).get(k, lambda v: v)(v) for k, v in d.items()}
    try:
        return cls(**kw)
    except (ParameterError, ParameterTypeError, TypeError, ValueError) as e:
        field = str(getattr(e, "field", "") or "")  # "actuator.delay", or the block itself
        path = f"{source}.{field.split('.', 1)[1]}" if "." in field else source
        raise ConfigError(path, getattr(e, "value", d),
                          getattr(e, "allowed", str(e))) from None


def _suffixes(vehicle) -> list[str]:
    return [("_" + w if w else "") for w in vehicle.wheels.names]


def road_velocity_density(road, speed: float, f_ref: float = 1.5) -> float:
    """One-sided density of one wheel's road velocity q̇ at ``speed``, (m/s)²/Hz, at
    ``f_ref`` Hz: 4π²·G_d(n0)·n0²·v for an ISO road of waviness 2 (white in time); for other
    roads the value at ``f_ref`` (the comfort band), where the weighted response lives.

    Parameters
    ----------
    road : str, ISORoad or FilteredNoiseRoad
    speed : float
        m/s.
    f_ref : float
        Hz.

    Examples
    --------
    >>> round(road_velocity_density("C", 20.0), 7)   # 4π²·256e-6·0.1²·20
    0.0020213
    """
    road = as_road(road)
    v = check_positive("speed", speed)
    f = check_positive("f_ref", f_ref)
    if isinstance(road, ISORoad) and road.waviness == 2.0:
        return 4 * math.pi**2 * road.G0 * N0**2 * v
    return float((2 * math.pi * f) ** 2 * road.psd(np.array([f / v]))[0] / v)


# -- the physical plant ---------------------------------------------------------------------

def _sensor_rows(G: control.StateSpace, vehicle, channels: dict):
    """C and D rows (on G's states and inputs) of every sensor's true signal."""
    out, states = list(G.output_labels), list(G.state_labels)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    kind = vehicle.kind
    rows_C, rows_D = [], []
    for name in channels:
        sensor, _, w = name.partition("_")
        s = f"_{w}" if w else ""
        if sensor == "acc":
            if kind == "quarter":
                i = out.index("z_s_ddot")
                c, d = C[i], D[i]
            elif kind == "half":
                iz, ip = out.index("z_c_ddot"), out.index("phi_c_ddot")
                arm = vehicle.a if w == "f" else -vehicle.b
                c, d = C[iz] + arm * C[ip], D[iz] + arm * D[ip]
            else:
                i = out.index(f"z{s}_ddot")
                c, d = C[i], D[i]
        elif sensor == "defl":
            i = out.index(f"defl{s}")
            c, d = C[i], D[i]
        elif sensor == "wacc":
            st = {"quarter": "z_u_dot", "half": f"z_t{w}_dot", "full": f"z{s}_dot"}[kind]
            i = states.index(st)
            c, d = A[i], B[i]
        else:  # gyros: a rate state
            i = states.index("phi_c_dot" if name == "gyro_pitch" else "theta_c_dot")
            c, d = np.eye(A.shape[0])[i], np.zeros(B.shape[1])
        rows_C.append(c)
        rows_D.append(d)
    return np.array(rows_C), np.array(rows_D)


def physical_plant(vehicle: VehicleParameters, actuator: Actuator | None = None,
                   sensors: Sensors | None = None) -> control.StateSpace:
    """The vehicle with its actuators and sensors, in physical units.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    actuator : Actuator, optional
    sensors : Sensors, optional

    Returns
    -------
    control.StateSpace
        Inputs: the road velocities, the sensor noises ``n_<sensor>`` (physical units) and
        the commands ``u_<w>_cmd`` (equal to the forces for an ideal actuator); outputs: the
        vehicle's outputs, the forces ``u_<w>`` and the measurements ``<sensor>_m``;
        ``.wheels`` carries the geometry.

    Examples
    --------
    >>> from ridebands.vehicles import HalfCar
    >>> P = physical_plant(HalfCar())
    >>> P.nstates, P.input_labels[-2:], P.output_labels[-1]
    (10, ['u_f_cmd', 'u_r_cmd'], 'defl_r_m')
    """
    vehicle = _vehicle(vehicle)
    actuator = Actuator() if actuator is None else actuator
    sensors = Sensors() if sensors is None else sensors
    if not isinstance(actuator, Actuator):
        raise ParameterTypeError("actuator", actuator, "a ridebands.synthesis.Actuator")
    if not isinstance(sensors, Sensors):
        raise ParameterTypeError("sensors", sensors, "a ridebands.synthesis.Sensors")
    G = vehicle_model(vehicle, actuators=True, road_input="velocity")
    w, u = road_velocity_inputs(vehicle), control_inputs(vehicle)
    ch = sensors.channels(vehicle)
    Cs, Ds = _sensor_rows(G, vehicle, ch)
    nu = len(u)
    nw = len(w)
    # the vehicle with the forces and the sensors' true signals as extra outputs
    C = np.vstack([np.asarray(G.C), np.zeros((nu, G.nstates)), Cs])
    D = np.vstack([np.asarray(G.D), np.hstack([np.zeros((nu, nw)), np.eye(nu)]), Ds])
    sens_true = [f"{s}_true" for s in ch]
    veh = control.ss(G.A, G.B, C, D, states=G.state_labels, inputs=G.input_labels,
                     outputs=list(G.output_labels) + [f"{x}_out" for x in u] + sens_true,
                     name="vehicle")
    blocks = [veh]
    cmd = [f"{x}_cmd" for x in u]
    chain_in = cmd
    # the command → force chain (an identity for an ideal actuator)
    if actuator.delay > 0:
        tau = actuator.delay
        # e^{−sτ} ≈ (2/τ − s)/(2/τ + s) = −1 + (4/τ)/(s + 2/τ)
        pade = control.ss(-2 / tau * np.eye(nu), 4 / tau * np.eye(nu),
                          np.eye(nu), -np.eye(nu), inputs=cmd,
                          outputs=[f"{x}_late" for x in u],
                          states=[f"{x}_delay" for x in u], name="delay")
        blocks.append(pade)
        chain_in = [f"{x}_late" for x in u]
    if math.isinf(actuator.bandwidth):
        lag = control.ss([], [], [], np.eye(nu), inputs=chain_in, outputs=u, name="act")
    else:
        om = actuator.bandwidth
        lag = control.ss(-om * np.eye(nu), om * np.eye(nu), np.eye(nu), np.zeros((nu, nu)),
                         inputs=chain_in, outputs=u, states=[f"{x}_act" for x in u],
                         name="actuators")
    blocks.append(lag)
    noise = [f"n_{s}" for s in ch]
    sens = control.ss([], [], [], np.hstack([np.eye(len(ch)), np.eye(len(ch))]),
                      inputs=sens_true + noise, outputs=[f"{s}_m" for s in ch], name="sensors")
    blocks.append(sens)
    outputs = list(G.output_labels) + [f"{x}_out" for x in u] + [f"{s}_m" for s in ch]
    P = control.interconnect(blocks, inputs=w + noise + cmd, outputs=outputs,
                             name=f"{vehicle.kind}_car_realistic", check_unused=False)
    P = control.ss(P.A, P.B, P.C, P.D, states=P.state_labels, inputs=P.input_labels,
                   outputs=list(G.output_labels) + u + [f"{s}_m" for s in ch], name=P.name)
    P.wheels = vehicle.wheels
    return P


# -- the synthesis plants -------------------------------------------------------------------

def _scaled_inputs(G, scales: dict):
    B, D = np.asarray(G.B, dtype=float).copy(), np.asarray(G.D, dtype=float).copy()
    for name, s in scales.items():
        j = list(G.input_labels).index(name)
        B[:, j] *= s
        D[:, j] *= s
    return control.ss(G.A, B, G.C, D, states=G.state_labels, inputs=G.input_labels,
                      outputs=G.output_labels, name=G.name)


def _design_speed(speed):
    return check_positive("speed", speed)


def comfort_plant(vehicle: VehicleParameters, constraints: Constraints | None = None, *,
                  actuator: Actuator | None = None, sensors: Sensors | None = None,
                  weights: ComfortWeights | None = None, speed: float = 20.0, road="C",
                  state_feedback: bool = False):
    """The H2 synthesis plant of the comfort designs (module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
    actuator : Actuator, optional
    sensors : Sensors, optional
    weights : ComfortWeights, optional
    speed : float
        Design speed, m/s.
    road : str or ISORoad
    state_feedback : bool
        No measurements (the ``h2`` ideal design).

    Returns
    -------
    P : control.StateSpace
    nmeas, ncon : int
    limits : list of OutputLimit
        The H2 limits (RMS·crest <= limit) on P's ``lim_*`` outputs.

    Examples
    --------
    >>> from ridebands.vehicles import HalfCar
    >>> P, nmeas, ncon, limits = comfort_plant(HalfCar())
    >>> P.nstates, nmeas, ncon, len(limits)
    (20, 4, 2, 6)
    """
    vehicle, c = _vehicle(vehicle), _constraints(constraints)
    wts = ComfortWeights() if weights is None else weights
    # the tire-load limit on its spring part k_t·(z_u − q) (plants.tire_spring_load)
    G = tire_spring_load(physical_plant(vehicle, actuator, sensors), vehicle)
    w = road_velocity_inputs(vehicle)
    ch = (Sensors() if sensors is None else sensors).channels(vehicle)
    S = road_velocity_density(road, _design_speed(speed))
    scales = {x: math.sqrt(S / 2) for x in w}
    scales.update({f"n_{s}": a / math.sqrt(2) for s, a in ch.items()})
    Gs = _scaled_inputs(G, scales)
    cmd = [x for x in G.input_labels if x not in w and not x.startswith("n_")]
    sfx = _suffixes(vehicle)
    loads = vehicle.static_tire_loads
    k = wts.crest
    blocks = [Gs]
    perf = performance_outputs(vehicle)
    z = []
    for out in perf:
        if out in _SEAT:
            rho = wts.pitch if out == "phi_c_ddot" else wts.roll
            W = comfort_weight("We", band_limit=False, factor=_SEAT[out] * rho, signal=out)
        else:
            W = comfort_weight("Wk", band_limit=False, signal=out)
        blocks.append(W)
        z.append(f"{out}_w")
    static = []  # (output name, source signal, gain)
    for s, load in zip(sfx, loads, strict=True):
        static += [(f"stroke{s}", f"defl{s}", wts.stroke * k / c.stroke),
                   (f"load{s}", f"tire{s}", wts.load * k / load),
                   (f"force{s}", f"u{s}", wts.force * k / c.force)]
    static += [(f"command{s}", x, wts.command * k / c.force) for s, x in zip(sfx, cmd,
                                                                             strict=True)]
    lims = []
    for s, load in zip(sfx, loads, strict=True):
        lims += [(f"lim_stroke{s}", f"defl{s}", k / c.stroke),
                 (f"lim_load{s}", f"tire{s}", k / load),
                 (f"lim_force{s}", f"u{s}", k / c.force)]
    for name, src, g in static + lims:
        blocks.append(control.ss([], [], [], [[g]], inputs=[src], outputs=[name],
                                 name=f"w_{name}"))
    z += [n for n, _, _ in static]
    limit_names = [n for n, _, _ in lims]
    meas = [] if state_feedback else [f"{s}_m" for s in ch]
    ins = w + ([] if state_feedback else [f"n_{s}" for s in ch]) + cmd
    P = control.interconnect(blocks, inputs=ins, outputs=z + limit_names + meas,
                             name=f"{vehicle.kind}_comfort_plant", check_unused=False)
    P = _leak_warp(P, vehicle, len(cmd))
    limits = [OutputLimit(n, 1.0, "h2") for n in limit_names]
    return P, len(meas), len(cmd), limits


def band_weight(band_hz, signal: str) -> control.StateSpace:
    """The band-pass weight B·s/(s² + B·s + ω0²) (ω0² = ω1·ω2, B = ω2 − ω1): gain 1 at
    ω0 and 1/√2 at the band's edges, the frequency weight of ``ffhinf-of``.

    Parameters
    ----------
    band_hz : (float, float)
    signal : str
        Input name; the output is ``signal + "_w"``.

    Examples
    --------
    >>> import numpy as np
    >>> W = band_weight((1.0, 4.0), "z")
    >>> [round(float(abs(W(2j * np.pi * f))), 4) for f in (1.0, 2.0, 4.0)]
    [0.7071, 1.0, 0.7071]
    """
    lo, hi = check_band("band_hz", band_hz, fmax=50.0)
    w1, w2 = 2 * math.pi * lo, 2 * math.pi * hi
    B, w0 = w2 - w1, math.sqrt(w1 * w2)
    return control.ss([[0.0, 1.0], [-w0 * w0, -B]], [[0.0], [1.0]], [[0.0, B]], [[0.0]],
                      inputs=[signal], outputs=[signal + "_w"],
                      states=[f"band_{signal}_{i}" for i in (1, 2)], name=f"band_{signal}")


def hinf_plant(vehicle: VehicleParameters, constraints: Constraints | None = None, *,
               actuator: Actuator | None = None, sensors: Sensors | None = None,
               weights: ComfortWeights | None = None, speed: float = 20.0, road="C",
               band_hz=None):
    """The H∞ synthesis plant of ``hinf-of``/``ffhinf-of``: road velocities in m/s (as the
    state-feedback designs), sensor noises relative to the road's density, objective the
    body accelerations [z̈, ρ_p·0.40·φ̈, ρ_r·0.63·θ̈], energy-to-peak limits on the normalised
    strokes, tire loads, forces and commands.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
    actuator, sensors, weights, speed, road :
        As :func:`comfort_plant`.
    band_hz : (float, float), optional
        Weight the objective by :func:`band_weight` (``ffhinf-of``).

    Returns
    -------
    P : control.StateSpace
    nmeas, ncon : int
    limits : list of OutputLimit

    Examples
    --------
    >>> from ridebands.vehicles import HalfCar
    >>> P, nmeas, ncon, limits = hinf_plant(HalfCar())
    >>> P.nstates, nmeas, len(limits)
    (10, 4, 8)
    """
    vehicle, c = _vehicle(vehicle), _constraints(constraints)
    wts = ComfortWeights() if weights is None else weights
    # the tire-load limit on its spring part k_t·(z_u − q) (plants.tire_spring_load)
    G = tire_spring_load(physical_plant(vehicle, actuator, sensors), vehicle)
    w = road_velocity_inputs(vehicle)
    ch = (Sensors() if sensors is None else sensors).channels(vehicle)
    S = road_velocity_density(road, _design_speed(speed))
    Gs = _scaled_inputs(G, {f"n_{s}": a / math.sqrt(S) for s, a in ch.items()})
    cmd = [x for x in G.input_labels if x not in w and not x.startswith("n_")]
    sfx = _suffixes(vehicle)
    loads = vehicle.static_tire_loads
    gains = []
    for out in performance_outputs(vehicle):
        rho = {"phi_c_ddot": wts.pitch * 0.40, "theta_c_ddot": wts.roll * 0.63}.get(out, 1.0)
        gains.append((f"{out}_s" if band_hz is not None else f"{out}_w", out, rho))
    lims = []
    for s, load in zip(sfx, loads, strict=True):
        lims += [(f"stroke{s}", f"defl{s}", 1 / c.stroke), (f"load{s}", f"tire{s}", 1 / load),
                 (f"force{s}", f"u{s}", 1 / c.force)]
    lims += [(f"command{s}", x, 1 / c.force) for s, x in zip(sfx, cmd, strict=True)]
    blocks = [Gs] + [control.ss([], [], [], [[g]], inputs=[src], outputs=[name],
                                name=f"w_{name}") for name, src, g in gains + lims]
    objective = [n for n, _, _ in gains]
    if band_hz is not None:
        perf = performance_outputs(vehicle)
        blocks += [band_weight(band_hz, f"{p}_s") for p in perf]
        objective = [f"{p}_s_w" for p in perf]
    meas = [f"{s}_m" for s in ch]
    P = control.interconnect(blocks, inputs=w + [f"n_{s}" for s in ch] + cmd,
                             outputs=objective + [n for n, _, _ in lims] + meas,
                             name=f"{vehicle.kind}_hinf_plant", check_unused=False)
    P = _leak_warp(P, vehicle, len(cmd))
    return P, len(meas), len(cmd), c.limits([n for n, _, _ in lims])


def _leak_warp(P, vehicle, ncon):
    """The synthesis plant as a StateSpace, with the full car's kinematic warp mode (λ = 0,
    reached by no force) moved to −WARP_LEAK as in :func:`suspension_plant`."""
    A = np.asarray(P.A, dtype=float)
    if vehicle.kind == "full":
        for v, w in kinematic_modes(A, np.asarray(P.B, dtype=float)[:, -ncon:]):
            A = A - WARP_LEAK * np.outer(v, w) / float(w @ v)
    out = control.ss(A, P.B, P.C, P.D, states=P.state_labels, inputs=P.input_labels,
                     outputs=P.output_labels, name=P.name)
    out.wheels = vehicle.wheels
    return out


# -- closed loops -----------------------------------------------------------------------------

def output_feedback_loop(vehicle: VehicleParameters, K: control.StateSpace,
                         actuator: Actuator | None = None, sensors: Sensors | None = None,
                         name: str = "closed_loop") -> control.StateSpace:
    """The physical closed loop of an output-feedback controller ``u_cmd = K·y_m``.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    K : control.StateSpace
        Inputs: the measurements ``<sensor>_m``; outputs: the commands.
    actuator, sensors : optional
    name : str

    Returns
    -------
    control.StateSpace
        Inputs: the road velocities and the sensor noises ``n_<sensor>`` (physical units);
        outputs: the vehicle's outputs and the forces. ``.wheels`` and ``.noise_inputs``.

    Examples
    --------
    >>> import control, numpy as np
    >>> from ridebands.vehicles import QuarterCar
    >>> P = physical_plant(QuarterCar())
    >>> K = control.ss([], [], [], np.zeros((1, 2)), inputs=["acc_m", "defl_m"],
    ...                outputs=["u_cmd"])
    >>> output_feedback_loop(QuarterCar(), K).input_labels
    ['q_dot', 'n_acc', 'n_defl']
    """
    G = physical_plant(vehicle, actuator, sensors)
    w = road_velocity_inputs(vehicle)
    noise = [x for x in G.input_labels if x.startswith("n_")]
    cmd = [x for x in G.input_labels if x not in w and x not in noise]
    meas = [x for x in G.output_labels if x.endswith("_m")]
    if list(K.input_labels) != meas or list(K.output_labels) != cmd:
        raise ParameterError("K", f"{list(K.input_labels)} → {list(K.output_labels)}",
                             f"a controller {meas} → {cmd}")
    cl = lft(G, K, len(meas), len(cmd), name)
    keep = [i for i, o in enumerate(cl.output_labels) if o not in meas]
    cl = control.ss(cl.A, cl.B, np.asarray(cl.C)[keep], np.asarray(cl.D)[keep],
                    states=cl.state_labels, inputs=cl.input_labels,
                    outputs=[cl.output_labels[i] for i in keep], name=name)
    cl.wheels = vehicle.wheels
    cl.noise_inputs = noise
    return cl


def _sf_comfort_controller(P, Kx, vehicle):
    """The ideal ``h2`` controller as a system: input the vehicle's states, states the comfort
    weights' (they are integrated inside the controller from the accelerations it causes)."""
    G = vehicle_model(vehicle, actuators=True, road_input="velocity")
    n = G.nstates
    Kd = np.asarray(Kx.D, dtype=float)
    Kv, Kf = Kd[:, :n], Kd[:, n:]
    A, B = np.asarray(P.A, dtype=float), np.asarray(P.B, dtype=float)
    nw = len(road_velocity_inputs(vehicle))
    # weight states ξ: ξ' = A_fx·x + A_ff·ξ + B_fu·u (P's rows below the vehicle's)
    Afx, Aff, Bfu = A[n:, :n], A[n:, n:], B[n:, nw:]
    Ak = Aff + Bfu @ Kf
    Bk = Afx + Bfu @ Kv
    u = control_inputs(vehicle)
    return control.ss(Ak, Bk, Kf, Kv, states=[f"xk_{s}" for s in P.state_labels[n:]],
                      inputs=[f"x_{s}" for s in G.state_labels], outputs=u, name="K_h2")


def _sf_comfort_loop(vehicle, K, name):
    G = vehicle_model(vehicle, actuators=True, road_input="velocity")
    n = G.nstates
    veh = control.ss(G.A, G.B, np.vstack([G.C, np.eye(n)]),
                     np.vstack([G.D, np.zeros((n, G.ninputs))]), states=G.state_labels,
                     inputs=G.input_labels, outputs=list(G.output_labels) + list(K.input_labels),
                     name="car")
    w, u = road_velocity_inputs(vehicle), control_inputs(vehicle)
    cl = control.interconnect([veh, K], inputs=w, outputs=list(G.output_labels) + u,
                              name=name, check_unused=False)
    cl = control.ss(cl.A, cl.B, cl.C, cl.D, states=cl.state_labels, inputs=cl.input_labels,
                    outputs=cl.output_labels, name=name)
    cl.wheels = vehicle.wheels
    cl.noise_inputs = []
    return cl


# -- the designs ---------------------------------------------------------------------------------

def _with_weight_tightening(once, weights: ComfortWeights, check, attempts: int = 3,
                            factor: float = 2.0):
    """Run ``once(weights)``; a broken limit in the time-domain check multiplies the weight of
    its family (stroke, tire load, force) by ``factor`` and designs again."""
    family = {"stroke": "stroke", "tire_load_ratio": "load", "force": "force"}
    wts = weights
    last, why = None, []
    for attempt in range(attempts):
        try:
            d = once(wts)
            d.extra["weights"] = wts.to_dict()
            d.extra["weights_tightened"] = attempt
            d.extra["tightened_because"] = why
            return d
        except LimitViolation as e:
            last = e
            why.append(str(e))
            if check is None or attempt == attempts - 1:
                break
            wts = dataclasses.replace(wts, **{family[k]: factor * getattr(wts, family[k])
                                              for k in e.broken})
    limits = ", ".join(f"{k.replace('_', '-')} (reached {v:.3g}, limit {lim:g})"
                       for k, (v, lim) in last.broken.items())
    how = "doubling" if factor == 2.0 else f"multiplying by {factor:g}"
    err = LimitViolation(f"{last} — after {how} the weights of the broken limits "
                         f"{attempts - 1} times; relax {limits} or choose another design",
                         last.broken, last.peaks)
    err.design = getattr(last, "design", None)
    if err.design is not None:  # the weights it was made with (its limit of performance)
        err.design.extra.setdefault("weights", wts.to_dict())
    raise err


def _noisy_check(check: TimeDomainCheck | None, channels: dict):
    """The check with the sensors' noise attached (a seeded realisation when the caller's
    inputs carry none, or carry other sensors)."""
    if check is None or not channels:
        return check
    have = check.inputs.noise
    if have is not None and all(k in have.asd and abs(have.asd[k] - a) <= 1e-12 * a
                                for k, a in channels.items()):
        return check
    t = check.timepts
    noise = SensorNoise(channels, float(t[-1]), 1.0 / float(t[1] - t[0]),
                        seed=have.seed if have is not None else 0, t0=float(t[0]))
    return TimeDomainCheck(check.inputs.with_noise(noise), t, check.label)


def _finish_loop(method, vehicle, c, controller, cl, bound, band, info, check, extra):
    return finish_design(method, vehicle, c, controller, cl, bound, band, info, check, extra)


def _options(actuator, sensors, weights, speed):
    actuator = Actuator() if actuator is None else actuator
    sensors = Sensors() if sensors is None else sensors
    weights = ComfortWeights() if weights is None else weights
    for name, v, cls in (("actuator", actuator, Actuator), ("sensors", sensors, Sensors),
                         ("weights", weights, ComfortWeights)):
        if not isinstance(v, cls):
            raise ParameterTypeError(name, v, f"a ridebands.synthesis.{cls.__name__}")
    return actuator, sensors, weights, _design_speed(speed)


def design_h2(car: VehicleParameters | None = None, constraints: Constraints | None = None, *,
              weights: ComfortWeights | None = None, report_band=(4.0, 7.0),
              check: TimeDomainCheck | None = None, speed: float = 20.0, road="C") -> Design:
    """``h2``: comfort-weighted H2 state feedback, ideal actuator, no noise — the upper bound
    of what feedback can do on the comfort measure (module docstring).

    Parameters
    ----------
    car : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    weights : ComfortWeights, optional
    report_band : (float, float)
        Band of the reported in-band peak, Hz.
    check : TimeDomainCheck, optional
    speed : float
        Design speed, m/s.
    road : str or ISORoad

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_h2(rb.QuarterCar())
    >>> d.controller.nstates, d.verified["max_real_eig"] < 0   # Wk's states
    (6, True)
    """
    car, c, check = _vehicle(car), _constraints(constraints), _check(check)
    band = check_band("report_band", report_band)
    _, _, weights, speed = _options(None, None, weights, speed)

    def once(wts):
        P, _, ncon, limits = comfort_plant(car, c, actuator=Actuator(math.inf),
                                           weights=wts, speed=speed, road=road,
                                           state_feedback=True)
        Kx, _, norm, info = h2syn(P, 0, ncon, constraints=limits, state_feedback=True,
                                  margin=c.margin, name="K_h2")
        K = _sf_comfort_controller(P, Kx, car)
        cl = _sf_comfort_loop(car, K, "h2")
        return _finish_loop("h2", car, c, K, cl, norm, band, info, check,
                            {"design_speed": speed, "h2_norm": norm})

    return _with_weight_tightening(once, weights, check)


def design_h2_of(car: VehicleParameters | None = None, constraints: Constraints | None = None,
                 *, actuator: Actuator | None = None, sensors: Sensors | None = None,
                 weights: ComfortWeights | None = None, report_band=(4.0, 7.0),
                 check: TimeDomainCheck | None = None, speed: float = 20.0,
                 road="C") -> Design:
    """``h2-of``: comfort-weighted H2 output feedback from the sensors, with the actuator and
    the H2 limits (the LQG optimum when no limit is active, :func:`h2syn`).

    Parameters
    ----------
    car : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    actuator : Actuator, optional
    sensors : Sensors, optional
    weights : ComfortWeights, optional
    report_band : (float, float)
    check : TimeDomainCheck, optional
        The case of the time-domain check; the sensors' noise is attached to it.
    speed : float
        Design speed, m/s.
    road : str or ISORoad

    Returns
    -------
    Design
        ``closed_loop`` inputs: road velocities and sensor noises.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_h2_of(rb.HalfCar())
    >>> d.controller.input_labels, d.controller.nstates
    (['acc_f_m', 'acc_r_m', 'defl_f_m', 'defl_r_m'], 20)
    """
    car, c, check = _vehicle(car), _constraints(constraints), _check(check)
    band = check_band("report_band", report_band)
    actuator, sensors, weights, speed = _options(actuator, sensors, weights, speed)
    check = _noisy_check(check, sensors.channels(car))

    def once(wts):
        return _h2_of_once(car, c, actuator, sensors, wts, speed, road, band, check, "h2-of")

    return _with_weight_tightening(once, weights, check)


def _shift_d22(P, nmeas, ncon):
    """P with D22 removed (the controller measures y − D22·u: it knows its own command) and
    the D22 taken out; an ideal force reaches the accelerometers directly."""
    D = np.array(P.D, dtype=float)  # a copy: P is left as it is
    D22 = D[-nmeas:, -ncon:].copy()
    if not np.any(D22):
        return P, None
    D[-nmeas:, -ncon:] = 0.0
    Q = control.ss(P.A, P.B, P.C, D, states=P.state_labels, inputs=P.input_labels,
                   outputs=P.output_labels, name=P.name)
    Q.wheels = getattr(P, "wheels", None)
    return Q, D22


def _unshift(K, D22):
    """u = K'·(y − D22·u) as a controller on y."""
    if D22 is None:
        return K
    F = control.ss([], [], [], D22, inputs=list(K.output_labels),
                   outputs=list(K.input_labels))
    out = control.feedback(K, F, sign=-1)
    return control.ss(out.A, out.B, out.C, out.D, states=out.nstates,
                      inputs=list(K.input_labels), outputs=list(K.output_labels),
                      name=K.name)


def _with_input_noise(P, nmeas, ncon, sigma):
    """P with a fictitious white disturbance of intensity σ² beside each command (loop
    transfer recovery, Doyle & Stein 1979): it enters the states and the measurements as the
    command does, so the Kalman filter learns to trust the model less where the payload
    changes it; it is kept out of the objective rows (the cost is of the real inputs)."""
    if sigma <= 0:
        return P
    B, D = np.asarray(P.B, dtype=float), np.asarray(P.D, dtype=float)
    nw = P.ninputs - ncon
    Bf = sigma * B[:, nw:]
    Df = np.zeros((P.noutputs, ncon))
    Df[-nmeas:] = sigma * D[-nmeas:, nw:]
    ins = list(P.input_labels)
    Q = control.ss(P.A, np.hstack([B[:, :nw], Bf, B[:, nw:]]), P.C,
                   np.hstack([D[:, :nw], Df, D[:, nw:]]), states=P.state_labels,
                   inputs=ins[:nw] + [f"ltr_{x}" for x in ins[nw:]] + ins[nw:],
                   outputs=P.output_labels, name=P.name)
    Q.wheels = getattr(P, "wheels", None)
    return Q


def _plant_of(car, c, actuator, sensors, wts, speed, road):
    """:func:`comfort_plant`, built once per process for the same arguments (the robust
    design's candidates and vertex checks ask for the same four plants over and over; every
    user of the result copies before changing it)."""
    args = (car, c, actuator, sensors, wts, speed, road)
    try:
        hash(args)
    except TypeError:  # an unhashable argument (a user's road class): no memo
        return comfort_plant(car, c, actuator=actuator, sensors=sensors, weights=wts,
                             speed=speed, road=road)
    return _plant_memo(*args)


@functools.lru_cache(maxsize=16)
def _plant_memo(car, c, actuator, sensors, wts, speed, road):
    return comfort_plant(car, c, actuator=actuator, sensors=sensors, weights=wts,
                         speed=speed, road=road)


def _h2_of_controller(car, c, actuator, sensors, wts, speed, road, method, ltr=0.0,
                      riccati=True):
    P, nmeas, ncon, limits = _plant_of(car, c, actuator, sensors, wts, speed, road)
    P = _with_input_noise(P, nmeas, ncon, ltr)
    P, D22 = _shift_d22(P, nmeas, ncon)
    K, _, norm, info = h2syn(P, nmeas, ncon, constraints=limits, margin=c.margin,
                             riccati=riccati, name=f"K_{method}")
    return _unshift(K, D22), norm, info


def _h2_of_once(car, c, actuator, sensors, wts, speed, road, band, check, method):
    K, norm, info = _h2_of_controller(car, c, actuator, sensors, wts, speed, road, method)
    cl = output_feedback_loop(car, K, actuator, sensors, method)
    return _finish_loop(method, car, c, K, cl, norm, band, info, check,
                        {"design_speed": speed, "h2_norm": norm,
                         "actuator": actuator.to_dict(), "sensors": sensors.to_dict()})


def _comfort_norm(v, K, c, actuator, sensors, wts, speed, road):
    """The H2 objective of controller K on vehicle v's comfort plant."""
    P, nmeas, ncon, _ = _plant_of(v, c, actuator, sensors, wts, speed, road)
    cl = lft(P, K, nmeas, ncon)
    z = [o for o in cl.output_labels if not o.startswith("lim_")]
    from .norms import h2_norm

    return h2_norm(cl, outputs=z)


def design_hinf_of(car: VehicleParameters | None = None,
                   constraints: Constraints | None = None, *, band_hz=None,
                   actuator: Actuator | None = None, sensors: Sensors | None = None,
                   weights: ComfortWeights | None = None, report_band=(4.0, 7.0),
                   check: TimeDomainCheck | None = None, speed: float = 20.0,
                   road="C") -> Design:
    """``hinf-of`` (``band_hz=None``) and ``ffhinf-of`` (aimed at ``band_hz``): output-feedback
    H∞ of the road velocities and sensor noises to the body accelerations, with energy-to-peak
    limits (:func:`hinf_plant`), in the engine's classic family.

    ``ffhinf-of`` weights the objective by the band-pass :func:`band_weight`: the engine's
    exact finite-frequency output feedback (generalized KYP, the dilated family) took 187 s
    for one solve of the 10-state half car and ended "optimal_inaccurate" (docs/control.md),
    so the design aims at the band through the weight, and its in-band peak is verified
    exactly (Hamiltonian test on the band).

    Parameters
    ----------
    car : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    band_hz : (float, float), optional
        The design band (FF-H∞).
    actuator, sensors, weights : optional
    report_band : (float, float)
        Band of the reported in-band peak (the design band for FF-H∞).
    check : TimeDomainCheck, optional
    speed : float
        The speed that scales the noise against the road, m/s.
    road : str or ISORoad

    Returns
    -------
    Design

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_hinf_of(rb.QuarterCar())
    >>> d.method, d.controller.nstates
    ('hinf-of', 5)
    """
    car, c, check = _vehicle(car), _constraints(constraints), _check(check)
    actuator, sensors, weights, speed = _options(actuator, sensors, weights, speed)
    method = "hinf-of" if band_hz is None else "ffhinf-of"
    band = check_band("band_hz", band_hz, fmax=50.0) if band_hz is not None else None
    rep = band if band is not None else check_band("report_band", report_band)
    check = _noisy_check(check, sensors.channels(car))

    def once(cc):
        P, nmeas, ncon, limits = hinf_plant(car, cc, actuator=actuator, sensors=sensors,
                                            weights=weights, speed=speed, road=road,
                                            band_hz=band)
        nobj = len(performance_outputs(car))
        # an ideal force reaches the accelerometers directly (D22 ≠ 0): design on y − D22·u,
        # which the controller knows, and close that loop inside it (the same closed loop)
        P, D22 = _shift_d22(P, nmeas, ncon)
        K, _, gamma, info = hinfsyn(P, nmeas, ncon, objective=list(P.output_labels[:nobj]),
                                    constraints=limits, margin=cc.margin, family="classic",
                                    name=f"K_{method}")
        K = _unshift(K, D22)
        cl = output_feedback_loop(car, K, actuator, sensors, method)
        return _finish_loop(method, car, cc, K, cl, info.certificate, rep, info, check,
                            {"gamma_verified": gamma, "design_speed": speed,
                             "actuator": actuator.to_dict(), "sensors": sensors.to_dict()})

    from .designs import with_tightening

    return with_tightening(once, c, check)


def quadratic_stability(loops, margin: float = 0.0) -> dict:
    """A common quadratic Lyapunov function of vertex closed loops: P ≻ 0 with
    A_iᵀP + P·A_i + 2·margin·P ≺ 0 for every i (one LMI; by convexity it holds on the whole
    polytope of the A_i).

    Parameters
    ----------
    loops : list of control.StateSpace
    margin : float
        Decay rate, 1/s.

    Returns
    -------
    dict
        ``certified`` (bool), ``status`` (the solver's), ``time_s``.

    Examples
    --------
    >>> import control
    >>> loops = [control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]),
    ...          control.ss([[-3.0]], [[1.0]], [[1.0]], [[0.0]])]
    >>> quadratic_stability(loops, margin=0.5)["certified"]
    True
    """
    import scipy.linalg

    from .verify import deflate_kinematic

    # a kinematic mode (the full car's warp, λ = 0 in every vertex, reached by nothing) is
    # not the controller's to stabilise: it is moved aside as in the verification
    As = [np.asarray(deflate_kinematic(sys).A, dtype=float) for sys in loops]
    n = As[0].shape[0]
    alpha = check_positive("margin", margin, allow_zero=True)
    # precondition: in the coordinates where the vertex mean's Lyapunov matrix (with the
    # margin) is the identity, the common certificate is sought near I — the states span
    # metres to newtons and the raw LMI is beyond the solver's accuracy
    Am = np.mean(As, axis=0) + alpha * np.eye(n)
    try:
        P0 = scipy.linalg.solve_continuous_lyapunov(Am.T, -np.eye(n))
        L = np.linalg.cholesky(0.5 * (P0 + P0.T)).T  # P0 = Lᵀ·L
        Li = np.linalg.inv(L)
    except (np.linalg.LinAlgError, ValueError):
        return {"certified": False, "status": "the vertex mean is not stable with the margin",
                "time_s": math.nan}
    Ts = [L @ A @ Li + alpha * np.eye(n) for A in As]
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    eps = 1e-3  # strictness, against P ⪰ I (the mean alone meets it with 1, at P = I)
    cons = [P >> np.eye(n), P << t * np.eye(n)]
    cons += [T.T @ P + P @ T << -eps * np.eye(n) for T in Ts]
    prob = cp.Problem(cp.Minimize(t), cons)
    try:
        res = solve(prob, "quadratic stability LMI", "the vertices have no common certificate")
    except DesignError as e:
        return {"certified": False, "status": str(e), "time_s": math.nan}
    # the certificate checked independently of the solver (a congruence keeps definiteness:
    # Lᵀ·(T̃ᵀP̃ + P̃T̃)·L = AᵀP + PA + 2αP with P = Lᵀ·P̃·L)
    Pt = 0.5 * (np.asarray(P.value) + np.asarray(P.value).T)
    worst = max(float(np.linalg.eigvalsh(T.T @ Pt + Pt @ T).max()) for T in Ts)
    ok = worst < 0 and float(np.linalg.eigvalsh(Pt).min()) > 0
    return {"certified": bool(ok), "status": res.status, "time_s": res.time_s,
            "condition": float(t.value), "max_eig": worst}


def payload_stability(car: VehicleParameters, K: control.StateSpace,
                      actuator: Actuator | None = None, sensors: Sensors | None = None,
                      payload: Payload | None = None, margin: float = 0.0) -> dict:
    """Exact robust stability of an output-feedback loop over the payload interval by the
    guardian map (Saydy, Tits & Abed 1990).

    The sprung mass and its inertias scale together by s, so the loop's A is affine in
    δ = 1/s − 1: A(δ) = A0 + δ·A1, A1 = E·Fᵀ of the rank r of the body's rows. Every
    eigenvalue of A(δ) + α·I stays left of the axis on the δ interval iff it does at δ = 0
    and the Kronecker sum S(δ) = A_α(δ) ⊕ A_α(δ) (eigenvalues λ_i + λ_j) is nonsingular on
    the interval (an eigenvalue reaching the axis makes λ_i + λ̄_i, or 2λ_i, zero). With
    S(δ) = S0 + δ·U·Vᵀ, S(δ) is singular exactly when −1/δ is an eigenvalue of the
    2rn × 2rn matrix Vᵀ·S0⁻¹·U, whose columns are Sylvester solutions — no gridding.

    Parameters
    ----------
    car : QuarterCar, HalfCar or FullCar
    K : control.StateSpace
        The controller (measurements → commands).
    actuator, sensors, payload : optional
    margin : float
        Decay rate α, 1/s.

    Returns
    -------
    dict
        ``certified``, ``status``, ``time_s``, ``crossings`` (the δ where the loop reaches
        the margin, as sprung-mass ratios; empty when certified), ``affine_error``.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_h2_of(rb.QuarterCar())
    >>> payload_stability(rb.QuarterCar(), d.controller, payload=Payload(0.3))["certified"]
    True
    """
    import time

    import scipy.linalg

    from .verify import deflate_kinematic

    t0 = time.perf_counter()
    car = _vehicle(car)
    if not isinstance(K, control.StateSpace):
        raise ParameterTypeError("K", K, "a control.StateSpace controller (measurements → "
                                 "commands), e.g. a Design's .controller")
    payload = Payload() if payload is None else payload
    if not isinstance(payload, Payload):
        raise ParameterTypeError("payload", payload, "a ridebands.synthesis.Payload")
    alpha = check_positive("margin", margin, allow_zero=True)
    lo, hi = payload.vehicles(car)
    f = "m_s" if car.kind == "quarter" else "m_c"

    def a_of(v):
        loop = output_feedback_loop(v, K, actuator, sensors, "guardian")
        return np.asarray(deflate_kinematic(loop).A, dtype=float)

    A0, Alo, Ahi = a_of(car), a_of(lo), a_of(hi)
    d_lo, d_hi = getattr(car, f) / getattr(lo, f) - 1.0, getattr(car, f) / getattr(hi, f) - 1.0
    A1 = (Alo - A0) / d_lo
    err = float(np.abs(A0 + d_hi * A1 - Ahi).max() / max(np.abs(Ahi).max(), 1e-300))
    n = A0.shape[0]
    out = {"certified": False, "time_s": math.nan, "crossings": [], "affine_error": err}
    if err > 1e-8:
        out["status"] = f"the loop is not affine in 1/m (error {err:.1e})"
        return out
    Aa = A0 + alpha * np.eye(n)
    if np.linalg.eigvals(Aa).real.max() >= 0:
        out.update(status="the nominal loop misses the margin",
                   time_s=time.perf_counter() - t0)
        return out
    u_, sv, vt = np.linalg.svd(A1)
    r = int(np.sum(sv > 1e-12 * sv[0])) if sv.size and sv[0] > 0 else 0
    if r == 0:
        out.update(certified=True, status="the loop does not depend on the payload",
                   time_s=time.perf_counter() - t0)
        return out
    E, F = u_[:, :r] * sv[:r], vt[:r].T  # A1 = E·Fᵀ
    eye = np.eye(n)
    # S(δ) = Aa ⊗ I + I ⊗ Aa + δ·(A1 ⊗ I + I ⊗ A1); column-major vec: vec(M·X + X·Mᵀ) =
    # (I ⊗ M + M ⊗ I)·vec(X), so S0⁻¹·vec(C) = vec(X) with Aa·X + X·Aaᵀ = C
    U = np.hstack([np.kron(E, eye), np.kron(eye, E)])  # A1 ⊗ I = (E ⊗ I)(F ⊗ I)ᵀ
    V = np.hstack([np.kron(F, eye), np.kron(eye, F)])
    # scipy.linalg.solve_sylvester's steps with the one real Schur form Aa = Q·R·Qᵀ shared by
    # every column (it would recompute two Schur forms a column): R·Y + Y·Rᵀ = Qᵀ·C·Q
    R, Q = scipy.linalg.schur(Aa, output="real")
    trsyl, = scipy.linalg.get_lapack_funcs(("trsyl",), (R,))
    Cs = U.T.reshape(-1, n, n).transpose(0, 2, 1)  # column j as its n × n matrix (order F)
    F = Q.T @ Cs @ Q
    Y = np.empty_like(F)
    for j in range(F.shape[0]):
        y, scale, info = trsyl(R, R, F[j], tranb="C")
        if info < 0:
            raise np.linalg.LinAlgError(f"trsyl: illegal value in argument {-info}")
        Y[j] = scale * y
    Z = (Q @ Y @ Q.T).transpose(0, 2, 1).reshape(-1, n * n).T
    mu = np.linalg.eigvals(V.T @ Z)
    tol = 1e-6 * max(float(np.abs(mu).max()), 1e-300)
    real = mu[(np.abs(mu.imag) <= tol) & (np.abs(mu.real) > tol)].real
    deltas = -1.0 / real
    inside = np.sort(deltas[(deltas >= min(d_lo, d_hi)) & (deltas <= max(d_lo, d_hi))])
    out["time_s"] = time.perf_counter() - t0
    if inside.size:
        # λ_i + λ_j and λ_j + λ_i: every crossing appears twice
        out["crossings"] = sorted({round(float(1.0 / (1.0 + d)), 10) for d in inside})
        out["status"] = ("the loop reaches the margin at sprung-mass ratio "
                         + ", ".join(f"{x:.3f}" for x in out["crossings"]))
        return out
    out.update(certified=True, status=f"no eigenvalue reaches Re λ = −{alpha:g} 1/s for "
               f"sprung-mass ratios {1 - payload.mass:g} … {1 + payload.mass:g} "
               f"(guardian map, rank {r})")
    return out


def design_robust(car: VehicleParameters | None = None,
                  constraints: Constraints | None = None, *, payload: Payload | None = None,
                  actuator: Actuator | None = None, sensors: Sensors | None = None,
                  weights: ComfortWeights | None = None, report_band=(4.0, 7.0),
                  check: TimeDomainCheck | None = None, speed: float = 20.0, road="C",
                  progress=None) -> Design:
    """``robust``: the comfort H2 output feedback made robust over the payload interval
    (module docstring): of the LQG controllers of the nominal car, the interval's centre in
    1/m, the two vertices and the nominal car with loop transfer recovery, those certified
    stable over the whole interval by the guardian map, the best on its worst-vertex H2
    objective; every vertex passes the time-domain check.

    Parameters
    ----------
    car : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    payload : Payload, optional
    actuator, sensors, weights : optional
    report_band : (float, float)
    check : TimeDomainCheck, optional
    speed : float
    road : str or ISORoad
    progress : callable, optional

    Returns
    -------
    Design
        ``extra["vertices"]``: per vertex, its sprung mass and verified figures;
        ``extra["certificate"]``: how robustness was established;
        ``extra["candidates"]``: what each candidate gave.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_robust(rb.QuarterCar())
    >>> d.extra["certificate"]["kind"], len(d.extra["vertices"])
    ('guardian map (exact over the payload interval)', 2)
    """
    car, c, check = _vehicle(car), _constraints(constraints), _check(check)
    band = check_band("report_band", report_band)
    actuator, sensors, weights, speed = _options(actuator, sensors, weights, speed)
    payload = Payload() if payload is None else payload
    if not isinstance(payload, Payload):
        raise ParameterTypeError("payload", payload, "a ridebands.synthesis.Payload")
    check = _noisy_check(check, sensors.channels(car))
    verts = payload.vehicles(car)

    def once(wts):
        # candidates: the LQG of the nominal car, of the payload interval's centre in 1/m
        # (the loop is affine in 1/m) and of each vertex; each certified exactly over the
        # interval (guardian map); the one with the best worst-vertex objective is kept
        s_mid = 2.0 / (1.0 / (1.0 - payload.mass) + 1.0 / (1.0 + payload.mass))
        mid = Payload(abs(s_mid - 1.0)).vehicles(car)[0 if s_mid < 1 else 1] \
            if abs(s_mid - 1.0) > 1e-12 else car
        cands = [("nominal car", car, 0.0),
                 (f"sprung mass × {s_mid:.3f} (centre in 1/m)", mid, 0.0),
                 ("light vertex", verts[0], 0.0), ("heavy vertex", verts[1], 0.0)]
        cands += [(f"nominal car, LTR input noise {f * c.force:g} N/√Hz", car, f * c.force)
                  for f in _LTR]
        # the candidates are independent: on worker processes (ridebands.parallel); then
        # certified in the order of their worst-vertex objective until one is (the same
        # choice as certifying all and keeping the best certified, without the guardian maps
        # of the candidates it beats)
        results = map_processes(_robust_candidate, [
            (car, design_car, ltr, c, actuator, sensors, wts, weights, speed, road, verts)
            for _, design_car, ltr in cands])
        notes = [note for note, _ in results]
        # in the order of their worst-vertex objective, the first candidate certified stable
        # over the interval (guardian map) whose loop holds every limit at every vertex on
        # the scenario is kept (the nominal car's is the h2-of controller itself)
        best, first_break = None, None
        for i in sorted((i for i, (_, f) in enumerate(results) if f is not None),
                        key=lambda i: results[i][1][0]):
            worst, K, norm, info = results[i][1]
            if best is not None:
                notes[i] = (f"worst-vertex objective {worst:.4g} (not needed: a better "
                            "candidate holds)")
                continue
            cert = payload_stability(car, K, actuator, sensors, payload, c.margin)
            if not cert["certified"]:
                notes[i] = cert["status"]
                continue
            rows, broken = _vertex_rows(car, K, verts, actuator, sensors, c, band, check)
            if broken is not None:
                notes[i] = f"certified, but {broken}"
                first_break = first_break or broken
                continue
            notes[i] = f"certified and within the limits, worst-vertex objective {worst:.4g}"
            best = (worst, cands[i][0], K, norm, info, cert, rows)
        tried = [f"{label}: {note}" for (label, _, _), note in zip(cands, notes, strict=True)]
        if best is None:
            if first_break is not None:  # certified candidates break a limit: tighten
                raise first_break
            raise DesignError("robust: no candidate controller is stable over the payload "
                              f"(±{100 * payload.mass:g} %): " + "; ".join(tried)
                              + "; narrow the payload range")
        worst, label, K, norm, info, cert, vrows = best
        _say(progress, f"robust: the LQG of the {label} kept ({'; '.join(tried)})")
        cl = output_feedback_loop(car, K, actuator, sensors, "robust")
        d = _finish_loop("robust", car, c, K, cl, norm, band, info, check,
                         {"design_speed": speed, "h2_norm": norm, "worst_vertex_h2": worst,
                          "designed_for": label, "candidates": tried,
                          "actuator": actuator.to_dict(), "sensors": sensors.to_dict()})
        d.extra["vertices"] = vrows
        d.extra["certificate"] = {"kind": "guardian map (exact over the payload interval)",
                                  **cert}
        d.extra["payload"] = payload.to_dict()
        return d

    # a broken limit at a vertex raises its family's weight by 25 % a round (doubling
    # overshoots: on the paper case it made every LQG but the LTR ones unstable at a vertex)
    return _with_weight_tightening(once, weights, check, attempts=6, factor=1.25)


def _vertex_rows(car, K, verts, actuator, sensors, c, band, check):
    """Each payload vertex's verified figures with controller K → (rows, None), or
    (rows so far, the LimitViolation naming the vertex) when one breaks a limit."""
    rows = []
    for i, v in enumerate(verts):
        loop = output_feedback_loop(v, K, actuator, sensors, f"robust_{i}")
        try:
            fig = verify_design(loop, v, c, band_hz=band, check=check)
        except LimitViolation as e:
            err = LimitViolation(f"payload vertex (sprung mass × {_mass_ratio(v, car):.2f}): "
                                 f"{e}", e.broken, e.peaks)
            return rows, err
        rows.append({"mass_ratio": _mass_ratio(v, car), **fig})
    return rows, None


_LTR = (0.01, 0.03, 0.1, 0.3)  #: LTR input-noise levels of the robust candidates (× force limit)


def _robust_candidate(args):
    """One robust candidate: its LQG by Riccati equations (designed with the weights ``wts``
    of this round) and its worst-vertex objective under the caller's weights ``base`` (the
    same measure in every round, so that candidates of rounds with tightened weights compare
    with the first) → (note, (worst, K, norm, info) or None); infinite when a vertex's loop
    is unstable."""
    car, design_car, ltr, c, actuator, sensors, wts, base, speed, road, verts = args
    try:
        # a candidate is one Riccati solve; one outside that path is dropped, not handed to
        # the LMIs (a full car's comfort plant would take many minutes)
        K, norm, info = _h2_of_controller(design_car, c, actuator, sensors, wts, speed, road,
                                          "robust", ltr, riccati="only")
    except DesignError as e:
        return str(e), None
    norms = [_comfort_norm(v, K, c, actuator, sensors, base, speed, road)
             for v in [car, *verts]]
    bad = [f"sprung mass × {_mass_ratio(v, car):.2f}" for v, x in zip([car, *verts], norms,
                                                                     strict=True)
           if not math.isfinite(x)]
    if bad:
        return "the loop is unstable at " + " and ".join(bad), None
    worst = max(norms)
    return f"worst-vertex objective {worst:.4g}", (worst, K, norm, info)


def _mass_ratio(v, car):
    f = "m_s" if car.kind == "quarter" else "m_c"
    return getattr(v, f) / getattr(car, f)


def _say(progress, line):
    if progress is not None:
        progress(line)
