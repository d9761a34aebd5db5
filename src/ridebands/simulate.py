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

__all__ = ["simulate", "simulate_ensemble", "min_sampling_rate"]

_RATE_FACTOR = 10.0  # fs must be at least this many times the highest mode frequency


def min_sampling_rate(sys: control.StateSpace) -> float:
    """Lowest sampling rate ``simulate`` accepts: 10 × the highest mode frequency |λ|/2π, Hz."""
    lam = np.linalg.eigvals(np.asarray(sys.A, dtype=float)) if sys.nstates else np.zeros(0)
    return _RATE_FACTOR * float(np.max(np.abs(lam), initial=0.0)) / (2 * np.pi)


def simulate(sys: control.StateSpace, inputs, t, method: str = "auto", x0="equilibrium",
             return_x: bool = True, check_rate: bool = True,
             gl3_form: str = "quadrature") -> control.TimeResponseData:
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
    gl3_form : {"quadrature", "product"}
        GL3 kernels: the paper's quadrature (Eq. 8), or the product form that stays accurate
        for stiff modes with |λ|·Δt ≫ 1 (see :func:`ridebands.ptim.gl3_kernels`).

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
        X = ptim.lti_gl3(A, B, t, ug, x0=x0, form=check_choice("gl3_form", gl3_form,
                                                                ("quadrature", "product")))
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


def simulate_ensemble(sys: control.StateSpace, scenario, n_runs: int, outputs=None,
                      method: str = "linear", seed: int | None = None, chunk: int = 50,
                      progress: bool = False) -> control.TimeResponseData:
    """Simulate ``n_runs`` independent road realisations of a scenario in batches.

    Realisation j uses the road of ``numpy.random.default_rng([seed, j])`` (see
    :meth:`ridebands.RoadProfile.iso8608`), so results do not depend on ``chunk``.

    Parameters
    ----------
    sys : control.StateSpace
        System whose road inputs are named q_f, q_r or q_f_dot, q_r_dot.
    scenario : ridebands.scenario.Scenario
        Road class, speed history, duration, fs, delay and wheelbase.
    n_runs : int
        Number of realisations (>= 1).
    outputs : list of str, optional
        Output names kept (all by default); fewer outputs are cheaper.
    method : {"linear", "gl3"}
        PTIM particular solution (see :func:`simulate`).
    seed : int, optional
        Road seed; the scenario's by default.
    chunk : int
        Realisations made and integrated together.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    control.TimeResponseData
        Multi-trace: outputs shaped (p, n_runs, len t); no states.
    """
    from tqdm import tqdm

    check_choice("method", method, ("linear", "gl3"))
    if not (isinstance(n_runs, int | np.integer) and n_runs >= 1):
        raise ParameterError("n_runs", n_runs, "an integer >= 1")
    names = list(sys.output_labels) if outputs is None else list(outputs)
    for name in names:
        if name not in sys.output_labels:
            raise ParameterError("outputs", name, "outputs of the system: "
                                 + ", ".join(sys.output_labels))
    rows = [list(sys.output_labels).index(n) for n in names]
    t = scenario.time_grid()
    if 1.0 / (t[1] - t[0]) < min_sampling_rate(sys):
        raise SimulationError("fs", scenario.fs, f">= {min_sampling_rate(sys):.1f} Hz")
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    C, D = np.asarray(sys.C, float)[rows], np.asarray(sys.D, float)[rows]
    Y = np.empty((len(names), n_runs, t.size))
    tg = ptim.gauss_times(t).ravel() if method == "gl3" else None
    bar = tqdm(total=n_runs, desc="realisations", unit="run", disable=not progress,
               file=None, leave=False)
    for first in range(0, n_runs, chunk):
        k = min(chunk, n_runs - first)
        prof = scenario.road_profile(n_realisations=k, seed=seed, first=first)
        fn = scenario.wheel_inputs(prof).for_inputs(sys.input_labels)
        u = fn(t).reshape(k, sys.ninputs, t.size)
        x0 = _equilibrium(A, B, u[:, :, 0])
        if method == "gl3":
            ug = fn(tg).reshape(k, sys.ninputs, t.size - 1, 3)
            y = ptim.lti_gl3(A, B, t, ug, x0=x0, C=C)
        else:
            y = ptim.lti_linear(A, B, t, u, x0=x0, C=C)
        Y[:, first:first + k] = np.moveaxis(y + D @ u, 0, 1)
        bar.update(k)
    bar.close()
    return control.TimeResponseData(
        t, Y, output_labels=names, sysname=sys.name, multi_trace=True, issiso=False,
        title=f"{n_runs} realisations of {sys.name}")
