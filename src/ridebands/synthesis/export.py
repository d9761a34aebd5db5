"""A design's controller for use outside ridebands (layer 6): the loop it closes, its margins,
and its export to MATLAB (``.mat``) or JSON with signal names, units and sample time, with a
discrete-time version whose closed loop is verified.

The controller of a :class:`~ridebands.synthesis.Design` is a ``control.StateSpace``
``u = K·y`` (positive feedback): static on the vehicle's velocity-form states for the state
feedback designs, dynamic on the measurements ``<sensor>_m`` for the output-feedback ones.
:func:`loop_plant` rebuilds the plant it is closed around (from the controller's outputs to its
inputs), so that the loop gain at the plant input is ``L = −K·P`` (python-control's
negative-feedback convention) and the closed loop ``feedback(P, K, +1)`` — checked against the
design's own closed loop.
"""

from __future__ import annotations

import json
import math
import os
from numbers import Real
from pathlib import Path

import control
import numpy as np

from ..errors import DesignError, ParameterError, ParameterTypeError
from ..vehicles import vehicle_model

__all__ = ["loop_plant", "loop_margins", "export_controller", "signal_unit"]


def signal_unit(name: str) -> str:
    """The SI unit of a controller signal, from its name.

    Parameters
    ----------
    name : str
        ``u_f``, ``u_f_cmd`` (N), ``acc_f_m`` (m/s²), ``defl_f_m``/``defl_f`` (m),
        ``z_c_dot`` (m/s), ``phi_c_dot`` (rad/s) …; an ``x_`` prefix (a state read by the
        controller) is ignored.

    Examples
    --------
    >>> [signal_unit(s) for s in ("u_r_cmd", "acc_f_m", "x_defl_f", "phi_c_dot", "w1")]
    ['N', 'm/s²', 'm', 'rad/s', '']
    """
    n = name.removeprefix("x_")
    if n.startswith("u"):
        return "N"
    if n.startswith(("acc", "wacc")):
        return "m/s²"
    if n.startswith(("defl", "tire_defl")):
        return "m"
    if n.startswith(("pitch_rate", "roll_rate", "phi", "theta")):
        return "rad/s"
    if n.endswith("_dot"):
        return "m/s"
    return ""


def loop_plant(design) -> control.StateSpace:
    """The plant the design's controller is closed around: inputs the controller's outputs
    (forces or commands), outputs the controller's inputs (states or measurements), same
    names.

    Parameters
    ----------
    design : Design
        A design with one LTI controller (not a speed-scheduled bank).

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design_lqr(rb.QuarterCar(), check=None)
    >>> P = loop_plant(d)
    >>> P.input_labels, P.output_labels == d.controller.input_labels
    (['u'], True)
    """
    K = getattr(design, "controller", None)
    if not isinstance(K, control.StateSpace):
        raise DesignError(f"{getattr(design, 'method', design)!r} has no single LTI controller "
                          "(a speed-scheduled bank): nothing to export or analyse as one loop")
    car = design.vehicle
    ins = list(K.input_labels)
    if all(s.endswith("_m") for s in ins):  # output feedback: the physical plant
        from ..vehicles.hardware import physical_plant

        P = physical_plant(car, getattr(design.details, "actuator", None),
                           getattr(design.details, "sensors", None))
        return P[[P.output_labels.index(s) for s in ins],
                 [P.input_labels.index(u) for u in K.output_labels]]
    G = vehicle_model(car, actuators=True, road_input="velocity")
    prefix = "x_" if ins and ins[0].startswith("x_") else ""
    states = [prefix + s for s in G.state_labels]
    if sorted(states) != sorted(ins):
        raise DesignError(f"the controller of {design.method!r} reads {ins}, not the "
                          f"vehicle's states {states}")
    cols = [G.input_labels.index(u) for u in K.output_labels]
    rows = [states.index(s) for s in ins]
    n = G.nstates
    return control.ss(G.A, G.B[:, cols], np.eye(n)[rows], np.zeros((len(rows), len(cols))),
                      states=G.state_labels, inputs=list(K.output_labels), outputs=ins,
                      name="plant")


def _closed(P, K):
    return control.feedback(P, K, sign=+1)


