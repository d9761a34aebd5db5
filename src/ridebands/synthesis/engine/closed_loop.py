"""Closing the loop and the independent verification of every design (layer 6).

:func:`lft` is the closed loop of P with u = K·y (positive feedback, as ``control.hinfsyn``
and MATLAB's ``lft``), by python-control's Redheffer star product, checked against the
algebra A_cl = [[A + B2·F·D_K·C2, B2·F·C_K], [B_K·(I + D22·F·D_K)·C2, A_K + B_K·D22·F·C_K]],
F = (I − D_K·D22)⁻¹.

**Verification** (:func:`verify`, independent of the certificate): the closed-loop
eigenvalues (the margin), the objective's norm on its band
(:func:`ridebands.synthesis.norms.hinf_norm`, an exact Hamiltonian test) or its H2 norm (the
Gramian), every limit from the Gramian (the energy-to-peak gain, or the H2 norm), at every
vertex. A verified value above the certificate raises :class:`ridebands.DesignError`; the
value returned as ``gamma`` (``norm``) *is* the verified one.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ...errors import DesignError
from ..norms import h2_norm, hinf_norm, max_real_eig, peak_gains
from .hinf_riccati import shift_d22

__all__ = ["lft", "closed_loop_of"]


def lft(P: control.StateSpace, K: control.StateSpace, nmeas: int, ncon: int,
        name: str = "closed_loop") -> control.StateSpace:
    """The closed loop of P with u = K·y (positive feedback) as a named StateSpace: inputs w,
    outputs z, states P's then K's. Built by python-control's ``StateSpace.lft`` (the
    Redheffer star product; ``control.interconnect`` gives the same loop 15× slower) and
    checked against the algebra.

    Parameters
    ----------
    P : control.StateSpace
    K : control.StateSpace
        Inputs: the measurements (names of P's last ``nmeas`` outputs); outputs: the controls.
    nmeas, ncon : int
    name : str

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 0], [0, 0]],
    ...                inputs=["w", "u"], outputs=["z", "y"])
    >>> K = control.ss([], [], [], [[-2.0]], inputs=["y"], outputs=["u"])
    >>> lft(P, K, 1, 1).A
    array([[-3.]])
    """
    nz = P.noutputs - nmeas
    nw = P.ninputs - ncon
    Kn = control.ss(K.A, K.B, K.C, K.D)
    try:
        star = control.ss(P.A, P.B, P.C, P.D).lft(Kn, nu=ncon, ny=nmeas)
    except ValueError as e:  # python-control's rank test of [[I, −D22], [−D_K, I]]
        raise DesignError(
            f"the closed loop cannot be verified: python-control's lft says {e} (controller "
            f"feedthrough up to {np.abs(np.asarray(K.D)).max():.3g}: a gain that large "
            "usually means the optimum is not attained)") from None
    states = [f"P_{x}" for x in P.state_labels] + [f"K_{x}" for x in K.state_labels]
    cl = control.ss(star.A, star.B, star.C, star.D, states=states[:star.nstates],
                    inputs=list(P.input_labels[:nw]), outputs=list(P.output_labels[:nz]),
                    name=name)
    # algebra: with D22 = 0, A_cl = [[A + B2·D_K·C2, B2·C_K], [B_K·C2, A_K]]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    B2, C2, D22 = B[:, nw:], C[nz:], D[nz:, nw:]
    AK, BK, CK, DK = (np.asarray(m, dtype=float).reshape(s) for m, s in zip(
        (K.A, K.B, K.C, K.D), ((K.nstates, K.nstates), (K.nstates, nmeas), (ncon, K.nstates),
                               (ncon, nmeas)), strict=True))
    F = np.linalg.inv(np.eye(ncon) - DK @ D22)
    Acl = np.block([[A + B2 @ F @ DK @ C2, B2 @ F @ CK],
                    [BK @ (np.eye(nmeas) + D22 @ F @ DK) @ C2, AK + BK @ D22 @ F @ CK]])
    ref = Acl if K.nstates else Acl[:A.shape[0], :A.shape[0]]
    got = np.asarray(cl.A)
    if got.shape != ref.shape or not np.allclose(got, ref, rtol=1e-9,
                                                 atol=1e-9 * max(np.abs(ref).max(), 1.0)):
        raise DesignError("the closed loop from control's StateSpace.lft disagrees with "
                          "the algebra of u = K·y")
    return cl


def closed_loop_of(P, K, nmeas, ncon, name="closed_loop"):
    """:func:`lft` for a plant or a list of vertex plants (a list of closed loops).

    Parameters
    ----------
    P : control.StateSpace or list
    K : control.StateSpace
    nmeas, ncon : int
    name : str

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]],
    ...                inputs=["w", "u"], outputs=["z", "y"])
    >>> K = control.ss([], [], [], [[-1.0]])
    >>> CL = closed_loop_of(P, K, 1, 1)
    >>> CL.poles().real.round(6).tolist()   # u = −y: ẋ = −2x + w
    [-2.0]
    """
    if isinstance(P, list | tuple):
        return [lft(p, K, nmeas, ncon, f"{name}_{i}") for i, p in enumerate(P)]
    return lft(P, K, nmeas, ncon, name)


def verify(problem, K, certificate, info):
    """The closed loops of ``problem``'s plants with K, checked (module docstring); sets
    ``info.max_real_eig``, ``vertex_norms``, ``limits`` and ``verified``; returns the closed
    loops and the verified norm."""
    plants, nmeas, ncon = problem.closing, problem.ny_closed, problem.ncon
    obj, limits, band_hz, alpha = list(problem.objective), problem.limits, problem.band_hz, \
        problem.alpha
    kind = problem.kind
    cls = [lft(p, K, nmeas, ncon, "closed_loop") for p in plants]
    worst_re = max(max_real_eig(c.A) for c in cls)
    info.max_real_eig = worst_re
    if worst_re > -alpha * (1 - 1e-6) - 1e-12:
        advice = ("relax the limits or the band" if limits or band_hz is not None or alpha
                  else "the solver's result is not trustworthy (no limit, band or margin "
                  "was asked for)")
        raise DesignError(f"the closed loop is not stable with the margin: max Re λ = "
                          f"{worst_re:.3g} 1/s (required <= {-alpha:g}); {advice}")
    wn = list(plants[0].input_labels[:plants[0].ninputs - ncon])
    norms = []
    for c in cls:
        if kind == "h2":
            norms.append(h2_norm(c, inputs=wn, outputs=obj))
        else:
            norms.append(hinf_norm(c, band_hz=band_hz, inputs=wn, outputs=obj))
    info.vertex_norms = norms
    verified = max(norms)
    for lim in limits:
        vals = []
        for c in cls:
            if lim.kind == "peak":
                g = peak_gains(c, inputs=wn, outputs=[lim.output])[lim.output]
                vals.append(g * math.sqrt(lim.energy))
            else:
                vals.append(h2_norm(c, inputs=wn, outputs=[lim.output]))
        v = max(vals)
        info.limits[lim.output] = {"kind": lim.kind, "bound": lim.bound, "verified": v,
                                   "ratio": v / lim.bound}
        if v > lim.bound * (1 + 1e-4):
            raise DesignError(f"the limit on {lim.output} is certified but the closed loop "
                              f"reaches {v:.4g} > {lim.bound:.4g}: the solver result is not "
                              "trustworthy")
    if verified > certificate * (1 + 2e-3) + 1e-12:
        raise DesignError(f"the closed-loop {('H2' if kind == 'h2' else 'H∞')} norm "
                          f"{verified:.5g} exceeds the certified {certificate:.5g}: the "
                          "solver result is not trustworthy")
    info.verified = verified
    return cls, verified


def controller_system(AK, BK, CK, DK, names, sf, name="K"):
    if sf:
        return control.ss(np.zeros((0, 0)), np.zeros((0, len(names["x"]))),
                          np.zeros((DK.shape[0], 0)), DK, inputs=names["x"],
                          outputs=names["u"], name=name)
    if names.get("D22") is not None:  # designed for D22 = 0: shift the loop back
        AK, BK, CK, DK = shift_d22(AK, BK, CK, DK, names["D22"])
    n = AK.shape[0]
    return control.ss(AK, BK, CK, DK, states=[f"xk{i + 1}" for i in range(n)],
                      inputs=names["y"], outputs=names["u"], name=name)
