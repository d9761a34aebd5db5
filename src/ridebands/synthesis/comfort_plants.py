"""The synthesis plants of the comfort designs (layer 6): the ISO 2631-1 comfort objective, the
disturbance in physical units, the H2 and H∞ generalized plants of the realistic designs
(:mod:`ridebands.synthesis.realistic`) and their closed loops.

**Comfort objective.** Wk on z̈ and We on pitch (× 0.40 m/rad) and roll (× 0.63 m/rad) as
balanced rational weights (:func:`ridebands.synthesis.weights.comfort_weight`), so that the
H2 norm of the synthesis plant *is* the stationary comfort measure at the design speed.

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
RMS·c <= limit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import control
import numpy as np

from ..checks import check_band, check_positive, check_weight, renamed
from ..errors import ParameterError
from ..road import N0, ISORoad, as_road
from ..vehicles import VehicleParameters, vehicle_model
from ..vehicles.hardware import Actuator, Sensors, _suffixes, physical_plant
from .designs import _constraints, _vehicle
from .engine import OutputLimit, lft
from .plants import (
    WARP_LEAK,
    Constraints,
    control_inputs,
    kinematic_modes,
    performance_outputs,
    road_velocity_inputs,
    tire_spring_load,
)
from .weights import comfort_weight

__all__ = ["ComfortWeights", "comfort_plant", "hinf_plant", "band_weight",
           "output_feedback_loop", "road_velocity_density"]

_SEAT = {"phi_c_ddot": 0.40, "theta_c_ddot": 0.63}  # ISO 2631-1 §8.2 multiplying factors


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
            object.__setattr__(self, f, check_weight(f"weights.{f}", getattr(self, f)))

    def to_dict(self) -> dict:
        """JSON-ready."""
        return dataclasses.asdict(self)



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


def _setup(vehicle, constraints, actuator, sensors, weights, road, speed):
    """What both plants start from: the vehicle, its limits, the weights, the physical plant
    (the tire-load limit on its spring part k_t·(z_u − q), plants.tire_spring_load), its road
    inputs, the sensor channels and the road-velocity density at the design speed."""
    vehicle, c = _vehicle(vehicle), _constraints(constraints)
    wts = ComfortWeights() if weights is None else weights
    G = tire_spring_load(physical_plant(vehicle, actuator, sensors), vehicle)
    w = road_velocity_inputs(vehicle)
    ch = (Sensors() if sensors is None else sensors).channels(vehicle)
    return vehicle, c, wts, G, w, ch, road_velocity_density(road, _design_speed(speed))


@renamed(weights="comfort_weights")
def comfort_plant(vehicle: VehicleParameters, constraints: Constraints | None = None, *,
                  actuator: Actuator | None = None, sensors: Sensors | None = None,
                  comfort_weights: ComfortWeights | None = None, speed: float = 20.0, road="C",
                  state_feedback: bool = False):
    """The H2 synthesis plant of the comfort designs (module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
    actuator : Actuator, optional
    sensors : Sensors, optional
    comfort_weights : ComfortWeights, optional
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
    vehicle, c, wts, G, w, ch, S = _setup(vehicle, constraints, actuator, sensors, comfort_weights,
                                          road, speed)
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


@renamed(weights="comfort_weights")
def hinf_plant(vehicle: VehicleParameters, constraints: Constraints | None = None, *,
               actuator: Actuator | None = None, sensors: Sensors | None = None,
               comfort_weights: ComfortWeights | None = None, speed: float = 20.0, road="C",
               band_hz=None):
    """The H∞ synthesis plant of ``hinf-of``/``ffhinf-of``: road velocities in m/s (as the
    state-feedback designs), sensor noises relative to the road's density, objective the
    body accelerations [z̈, ρ_p·0.40·φ̈, ρ_r·0.63·θ̈], energy-to-peak limits on the normalised
    strokes, tire loads, forces and commands.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    constraints : Constraints, optional
    actuator, sensors, comfort_weights, speed, road :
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
    vehicle, c, wts, G, w, ch, S = _setup(vehicle, constraints, actuator, sensors, comfort_weights,
                                          road, speed)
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
