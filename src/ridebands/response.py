"""Batched frequency responses of a ``control.StateSpace`` (layer 4): every frequency of a
sweep in one eigen-decomposition, no Python loop over frequencies (python-control evaluates
one frequency at a time). Used by the statistics, the norms and the plots.

Examples
--------
>>> import control, numpy as np
>>> g = control.ss(control.tf([1.0], [1.0, 0.2, 1.0]))
>>> H = freqresp(g.A, g.B, g.C, g.D, [0.0, 1.0])
>>> np.round(np.abs(H[:, 0, 0]), 6).tolist()
[1.0, 5.0]
"""

from __future__ import annotations

import control
import numpy as np

from .errors import ParameterError, ParameterTypeError

__all__ = ["subsystem", "freqresp", "frequency_response", "sigma_max"]


def subsystem(sys: control.StateSpace, inputs=None, outputs=None) -> control.StateSpace:
    """``sys`` restricted to named inputs and outputs (all by default).

    Parameters
    ----------
    sys : control.StateSpace
    inputs, outputs : list of str, optional

    Examples
    --------
    >>> import ridebands as rb
    >>> s = subsystem(rb.half_car_model(), outputs=["z_c_ddot"])
    >>> s.noutputs, s.ninputs
    (1, 2)
    """
    if not isinstance(sys, control.StateSpace):
        raise ParameterTypeError("sys", sys, "a control.StateSpace")
    ins = list(sys.input_labels) if inputs is None else list(inputs)
    outs = list(sys.output_labels) if outputs is None else list(outputs)
    for name in ins:
        if name not in sys.input_labels:
            raise ParameterError("inputs", name, "inputs of the system: "
                                 + ", ".join(sys.input_labels))
    for name in outs:
        if name not in sys.output_labels:
            raise ParameterError("outputs", name, "outputs of the system: "
                                 + ", ".join(sys.output_labels))
    if ins == list(sys.input_labels) and outs == list(sys.output_labels):
        return sys
    return sys[outs, ins]


def _mats(sys):
    return tuple(np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))


def freqresp(A, B, C, D, w) -> np.ndarray:
    """G(jω) = C(jωI − A)⁻¹B + D at every ω (rad/s): array (len ω, p, m).

    One eigen-decomposition of A when its eigenvectors are well conditioned (cond < 1e8),
    otherwise a batched solve; no Python loop over frequencies.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices.
    w : array_like
        Angular frequencies, rad/s.

    Examples
    --------
    >>> import numpy as np
    >>> G = freqresp(np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]),
    ...              np.zeros((1, 1)), np.array([0.0, 1.0]))
    >>> np.round(G[:, 0, 0], 3).tolist()   # 1/(jω + 1)
    [(1+0j), (0.5-0.5j)]
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in (A, B, C, D))
    w = np.atleast_1d(np.asarray(w, dtype=float))
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (w.size,) + D.shape).copy()
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        CV = C @ V
        VB = np.linalg.solve(V, B)
        inv = 1.0 / (1j * w[:, None] - lam[None, :])  # (F, n)
        return np.einsum("pn,fn,nm->fpm", CV, inv, VB, optimize=True) + D[None]
    out = np.empty((w.size, C.shape[0], B.shape[1]), dtype=complex)
    for i in range(0, w.size, 256):
        ws = w[i:i + 256]
        M = 1j * ws[:, None, None] * np.eye(n)[None] - A[None]
        out[i:i + 256] = C[None] @ np.linalg.solve(M, np.broadcast_to(B, (ws.size,) + B.shape)) \
            + D[None]
    return out


def sigma_max(sys: control.StateSpace, f, *, inputs=None, outputs=None) -> np.ndarray:
    """Largest singular value of ``sys(j2πf)`` at every frequency ``f`` (Hz), batched.

    Parameters
    ----------
    sys : control.StateSpace
    f : array_like
        Frequencies, Hz.
    inputs, outputs : list of str, optional
        Channels (all by default).

    Examples
    --------
    >>> import ridebands as rb
    >>> s = sigma_max(rb.half_car_model(road_input="velocity"), [1.0, 8.0],
    ...               inputs=["q_f_dot", "q_r_dot"], outputs=["z_c_ddot"])
    >>> s.shape
    (2,)
    """
    sub = subsystem(sys, inputs, outputs)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sub.A, sub.B, sub.C, sub.D))
    H = freqresp(A, B, C, D, 2 * np.pi * np.asarray(f, dtype=float))
    return np.linalg.svd(H, compute_uv=False)[:, 0]


def frequency_response(sys: control.StateSpace, f, *, inputs=None, outputs=None
                       ) -> np.ndarray:
    """sys(j2πf) for every frequency ``f`` (Hz), batched: array (len f, p, m).

    Parameters
    ----------
    sys : control.StateSpace
    f : array_like
        Frequencies, Hz.
    inputs, outputs : list of str, optional
        Channels (all by default).

    Examples
    --------
    >>> import ridebands as rb
    >>> frequency_response(rb.half_car_model(), [1.0, 2.0], outputs=["z_c_ddot"]).shape
    (2, 1, 2)
    """
    sub = subsystem(sys, inputs, outputs)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sub.A, sub.B, sub.C, sub.D))
    return freqresp(A, B, C, D, 2 * np.pi * np.asarray(f, dtype=float))


