"""Speed-scheduled finite-frequency H∞ (layer 6): one FF-H∞ gain per speed, aimed at the DFD
band tracked there, interpolated in speed and run as a linear time-varying closed loop.

Rule: K(v) is the entry-wise linear interpolation of the designed gains between the two
neighbouring design speeds, held constant below the lowest and above the highest
(vectorised: one ``searchsorted`` for all speeds). Every frozen closed loop A + B2·K(v) is
checked on a 0.25 m/s grid over the run's speed range (stable with the margin), and the LTV
closed loop is simulated on the caller's case with PTIM (H and B frozen over each step at the
step's mid-point speed). A bank has no single band: its rows in a comparison carry no
in-band peak or H∞ norm; its figures are the time-varying ones.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import ptim
from ..checks import (
    check_band,
    check_callable,
    check_finite_array,
    check_numbers,
    check_real,
    check_search,
    renamed,
)
from ..errors import DesignError, ParameterError, ParameterTypeError
from ..parallel import map_processes
from ..timefreq import band_at_speed
from ..vehicles import VehicleParameters, vehicle_model
from .controller import check_runs, check_scenario, ensemble_statistics
from .designs import Design, _check, _constraints, _vehicle, design_ffhinf, state_feedback_loop
from .details import ScheduledDetails
from .plants import Constraints, control_inputs, performance_outputs, road_velocity_inputs
from .verify import TimeDomainCheck, Verification, check_limits

__all__ = ["ScheduledDesign", "design_scheduled", "scheduled_response", "DEFAULT_SPEEDS"]

DEFAULT_SPEEDS = (3.5, 7.0, 10.5, 14.0, 17.5, 21.0, 24.5, 28.0)


class ScheduledDesign(Design):
    """A bank of FF-H∞ gains K_i at speeds v_i; :meth:`gain` interpolates (module docstring).

    ``K`` and ``closed_loop`` are those of the gain at the reference speed
    (``details.reference_speed``, the mean speed of the checked case). As a
    :class:`~ridebands.synthesis.controller.Controller` it is time-varying: ``simulate`` runs
    the LTV loop (:func:`scheduled_response`), ``statistics`` are a Monte Carlo;
    :meth:`frozen_loop` is the LTI loop of the gain at one speed.

    Attributes
    ----------
    method, vehicle, controller, closed_loop, bound, band_hz, info, verification : \
            as :class:`ridebands.synthesis.Design`
    details : ScheduledDetails
        ``speeds`` (m/s), ``bands`` and ``gains`` (len speeds, nu, nx) of the bank, the
        reference speed.
    time_invariant, structure, statistics_method : \
            the controller interface: False, "a speed-scheduled bank", "montecarlo"

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_scheduled(rb.QuarterCar(), None, speeds=[10.0, 20.0], check=None)
    >>> d.gain(15.0).shape   # interpolated between the two gains
    (1, 4)
    """

    time_invariant = False
    structure = "a speed-scheduled bank"
    statistics_method = "montecarlo"

    def simulate(self, inputs, timepts) -> dict:
        """The LTV closed loop on wheel inputs (:func:`scheduled_response`).

        Parameters
        ----------
        inputs : WheelInputs
        timepts : array_like
            Evenly spaced times, s.
        """
        return scheduled_response(self, inputs, timepts)

    def statistics(self, scenario, timepts=None, *, n_runs: int = 100):
        """RMS(t) with its 99 % χ² band and the weighted RMS per comfort axis of the LTV loop,
        from a batched Monte Carlo of ``n_runs`` realisations of the scenario's road (starting
        at its seed), on the scenario's time grid.

        Parameters
        ----------
        scenario : Scenario
        timepts : None
            The Monte Carlo runs on ``scenario.time_grid()``: other times are refused.
        n_runs : int

        Returns
        -------
        (RMSResult, dict)
        """
        if timepts is not None:
            raise ParameterTypeError("timepts", "times", "None: the Monte Carlo of a "
                                     "scheduled loop runs on the scenario's time grid")
        n_runs = check_runs(n_runs)
        check_scenario(scenario)
        t = scenario.time_grid()
        inputs = scenario.random_inputs()
        perf = performance_outputs(scenario.vehicle)
        ys = {k: [] for k in perf}
        for first in range(0, n_runs, 25):
            k = min(25, n_runs - first)
            y = scheduled_response(self, inputs.realise(scenario.duration, n_runs=k,
                                                        first=first), t)
            for name in perf:
                ys[name].append(np.atleast_2d(y[name]))
        return ensemble_statistics({k: np.concatenate(v) for k, v in ys.items()}, scenario,
                                   n_runs)

    def frozen_loop(self, v=None):
        """The LTI closed loop of the gain K(v) frozen at speed ``v`` (the reference speed's,
        :attr:`closed_loop`, when None).

        Parameters
        ----------
        v : float, optional
            Speed, m/s.
        """
        if v is None:
            return self.closed_loop
        return state_feedback_loop(self.vehicle, self.gain(check_real("v", v, minimum=0.0)),
                                   name="scheduled")

    def gain(self, v=None) -> np.ndarray:
        """K(v): (nu, nx) for a scalar speed, (len v, nu, nx) for an array of speeds.

        Parameters
        ----------
        v : float or array_like, optional
            Speed(s), m/s (the reference gain when None).
        """
        if v is None:
            return self.K
        speeds = np.asarray(self.details.speeds, dtype=float)
        bank = np.asarray(self.details.gains, dtype=float)
        vv = np.atleast_1d(check_finite_array("v", v))
        if vv.ndim != 1 or np.any(vv < 0):
            raise ParameterError("v", v, "a speed or a 1-D array of speeds >= 0 m/s")
        # outside the design speeds the nearest end's gain holds
        vv = np.clip(vv, speeds[0], speeds[-1])
        i = np.clip(np.searchsorted(speeds, vv, side="right") - 1, 0, speeds.size - 2)
        a = ((vv - speeds[i]) / (speeds[i + 1] - speeds[i]))[:, None, None]
        K = (1 - a) * bank[i] + a * bank[i + 1]
        return K[0] if np.ndim(v) == 0 else K

    def to_dict(self) -> dict:
        """The JSON interface, with the bank."""
        d = super().to_dict()
        d["speeds"] = list(self.details.speeds)
        d["bands_hz"] = [list(b) for b in self.details.bands]
        d["gains"] = np.asarray(self.details.gains).tolist()
        return d


@renamed(car="vehicle")
def design_scheduled(vehicle: VehicleParameters | None = None,
                     constraints: Constraints | None = None, *, road="C",
                     speeds=DEFAULT_SPEEDS, check: TimeDomainCheck | None = None,
                     search: dict | None = None, progress=None) -> ScheduledDesign:
    """FF-H∞ gains for the band tracked at each speed, scheduled by speed and verified as an
    LTV closed loop on the caller's case.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    constraints : Constraints, optional
    road : str or ISORoad
        The road whose stationary response sets the band at each speed.
    speeds : sequence of float
        Design speeds, m/s (at least two).
    check : TimeDomainCheck, optional
        The case of the LTV run (its motion sets the speed range of the frozen-stability
        grid and the reference speed); without it only the frozen grid over the design
        speeds is checked.
    search : dict, optional
        Scalar search of each FF-H∞ design (default σ = 1, δ = 1, 5 solves).
    progress : callable, optional
        Called with a line per design speed.

    Returns
    -------
    ScheduledDesign

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_scheduled(rb.QuarterCar(), speeds=(10.0, 20.0))
    >>> d.gain([10.0, 15.0, 20.0]).shape
    (3, 1, 4)
    """
    vehicle, c, check = _vehicle(vehicle), _constraints(constraints), _check(check)
    speeds = np.sort(check_numbers("speeds", speeds, positive=True))
    if speeds.size < 2 or np.any(np.diff(speeds) <= 0):
        raise ParameterError("speeds", speeds.tolist(), "at least two distinct speeds > 0 m/s")
    search = {"sigmas": (1.0,), "deltas": (1.0,), "budget": 5,
              **check_search("search", search)}
    check_callable("progress", progress)
    passive = vehicle_model(vehicle)
    t0 = time.perf_counter()
    bands = [_band_at(passive, road, v) for v in speeds]
    distinct = list(dict.fromkeys(bands))

    def done(i, d):
        if progress:
            v = ", ".join(f"{x:g}" for x, b in zip(speeds, bands, strict=True)
                          if b == distinct[i])
            progress(f"scheduled: v = {v} m/s, band {distinct[i][0]:.2f}-{distinct[i][1]:.2f}"
                     f" Hz, in-band peak {d.verification.band_peak:.3f} "
                     f"(passive {d.verification.passive_band_peak:.3f})")

    # the bands' designs are independent: on worker processes (ridebands.parallel)
    results = map_processes(_band_design, [(vehicle, c, b, search) for b in distinct], done=done)
    cache = dict(zip(distinct, results, strict=True))
    designs = [cache[b] for b in bands]
    gains = [d.K for d in designs]
    statuses = [d.solver["status"] for d in designs]
    elapsed = time.perf_counter() - t0
    if check is not None:
        v_all = check.inputs.motion.v(check.timepts)
        ref_v = float(np.mean(v_all))
        v_range = (float(v_all.min()), float(v_all.max()))
    else:
        ref_v = float(np.mean(speeds))
        v_range = (float(speeds[0]), float(speeds[-1]))
    details = ScheduledDetails(speeds=speeds.tolist(), bands=bands, gains=np.array(gains),
                               reference_speed=ref_v)
    tmp = ScheduledDesign("scheduled", vehicle, designs[0].controller, designs[0].closed_loop,
                          0.0, None, {}, details=details)  # the bank, for its gains
    K_ref = tmp.gain(ref_v)
    verification = _verify_scheduled(vehicle, c, tmp, v_range, check)
    import control

    Kss = control.ss([], [], [], K_ref, inputs=designs[0].controller.input_labels,
                     outputs=control_inputs(vehicle), name="K_scheduled")
    cl = state_feedback_loop(vehicle, K_ref, name="scheduled")
    info = {"name": "CLARABEL", "status": _worst(statuses), "statuses": statuses,
            "time_s": elapsed, "designs": len(cache)}
    return ScheduledDesign("scheduled", vehicle, Kss, cl, max(d.bound for d in designs), None,
                           info, verification, details)


def _band_at(passive, road, v: float) -> tuple[float, float]:
    """The band tracked at design speed ``v`` (rounded to 0.01 Hz); a speed at which there is
    none (too slow for the road to excite the car) is refused naming ``speeds``."""
    try:
        return check_band("band", tuple(round(f, 2) for f in band_at_speed(passive, road, v)))
    except ParameterError:
        raise ParameterError("speeds", float(v), "speeds at which the road excites a band "
                             "of the car (this one is too slow: no band to design for)") from None


def _band_design(args):
    car, c, band, search = args
    return design_ffhinf(car, c, band_hz=band, search=search)


def _worst(statuses) -> str:
    return "optimal" if all(s == "optimal" for s in statuses) else \
        next(s for s in statuses if s != "optimal")


def scheduled_response(design: ScheduledDesign, inputs, timepts):
    """The LTV closed loop of a scheduled design on wheel inputs (PTIM-GL3, H and B frozen
    over each step at the mid-point speed).

    Parameters
    ----------
    design : ScheduledDesign
    inputs : WheelInputs
        One or several realisations.
    timepts : array_like
        Evenly spaced times, s.

    Returns
    -------
    dict
        Signal name → (len t) array, or (R, len t) for R realisations: the vehicle's outputs
        and the forces.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.QuarterCar()
    >>> d = design_scheduled(car, None, speeds=[10.0, 20.0], check=None)
    >>> sc = rb.Scenario(vehicle=car, duration=2.0)
    >>> y = scheduled_response(d, sc.wheel_inputs(), sc.time_grid())
    >>> sorted(y)[:2], y["u"].shape == sc.time_grid().shape
    (['defl', 'tire'], True)
    """
    car = design.vehicle
    base = vehicle_model(car, actuators=True, road_input="velocity")
    A, B = np.asarray(base.A), np.asarray(base.B)
    nw = len(road_velocity_inputs(car))
    B1, B2 = B[:, :nw], B[:, nw:]
    t = np.asarray(timepts, dtype=float)
    motion = inputs.motion
    vm = motion.v(0.5 * (t[1:] + t[:-1]))
    Hs = A[None] + B2[None] @ design.gain(vm)
    Bs = np.broadcast_to(B1, (vm.size,) + B1.shape)
    tg = ptim.gauss_times(t)
    R = inputs.n_runs
    ug = inputs.velocity(tg.ravel()).reshape(R, nw, *tg.shape)
    X = ptim.ltv_gl3(Hs, Bs, t, ug)  # (R, n, T)
    Kt = design.gain(motion.v(t))  # (T, nu, n)
    u = np.einsum("tij,rjt->rit", Kt, X)
    ut = inputs.velocity(t).reshape(R, nw, t.size)
    y = np.einsum("pn,rnt->rpt", np.asarray(base.C), X) + \
        np.einsum("pm,rmt->rpt", np.asarray(base.D)[:, :nw], ut) + \
        np.einsum("pm,rmt->rpt", np.asarray(base.D)[:, nw:], u)
    names = list(base.output_labels) + control_inputs(car)
    Y = np.concatenate([y, u], axis=1)
    return {k: (Y[0, i] if R == 1 else Y[:, i]) for i, k in enumerate(names)}


def _verify_scheduled(car, c, design, v_range, check) -> Verification:
    """Frozen stability on a speed grid and the LTV run of the caller's case (PTIM)."""
    base = vehicle_model(car, actuators=True, road_input="velocity")
    nw = len(road_velocity_inputs(car))
    A, B2 = np.asarray(base.A), np.asarray(base.B)[:, nw:]
    grid = np.arange(max(0.0, v_range[0]), v_range[1] + 0.25, 0.25)
    lam = np.linalg.eigvals(A[None] + B2[None] @ design.gain(grid))
    mags = np.abs(lam)
    scale = max(float(mags.max()), 1e-300)
    lam = np.where(mags <= 1e-9 * scale, -np.inf, lam.real)  # the full car's kinematic mode
    worst = float(lam.max())
    if worst > -c.margin:
        raise DesignError(f"scheduled gains lose stability between design speeds: max Re λ = "
                          f"{worst:.3g} 1/s; use more design speeds")
    out = {"max_real_eig": worst, "band_peak": math.nan, "band_peak_hz": math.nan,
           "passive_band_peak": math.nan, "hinf": math.nan, "time_domain": None}
    if check is not None:
        y = scheduled_response(design, check.inputs, check.timepts)
        out.update(check_limits(car, c, y, f"the scheduled LTV run on {check.label}"))
        out["time_domain"] = check.label
    return Verification(**out)
