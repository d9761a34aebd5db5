"""Building generalized plants from a physical plant and weights (layer 6), in the spirit of
``control.augw``/``mixsyn`` but with named signals kept: performance weights on named
outputs, weights on the controls, noise on the measurements, and the ISO 2631-1 comfort
weights as exact rational filters with scaled states.

Examples
--------
>>> import ridebands as rb
>>> G = rb.quarter_car_model(actuators=True, road_input="velocity")
>>> P = augment(G, disturbances=["q_dot"], controls=["u"],
...             performance={"z_s_ddot": 1.0}, control_weights={"u": 1e-3},
...             measurements={"defl": 1e-3})
>>> P.input_labels, P.output_labels
(['q_dot', 'n_defl', 'u'], ['z_s_ddot_w', 'u_w', 'defl_m'])
"""

from __future__ import annotations

import control
import numpy as np

from ..checks import check_positive
from ..comfort import weighting_zpk
from ..errors import ParameterError, ParameterTypeError

__all__ = ["augment", "comfort_weight", "as_weight"]


def comfort_weight(name: str = "Wk", *, factor: float = 1.0, band_limit: bool = True,
                   signal: str = "a") -> control.StateSpace:
    """An ISO 2631-1 weighting (Annex A) as a StateSpace with balanced states, for use in a
    synthesis plant: a cascade of second-order sections in a balanced realisation, whose
    states are of the order of the signal (the unscaled companion form spans ten orders of
    magnitude, which an SDP solver cannot take).

    Parameters
    ----------
    name : {"Wk", "Wd", "We", "Wf"}
    factor : float
        Multiplying factor (0.40 m/rad for pitch on a seat).
    band_limit : bool
        Keep the band-limiting low-pass at 100 Hz (two states that change nothing below
        20 Hz; off by default in designs to spare the solver).
    signal : str
        Name of the input; the output is ``signal + "_w"``.

    Returns
    -------
    control.StateSpace
        SISO, abs(W(j2πf)) equal to :func:`ridebands.comfort.weighting_magnitude` (× factor;
        without the low-pass when ``band_limit`` is False).

    Examples
    --------
    >>> import numpy as np
    >>> from ridebands.comfort import weighting_magnitude
    >>> W = comfort_weight("Wk")
    >>> f = np.array([1.0, 5.0, 20.0])
    >>> H = np.abs(W(2j * np.pi * f)).ravel()
    >>> bool(np.allclose(H, weighting_magnitude("Wk", f), rtol=1e-9))
    True
    """
    z, p, k = weighting_zpk(name)
    factor = check_positive("factor", factor)
    if not band_limit:
        w2 = 2 * np.pi * 100.0
        lp = np.roots([1.0, np.sqrt(2) * w2, w2 * w2])
        keep = np.ones(p.size, bool)
        for r in lp:
            keep[np.argmin(np.abs(p - r) + (~keep) * 1e300)] = False
        p = p[keep]
        k = k / (w2 * w2)
    sys = control.ss(control.zpk(z, p, k * factor))
    A, B, C, D = _balanced(*(np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D)))
    n = np.shape(A)[0]
    return control.ss(A, B, C, D, inputs=[signal], outputs=[signal + "_w"],
                      states=[f"{name}_{signal}_{i + 1}" for i in range(n)],
                      name=f"{name}_{signal}")


def _sqrtm_psd(W):
    lam, V = np.linalg.eigh(0.5 * (W + W.T))
    return V * np.sqrt(np.clip(lam, lam.max() * 1e-300, None))[None, :]


def _balanced(A, B, C, D):
    """A balanced realisation (equal, diagonal Gramians) by the square-root algorithm, after
    a diagonal pre-balancing of the companion form (whose Gramians span many decades)."""
    import scipy.linalg

    n = A.shape[0]
    M = np.block([[A, B], [C, np.zeros((C.shape[0], B.shape[1]))]])
    _, (sc, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    s = sc[:n]
    A, B, C = A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :]
    Wc = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    Lc, Lo = _sqrtm_psd(Wc), _sqrtm_psd(Wo)
    U, sv, Vt = np.linalg.svd(Lo.T @ Lc)
    T = Lc @ Vt.T / np.sqrt(sv)[None, :]
    Ti = (U / np.sqrt(sv)[None, :]).T @ Lo.T
    return Ti @ A @ T, Ti @ B, C @ T, D


