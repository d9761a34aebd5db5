"""The physical hardware of an active suspension (layer 2, beside the vehicle models): the
corner actuators, the sensors and their noise, the payload range, and the physical plant that
joins them to a vehicle — what a user simulating a car with sensors needs, without the
synthesis.

* :class:`Actuator` — per corner u = ω/(s + ω)·u_cmd (default ω = 60 rad/s, a hydraulic
  class; ``bandwidth=inf``: an ideal force), an optional transport delay by a first-order
  Padé section (in the synthesis and in the simulation);
* :class:`Sensors` — body accelerometers above every wheel, suspension deflection sensors,
  optional wheel accelerometers and pitch/roll-rate gyros, each with a white noise of the
  given one-sided amplitude spectral density (a density of 0: sensor not fitted);
* :class:`Payload` — the sprung mass and its inertias scaled together by 1 ± ``mass``: the
  closed loop of a strictly proper controller is affine in 1/m, so a quadratic certificate
  at the two vertices covers every payload between them;
* :func:`physical_plant` — the vehicle with its actuators and sensors (named
  ``control.StateSpace`` blocks joined by ``control.interconnect``), in physical units.

The synthesis re-exports them (``ridebands.synthesis.Actuator`` …).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import control
import numpy as np

from ..checks import check_positive
from ..config import from_table
from ..errors import ParameterError, ParameterTypeError
from ._base import VehicleParameters

__all__ = ["Actuator", "Sensors", "Payload", "physical_plant", "MAX_BANDWIDTH", "NOISE_FLOOR"]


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
        return from_table(cls, d, source, convert={"bandwidth": lambda v: math.inf if v == "ideal"
                                                   else v})


#: the least noise density of a fitted sensor (see :class:`Sensors`)
NOISE_FLOOR = {"body_accel": 1e-6, "wheel_accel": 1e-6, "deflection": 1e-6,
               "pitch_rate": 1e-6, "roll_rate": 1e-6}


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

    Notes
    -----
    A fitted sensor's density may not be below :data:`NOISE_FLOOR` (1e-6 in its unit:
    m/s²/√Hz, m/√Hz, rad/s/√Hz; 10⁴ below the automotive accelerometers of the defaults):
    under it the output-feedback H2 problem is numerically singular. Measured on the default
    quarter car: accelerometers of 1e-7 made the LMI fail after 30–50 s, and accelerometers
    at 1e-6 with deflection at 1e-7 ran for minutes; with both at 1e-6 the quarter and half
    cars' ``h2-of`` designs solve in 0.5 s.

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
            v = check_positive(f"sensors.{f}", getattr(self, f), allow_zero=True)
            if 0 < v < NOISE_FLOOR[f]:
                raise ParameterError(f"sensors.{f}", v, f"0 (not fitted) or at least "
                                     f"{NOISE_FLOOR[f]:g}: below it the output-feedback design "
                                     "is numerically singular (a sensor without noise)")
            object.__setattr__(self, f, v)
        if self.body_accel == 0 and self.deflection == 0 and self.wheel_accel == 0:
            raise ParameterError("sensors", self.to_dict(), "at least one fitted sensor per "
                                 "corner (body or wheel accelerometers, or deflection)")

    def channels(self, vehicle: VehicleParameters) -> dict:
        """Sensor name → amplitude density, for a vehicle.

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        self.check_fits(vehicle)
        out = {}
        sfx = _suffixes(vehicle)
        for kind, asd in (("acc", self.body_accel), ("defl", self.deflection),
                          ("wacc", self.wheel_accel)):
            if asd > 0:
                out.update({f"{kind}{s}": asd for s in sfx})
        if self.pitch_rate > 0:
            out["gyro_pitch"] = self.pitch_rate
        if self.roll_rate > 0:
            out["gyro_roll"] = self.roll_rate
        return out

    def check_fits(self, vehicle: VehicleParameters) -> None:
        """Refuse a gyro the vehicle has no motion for: ``pitch_rate`` on a quarter car,
        ``roll_rate`` on a quarter or half car (it would be silently dropped).

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        _check_vehicle(vehicle)
        if self.pitch_rate > 0 and vehicle.kind == "quarter":
            raise ParameterError("sensors.pitch_rate", self.pitch_rate, "0 on a quarter car "
                                 "(it has no pitch to measure)")
        if self.roll_rate > 0 and vehicle.kind != "full":
            raise ParameterError("sensors.roll_rate", self.roll_rate, f"0 on a {vehicle.kind} "
                                 "car (only the full car rolls)")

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
        return from_table(cls, d, source)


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
        _check_vehicle(vehicle)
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
        return from_table(cls, d, source)



def _check_vehicle(vehicle) -> None:
    if not isinstance(vehicle, VehicleParameters):
        raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar or FullCar")


def _suffixes(vehicle) -> list[str]:
    """The corner suffixes of a vehicle's signal names ('' for a quarter car, '_f', …)."""
    return [("_" + w if w else "") for w in vehicle.wheels.names]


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
    from . import HalfCar, vehicle_model

    vehicle = HalfCar() if vehicle is None else vehicle
    if not isinstance(vehicle, VehicleParameters):
        raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar or FullCar")
    actuator = Actuator() if actuator is None else actuator
    sensors = Sensors() if sensors is None else sensors
    if not isinstance(actuator, Actuator):
        raise ParameterTypeError("actuator", actuator, "a ridebands.synthesis.Actuator")
    if not isinstance(sensors, Sensors):
        raise ParameterTypeError("sensors", sensors, "a ridebands.synthesis.Sensors")
    G = vehicle_model(vehicle, actuators=True, road_input="velocity")
    w, u = vehicle.wheels.inputs("velocity"), [f"u{s}" for s in _suffixes(vehicle)]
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
                     name="car")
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

