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
function, the force beyond it integrated exactly: fourth order (the steps:
:mod:`ridebands.nonlinear_step`; the switches: :mod:`ridebands.nonlinear_events`; the car in
the loop's form and what a law sees: :mod:`ridebands.nonlinear_car`). The law is sampled once
per step (a digital controller at the simulation rate): it sees the states at t_k, and its
command is held over the step; a semi-active damper's coefficient follows the held command
through the exact first-order valve lag.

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
    renamed,
)
from .errors import ParameterError, ParameterTypeError, SimulationError
from .excitation import RandomInputs, WheelInputs
from .nonlinear import Nonlinearities
from .nonlinear_car import NonlinearCar, Signals
from .nonlinear_step import _Kernels, _run
from .simulation import _check_times, _equilibrium, check_sampling_rate
from .vehicles import VehicleParameters

__all__ = ["simulate_nonlinear", "Signals", "NonlinearCar"]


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
        one corrector pass whose rates start the next step; a switch located on the
        switching function's cubic and the force's pieces integrated exactly): fourth order
        for a symmetric damper, about 1.0–1.2× the time of ``2``. On the semi-active half car
        with contact loss of docs/nonlinear.md, 5.6e-4 (order 2) against 4.3e-6 (order 4)
        of solve_ivp at 1 kHz.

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
    if isinstance(outputs, str):
        raise ParameterTypeError("outputs", outputs, "a list of output names")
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
    chunk = max(1, min(n_runs, int(600e6 // per_run))) if chunk is None else \
        check_int("chunk", chunk, minimum=1)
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
                 events)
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
