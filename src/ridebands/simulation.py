"""``simulate()`` and ``simulate_ensemble()`` (layer 4): any continuous ``control.StateSpace``
(or an interconnection of one with a time-varying :class:`ridebands.excitation.RoadSystem`)
driven by wheel inputs, by PTIM, in python-control's argument order
(``forced_response(sysdata, timepts, inputs, initial_state, ...)``).

Results are ``control.TimeResponseData`` carrying the system's signal names, so ``.plot()``,
``.to_pandas()`` and indexing by name work as for python-control's own responses. Several
input realisations give a multi-trace response.

Examples
--------
>>> import numpy as np
>>> import ridebands as rb
>>> car, motion = rb.HalfCar(), rb.ConstantAcceleration(2.0)
>>> w = rb.wheel_inputs(rb.RoadProfile.iso8608("C", 30.0), motion, car)
>>> t = np.arange(0, 5.0 + 1e-9, 1e-3)
>>> r = rb.simulate(rb.half_car_model(car), t, w)
>>> r.outputs.shape, r.output_labels[0]
((6, 5001), 'z_c_ddot')
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import control
import numpy as np

from . import ptim
from .checks import (
    check_bool,
    check_choice,
    check_finite_array,
    check_int,
    check_memory,
    pop_aliases,
)
from .errors import ParameterError, ParameterTypeError, SimulationError
from .excitation import RandomInputs, RoadSystem, WheelInputs

__all__ = ["simulate", "simulate_ensemble", "min_sampling_rate", "check_sampling_rate",
           "ltv_matrices"]

_RATE_FACTOR = 10.0  # fs must be at least this many times the highest mode frequency

Method = Literal["auto", "gl3", "linear"]
GL3Form = Literal["quadrature", "product"]


def check_sampling_rate(sys, fs: float) -> None:
    """Raise :class:`SimulationError` when ``fs`` (Hz) is below :func:`min_sampling_rate`.

    Parameters
    ----------
    sys : control.StateSpace
    fs : float
        Sampling rate, Hz.

    Examples
    --------
    >>> import ridebands as rb
    >>> check_sampling_rate(rb.half_car_model(), 50.0)
    Traceback (most recent call last):
    ...
    ridebands.errors.SimulationError: fs = 50 is not allowed: >= 85.4 Hz ...
    """
    need = min_sampling_rate(sys)
    if fs < need:
        raise SimulationError("fs", round(float(fs), 6), f">= {need:.1f} Hz (10 × the highest "
                              "mode frequency of the system)")


def min_sampling_rate(sys) -> float:
    """Lowest sampling rate ``simulate`` accepts: 10 × the highest mode frequency abs(λ)/2π, Hz.

    Parameters
    ----------
    sys : control.StateSpace
        A continuous system (for an interconnection with a road system, its frozen matrices
        at t = 0).

    Examples
    --------
    >>> import ridebands as rb
    >>> round(min_sampling_rate(rb.half_car_model()), 1)
    85.4
    """
    A = np.asarray(sys.A if isinstance(sys, control.StateSpace) else ltv_matrices(sys)(0.0)[0],
                   dtype=float)
    lam = np.linalg.eigvals(A) if A.size else np.zeros(0)
    return _RATE_FACTOR * float(np.max(np.abs(lam), initial=0.0)) / (2 * np.pi)


def ltv_matrices(sys) -> Callable:
    """The state-space matrices of ``sys`` as a function of time: ``f(t) -> (A, B, C, D)``
    with a leading time axis.

    ``sys`` is a ``control.StateSpace`` (constant), a :class:`ridebands.excitation.RoadSystem`
    or a ``control.InterconnectedSystem`` of such systems (built by ``control.interconnect``):
    the interconnection's linear matrices follow exactly from its connection maps,
    u_sub = (I − M_c·D)⁻¹·(M_c·C·x + M_i·u), with no numerical linearisation.

    Parameters
    ----------
    sys : control.StateSpace, RoadSystem or control.InterconnectedSystem

    Examples
    --------
    >>> import control
    >>> import ridebands as rb
    >>> road = rb.road_system(rb.ConstantSpeed(20.0), "C", wheels=2.8)
    >>> ic = control.interconnect([road, rb.half_car_model()], inputs=["w"],
    ...                           outputs=["z_c_ddot"], check_unused=False)
    >>> [m.shape for m in ltv_matrices(ic)([0.0, 1.0])]
    [(2, 10, 10), (2, 10, 1), (2, 1, 10), (2, 1, 1)]
    """
    if isinstance(sys, control.StateSpace):
        if not sys.isctime():
            raise ParameterError("sys.dt", sys.dt, "a continuous-time system (dt = 0)")
        mats = [np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D)]

        def constant(t):
            shape = np.shape(t)
            return tuple(np.broadcast_to(m, shape + m.shape) for m in mats)

        return constant
    if isinstance(sys, RoadSystem):
        return sys.matrices
    if isinstance(sys, control.InterconnectedSystem):
        subs = [ltv_matrices(s) for s in sys.syslist]
        Mc, Mi, Mo = (np.asarray(m, dtype=float) for m in
                      (sys.connect_map, sys.input_map, sys.output_map))

        def interconnected(t):
            t = np.asarray(t, dtype=float)
            parts = [f(t) for f in subs]
            A = _blockdiag([p[0] for p in parts], t.shape)
            B = _blockdiag([p[1] for p in parts], t.shape)
            C = _blockdiag([p[2] for p in parts], t.shape)
            D = _blockdiag([p[3] for p in parts], t.shape)
            nu = Mc.shape[0]
            F = np.linalg.inv(np.eye(nu) - Mc @ D)  # algebraic loops, solved exactly
            Ux = F @ Mc @ C  # u_sub = Ux·x + Uu·u
            Uu = F @ Mi
            Ac = A + B @ Ux
            Bc = B @ Uu
            Y = np.concatenate([C + D @ Ux, Ux], axis=-2)  # [y_sub; u_sub] = Y·x + W·u
            W = np.concatenate([D @ Uu, np.broadcast_to(Uu, D.shape[:-2] + Uu.shape[-2:])],
                               axis=-2)
            return Ac, Bc, Mo @ Y, Mo @ W

        return interconnected
    raise ParameterTypeError("sys", sys, "a continuous control.StateSpace, a ridebands "
                             "RoadSystem, or an interconnection of them")


def _blockdiag(mats, lead):
    rows = sum(m.shape[-2] for m in mats)
    cols = sum(m.shape[-1] for m in mats)
    out = np.zeros(tuple(lead) + (rows, cols))
    r = c = 0
    for m in mats:
        out[..., r:r + m.shape[-2], c:c + m.shape[-1]] = m
        r += m.shape[-2]
        c += m.shape[-1]
    return out


def _check_times(timepts) -> tuple[np.ndarray, float]:
    t = check_finite_array("timepts", timepts)
    if t.ndim != 1 or t.size < 2:
        raise SimulationError("timepts", f"shape {t.shape}", "a 1-D grid of at least two times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(1.0, abs(t[-1])):
        raise SimulationError("timepts", "uneven or decreasing", "evenly spaced increasing times")
    return t, dt


def simulate(sys, timepts, inputs, *, initial_state="equilibrium", method: Method = "auto",
             return_states: bool = True, check_rate: bool = True,
             gl3_form: GL3Form = "quadrature", **kwargs) -> control.TimeResponseData:
    """Simulate a continuous-time system by PTIM.

    Parameters
    ----------
    sys : control.StateSpace or control.InterconnectedSystem
        A continuous-time system (e.g. :func:`ridebands.half_car_model`), or an
        interconnection of one with a :func:`ridebands.road_system`, integrated as a linear
        time-varying system: by the fourth-order commutator-free Magnus scheme
        (:func:`ridebands.ptim.ltv_cf4`) for a callable input, with the matrices frozen at
        each step's midpoint for sampled inputs.
    timepts : array_like
        Evenly spaced times, s.
    inputs : WheelInputs, callable or array_like
        ``WheelInputs``: the road inputs the system's input names ask for (``q_f, q_r`` or
        ``q_f_dot, q_r_dot`` …; other inputs are zero). A callable ``u(t)`` returning
        (m, len t) or (R, m, len t). An array (m, len t) or (R, m, len t) of samples on
        ``timepts``.
    initial_state : "equilibrium", None or array_like
        Initial state (n,) or (R, n). ``"equilibrium"`` (default): the static state for the
        inputs at t[0], ``A·x0 + B·u(t0) = 0`` — a car standing on the road, so no spurious
        start transient; ``None`` or 0: zero. Alias: ``x0``.
    method : {"auto", "gl3", "linear"}
        ``"gl3"``: 3-point Gauss–Legendre particular solution (needs a callable; O(Δt⁶) for
        smooth inputs). ``"linear"``: inputs linearly interpolated between samples (exact for
        such inputs; what ``control.forced_response`` assumes). ``"auto"``: gl3 for callables
        and WheelInputs, linear for arrays.
    return_states : bool
        Keep the states in the result. Alias: ``return_x``.
    check_rate : bool
        Refuse a sampling rate below 10 × the highest mode frequency.
    gl3_form : {"quadrature", "product"}
        GL3 kernels: the paper's quadrature (Eq. 8), or the product form that stays accurate
        for stiff modes with abs(λ)·Δt ≫ 1 (see :func:`ridebands.ptim.gl3_kernels`).
    **kwargs
        The aliases ``x0`` and ``return_x``.

    Returns
    -------
    control.TimeResponseData
        Outputs (p, len t), or (p, R, len t) for R realisations.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> sys = rb.half_car_model()
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> u = np.zeros((2, t.size)); u[0, 100:] = 0.01        # a 1 cm step under the front
    >>> r = rb.simulate(sys, t, u, initial_state=None)
    >>> bool(abs(r.outputs[2, -1]) < 0.01)                    # front deflection settles
    True
    """
    vals = pop_aliases(kwargs, {"initial_state": ["x0"], "return_states": ["return_x"]},
                       {"initial_state": initial_state, "return_states": return_states},
                       {"initial_state": "equilibrium", "return_states": True}, "simulate")
    initial_state, return_states = vals["initial_state"], vals["return_states"]
    return_states = check_bool("return_states", return_states)
    check_rate = check_bool("check_rate", check_rate)
    if not isinstance(sys, control.StateSpace | control.InterconnectedSystem | RoadSystem):
        raise ParameterTypeError("sys", sys, "a continuous control.StateSpace (or an "
                                 "interconnection with a ridebands road system)")
    if isinstance(sys, control.StateSpace) and not sys.isctime():
        raise ParameterError("sys.dt", sys.dt, "a continuous-time system (dt = 0)")
    if isinstance(sys, control.StateSpace) and not all(
            np.all(np.isfinite(np.asarray(M, dtype=float))) for M in (sys.A, sys.B, sys.C, sys.D)):
        raise ParameterError("sys", "NaN or inf in its matrices", "a system of finite A, B, C, D")
    check_choice("method", method, ("auto", "gl3", "linear"))
    check_choice("gl3_form", gl3_form, ("quadrature", "product"))
    t, dt = _check_times(timepts)
    if check_rate:
        check_sampling_rate(sys, 1.0 / dt)
    mats = ltv_matrices(sys)
    n, m = sys.nstates, sys.ninputs
    R = inputs.n_runs if isinstance(inputs, WheelInputs) else \
        (np.shape(inputs)[0] if not callable(inputs) and np.ndim(inputs) == 3 else 1)
    check_memory("simulate", 8.0 * t.size * R * (4 * m + 2 * n + sys.noutputs),
                 "simulate a shorter time, at a lower rate, or fewer realisations")
    if isinstance(inputs, WheelInputs):
        _check_span(inputs, t)
        inputs = inputs.for_inputs(sys.input_labels)
    if callable(inputs):
        method = "gl3" if method == "auto" else method
        u_grid = _call(inputs, t, m)
    else:
        if method == "gl3":
            raise ParameterError("method", "gl3", "'linear' for sampled inputs (GL3 needs the "
                                 "input as a callable, to evaluate it at the Gauss points)")
        method = "linear"
        u_grid = _batch(_as_samples(inputs, "inputs"), m, t.size, "inputs")
    single = u_grid.shape[0] == 1 and not (not callable(inputs) and np.ndim(inputs) == 3)
    x0 = _initial(initial_state, mats, t[0], u_grid[:, :, 0], n, u_grid.shape[0])
    # an unstable or too fast system (check_rate=False) overflows: refused below, quietly
    with np.errstate(all="ignore"):
        Y, X = _integrate(sys, mats, method, inputs, t, dt, u_grid, x0, gl3_form, m)
    if not (np.all(np.isfinite(Y)) and np.all(np.isfinite(X))):
        raise SimulationError("timepts", f"{t.size} samples at {1.0 / dt:g} Hz",
                              "a grid on which the response stays finite: it overflowed (an "
                              "unstable system, or modes too fast for the rate; check_rate="
                              "True refuses a rate too low)")
    return _response(sys, t, Y, X if return_states else None, u_grid, single)


def _integrate(sys, mats, method, inputs, t, dt, u_grid, x0, gl3_form, m):
    """The states X (R, n, len t) and outputs Y (R, p, len t) of :func:`simulate`."""
    if isinstance(sys, control.StateSpace):
        A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
        if method == "gl3":
            ug = _gauss_inputs(inputs, t, m, u_grid.shape[0])
            X = ptim.lti_gl3(A, B, t, ug, x0=x0, form=gl3_form)
        else:
            X = ptim.lti_linear(A, B, t, u_grid, x0=x0)
        Y = C @ X + D @ u_grid
    elif method == "gl3":  # linear time-varying, smooth input: fourth-order CF Magnus
        tn = t[:-1, None] + dt * ptim.GL2_NODES[None, :]  # (S, 2)
        A, B, _, _ = mats(tn)
        un = _call(inputs, tn.ravel(), m).reshape(u_grid.shape[0], m, *tn.shape)
        X = ptim.ltv_cf4(A, B, t, un, x0=x0)
    else:  # linear time-varying, sampled input: matrices frozen at each step's midpoint
        A, B, _, _ = mats(0.5 * (t[1:] + t[:-1]))
        X = ptim.ltv_linear(A, B, t, u_grid, x0=x0)
    if not isinstance(sys, control.StateSpace):
        _, _, C, D = mats(t)
        Y = np.einsum("tpn,rnt->rpt", C, X) + np.einsum("tpm,rmt->rpt", D, u_grid)
    return Y, X


def _check_span(inputs: WheelInputs, t: np.ndarray) -> None:
    """Refuse times at which a wheel would run off the end of the road profile, naming
    ``timepts`` (the road is made for a duration; the grid asks for longer)."""
    s = np.asarray(inputs.motion.s(np.array([t[0], t[-1]])), dtype=float)
    for prof, lag in inputs._sources:  # the distance travelled only grows
        lo, hi = float(s.min()) - lag, float(s.max()) - lag
        if lo < prof.x_start - 1e-9 or hi > prof.x_end + 1e-9:
            raise SimulationError("timepts", f"{t[0]:g}–{t[-1]:g} s",
                                  f"times the inputs cover (the road profile spans "
                                  f"{prof.x_start:g}–{prof.x_end:g} m; a wheel reaches "
                                  f"{lo:g}–{hi:g} m): make the inputs for a longer duration")


def _as_samples(value, what: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterTypeError(what, value, "WheelInputs, a callable u(t) or an array of "
                                 "real input samples") from None


def _initial(initial_state, mats, t0, u0, n, R):
    if isinstance(initial_state, str):
        check_choice("initial_state", initial_state, ("equilibrium",))
        A, B, _, _ = mats(np.array(t0))
        return _equilibrium(A, B, u0)
    if initial_state is None or (np.isscalar(initial_state) and initial_state == 0):
        return np.zeros((R, n))
    x0 = check_finite_array("initial_state", initial_state)
    if x0.shape == (n,):
        return np.broadcast_to(x0, (R, n)).copy()
    if x0.shape == (R, n):
        return x0
    raise SimulationError("initial_state", f"shape {x0.shape}", f"shape ({n},) or ({R}, {n})")


def _gauss_inputs(fn, t, m, R):
    tg = ptim.gauss_times(t)
    return _call(fn, tg.ravel(), m).reshape(R, m, *tg.shape)


def _equilibrium(A, B, u0) -> np.ndarray:
    """States (R, n) with A·x + B·u0 = 0 (least squares if A is singular, e.g. the full car's
    kinematic warp mode)."""
    rhs = -(B @ u0.T)
    try:
        x = np.linalg.solve(A, rhs)
        if np.all(np.isfinite(x)) and np.linalg.cond(A) < 1e12:
            return x.T
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(A, rhs, rcond=None)[0].T


def _call(fn: Callable, t, m: int) -> np.ndarray:
    try:
        u = np.asarray(fn(t), dtype=float)
    except (TypeError, ValueError):
        raise SimulationError("inputs(t)", "not real numbers", "a callable returning real "
                              "input samples") from None
    return _batch(u, m, np.size(t), "inputs(t)")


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


def _response(sys, t, Y, X, U, single: bool) -> control.TimeResponseData:
    if single:
        Y, U = Y[0], U[0]
        X = None if X is None else X[0]
    else:  # python-control's multi-trace layout: (signals, traces, times)
        Y, U = np.moveaxis(Y, 0, 1), np.moveaxis(U, 0, 1)
        X = None if X is None else np.moveaxis(X, 0, 1)
    return control.TimeResponseData(
        t, Y, states=X, inputs=U, output_labels=sys.output_labels,
        state_labels=sys.state_labels if X is not None else None,
        input_labels=sys.input_labels, sysname=sys.name, return_x=X is not None,
        multi_trace=not single, title=f"PTIM response of {sys.name}")


def simulate_ensemble(sys: control.StateSpace, timepts, inputs: RandomInputs, *,
                      n_runs: int, outputs=None, initial_state="equilibrium",
                      method: Literal["linear", "gl3"] = "linear", chunk: int | None = None,
                      progress: bool = False) -> control.TimeResponseData:
    """Simulate ``n_runs`` independent road realisations in batches.

    Realisation j uses the road of ``numpy.random.default_rng([seed, j])``, so results do
    not depend on ``chunk``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous system with road inputs (``q_f, q_r`` … or their ``_dot`` velocities).
    timepts : array_like
        Evenly spaced times starting at 0, s.
    inputs : RandomInputs
        The random road, speed history, geometry, delay and seed.
    n_runs : int
        Number of realisations (>= 1).
    outputs : list of str, optional
        Output names kept (all by default); fewer outputs are cheaper.
    initial_state : "equilibrium" or None
        Each run starts at rest on its road (default) or from zero.
    method : {"linear", "gl3"}
        PTIM particular solution (see :func:`simulate`).
    chunk : int, optional
        Realisations integrated together (default 128, fewer when their inputs would take
        more than 128 MB); their roads are made in smaller batches.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    control.TimeResponseData
        Multi-trace: outputs shaped (p, n_runs, len t); no states.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.HalfCar()
    >>> sys = rb.half_car_model(car)
    >>> road = rb.RandomInputs("C", rb.ConstantSpeed(20.0), car, seed=1)
    >>> r = rb.simulate_ensemble(sys, np.arange(0, 2.0, 1e-3), road, n_runs=4,
    ...                          outputs=["z_c_ddot"])
    >>> r.outputs.shape
    (1, 4, 2000)
    """
    from tqdm import tqdm

    if not isinstance(sys, control.StateSpace) or not sys.isctime():
        raise ParameterTypeError("sys", sys, "a continuous control.StateSpace")
    if not isinstance(inputs, RandomInputs):
        raise ParameterTypeError("inputs", inputs, "a ridebands.RandomInputs (road, motion, "
                                 "geometry, seed)")
    check_choice("method", method, ("linear", "gl3"))
    n_runs = check_int("n_runs", n_runs, minimum=1)
    names = list(sys.output_labels) if outputs is None else list(outputs)
    for name in names:
        if name not in sys.output_labels:
            raise ParameterError("outputs", name, "outputs of the system: "
                                 + ", ".join(sys.output_labels))
    rows = [list(sys.output_labels).index(n) for n in names]
    t, dt = _check_times(timepts)
    if 1.0 / dt < min_sampling_rate(sys):
        raise SimulationError("fs", round(1.0 / dt, 6), f">= {min_sampling_rate(sys):.1f} Hz")
    check_memory("simulate_ensemble", 8.0 * t.size * n_runs * len(names),
                 "ask for fewer runs, outputs or samples")
    # Runs are integrated together in chunks (128 by default: stepping that many at once is
    # fastest, ptim.BATCH_RUNS); their roads are made a few at a time, since a road's
    # spectrum and spline take 24 bytes a grid point and track.
    per_run = 8.0 * t.size * ((7 if method == "gl3" else 4) * sys.ninputs + len(names))
    chunk = max(1, min(128, int(128e6 // per_run))) if chunk is None else \
        check_int("chunk", chunk, minimum=1)
    check_memory("simulate_ensemble chunk", per_run * min(chunk, n_runs),
                 "use a smaller chunk")
    road_chunk = max(1, int(64e6 // (24.0 * inputs.profile(t[-1]).n_grid
                                      * len(inputs.wheels.tracks))))
    if initial_state not in ("equilibrium", None):
        raise ParameterError("initial_state", initial_state, "'equilibrium' or None")
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    C, D = np.asarray(sys.C, float)[rows], np.asarray(sys.D, float)[rows]
    Y = np.empty((len(names), n_runs, t.size))
    tg = ptim.gauss_times(t).ravel() if method == "gl3" else None
    bar = tqdm(total=n_runs, desc="realisations", unit="run", disable=not progress,
               leave=False)
    try:
        for first in range(0, n_runs, chunk):
            k = min(chunk, n_runs - first)
            u = np.empty((k, sys.ninputs, t.size))
            ug = np.empty((k, sys.ninputs, t.size - 1, 3)) if method == "gl3" else None
            for j in range(0, k, road_chunk):
                kj = min(road_chunk, k - j)
                fn = inputs.realise(t[-1], n_runs=kj, first=first + j).for_inputs(
                    sys.input_labels)
                u[j:j + kj] = fn(t).reshape(kj, sys.ninputs, t.size)
                if ug is not None:
                    ug[j:j + kj] = fn(tg).reshape(kj, sys.ninputs, t.size - 1, 3)
            x0 = _equilibrium(A, B, u[:, :, 0]) if initial_state == "equilibrium" else None
            if method == "gl3":
                y = ptim.lti_gl3(A, B, t, ug, x0=x0, C=C)
            else:
                y = ptim.lti_linear(A, B, t, u, x0=x0, C=C)
            if np.any(D):
                y += D @ u
            Y[:, first:first + k] = np.moveaxis(y, 0, 1)
            bar.update(k)
    finally:
        bar.close()
    # TimeResponseData copies its outputs (np.array); made empty and then handed the
    # ensemble, it holds Y itself: the outputs are in memory once (224 MB for 1000 runs of the
    # paper case, not twice that)
    r = control.TimeResponseData(
        t, Y[:, :0], output_labels=names, sysname=sys.name, multi_trace=True, issiso=False,
        title=f"{n_runs} realisations of {sys.name}")
    r.y, r.ntraces = Y, n_runs
    return r
