"""``simulate_nonlinear`` (layer 4): the linear car with its nonlinear elements
(:mod:`ridebands.nonlinear`) and a control law, by PTIM, for one road or a Monte Carlo
ensemble in one batched loop over time.

The scheme (docs/reference.md §14): the car's velocity-form model (its passive dampers included) is
exact over each step (the PTIM kernels of :mod:`ridebands.ptim`); the elements add forces —
the damper's departure ``−(c − c_passive)·v`` from the passive damper, the bump-stop and
actuator forces between body and wheel, and at each wheel the force that cancels the tire's
pull when the contact force would be negative. Those forces are linear over each step between
their values at its ends (a predictor step with them held, one corrector: second order in the
step), and where a bump-stop or contact switch happens inside a step its instant is located
(linear interpolation of the switching function) and the force's kink there integrated exactly
(the ramp kernel of the step's remainder, by its series). With ``order=4`` each force is
instead the cubic Hermite interpolant of its values and rates at the step's ends (the rates
from the car's equations, the valve's exact ċ; kernels of ``ptim.hermite_kernels``), predicted
from the past step and corrected once, and a switch is located on the cubic of its switching
function, the force beyond it integrated exactly: fourth order. The law is sampled once per step
(a digital controller at the simulation rate): it sees the states at t_k, and its command is
held over the step; a semi-active damper's coefficient follows the held command through the
exact first-order valve lag.

Examples
--------
>>> import numpy as np
>>> import ridebands as rb
>>> car = rb.QuarterCar()
>>> w = rb.wheel_inputs(rb.RoadProfile.iso8608("C", 20.0), rb.ConstantSpeed(10.0), car)
>>> t = np.arange(0, 1.0 + 1e-9, 1e-3)
>>> r = rb.simulate_nonlinear(car, t, w)                    # no element: the linear car
>>> lin = rb.simulate(rb.quarter_car_model(car, road_input="velocity"), t, w)
>>> bool(np.max(np.abs(r.outputs[:3] - lin.outputs)) < 1e-10 * np.max(np.abs(lin.outputs)))
True
"""

from __future__ import annotations

import math

import control
import numpy as np
from threadpoolctl import threadpool_limits

from . import ptim
from .checks import (
    check_bool,
    check_choice,
    check_finite_array,
    check_int,
    check_memory,
    old_name,
    renamed,
)
from .errors import ParameterError, ParameterTypeError, SimulationError
from .excitation import RandomInputs, WheelInputs
from .nonlinear import Nonlinearities, corner_damping
from .simulation import _check_times, _equilibrium, check_sampling_rate
from .vehicles import VehicleParameters
from .vehicles._base import assemble

__all__ = ["simulate_nonlinear", "Signals", "NonlinearCar"]


class Signals:
    """What a control law sees at a sampling instant (arrays (n_runs, n_corners) per corner,
    corners in the order of ``car.wheels.names``).

    Parameters
    ----------
    vehicle : NonlinearCar
    t : float
    x : ndarray (n_runs, n)
    sig : dict
        Name → array of the attributes below.

    Attributes
    ----------
    t : float
        Time, s.
    defl, tire_defl : ndarray
        Suspension and tire deflections, m.
    rel_vel, body_vel, wheel_vel : ndarray
        ż_body − ż_wheel, the body point's and the wheel's velocities above each corner, m/s.
    body_acc, wheel_acc : ndarray
        Accelerations of the body point and of the wheel, m/s² (with the forces of the past
        step: what an accelerometer reads just before the new command).
    tire_load : ndarray
        Dynamic tire load, N (positive when the contact force falls).
    x : ndarray (n_runs, n)
        The car's velocity-form states, named ``state_labels``.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.QuarterCar()
    >>> seen = []
    >>> law = lambda t, s: seen.append(s.measure("defl_m").shape) or np.zeros((1, 1))
    >>> r = rb.simulate_nonlinear(car, np.linspace(0, 0.1, 101), np.zeros((1, 101)), law=law)
    >>> seen[0]
    (1,)
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle: NonlinearCar, t, x, sig):
        self.t = t
        self.x = x
        self.state_labels = vehicle.state_labels
        self.corners = vehicle.corners
        for k, v in sig.items():
            setattr(self, k, v)

    def measure(self, name: str) -> np.ndarray:
        """One named signal (n_runs,): a state name, or a sensor of
        :class:`ridebands.synthesis.Sensors` (``acc_f_m``, ``defl_f_m``, ``wheel_acc_f_m``,
        ``pitch_rate_m``, ``roll_rate_m``; the ``_m`` suffix optional).

        Parameters
        ----------
        name : str
        """
        if name in self.state_labels:
            return self.x[:, self.state_labels.index(name)]
        base = name[:-2] if name.endswith("_m") else name
        for prefix, attr in (("wheel_acc", "wheel_acc"), ("acc", "body_acc"),
                             ("defl", "defl")):
            for i, c in enumerate(self.corners):
                if base == prefix + (f"_{c}" if c else ""):
                    return getattr(self, attr)[:, i]
        for rate, state in (("pitch_rate", "phi_c_dot"), ("roll_rate", "theta_c_dot")):
            if base == rate and state in self.state_labels:
                return self.x[:, self.state_labels.index(state)]
        raise ParameterError("measurement", name, "a state (" + ", ".join(self.state_labels)
                             + ") or a sensor acc_<corner>_m, defl_<corner>_m, "
                             "wheel_acc_<corner>_m, pitch_rate_m, roll_rate_m")


class NonlinearCar:
    """The matrices of a car and its elements for :func:`simulate_nonlinear` (velocity form).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    elements : Nonlinearities

    Examples
    --------
    >>> import ridebands as rb
    >>> nc = NonlinearCar(rb.HalfCar(), rb.Nonlinearities())
    >>> nc.corners, nc.model.input_labels
    (['f', 'r'], ['q_f_dot', 'q_r_dot', 'u_f', 'u_r'])
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle: VehicleParameters, elements: Nonlinearities):
        mech = vehicle.mechanics()
        self.vehicle, self.elements = vehicle, elements
        self.model = assemble(mech, True, "velocity")
        c, n = mech.E.shape
        self.nc, self.ng = c, n
        self.corners = list(vehicle.wheels.names)
        self.state_labels = list(self.model.state_labels)
        A = np.asarray(self.model.A, float)
        B = np.asarray(self.model.B, float)
        Minv = np.diag(1.0 / np.diag(mech.M))
        S = np.zeros((c, n))
        S[:, n - c:] = np.eye(c)
        Bw = np.zeros((A.shape[0], c))
        Bw[2 * c:] = Minv @ S.T
        self.A = A
        self.Br = B[:, :c]
        self.Bf = np.hstack([B[:, c:], Bw])  # forces [u (c), w (c)]
        self.C = np.asarray(self.model.C, float)
        Dw = np.zeros((self.C.shape[0], c))
        Dw[-c:] = -np.eye(c)  # tire output: the real dynamic load L − w
        n_acc = self.C.shape[0] - 2 * c
        racc = np.array([r for _, r in mech.accel_outputs])
        Dw[:n_acc] = racc @ Minv @ S.T
        D = np.asarray(self.model.D, float)
        self.Dr, self.Df = D[:, :c], np.hstack([D[:, c:], Dw])
        self.output_labels = list(self.model.output_labels)
        Eb = mech.E.copy()
        Eb[:, n - c:] = 0.0
        self.E, self.Eb, self.S = mech.E, Eb, S
        self.Kt, self.Ct = mech.Kt.astype(float), mech.Ct.astype(float)
        self.static = np.asarray(vehicle.static_tire_loads, float)
        self.c_nom = corner_damping(vehicle)
        self.Agg = A[2 * c:]  # ġ̇ = Agg·x + Bgr·q̇ + Bgf·f
        self.Bgr, self.Bgf = self.Br[2 * c:], self.Bf[2 * c:]
        # signals linear in the state: [v, L_x (tire load less its road term), d, body
        # velocity, wheel velocity] = x·Wx; accelerations [body, wheel] = x·Wa_x + q̇·Wa_r +
        # f·Wa_f
        N = A.shape[0]
        Ev, Eb_, Sw, Lx, D_ = (np.zeros((N, c)) for _ in range(5))
        Ev[2 * c:], Eb_[2 * c:], Sw[2 * c:] = mech.E.T, Eb.T, S.T
        Lx[c:2 * c] = np.diag(self.Kt)
        Lx += Sw * self.Ct
        D_[:c] = np.eye(c)
        self.Wx = np.hstack([Ev, Lx, D_, Eb_, Sw])
        Pa = np.hstack([Eb.T, S.T])  # (n_g, 2c)
        self.Wa_x, self.Wa_r, self.Wa_f = self.Agg.T @ Pa, self.Bgr.T @ Pa, self.Bgf.T @ Pa
        self.Wa_xT, self.Wa_rT, self.Wa_fT = (np.ascontiguousarray(W.T) for W in
                                              (self.Wa_x, self.Wa_r, self.Wa_f))
        d = elements.damper
        if d is not None:
            self.c_lo, self.c_hi = d.limits(vehicle)