def loop_margins(design, fmin: float = 0.05, fmax: float = 200.0, n: int = 300) -> dict:
    """Margins of the loop broken at the plant input, ``L = −K·P``: the disk margin (balanced,
    ``control.disk_margins``) over all inputs at once and per actuator loop (the others
    closed), and the classical gain and phase margins of each actuator loop
    (``control.stability_margins``), with the closed-loop poles beside the passive car's.

    Parameters
    ----------
    design : Design
    fmin, fmax : float
        Frequency range of the margins, Hz.
    n : int
        Frequencies.

    Returns
    -------
    dict
        ``disk_margin`` α, ``disk_gain_margin_db``, ``disk_phase_margin_deg`` (MIMO, every
        input perturbed at once); ``loops`` — per actuator, the others closed: ``disk_*``,
        ``gain_margin_db`` (the classical one, below 0 dB where a gain *reduction*
        destabilises; None: no phase crossover), ``phase_margin_deg``, ``crossover_hz``
        (phase crossover, Hz); the classical margins are at least the disk ones; ``poles``,
        ``passive_poles`` (1/s) and ``closed_loop_check`` (largest pole difference against
        the design's closed loop).

    Examples
    --------
    >>> import ridebands as rb
    >>> m = loop_margins(rb.synthesis.design_lqr(rb.QuarterCar(), check=None))
    >>> round(m["disk_margin"], 2), m["closed_loop_check"] < 1e-9   # α 0.32: ±2.9 dB, ±18°
    (0.32, True)
    """
    K = design.controller
    P = loop_plant(design)
    if not np.any(K.D) and not (K.nstates and np.any(K.C) and np.any(K.B)):
        raise DesignError(f"{design.method!r} has no feedback (a zero controller: a passive "
                          "car): no loop to take margins of")
    w = 2 * np.pi * np.geomspace(fmin, fmax, n)
    L = -K * P  # inputs: the plant inputs; the loop broken there
    dm, dgm, dpm = control.disk_margins(L, w)
    cl = _closed(P, K)
    poles = np.linalg.eigvals(cl.A)
    own = np.linalg.eigvals(design.closed_loop.A)
    check = _pole_distance(poles, own)
    loops = {}
    for i, u in enumerate(K.output_labels):
        # loop i alone, the other actuators' loops closed: −K·P from u_i to u_i
        others = [j for j in range(K.noutputs) if j != i]
        Li = _single_loop(P, K, i, others)
        # classical margins from the frequency response (a polynomial form of a 20-state
        # loop is ill-conditioned); the phase margin as the crossover phase's distance from
        # −180° (the wrapped value may be off by a turn)
        frd = control.FrequencyResponseData(control.frequency_response(Li, w))
        gm, pm, _, wpc, wgc, _ = control.stability_margins(frd)
        # the disk margin on the grid with both crossovers in it: at a crossover the disk
        # margin is at most the classical one, so the two agree exactly there
        extra = [x for x in (wpc, wgc) if x is not None and math.isfinite(x) and x > 0]
        ldm, ldgm, ldpm = control.disk_margins(Li, np.unique(np.concatenate([w, extra])))
        if pm is not None and math.isfinite(pm):
            pm = abs(((pm + 180.0) % 360.0) - 180.0)
        loops[u] = {"disk_margin": float(ldm), "disk_gain_margin_db": float(ldgm),
                    "disk_phase_margin_deg": float(ldpm),
                    "gain_margin_db": 20 * math.log10(gm) if gm is not None and
                    math.isfinite(gm) and gm > 0 else None,
                    "phase_margin_deg": float(pm) if pm is not None and math.isfinite(pm)
                    else None,
                    "crossover_hz": float(wpc) / (2 * np.pi) if wpc is not None and
                    math.isfinite(wpc) and wpc > 0 else None}
    passive = vehicle_model(design.vehicle, road_input="velocity")
    return {"disk_margin": float(dm), "disk_gain_margin_db": float(dgm),
            "disk_phase_margin_deg": float(dpm), "loops": loops,
            "poles": poles, "passive_poles": np.linalg.eigvals(passive.A),
            "closed_loop_check": check}


