"""``simulate()``: any continuous ``control.StateSpace`` driven by wheel inputs, by PTIM.

Returns a ``control.TimeResponseData`` carrying the system's signal names, so
``.plot()``, ``.to_pandas()`` and indexing by name work as for python-control's own
responses. Several input realisations give a multi-trace response.
"""

from __future__ import annotations

from collections.abc import Callable

import control
import numpy as np

from . import ptim
from .errors import ParameterError, SimulationError, check_choice
from .excitation import WheelInputs

__all__ = ["simulate", "min_sampling_rate"]

_RATE_FACTOR = 10.0  # fs must be at least this many times the highest mode frequency


def min_sampling_rate(sys: control.StateSpace) -> float:
    """Lowest sampling rate ``simulate`` accepts: 10 × the highest mode frequency |λ|/2π, Hz."""
    lam = np.linalg.eigvals(np.asarray(sys.A, dtype=float)) if sys.nstates else np.zeros(0)
    return _RATE_FACTOR * float(np.max(np.abs(lam), initial=0.0)) / (2 * np.pi)


def simulate(sys: control.StateSpace, inputs, t, method: str = "auto", x0="equilibrium",
             return_x: bool = True, check_rate: bool = True) -> control.TimeResponseData:
    """Simulate a continuous-time state-space system by PTIM.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system (e.g. :func:`ridebands.half_car_model`).
    inputs : WheelInputs, callable or array_like
        ``WheelInputs``: the road inputs the system's input names ask for
        (``q_f, q_r`` or ``q_f_dot, q_r_dot``; other inputs are zero).
        A callable ``u(t)`` returning (m, len t) or (R, m, len t).
        An array (m, len t) or (R, m, len t) of samples on ``t``.
    t : array_like
        Evenly spaced times, s.
    method : {"auto", "gl3", "linear"}
        ``"gl3"``: 3-point Gauss–Legendre particular solution (needs a callable; O(Δt⁶)
        for smooth inputs). ``"linear"``: inputs linearly interpolated between samples
        (exact for such inputs; what ``control.forced_response`` assumes). ``"auto"``:
        gl3 for callables and WheelInputs, linear for arrays.
    x0 : "equilibrium", None or array_like
        Initial state (n,) or (R, n). ``"equilibrium"`` (default): the static state for
        the inputs at t[0], ``A·x0 + B·u(t0) = 0`` — a car standing on the road, so no
        spurious start transient; ``None``: zero.
    return_x : bool
        Keep the states in the result.
    check_rate : bool
        Refuse a sampling rate below 10 × the highest mode frequency.

    Returns
    -------
    control.TimeResponseData
        Outputs (p, len t), or (p, R, len t) for R realisations.
    """
    if not isinstance(sys, control.StateSpace):
        raise ParameterError("sys", type(sys).__name__, "a control.StateSpace")
    if not sys.isctime():
        raise ParameterError("sys.dt", sys.dt, "a continuous-time system (dt = 0)")
    check_choice("method", method, ("auto", "gl3", "linear"))
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise SimulationError("t", f"shape {t.shape}", "a 1-D grid of at least two times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise SimulationError("t", "not increasing", "evenly spaced increasing times")
    if check_rate and 1.0 / dt < min_sampling_rate(sys):
        raise SimulationError("fs", round(1.0 / dt, 6),
                              f">= {min_sampling_rate(sys):.1f} Hz (10 × the highest mode "
                              "frequency of the system)")
    if isinstance(inputs, WheelInputs):
        inputs = inputs.for_inputs(sys.input_labels)
    if callable(inputs):
        method = "gl3" if method == "auto" else method
        u_grid = _call(inputs, t, sys.ninputs)
    else:
        if method == "gl3":
            raise ParameterError("method", "gl3", "'linear' for sampled inputs (GL3 needs the "
                                 "input as a callable, to evaluate it at the Gauss points)")
        method = "linear"
        u_grid = _batch(np.asarray(inputs, dtype=float), sys.ninputs, t.size, "inputs")
    single = u_grid.shape[0] == 1 and not (not callable(inputs) and np.ndim(inputs) == 3)
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    C, D = np.asarray(sys.C, float), np.asarray(sys.D, float)
    if isinstance(x0, str):
        check_choice("x0", x0, ("equilibrium",))
        x0 = _equilibrium(A, B, u_grid[:, :, 0])
    if method == "gl3":
        tg = ptim.gauss_times(t)
        ug = _call(inputs, tg.ravel(), sys.ninputs).reshape(u_grid.shape[0], sys.ninputs,
                                                             *tg.shape)
        X = ptim.lti_gl3(A, B, t, ug, x0=x0)
    else:
        X = ptim.lti_linear(A, B, t, u_grid, x0=x0)
    Y = C @ X + D @ u_grid
    return _response(sys, t, Y, X if return_x else None, u_grid, single, return_x)


def _equilibrium(A, B, u0) -> np.ndarray:
    """States (R, n) with A·x + B·u0 = 0 (least squares if A is singular)."""
    rhs = -(B @ u0.T)
    try:
        return np.linalg.solve(A, rhs).T
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(A, rhs, rcond=None)[0].T


def _call(fn: Callable, t, m: int) -> np.ndarray:
    return _batch(np.asarray(fn(t), dtype=float), m, np.size(t), "inputs(t)")


def _batch(u: np.ndarray, m: int, nt: int, what: str) -> np.ndarray:
    if u.ndim == 1 and m == 1:
        u = u[None, :]
    if u.ndim == 2:
        u = u[None]
    if u.ndim != 3 or u.shape[1:] != (m, nt):
        raise SimulationError(what, f"shape {u.shape}",
                              f"shape ({m}, {nt}) or (n_runs, {m}, {nt})")
    if not np.all(np.isfinite(u)):
        raise SimulationError(what, "non-finite values", "finite input samples")
    return u


def _response(sys, t, Y, X, U, single: bool, return_x: bool) -> control.TimeResponseData:
    if single:
        Y, U = Y[0], U[0]
        X = None if X is None else X[0]
    else:  # python-control's multi-trace layout: (signals, traces, times)
        Y, U = np.moveaxis(Y, 0, 1), np.moveaxis(U, 0, 1)
        X = None if X is None else np.moveaxis(X, 0, 1)
    return control.TimeResponseData(
        t, Y, states=X, inputs=U, output_labels=sys.output_labels,
        state_labels=sys.state_labels if X is not None else None,
        input_labels=sys.input_labels, sysname=sys.name, return_x=return_x and X is not None,
        multi_trace=not single, title=f"PTIM response of {sys.name}")