def _law_kind(law, elements: Nonlinearities, car) -> str | None:
    if law is None:
        if elements.damper is not None:
            raise ParameterError("law", None, "a damper law (a ridebands.semiactive law or a "
                                 "callable (t, signals) -> coefficients in N·s/m) for the "
                                 "semi-active damper")
        if elements.actuator is not None:
            raise ParameterError("elements.actuator", elements.actuator,
                                 "None without a force law (nothing drives the actuators)")
        return None
    if not callable(law):
        raise ParameterTypeError("law", law, "a callable (t, signals) -> (n_runs, corners)")
    kind = getattr(law, "kind", "damper" if elements.damper is not None else "force")
    lcar = getattr(law, "vehicle", None)
    if lcar is None and "car" in getattr(law, "__dict__", {}):  # a law of earlier releases
        lcar = law.__dict__["car"]
    if lcar is not None and lcar != car:
        other = "with other parameters" if lcar.kind == car.kind else f"a {lcar.kind} car"
        raise ParameterError("law", type(law).__name__, f"a law made for this car (it was made "
                             f"for {other})")
    check_choice("law.kind", kind, ("damper", "force"))
    if kind == "damper" and elements.damper is None:
        raise ParameterError("law", law, "a force law, or elements with a SemiActiveDamper "
                             "for a damper law")
    if kind == "force" and elements.damper is not None:
        raise ParameterError("law", law, "a damper law for the semi-active damper (wrap a "
                             "force law in ridebands.semiactive.Clipped)")
    return kind


def _ramp_series(A, B, dt):
    """Coefficients R_j (J, n, m) with R(τ) = Σ_j R_j·τ^(j+1) = (1/τ)∫_0^τ e^{A(τ−s)}B·s ds."""
    x = float(np.max(np.sum(np.abs(A), axis=0))) * dt
    if x > 20:
        raise SimulationError("dt", dt, f"a step with ‖A·dt‖₁ <= 20 for the event kernels "
                              f"(here {x:.3g})")
    J = int(30 + 4 * x)
    out = np.empty((J,) + B.shape)
    P = B.copy()
    fact = 2.0
    for j in range(J):
        out[j] = P / fact
        P = A @ P
        fact *= j + 3
    return out


def _ramp(Rj, tau):
    """R(τ) for taus (k,) → (k, n, m)."""
    powers = tau[:, None] ** np.arange(1, Rj.shape[0] + 1)[None, :]
    return np.einsum("kj,jnm->knm", powers, Rj)