def _single_loop(P, K, i, others):
    """−K·P from plant input i to the controller's output i with the other loops closed."""
    if not others:
        return -K * P
    # close the other actuators: u_j = (K·y)_j for j ≠ i; u_i is the loop's input
    Pi, Po = P[:, [i]], P[:, others]
    Ki, Ko = K[[i], :], K[others, :]
    # y = Pi·u_i + Po·u_o with u_o = Ko·y  →  y = (I − Po·Ko)⁻¹·Pi·u_i
    eye = control.ss([], [], [], np.eye(P.noutputs))
    return -Ki * (control.feedback(eye, Po * Ko, sign=+1) * Pi)


def _pole_distance(a, b) -> float:
    """Largest distance from a pole of ``a`` to the nearest of ``b`` and back, relative to
    the pole's size (1/s)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.size == 0 and b.size == 0:
        return 0.0
    if a.size == 0 or b.size == 0:
        return math.inf
    d1 = max(np.min(np.abs(b - p)) / max(1.0, abs(p)) for p in a)
    d2 = max(np.min(np.abs(a - p)) / max(1.0, abs(p)) for p in b)
    return float(max(d1, d2))


def export_controller(design, path, *, fs: float | None = None, method: str = "tustin") -> dict:
    """Write the controller to ``path``: ``.mat`` (``scipy.io.savemat``, MATLAB) or ``.json``,
    with its A, B, C, D, signal names, units and sample time (0: continuous), and — with
    ``fs`` — the discrete-time controller at that rate (``control.sample_system``), whose
    closed loop with the zero-order-hold plant is verified stable before anything is written.

    Parameters
    ----------
    design : Design
    path : str or Path
        Ends in ``.mat`` or ``.json``; missing folders are made.
    fs : float, optional
        Sampling rate of the discrete controller, Hz: at least twice the frequency of the
        fastest closed-loop pole, and at most where the slowest pole still decays by 1e-9
        per sample (an error outside).
    method : str
        ``control.sample_system`` method for the controller (``SAMPLE_METHODS``; the plant
        is held: "zoh").

    Returns
    -------
    dict
        What was written (the arrays as lists), with ``discrete.closed_loop_max_abs_pole``.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design_lqr(rb.QuarterCar(), check=None)
    >>> out = export_controller(d, "K.json", fs=1000.0)
    >>> out["inputs"][:2], out["outputs"], out["discrete"]["closed_loop_max_abs_pole"] < 1
    (['defl', 'tire_defl'], ['u'], True)
    """
    if not isinstance(path, str | os.PathLike) or isinstance(path, bytes):
        raise ParameterTypeError("path", path, "a file name (str or pathlib.Path)")
    path = Path(path)
    kind = path.suffix.lower()
    if kind not in (".mat", ".json"):
        raise ParameterError("path", str(path), "a file name ending in .mat or .json")
    if not isinstance(method, str) or method not in SAMPLE_METHODS:
        raise ParameterError("method", method, "a control.sample_system method: "
                             + ", ".join(SAMPLE_METHODS))
    if fs is not None and (isinstance(fs, bool | np.bool_) or not isinstance(fs, Real)
                           or not (math.isfinite(fs) and fs > 0)):
        raise ParameterError("fs", fs, "a sampling rate > 0, Hz (a number, not a bool)")
    if not getattr(design, "time_invariant", True):
        raise ParameterError("design", design.method, "a design with one LTI controller (a "
                             f"{design.method} design is a bank of gains by speed: export "
                             "its frozen loops one speed at a time)")
    if design.method == "passive-opt":
        raise ParameterError("design", design.method, "a design with a controller "
                             "(passive-opt is tuned dampers with no controller: its tuned car "
                             "is design.vehicle)")
    K = design.controller
    P = loop_plant(design)
    check = _pole_distance(np.linalg.eigvals(_closed(P, K).A),
                           np.linalg.eigvals(design.closed_loop.A))
    if check > 1e-6:
        raise DesignError(f"the rebuilt loop of {design.method!r} does not match the design's "
                          f"closed loop (pole difference {check:.2g}): not exported")
    out = {"method": design.method, "vehicle": design.vehicle.kind,
           "convention": "u = K·y (positive feedback: the forces are the controller's output)",
           "A": np.asarray(K.A, float), "B": np.asarray(K.B, float),
           "C": np.asarray(K.C, float), "D": np.asarray(K.D, float), "dt": 0.0,
           "inputs": list(K.input_labels), "outputs": list(K.output_labels),
           "states": list(K.state_labels),
           "input_units": [signal_unit(s) for s in K.input_labels],
           "output_units": [signal_unit(s) for s in K.output_labels]}
    if fs is not None:
        fs = float(fs)
        _check_rate(fs, np.linalg.eigvals(_closed(P, K).A), design.method)
        dt = 1.0 / fs
        Kd = control.sample_system(K, dt, method=method) if K.nstates else \
            control.ss([], [], [], K.D, dt, inputs=K.input_labels, outputs=K.output_labels)
        Pd = control.sample_system(P, dt, method="zoh")
        cld = control.feedback(Pd, Kd, sign=+1)
        rho = float(np.max(np.abs(np.linalg.eigvals(cld.A)))) if cld.nstates else 0.0
        if not rho < 1.0:
            raise DesignError(f"the discrete controller of {design.method!r} at {fs:g} Hz does "
                              f"not stabilise the sampled plant (largest |pole| {rho:.4g}): "
                              "choose a higher rate")
        cont = np.linalg.eigvals(_closed(P, K).A)
        out["discrete"] = {"A": np.asarray(Kd.A, float), "B": np.asarray(Kd.B, float),
                           "C": np.asarray(Kd.C, float), "D": np.asarray(Kd.D, float),
                           "dt": dt, "method": method if K.nstates else "static gain",
                           "closed_loop_max_abs_pole": rho,
                           "continuous_max_abs_pole_sampled": float(
                               np.max(np.abs(np.exp(cont * dt))))}
    try:
        _write(path, kind, out)
    except OSError as e:
        raise ParameterError("path", str(path), f"a file that can be written "
                             f"({e.strerror or type(e).__name__})") from None
    return json.loads(json.dumps(out, default=_json))


#: the ``control.sample_system`` methods a controller may be sampled with
SAMPLE_METHODS = ("tustin", "bilinear", "zoh", "foh", "euler", "backward_diff", "matched",
                  "impulse")
#: the decay per sample of the loop's slowest pole below which exp(λT) is 1 to within the
#: precision of an eigenvalue of a matrix near the identity: the stability test is void
_MIN_DECAY = 1e-9


def _check_rate(fs: float, poles, method: str) -> None:
    """A rate the discrete loop can represent: above twice the frequency of the fastest
    closed-loop pole (|λ|/2π; below it the step is longer than the loop's fastest time
    scale and exp(λT) aliases), and low enough that the slowest pole still decays by
    ``_MIN_DECAY`` per step (above it every discrete pole is 1 to rounding)."""
    poles = np.asarray(poles)
    if poles.size == 0:
        return
    fastest = float(np.max(np.abs(poles))) / (2 * math.pi)
    if fs < 2 * fastest:
        raise ParameterError("fs", fs, f"a rate >= {2 * fastest:.4g} Hz: twice the fastest "
                             f"closed-loop pole of {method!r} ({fastest:.4g} Hz)")
    slowest = float(np.min(np.abs(poles.real)))
    if slowest > 0 and fs > slowest / _MIN_DECAY:
        raise ParameterError("fs", fs, f"a rate <= {slowest / _MIN_DECAY:.4g} Hz: above it the "
                             f"slowest closed-loop pole of {method!r} ({slowest:.4g} 1/s) "
                             f"decays by less than {_MIN_DECAY:g} per step, and the sampled "
                             "loop's poles are 1 to rounding")


def _write(path: Path, kind: str, out: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)  # as --out: missing folders are made
    if kind == ".mat":
        from scipy.io import savemat

        flat = {k: v for k, v in out.items() if k != "discrete"}
        flat = {k: (np.array(v, dtype=object) if isinstance(v, list) else v)
                for k, v in flat.items()}
        if "discrete" in out:
            flat["discrete"] = {k: v for k, v in out["discrete"].items()}
        savemat(str(path), flat)
    else:
        path.write_text(json.dumps(out, indent=2, default=_json) + "\n")


def _json(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(type(v))