def as_weight(w, signal: str) -> control.StateSpace:
    """A weight from a number (static) or a SISO ``control.StateSpace``/TransferFunction,
    renamed to ``signal → signal_w``.

    Parameters
    ----------
    w : float, control.StateSpace or control.TransferFunction
    signal : str

    Examples
    --------
    >>> import control
    >>> as_weight(2.0, "z").dcgain().item(), as_weight(control.tf([1], [1, 1]), "z").nstates
    (2.0, 1)
    """
    if isinstance(w, bool):
        raise ParameterTypeError(f"weight of {signal}", w, "a number or a SISO system")
    if isinstance(w, int | float | np.floating):
        return control.ss([], [], [], [[float(w)]], inputs=[signal], outputs=[signal + "_w"],
                          name=f"w_{signal}")
    if isinstance(w, control.TransferFunction):
        w = control.ss(w)
    if not isinstance(w, control.StateSpace) or w.ninputs != 1 or w.noutputs != 1:
        raise ParameterTypeError(f"weight of {signal}", w, "a number or a SISO system")
    return control.ss(w.A, w.B, w.C, w.D, inputs=[signal], outputs=[signal + "_w"],
                      states=[f"w_{signal}_{i + 1}" for i in range(w.nstates)] or None,
                      name=f"w_{signal}")


def augment(G: control.StateSpace, *, disturbances, controls, performance: dict,
            control_weights: dict | None = None, measurements: dict | None = None,
            limits=(), name: str = "P") -> control.StateSpace:
    """The generalized plant of a physical plant ``G`` with named weights.

    Inputs of P: the disturbances, one noise input ``n_<y>`` per noisy measurement, then the
    controls. Outputs: the weighted performance outputs ``<z>_w``, the weighted controls
    ``<u>_w``, the limited outputs (unweighted, in ``limits`` order), then the measurements
    ``<y>_m = y + level·n_<y>`` (python-control's convention: measurements last, controls
    last).

    Parameters
    ----------
    G : control.StateSpace
        Named physical plant.
    disturbances, controls : list of str
        Inputs of G.
    performance : dict
        Output of G → weight (a number or a SISO system).
    control_weights : dict, optional
        Control → weight.
    measurements : dict, optional
        Output of G → noise level (in the output's units per √Hz of unit-intensity noise;
        0 or None: noise-free).
    limits : sequence of str
        Outputs of G passed through unweighted (for :class:`OutputLimit`).
    name : str

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import ridebands as rb
    >>> G = rb.quarter_car_model(road_input="velocity", actuators=True)
    >>> P = augment(G, disturbances=["q_dot"], controls=["u"], performance={"z_s_ddot": 1.0},
    ...             control_weights={"u": 1e-3}, measurements={"defl": 0.0})
    >>> P.input_labels, P.output_labels[-1]
    (['q_dot', 'u'], 'defl_m')
    """
    if not isinstance(G, control.StateSpace):
        raise ParameterTypeError("G", G, "a named control.StateSpace")
    for key, names, where in (("disturbances", disturbances, G.input_labels),
                              ("controls", controls, G.input_labels),
                              ("performance", list(performance), G.output_labels),
                              ("control_weights", list(control_weights or {}), controls),
                              ("measurements", list(measurements or {}), G.output_labels),
                              ("limits", list(limits), G.output_labels)):
        for n in names:
            if n not in where:
                raise ParameterError(key, n, "one of " + ", ".join(where))
    blocks = [G]
    outs = []
    for z, w in performance.items():
        blocks.append(as_weight(w, z))
        outs.append(z + "_w")
    for u, w in (control_weights or {}).items():
        blocks.append(as_weight(w, u))
        outs.append(u + "_w")
    outs += list(limits)
    noise_in = []
    meas = []
    for y, level in (measurements or {}).items():
        lvl = 0.0 if level is None else float(level)
        if lvl < 0 or not np.isfinite(lvl):
            raise ParameterError(f"measurements.{y}", level, "a noise level >= 0")
        ins = [y] + ([f"n_{y}"] if lvl > 0 else [])
        blocks.append(control.ss([], [], [], [[1.0] + ([lvl] if lvl > 0 else [])], inputs=ins,
                                 outputs=[y + "_m"], name=f"sensor_{y}"))
        if lvl > 0:
            noise_in.append(f"n_{y}")
        meas.append(y + "_m")
    P = control.interconnect(blocks, inputs=list(disturbances) + noise_in + list(controls),
                             outputs=outs + meas, name=name, check_unused=False)
    if getattr(G, "wheels", None) is not None:
        P.wheels = G.wheels
    return P