@renamed(car="vehicle")
def simulate_nonlinear(vehicle: VehicleParameters, timepts, inputs, *, law=None,
                       elements: Nonlinearities | None = None, n_runs: int | None = None,
                       outputs=None, initial_state="equilibrium", method: str = "auto",
                       events: bool = True, return_states: bool = False,
                       chunk: int | None = None, first: int = 0,
                       order: int = 2) -> control.TimeResponseData:
    """Simulate a car with nonlinear elements and a control law (see the module docstring).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
        The car; its linear part is the velocity-form model with its passive dampers
        (``vehicle_model(car, road_input="velocity")``).
    timepts : array_like
        Evenly spaced times, s (the law's sampling instants).
    inputs : WheelInputs, RandomInputs or array_like
        The road: ``WheelInputs`` (its road velocities, GL3 over each step, as
        :func:`ridebands.simulate`), ``RandomInputs`` with ``n_runs`` (a Monte Carlo
        ensemble, realisation j the road of ``default_rng([seed, j])`` as
        :func:`ridebands.simulate_ensemble`; road linear between samples), or road velocities
        (c, len t) or (R, c, len t), m/s, linear between samples.
    law : callable, optional
        ``law(t, signals) -> (R, c)`` at each sampling instant (``signals`` a
        :class:`Signals`): damper coefficients in N·s/m (``law.kind == "damper"``, needs a
        semi-active damper; a request outside [c_min, c_max] is clipped and counts as
        saturated) or suspension forces in N (``"force"``, positive pushing body and wheel
        apart). ``law.reset(n_runs, dt)`` is called first when it exists.
        :mod:`ridebands.semiactive` has the laws and the adapters for linear designs.
    elements : Nonlinearities, optional
        The elements (none by default: the linear car).
    n_runs : int, optional
        Realisations of a ``RandomInputs`` road (only with one).
    outputs : list of str, optional
        Outputs kept (default all): the car's (``tire_*`` the real dynamic load, which stops
        at the static load when a wheel flies), ``u_*`` (force laws), ``c_*`` and
        ``damper_*`` (semi-active: coefficient, N·s/m, and force, N), ``bump_*`` (N).
    initial_state : "equilibrium" or None
        At rest on the road at t[0] (default) or zero.
    method : {"auto", "gl3", "linear"}
        The road's particular solution (``"auto"``: gl3 for ``WheelInputs``, linear
        otherwise).
    events : bool
        Locate the bump-stop and contact switches inside a step (default True).
    return_states : bool
        Keep the states.
    chunk : int, optional
        Realisations integrated together (default: as many as fit in about 600 MB).
    first : int
        Index of the first realisation of a ``RandomInputs`` road (default 0).
    order : {2, 4}
        The element forces over a step: ``2`` (default) linear between their values at its
        ends (one corrector pass; second order, the faster loop), ``4`` their cubic Hermite
        interpolant from the values and rates at both ends (a predictor from the past step,
        one corrector pass; a switch located on the switching function's cubic and the
        force's pieces integrated exactly): fourth order for a symmetric damper, about
        1.4× the time of ``2``. On the semi-active half car with contact loss of
        docs/nonlinear.md, 5.6e-4 (order 2) against 4.4e-6 (order 4) of solve_ivp at 1 kHz.

    Returns
    -------
    control.TimeResponseData
        Outputs (p, len t), or (p, R, len t) for several realisations. ``r.events`` holds
        per realisation (arrays (R,)): ``lift_off`` (a wheel left the road), ``bump_stop``
        (a stop was touched), ``saturated`` (a command was clipped), the time fractions
        ``airborne_fraction``, ``bump_fraction``, ``saturation_fraction`` (of the run with at
        least one corner so), and ``lift_off_time`` (R, c): the first instant each wheel left
        the road, s (nan: never).

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.HalfCar()
    >>> road = rb.RandomInputs("E", rb.ConstantSpeed(20.0), car, seed=1)
    >>> nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0, valve_hz=15.0),
    ...                        tire_contact=rb.TireContact())
    >>> r = rb.simulate_nonlinear(car, np.arange(0, 2.0, 1e-3), road, n_runs=4,
    ...                           law=rb.semiactive.Skyhook(), elements=nl,
    ...                           outputs=["z_c_ddot", "tire_f"])
    >>> r.outputs.shape, r.events["lift_off"].shape
    ((2, 4, 2000), (4,))
    """
    from .vehicles import vehicle_model

    if not isinstance(vehicle, VehicleParameters):
        raise ParameterTypeError("vehicle", vehicle, "a ridebands QuarterCar, HalfCar or FullCar")
    elements = Nonlinearities() if elements is None else elements
    if not isinstance(elements, Nonlinearities):
        raise ParameterTypeError("elements", elements, "a ridebands Nonlinearities")
    kind = _law_kind(law, elements, vehicle)
    check_choice("method", method, ("auto", "gl3", "linear"))
    events = check_bool("events", events)
    return_states = check_bool("return_states", return_states)
    order = check_choice("order", order, (2, 4))
    n_corr = 1  # one corrector pass (PECE): the fourth order needs it, a second gains ~8x
    if order == 4 and elements.contact and np.any(vehicle.mechanics().Ct) and (
            isinstance(inputs, WheelInputs) and method != "linear"):
        raise ParameterError("method", method, "'linear' with order=4 and a damped tire in "
                             "contact (the contact force's rate needs the road's "
                             "acceleration, known only for a road linear over each step)")
    t, dt = _check_times(timepts)
    nc = NonlinearCar(vehicle, elements)
    check_sampling_rate(vehicle_model(vehicle, road_input="velocity"), 1.0 / dt)
    c = nc.nc
    # -- the road ------------------------------------------------------------------------
    road_names = vehicle.wheels.inputs("velocity")
    single = False
    if isinstance(inputs, RandomInputs):
        if n_runs is None:
            raise ParameterError("n_runs", None, "the number of realisations of a RandomInputs")
        n_runs = check_int("n_runs", n_runs, minimum=1)
        first_run = check_int("first", first, minimum=0)
        if method == "gl3":
            raise ParameterError("method", method, "'linear' or 'auto' for a RandomInputs "
                                 "ensemble")
        method = "linear"
    else:
        if n_runs is not None:
            raise ParameterError("n_runs", n_runs, "None unless inputs is a RandomInputs")
        if first != 0:
            raise ParameterError("first", first, "0 unless inputs is a RandomInputs")
        if isinstance(inputs, WheelInputs):
            fn = inputs.for_inputs(road_names)
            method = "gl3" if method == "auto" else method
            u_all = np.asarray(fn(t), float).reshape(-1, c, t.size)
            ug_all = (np.asarray(fn(ptim.gauss_times(t).ravel()), float)
                      .reshape(u_all.shape[0], c, t.size - 1, 3) if method == "gl3" else None)
            single = inputs.n_runs == 1
        elif callable(inputs):
            raise ParameterTypeError("inputs", inputs, "WheelInputs, RandomInputs or an array "
                                     "of road velocities")
        else:
            if method == "gl3":
                raise ParameterError("method", "gl3", "'linear' for sampled inputs")
            method = "linear"
            u_all = check_finite_array("inputs", inputs)
            single = u_all.ndim == 2
            if u_all.ndim == 2:
                u_all = u_all[None]
            if u_all.ndim != 3 or u_all.shape[1:] != (c, t.size):
                raise SimulationError("inputs", f"shape {u_all.shape}",
                                      f"shape ({c}, {t.size}) or (n_runs, {c}, {t.size})")
            ug_all = None
        n_runs = u_all.shape[0]
    if not isinstance(initial_state, str | type(None)) or \
            initial_state not in ("equilibrium", None):
        raise ParameterError("initial_state", initial_state, "'equilibrium' or None")
    # -- outputs -------------------------------------------------------------------------
    suffix = [("_" + w if w else "") for w in nc.corners]
    extra = []
    if kind == "force":
        extra += [f"u{s}" for s in suffix]
    if elements.damper is not None:
        extra += [f"c{s}" for s in suffix] + [f"damper{s}" for s in suffix]
    if elements.bump_stop is not None:
        extra += [f"bump{s}" for s in suffix]
    all_names = nc.output_labels + extra
    names = all_names if outputs is None else list(outputs)
    for nm in names:
        if nm not in all_names:
            raise ParameterError("outputs", nm, "outputs of this simulation: "
                                 + ", ".join(all_names))
    n = nc.A.shape[0]
    check_memory("simulate_nonlinear", 8.0 * t.size * n_runs * (len(names)
                                                              + (n if return_states else 0)),
                 "ask for fewer runs, outputs or samples")
    per_run = 8.0 * t.size * (2 * c + (3 * c if method == "gl3" else 0))
    chunk = max(1, min(n_runs, int(600e6 // per_run))) if chunk is None else int(chunk)
    Y = np.empty((len(names), n_runs, t.size))
    X = np.empty((n, n_runs, t.size)) if return_states else None
    ev = {"lift_off": np.zeros(n_runs, bool), "bump_stop": np.zeros(n_runs, bool),
          "saturated": np.zeros(n_runs, bool), "airborne_fraction": np.zeros(n_runs),
          "bump_fraction": np.zeros(n_runs), "saturation_fraction": np.zeros(n_runs),
          "lift_off_time": np.full((n_runs, c), np.nan)}
    kern = _Kernels(nc, dt, method, order)
    for j0 in range(0, n_runs, chunk):
        k = min(chunk, n_runs - j0)
        sl = slice(j0, j0 + k)
        if isinstance(inputs, RandomInputs):
            u = inputs.realise(t[-1], n_runs=k, first=first_run + j0).for_inputs(
                road_names)(t)
            u = np.asarray(u, float).reshape(k, c, t.size)
            ug = None
        else:
            u, ug = u_all[sl], (None if ug_all is None else ug_all[sl])
        if initial_state == "equilibrium":
            x0 = _equilibrium(nc.A, nc.Br, u[:, :, 0])
        else:
            x0 = np.zeros((k, n))
        # one BLAS thread: the loop's products are small, and a second thread on a busy
        # core made them up to 15x slower (order 4 on a loaded machine)
        with threadpool_limits(1, user_api="blas"):
            _run(nc, kern, law, kind, t, dt, u, ug, x0, names, all_names, Y[:, sl],
                 None if X is None else X[:, sl], {key: v[sl] for key, v in ev.items()},
                 events, n_corr)
    if single:
        Yo, Xo = Y[:, 0], (None if X is None else X[:, 0])
    else:  # the ensemble handed over without a copy when there are no states
        Yo, Xo = (Y[:, :0], None) if X is None else (Y, X)
    r = control.TimeResponseData(
        t, Yo, states=Xo, output_labels=names,
        state_labels=nc.state_labels if Xo is not None else None, sysname=nc.model.name,
        return_x=Xo is not None, multi_trace=not single, issiso=False,
        title=f"nonlinear response of {nc.model.name}")
    if not single and X is None:
        r.y, r.ntraces = Y, n_runs
    r.events = ev if not single else {k_: v[0] for k_, v in ev.items()}
    r.elements = elements
    return r


class _Kernels:

    @property
    def car(self):
        """Old name of ``vehicle`` (goes in the next release)."""
        old_name("car", "vehicle")
        return self.vehicle

    def __init__(self, nc: NonlinearCar, dt: float, method: str, order: int = 2):
        A = nc.A
        self.order, self.A, self.Bf = order, A, nc.Bf
        if order == 4:
            self.KH = ptim.hermite_kernels(A, nc.Bf, dt)[1]
        if method == "gl3":
            self.T, K = ptim.gl3_kernels(A, nc.Br, dt)
            self.K = [np.asarray(Ki) for Ki in K]
        else:
            self.T, G0r, G1r = ptim.linear_kernels(A, nc.Br, dt)
            self.G0r, self.G1r = G0r, G1r
        _, self.G0, self.G1 = ptim.linear_kernels(A, nc.Bf, dt)
        self.Gs = self.G0 + self.G1
        self.Rj = _ramp_series(A, nc.Bf, dt)
        self.method = method


class _LazySignals(Signals):
    """Signals whose accelerations are computed only when a law reads them.

    The loop keeps every array corner-major, (c, R), so that an operation on one signal runs
    over contiguous memory; a law sees their transposes, (R, c), as documented."""

    def __init__(self, nc, t, xT, sigT, qdT, fT, ivel=None):
        c = nc.nc
        ivel = 3 * c if ivel is None else ivel
        self.t, self.x, self.state_labels, self.corners = t, xT.T, nc.state_labels, nc.corners
        self.rel_vel, self.defl = sigT[:c].T, sigT[2 * c:3 * c].T
        self.body_vel = sigT[ivel:ivel + c].T
        self.wheel_vel = sigT[ivel + c:ivel + 2 * c].T
        self.tire_defl = xT[c:2 * c].T
        self._nc, self._xT, self._sigT, self._qdT, self._fT, self._acc = (nc, xT, sigT, qdT,
                                                                         fT, None)

    def __getattr__(self, name):
        if name == "tire_load":
            c = self._nc.nc
            return (self._sigT[c:2 * c] - self._nc.Ct[:, None] * self._qdT).T
        if name in ("body_acc", "wheel_acc"):
            if self._acc is None:
                nc = self._nc
                self._acc = (nc.Wa_xT @ self._xT + nc.Wa_rT @ self._qdT
                             + nc.Wa_fT @ self._fT).T
            c = self._nc.nc
            return self._acc[:, :c] if name == "body_acc" else self._acc[:, c:]
        raise AttributeError(name)


def _any_corner(a):
    """(a[0] | a[1] | …) of a boolean (c, R) array: a reduction over the short first axis
    that stays on contiguous rows."""
    out = a[0].copy()
    for row in a[1:]:
        out |= row
    return out


def _run(nc: NonlinearCar, kern: _Kernels, law, kind, t, dt, u, ug, x0, names, all_names, Y,
         X, ev, events, n_corr=1):
    """The batched loop over time. Every array is corner- (or state-) major, (·, R)."""
    el = nc.elements
    R, c, S1 = u.shape
    S = S1 - 1
    WxT = np.ascontiguousarray(nc.Wx.T)
    ord4 = kern.order == 4
    ivel = 3 * c  # the rows of the body's and the wheel's velocities in sig
    if ord4:  # the signals carry dt·(the part of their rates from the state and the road) as
        # well, beside the three they are the rates of: [v, L_x, d, dt·(v̇, L̇_x, ḋ), body and
        # wheel velocities]; the road's part (Dyr·q̇) comes with the step's particular solution
        WxT = np.vstack([WxT[:3 * c], dt * (WxT[:3 * c] @ nc.A), WxT[3 * c:]])
        ivel = 6 * c
        Dyr = dt * (WxT[:3 * c] @ nc.Br)
    n = kern.T.shape[0]
    # the state and the signals sig = Wxᵀ·x advanced together: z = [x; sig]
    TW, GsW, G1W = (np.vstack([M, WxT @ M]) for M in (kern.T, kern.Gs, kern.G1))
    rows = [all_names.index(nm) for nm in names]
    n_lin = len(nc.output_labels)
    damper, bump, contact = el.damper, el.bump_stop, el.contact
    act = el.actuator if (el.actuator is not None and el.actuator.active) else None
    if law is not None and hasattr(law, "reset"):
        law.reset(R, dt)
    tire_damped = bool(np.any(nc.Ct))
    Ct, static = nc.Ct[:, None], np.asarray(nc.static, float)[:, None]
    # steps advanced per block of road terms and outputs: about 2 MB of them (cache-sized)
    block = int(np.clip(2e6 // (8.0 * R * (nc.A.shape[0] + 5 * c)), 8, 512))

    if kern.method == "gl3":
        KW = [np.vstack([Ki, WxT @ Ki]) for Ki in kern.K]
    else:
        G0rW, G1rW = np.vstack([kern.G0r, WxT @ kern.G0r]), np.vstack([kern.G1r,
                                                                        WxT @ kern.G1r])

    def particular(k0, k1):
        """The road's particular solutions of steps k0 … k1 − 1 and their signals,
        (n + 5c, k1 − k0, R): one product for the block."""
        if kern.method == "gl3":
            P = sum(KW[i] @ np.transpose(ug[:, :, k0:k1, i], (1, 2, 0)).reshape(c, -1)
                    for i in range(3))
        else:
            P = G0rW @ qd_flat[:, k0 * R:k1 * R] + G1rW @ qd_flat[:, (k0 + 1) * R:(k1 + 1) * R]
        return P.reshape(-1, k1 - k0, R)

    def sig_of(x, qd):
        """The signals of states x (n, ·) with the road velocities qd (c, ·)."""
        sig = WxT @ x
        if ord4:
            sig[3 * c:6 * c] += Dyr @ qd
        return sig

    qd_cm = np.ascontiguousarray(np.transpose(u, (1, 2, 0)))  # (c, S + 1, R)
    qd_flat = qd_cm.reshape(c, -1)
    x = np.ascontiguousarray(np.asarray(x0, dtype=float).T)  # (n, R)
    if damper is not None:
        alpha = damper.valve_factor(dt)
        c_lo, c_hi = np.asarray(nc.c_lo)[:, None], np.asarray(nc.c_hi)[:, None]
        c_nom, ratio = np.asarray(nc.c_nom)[:, None], damper.compression_ratio
        cf = np.broadcast_to(np.clip(c_nom, c_lo, c_hi), (c, R)).copy()
    else:
        cf = None
    aforce = np.zeros((c, R))
    any_force = damper is not None or bump is not None or contact or kind is not None
    f_zero = np.zeros((2 * c, R))
    n_air, n_bump, n_sat = np.zeros(R), np.zeros(R), np.zeros(R)

    def forces(sig, qd, cf, af, out=None):
        """Element forces f = [u; w] (2c, R) from the signals sig = Wxᵀ·x."""
        if not any_force:
            return f_zero if sig.shape[1] == R else np.zeros((2 * c, sig.shape[1]))
        f = np.empty((2 * c, sig.shape[1])) if out is None else out
        fu = f[:c]
        if damper is not None:
            v = sig[:c]
            ce = cf if ratio == 1.0 else np.where(v < 0, cf * ratio, cf)
            np.multiply(c_nom - ce, v, out=fu)
        else:
            fu[...] = 0.0
        if bump is not None:
            fu += bump.force(sig[2 * c:3 * c])
        if kind == "force":
            fu += af
        if contact:
            L = sig[c:2 * c] - Ct * qd if tire_damped else sig[c:2 * c]
            np.subtract(L, static, out=f[c:])
            np.maximum(f[c:], 0.0, out=f[c:])
        else:
            f[c:] = 0.0
        return f

    def switches(sig, qd):
        """Switching functions (k, R): contact (c), rebound stop (c), compression stop (c)."""
        parts = []
        if contact:
            L = sig[c:2 * c] - Ct * qd if tire_damped else sig[c:2 * c]
            parts.append(L - static)
        if bump is not None:
            d = sig[2 * c:3 * c]
            parts += [d - bump.rebound, -d - bump.compression]
        return (parts[0] if len(parts) == 1 else np.vstack(parts)) if parts else None

    sw_cols = np.array(([c + i for i in range(c)] if contact else [])
                       + (list(range(c)) * 2 if bump is not None else []), dtype=int)
    # each element force is gain·max(s, 0) of its switching function s
    sw_gain = np.array(([1.0] * c if contact else [])
                       + ([-bump.stiffness] * c + [bump.stiffness] * c if bump is not None
                          else []))

    # the fourth-order step: every element force taken as the cubic Hermite interpolant of
    # its values and rates at the step's ends (integrated exactly), a kink located on the
    # cubic of its switching function
    if ord4:
        KH = kern.KH
        KW01, KW23 = (np.vstack([M, WxT @ M]) for M in (np.hstack([KH[0], KH[1]]),
                                                         np.hstack([KH[2], KH[3]])))
        # the step's start part and the road's in one product: [T, K0, K1, road]·[x; f0;
        # dt·ḟ0; road] (the road's velocities at the step's ends, or at its Gauss points and
        # end; the road's part of the rates at the end, Dyr·q̇1, folded in)
        Dpad = np.zeros((TW.shape[0], c))
        Dpad[n + 3 * c:n + 6 * c] = Dyr
        road_cols = (KW + [Dpad] if kern.method == "gl3" else [G0rW, G1rW + Dpad])
        TK01 = np.hstack([TW, KW01] + road_cols)
        # [x; f0; dt·ḟ0; road] (zero forces without elements)
        XF = np.zeros((n + 4 * c + len(road_cols) * c, R))
        XFr = XF[n + 4 * c:].reshape(len(road_cols), c, R)
        FD0, FD1 = XF[n:n + 4 * c], np.empty((4 * c, R))
        # the predicted end needs the rows the forces and their rates read: sig[:6c]
        KW23p = np.ascontiguousarray(KW23[n:n + 6 * c])
        # [f; dt·ḟ] of the past step's start and end (the predictor's history)
        Hp0, Hp1 = np.zeros((4 * c, R)), np.zeros((4 * c, R))
        FD1p, T1, T2 = np.empty((4 * c, R)), np.empty((2 * c, R)), np.empty((2 * c, R))
        Z, Bz = np.empty((n + WxT.shape[0], R)), np.empty((n + WxT.shape[0], R))
        Zp = np.empty((6 * c, R))
        Dyf = dt * (WxT[:3 * c] @ nc.Bf)

        def predict():
            """[f1; dt·ḟ1] of the step's end, predicted (into FD1p): Taylor from the start
            with the 2nd and 3rd derivatives of the past step's cubic,
            f1 = f0 + d0 + 5·(fp0 − fp1) + 2·dp0 + 3·dp1, d1 = d0 + 12·(fp0 − fp1) + 5·dp0
            + 7·dp1 (d = dt·ḟ; p0, p1 the past step's start and end)."""
            f0, d0 = FD0[:2 * c], FD0[2 * c:]
            if not hist:
                np.add(f0, d0, out=FD1p[:2 * c])
                FD1p[2 * c:] = d0
                return
            fo, do = FD1p[:2 * c], FD1p[2 * c:]
            np.subtract(Hp0[:2 * c], Hp1[:2 * c], out=T1)
            np.multiply(T1, 5.0, out=fo)
            fo += f0
            fo += d0
            np.multiply(Hp0[2 * c:], 2.0, out=T2)
            fo += T2
            np.multiply(Hp1[2 * c:], 3.0, out=T2)
            fo += T2
            np.multiply(T1, 12.0, out=do)
            do += d0
            np.multiply(Hp0[2 * c:], 5.0, out=T2)
            do += T2
            np.multiply(Hp1[2 * c:], 7.0, out=T2)
            do += T2
        adt = (2 * math.pi * damper.valve_hz * dt if damper is not None and alpha > 0.0
               else 0.0)
        hist, redo = False, None

        def rates(sig, dqd, cfv, tgt, out):
            """dt·ḟ of the element forces into out[2c:] (out (4c, ·), f in out[:2c]);
            returns dt·ẏ of sig[:3c] (v, L_x, d)."""
            f, D = out[:2 * c], out[2 * c:]
            yd = Dyf @ f
            yd += sig[3 * c:6 * c]
            if damper is not None:
                v = sig[:c]
                mult = 1.0 if ratio == 1.0 else np.where(v < 0, ratio, 1.0)
                np.multiply(c_nom - (cfv if ratio == 1.0 else cfv * mult), yd[:c], out=D[:c])
                if adt:  # −dt·ċ·v, ċ = −a·(c − c_command)
                    D[:c] += (adt * mult if ratio != 1.0 else adt) * (cfv - tgt) * v
            else:
                D[:c] = 0.0
            if bump is not None:
                d = sig[2 * c:3 * c]
                D[:c] -= bump.stiffness * yd[2 * c:3 * c] * ((d > bump.rebound)
                                                            | (d < -bump.compression))
            if contact:
                Ld = yd[c:2 * c] - Ct * dqd if tire_damped else yd[c:2 * c]
                np.multiply(Ld, f[c:] > 0, out=D[c:])
            else:
                D[c:] = 0.0
            return yd

        def sw_rate(yd, dqd):
            """dt·ṡ of the switching functions (the rows of ``switches``)."""
            parts = []
            if contact:
                parts.append(yd[c:2 * c] - Ct * dqd if tire_damped else yd[c:2 * c])
            if bump is not None:
                parts += [yd[2 * c:3 * c], -yd[2 * c:3 * c]]
            return np.vstack(parts)

        def _events4(flip, s0, Ds0, xn, base, qd1, cn, tgt, af, dqd, ev, tk):
            """The runs with a switch inside the step, again: the switching function's cubic
            (its values and rates dt·ṡ at both ends) gives the instant θ; the force's part
            beyond θ, integrated exactly (the kernels of the step's remainder), replaces
            its Hermite cubic; three passes re-evaluate the end."""
            runs = np.nonzero(flip.any(axis=0))[0]

            def sub(a):
                return a[:, runs] if isinstance(a, np.ndarray) and a.shape[-1] == R else a

            x1, b, q1, cn_s, tg_s, af_s, dq_s = (sub(a) for a in (xn, base, qd1, cn, tgt,
                                                                   af, dqd))
            s0s, D0s = s0[:, runs], Ds0[:, runs]
            on0 = s0s > 0
            fd = np.empty((4 * c, runs.size))
            for _ in range(3):
                sig1 = sig_of(x1, q1)
                forces(sig1, q1, cn_s, af_s, out=fd[:2 * c])
                yd1 = rates(sig1, dq_s, cn_s, tg_s, fd)
                s1, Ds1 = switches(sig1, q1), sw_rate(yd1, dq_s)
                x2 = b[:n] + KW23[:n] @ fd
                jj, rr = np.nonzero(on0 != (s1 > 0))
                if jj.size:
                    theta, dx = _kink4(kern, dt, s0s[jj, rr], D0s[jj, rr], s1[jj, rr],
                                       Ds1[jj, rr], sw_cols[jj], sw_gain[jj], on0[jj, rr])
                    np.add.at(x2.T, rr, dx)
                x1 = x2
            xn[:, runs] = x1
            if contact and jj.size:
                lift = (~on0[jj, rr]) & (sw_cols[jj] >= c)
                if lift.any():
                    r_, c_ = runs[rr[lift]], sw_cols[jj[lift]] - c
                    cur = ev["lift_off_time"][r_, c_]
                    ev["lift_off_time"][r_, c_] = np.where(np.isnan(cur),
                                                           tk + theta[lift] * dt, cur)
            return runs

    # outputs: the selected rows of the car's (from the states and forces kept over a block of
    # steps, one product per block), then the extras (per step)
    lin_rows = [r_ for r_ in rows if r_ < n_lin]
    order = [lin_rows.index(r_) if r_ < n_lin else len(lin_rows) + r_ - n_lin for r_ in rows]
    Csel, Dfsel = nc.C[lin_rows], nc.Df[lin_rows]
    Drsel = nc.Dr[lin_rows] if np.any(nc.Dr) else None
    xbuf, fbuf = np.empty((n, block, R)), np.empty((2 * c, block, R))
    only_lin = len(lin_rows) == len(rows)
    ebuf = None if only_lin else np.empty((block, len(all_names) - n_lin, R))

    def store(k, x, sig, qd, f, cf):
        j = k % block
        xbuf[:, j] = x
        if any_force:
            fbuf[:, j] = f
        if ebuf is not None:
            parts = []
            if kind == "force":
                parts.append(aforce)
            if damper is not None:
                v = sig[:c]
                ce = cf if ratio == 1.0 else np.where(v < 0, cf * ratio, cf)
                parts += [cf, -ce * v]
            if bump is not None:
                parts.append(bump.force(sig[2 * c:3 * c]))
            ebuf[j] = np.vstack(parts)
        if j == block - 1 or k == S:
            k0 = k - j
            b = j + 1
            y = Csel @ xbuf[:, :b].reshape(n, -1)  # (p, steps·R)
            if any_force:
                y += Dfsel @ fbuf[:, :b].reshape(2 * c, -1)
            if Drsel is not None:
                y += Drsel @ qd_flat[:, k0 * R:(k + 1) * R]
            y = y.reshape(-1, b, R)
            if ebuf is not None:
                y = np.concatenate([y, np.transpose(ebuf[:b], (1, 0, 2))], axis=0)[order]
            Y[:, :, k0:k + 1] = np.transpose(y, (0, 2, 1))
        if X is not None:
            X[:, :, k] = x

    first_cmd = True
    # order 4 takes the start's rates from the past step's corrector (PEC) but for
    # the first step, after a switch and where the law moves the forces
    reuse, pec = False, ord4 and any_force
    reuse_next = pec
    yd_end = tgt_prev = dqd_prev = None
    sig = sig_of(x, qd_cm[:, 0])
    s_now = switches(sig, qd_cm[:, 0]) if events else None
    pos_now = None if s_now is None else s_now > 0
    if damper is not None:
        c_lo_tol, c_hi_tol = c_lo - 1e-9, c_hi + 1e-9
    P = None
    for k in range(S + 1):
        if k % block == 0 and k < S:
            if not ord4:  # (order 4: the road is in the step's product)
                P = particular(k, min(S, k + block))
            if not np.all(np.isfinite(x)):
                raise SimulationError("law", f"a loop that diverged before t = {t[k]:g} s",
                                      "a law that keeps the loop stable (a dynamic controller "
                                      "that is unstable by itself diverges once its force is "
                                      "clipped)")
        qd = qd_cm[:, k]
        f_pre = forces(sig, qd, cf, aforce, out=FD0[:2 * c] if ord4 else None)
        if reuse:  # order 4: the start's rates those of the past step's corrector
            FD0[2 * c:] = FD1[2 * c:]
        store(k, x, sig, qd, f_pre, cf)
        if contact:  # the contact rows of the switching functions are the forces' signs
            air = _any_corner(f_pre[c:] > 0 if pos_now is None else pos_now[:c])
            ev["lift_off"] |= air
            n_air += air
        if bump is not None:
            touch = _any_corner(np.abs(sig[2 * c:3 * c] - 0.5 * (bump.rebound - bump.compression))
                                > 0.5 * (bump.rebound + bump.compression))
            ev["bump_stop"] |= touch
            n_bump += touch
        if k == S:
            break
        # the law, sampled at t_k, its command held over the step
        c_next = cf
        same_start = True  # the forces at the step's start are f_pre unless the law moved them
        if kind is not None:
            cmd = law(t[k], _LazySignals(nc, t[k], x, sig, qd, f_pre, ivel))
            if not isinstance(cmd, np.ndarray) or cmd.shape != (R, c):
                cmd = _command(cmd, R, c)
            cmd = cmd.T
            if k % 64 == 0 and not np.all(np.isfinite(cmd)):
                raise SimulationError("law", f"a non-finite command at t = {t[k]:g} s",
                                      "finite commands (a loop that keeps stable)")
            if kind == "damper":
                tgt = np.minimum(np.maximum(cmd, c_lo), c_hi)
                sat = _any_corner((cmd < c_lo_tol) | (cmd > c_hi_tol))
                if first_cmd or alpha == 0.0:
                    cf = tgt
                    same_start = False
                c_next = tgt if alpha == 0.0 else tgt + (cf - tgt) * alpha
            else:
                sat = None
                new = cmd
                if act is not None:
                    sat = np.zeros(R, bool)
                    if math.isfinite(act.rate_max):
                        step = act.rate_max * dt
                        dlt = new - aforce
                        sat |= _any_corner(np.abs(dlt) > step * (1 + 1e-12))
                        new = aforce + np.clip(dlt, -step, step)
                    if math.isfinite(act.force_max):
                        sat |= _any_corner(np.abs(new) > act.force_max * (1 + 1e-12))
                        new = np.clip(new, -act.force_max, act.force_max)
                aforce = np.ascontiguousarray(new)
                same_start = False
            first_cmd = False
            if sat is not None:
                ev["saturated"] |= sat
                n_sat += sat
        qd1 = qd_cm[:, k + 1]
        if ord4:
            dqd = qd1 - qd if tire_damped else None
            tgt_k = tgt if kind == "damper" else None
            if not same_start:
                forces(sig, qd, cf, aforce, out=FD0[:2 * c])
            if reuse and same_start:
                # the rates jump where the held command and the road's slope do
                yd0 = yd_end
                if adt:
                    v = sig[:c]
                    dlt = (tgt_prev - tgt_k) * v
                    if ratio != 1.0:
                        dlt *= np.where(v < 0, ratio, 1.0)
                    dlt *= adt
                    FD0[2 * c:3 * c] += dlt
                if contact and tire_damped:
                    FD0[3 * c:] -= Ct * (dqd - dqd_prev) * (FD0[c:2 * c] > 0)
            else:
                yd0 = rates(sig, dqd, cf, tgt_k, FD0)
            tgt_prev, dqd_prev = tgt_k, dqd
            XF[:n] = x
            if kern.method == "gl3":
                XFr[:3] = np.transpose(ug[:, :, k, :], (2, 1, 0))
                XFr[3] = qd1
            else:
                XFr[0], XFr[1] = qd, qd1
            base = np.matmul(TK01, XF, out=Bz)
            if any_force:
                predict()  # the end predicted, its signals the forces read
                zp = np.matmul(KW23p, FD1p, out=Zp)
                zp += base[n:n + 6 * c]
                for i in range(n_corr if hist else n_corr + 2):
                    zs = zp if i == 0 else Z[n:]
                    forces(zs, qd1, c_next, aforce, out=FD1[:2 * c])
                    yd_end = rates(zs, dqd, c_next, tgt_k, FD1)
                    np.matmul(KW23, FD1, out=Z)
                    Z += base
                if redo is not None:  # after a switch the past step is a poor predictor
                    zr, br = Z[:, redo], base[:, redo]
                    sub = [a[:, redo] if isinstance(a, np.ndarray) and a.shape[-1] == R
                           else a for a in (qd1, dqd, c_next, tgt_k, aforce)]
                    fd = np.empty((4 * c, redo.size))
                    for _ in range(2):
                        forces(zr[n:], sub[0], sub[2], sub[4], out=fd[:2 * c])
                        rates(zr[n:], sub[1], sub[2], sub[3], fd)
                        zr = br + KW23 @ fd
                    Z[:, redo], FD1[:, redo] = zr, fd
                    redo = None
                    reuse_next = False
                Hp0[...] = FD0
                Hp1[...] = FD1
                hist = True
                z = Z
                reuse_next = reuse_next and same_start
            else:
                z = base
            xn, sig = z[:n], z[n:]
            if s_now is not None:
                s_new = switches(sig, qd1)
                pos_new = s_new > 0
                flip = pos_now != pos_new
                if flip.any():
                    reuse_next = False
                    xn = xn.copy()
                    redo = _events4(flip, s_now, sw_rate(yd0, dqd), xn, base, qd1, c_next,
                                    tgt_k, aforce, dqd, ev, t[k])
                    sig = sig_of(xn, qd1)
                    s_new = switches(sig, qd1)
                    pos_new = s_new > 0
                s_now, pos_now = s_new, pos_new
            x = xn
            cf = c_next
            reuse, reuse_next = reuse_next, pec
            continue
        # predictor with the forces of the step's start held, corrector with them linear
        f0 = f_pre if same_start else forces(sig, qd, cf, aforce)
        p = P[:, k % block]
        zp = TW @ x
        zp += p
        if any_force:
            zp += GsW @ f0
            f1 = forces(zp[n:], qd1, c_next, aforce)
            z = zp + G1W @ (f1 - f0)
        else:
            z = zp
        xn, sig = z[:n], z[n:]
        if s_now is not None:
            s_new = switches(sig, qd1)
            pos_new = s_new > 0
            flip = pos_now != pos_new
            if flip.any():
                out = _events(kern, dt, flip.T, s_now.T, s_new.T, switches(zp[n:], qd1).T,
                              sw_cols, sw_gain, xn.T,
                              lambda z_, q=qd1: switches(WxT @ z_.T, q).T, ev, t[k], c,
                              contact)
                xn = np.ascontiguousarray(out.T)
                sig = WxT @ xn
                s_new = switches(sig, qd1)
                pos_new = s_new > 0
            s_now, pos_now = s_new, pos_new
        x = xn
        cf = c_next
    S1f = float(S + 1)
    ev["airborne_fraction"][:] = n_air / S1f
    ev["bump_fraction"][:] = n_bump / S1f
    ev["saturation_fraction"][:] = n_sat / max(1.0, float(S))


def _command(cmd, R, c):
    cmd = np.asarray(cmd, dtype=float)
    if cmd.shape in ((c,), (1, c), ()):
        cmd = np.broadcast_to(cmd, (R, c))
    if cmd.shape != (R, c):
        raise SimulationError("law", f"a command of shape {np.shape(cmd)}",
                              f"shape ({R}, {c}): one value per run and corner")
    if not np.all(np.isfinite(cmd)):
        raise SimulationError("law", "a non-finite command", "finite commands")
    return cmd


def _kink4(kern, dt, a0, d0, a1, d1, cols, gain, on0):
    """For switches inside a step (arrays (k,) of the switching function's values a and
    rates d = dt·ṡ at both ends): the instant θ (in steps) where its cubic Hermite interpolant
    crosses zero, and the state's correction (k, n) that replaces the element force's Hermite
    cubic (built from g·max(s, 0) at the ends) by g·max(s(σ), 0) integrated exactly."""
    m0, m1 = a0, d0
    m2 = -3 * a0 - 2 * d0 + 3 * a1 - d1
    m3 = 2 * a0 + d0 - 2 * a1 + d1
    lo, hi = np.zeros_like(a0), np.ones_like(a0)
    th = np.clip(a0 / (a0 - a1), 0.0, 1.0)
    for _ in range(12):  # Newton in the bracket, bisection where it leaves it
        val = m0 + th * (m1 + th * (m2 + th * m3))
        der = m1 + th * (2 * m2 + 3 * th * m3)
        same = (val > 0) == on0
        lo, hi = np.where(same, th, lo), np.where(same, hi, th)
        with np.errstate(divide="ignore", invalid="ignore"):
            nt = th - val / der
        bad = ~((nt > lo) & (nt < hi))
        th = np.where(bad, 0.5 * (lo + hi), nt)
    th = np.clip(th, 1e-12, 1 - 1e-12)
    be = 1.0 - th
    q = [m0 + th * (m1 + th * (m2 + th * m3)), be * (m1 + th * (2 * m2 + 3 * th * m3)),
         be ** 2 * (m2 + 3 * th * m3), be ** 3 * m3]  # the cubic in λ on σ = θ + (1 − θ)·λ
    n = kern.A.shape[0]
    k = a0.size
    Mx = np.zeros((k, n + 4, n + 4))
    tau = (be * dt)[:, None, None]
    Mx[:, :n, :n] = kern.A[None] * tau
    Mx[:, :n, n] = kern.Bf[:, cols].T * tau[:, :, 0]
    for j in range(3):
        Mx[:, n + j, n + j + 1] = 1.0
    E = ptim.expm_2n(Mx, 1.0)
    part = sum(q[j][:, None] * (math.factorial(j) * E[:, :n, n + j]) for j in range(4))
    KH = kern.KH
    bulk = KH[2][:, cols].T * a1[:, None] + KH[3][:, cols].T * d1[:, None]
    sgn = np.where(on0, -1.0, 1.0) * gain
    return th, sgn[:, None] * (part - bulk)


def _events(kern, dt, flip, s0, s1, sp, cols, gain, xn, switches, ev, tk, c, contact):
    """Correct the runs whose bump-stop or contact state switched inside the step.

    The element's force g·max(s, 0) was taken linear over the step between its values at the
    start (s0) and at the predicted end (sp); it is replaced by its two pieces meeting at zero
    at the located instant θ (linear interpolation of s between s0 and the corrected end s1).
    The difference is a hat of height h at θ: Δx = h·(Δt/θ)·(G1 − R(Δt − θ))·e_col; then the
    end value is refreshed once at the corrected state (Δx = R(Δt − θ)·Δb·e_col)."""
    r_idx, j_idx = np.nonzero(flip)
    a0, a1 = s0[r_idx, j_idx], s1[r_idx, j_idx]
    theta = np.clip(dt * a0 / (a0 - a1), 1e-9 * dt, (1 - 1e-9) * dt)
    col = cols[j_idx]
    g = gain[j_idx]
    kk = np.arange(col.size)
    Rcol = _ramp(kern.Rj, dt - theta)[kk, :, col]  # (k, n)
    G1col = kern.G1[:, col].T  # (k, n)
    on0 = a0 > 0
    a = np.where(on0, g * a0, 0.0)
    b = np.where(on0, 0.0, g * np.maximum(sp[r_idx, j_idx], 0.0))
    h = -(a + (b - a) * theta / dt)
    out = xn.copy()
    np.add.at(out, r_idx, (h * dt / theta)[:, None] * (G1col - Rcol))
    s2 = switches(out)
    b2 = np.where(on0, 0.0, g * np.maximum(s2[r_idx, j_idx], 0.0))
    np.add.at(out, r_idx, (b2 - b)[:, None] * Rcol)
    if contact:
        lift = (~on0) & (col >= c)
        if lift.any():
            rr, cc = r_idx[lift], col[lift] - c
            cur = ev["lift_off_time"][rr, cc]
            ev["lift_off_time"][rr, cc] = np.where(np.isnan(cur), tk + theta[lift], cur)
    return out
