"""The plant-agnostic synthesis engine (layer 6): H∞ (entire band or finite frequency) and
H2 state or output feedback with hard limits on named outputs, robust over vertex plants,
every result verified on the closed loop independently of its certificate.

Conventions (python-control's ``hinfsyn``): the generalized plant ``P`` is a named
``control.StateSpace`` whose last ``ncon`` inputs are the controls u (the others the
disturbances w) and whose last ``nmeas`` outputs are the measurements y (the others the
performance outputs z). The controller closes ``u = K·y`` (positive feedback, as
``control.hinfsyn`` and MATLAB's ``lft``). State feedback (``state_feedback=True``, or
measurements equal to the states without noise) returns a static gain on the states.

This module is the one dispatcher: :func:`hinfsyn` and :func:`h2syn` build the
:class:`~.problem.Problem` (checks, partition, D22 shift, scaling: :mod:`.problem`), choose
the algorithm, and verify its controller (:mod:`.closed_loop`). The algorithms, one module
each:

* :mod:`.hinf_riccati` — the two-Riccati γ-iteration with general D-terms (Glover & Doyle
  1988), the route of a plain H∞ problem (one plant, output feedback, the entire band, no
  limit, no margin) when D12 and D21 have full rank and no imaginary-axis zero
  (``info.family == "riccati"``);
* :mod:`.elimination` — the elimination LMIs' infimum (Gahinet & Apkarian 1994) and a Riccati
  controller of the ε-regularised plant, for a plain problem that is singular
  (``"elimination"``);
* :mod:`.classic` — the classic LMIs (one Lyapunov matrix; the bounded-real and H2 lemmas in
  the change of variables of Scherer, Gahinet & Chilali 1997), for limits, margins and
  vertices, and where the routes above fail (``"classic"``);
* :mod:`.dilated` — the dilated LMIs of the generalized KYP lemma (Iwasaki & Hara 2005), for
  a finite band (``"dilated"``);
* :mod:`.robust` — the V–K iteration of output feedback over vertex plants;
* :mod:`.riccati_h2` — the LQR / LQG with H2 limits by Lagrange multipliers, :func:`h2syn`'s
  first try on one plant (``"riccati"``);
* :mod:`.feasibility` — which limits make an infeasible LMI problem infeasible;
* :mod:`.lmis` — the variables, the LMI builders (the classic H∞ form an argument) and the
  controller reconstruction they share.

``info.lower_bound`` is the γ no controller reaches (the γ-iteration's infeasible end, or the
elimination infimum). A plant with D22 ≠ 0 is designed for the measurement y − D22·u and the
controller returned is K = K0·(I + D22·K0)⁻¹, verified on the original plant, on every route
and in :func:`h2syn`. The returned ``gamma`` (``norm``) *is* the verified value; the
certificate is ``info.certificate``.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Literal

from threadpoolctl import threadpool_limits

from ...checks import check_band, check_int, check_real, check_search
from ...errors import DesignError, ParameterError
from .classic import classic_h2, classic_hinf
from .closed_loop import closed_loop_of, controller_system, lft, verify
from .dilated import dilated_hinf
from .elimination import elimination_route
from .hinf_riccati import riccati_hinf_route
from .lmis import unscale_controller
from .problem import Options, OutputLimit, Problem, SynthesisInfo, setup
from .riccati_h2 import h2_feedthrough, riccati_h2
from .robust import robust_of

__all__ = ["OutputLimit", "SynthesisInfo", "hinfsyn", "h2syn", "closed_loop_of", "lft"]


def _one_blas_thread(fn):
    """Run ``fn`` with BLAS/LAPACK on one thread. The engine's dense matrices are small (a
    Hamiltonian of 2n, a closed loop of 2n, n up to ~50): OpenBLAS's threads only contend for
    them, the more so on a machine shared with other work — the real Schur form of a 100×100
    Hamiltonian, the γ-iteration's step, took 0.26 s with OpenBLAS's default threads and
    0.07 s on one thread on the 2-core machine under load, an eigenvalue decomposition 0.62
    and 0.03 s. The solver (Clarabel) is set to one thread anyway (:mod:`..lmi`)."""

    @functools.wraps(fn)
    def one_thread(*args, **kwargs):
        with threadpool_limits(1, user_api="blas"):
            return fn(*args, **kwargs)

    return one_thread


@_one_blas_thread
def hinfsyn(P, nmeas: int, ncon: int, *, band_hz=None, objective=None, constraints=(),
            state_feedback: bool | None = None, margin: float = 0.0,
            family: Literal["auto", "riccati", "elimination", "classic", "dilated"] = "auto",
            time_scale: float | None = None, normalize: bool = True, search: dict | None = None,
            conditioning: float = 2e-3, name: str = "K"):
    """H∞ (entire-frequency or finite-frequency) synthesis by LMIs, verified.

    Parameters
    ----------
    P : control.StateSpace or list of control.StateSpace
        Generalized plant (last ``ncon`` inputs are controls, last ``nmeas`` outputs
        measurements), or vertex plants with the same signals for a robust design.
    nmeas, ncon : int
        Numbers of measurements and controls.
    band_hz : (float, float), optional
        Finite-frequency band [f1, f2] in Hz (f1 = 0: a low band; f2 = inf: a high band),
        by the generalized KYP lemma; the entire frequency range by default.
    objective : list of str, optional
        Performance outputs in the H∞ objective (default: every performance output without a
        limit).
    constraints : sequence of OutputLimit
        Hard limits on performance outputs.
    state_feedback : bool, optional
        Static feedback of P's states (default: when the measurements are the states,
        noise-free).
    margin : float
        Required stability margin: closed-loop Re λ <= −margin, 1/s.
    family : {"auto", "riccati", "elimination", "classic", "dilated"}
        Route: "riccati" is the two-Riccati γ-iteration (one plant, output feedback, the
        entire band, no limit, no margin; D12, D21 of full rank and no imaginary-axis zeros:
        :mod:`.hinf_riccati`); "elimination" the Gahinet–Apkarian LMIs without controller
        variables, for singular problems (the same plain problems: :mod:`.elimination`);
        "classic" and "dilated" the LMI families
        (:mod:`.lmis`). "auto" takes the Riccati route where it applies and falls back
        to the LMIs (the reason in ``info.diagnostics``), classic for the entire band and
        dilated for a finite band. ``info.family`` is the route taken.
    time_scale : float, optional
        ω_s, rad/s (default: the band centre, or the plant's mean mode frequency).
    normalize : bool
        Divide the objective by its open-loop norm so that γ is of order one.
    search : dict, optional
        Dilated family: ``sigmas``, ``deltas`` (start grids, default (1, 3) and (1,)) and
        ``budget`` (solves, default 8) of the pattern search on σ and δ.
    conditioning : float
        In [0, 1]. Classic output feedback: the controller is taken at
        γ = (1 + conditioning)·γ_opt with the most interior certificate, which keeps it well
        conditioned; the Riccati route: the central controller at that γ.
    name : str
        Name of the controller system.

    Returns
    -------
    K : control.StateSpace
        The controller u = K·y (static, on the states, for state feedback), named signals.
    CL : control.StateSpace or list
        The closed loop w → z (a list for vertex plants).
    gamma : float
        The closed-loop H∞ norm of w → objective on the band, verified.
    info : SynthesisInfo

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0], [0.0, 1.0]],
    ...                [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    ...                [[0, 0], [0, 1.0], [0, 0], [0, 0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "x1", "x2"])
    >>> K, CL, gamma, info = hinfsyn(P, 2, 1)
    >>> info.state_feedback, bool(gamma <= info.certificate)
    (True, True)
    """
    t0 = time.perf_counter()
    nmeas, ncon = check_int("nmeas", nmeas, minimum=0), check_int("ncon", ncon, minimum=1)
    band = None if band_hz is None else check_band("band_hz", band_hz, allow_edges=True)
    conditioning = check_real("conditioning", conditioning, minimum=0.0, maximum=1.0)
    if family not in ("auto", "riccati", "elimination", "classic", "dilated"):
        raise ParameterError("family", family, "'auto', 'riccati', 'elimination', 'classic' "
                             "or 'dilated'")
    if search is not None:
        search = check_search("search", search)
    # singular D12, D21 only where the elimination LMIs can take them
    singular_ok = (band is None and not constraints and not isinstance(P, list | tuple)
                   and margin == 0 and family in ("auto", "elimination"))
    problem = setup(P, nmeas, ncon, kind="hinf", objective=objective, constraints=constraints,
                    state_feedback=state_feedback, margin=margin, band_hz=band,
                    time_scale=time_scale, normalize=normalize, singular_ok=singular_ok,
                    options=Options(family=family, conditioning=conditioning, search=search,
                                    name=name))
    return solve_hinf(problem, t0)


def hinf_problem(P, nmeas: int, ncon: int, *, hinf_form="gamma2", settled: float = 1e-3,
                 objective=None, constraints=(), state_feedback: bool | None = None,
                 margin: float = 0.0, time_scale: float | None = None, normalize: bool = True,
                 conditioning: float = 2e-3, name: str = "K") -> Problem:
    """The :class:`~.problem.Problem` of :func:`hinfsyn` with ``family="classic"``, the
    classic LMIs' settings explicit: ``hinf_form`` ("gamma2", the −I, −γ²I form, or
    "symmetric", −γI, −γI; :mod:`.lmis`) and ``settled`` (the relative move of γ at which the
    re-scaling stops, :mod:`.classic`); the other keywords are :func:`hinfsyn`'s. Solve it
    with :func:`solve_hinf`. Not in ``__all__``: for comparing the forms
    (benchmarks/bench_realistic.py)."""
    conditioning = check_real("conditioning", conditioning, minimum=0.0, maximum=1.0)
    return setup(P, nmeas, ncon, kind="hinf", objective=objective, constraints=constraints,
                 state_feedback=state_feedback, margin=margin, time_scale=time_scale,
                 normalize=normalize,
                 options=Options(family="classic", conditioning=conditioning,
                                 hinf_form=hinf_form, settled=settled, name=name))


@_one_blas_thread
def solve_hinf(problem: Problem, t0: float | None = None):
    """:func:`hinfsyn` on a :class:`~.problem.Problem`: the route, the algorithm, the
    verification; returns (K, CL, gamma, info)."""
    t0 = time.perf_counter() if t0 is None else t0
    opts = problem.options
    family, conditioning = opts.family, opts.conditioning
    band, limits, sf, alpha = problem.band_hz, problem.limits, problem.sf, problem.alpha
    plain = band is None and not limits and problem.vertices == 1 and not sf and alpha == 0
    if family in ("riccati", "elimination") and not plain:
        raise ParameterError("family", family, "'auto', 'classic' or 'dilated' (the Riccati "
                             "and elimination routes are for one plant, output feedback, the "
                             "entire band, no limit and no margin)")
    fam = family if family != "auto" else ("classic" if band is None else "dilated")
    if band is not None and fam == "classic":
        raise ParameterError("family", family, "'dilated' (or 'auto') for a finite band")
    if opts.search and fam != "dilated":
        raise ParameterError("search", opts.search, "None: the σ, δ search is the dilated "
                             "family's (a finite band)")
    info = SynthesisInfo("ffhinf" if band else "hinf", math.nan, math.nan, band, sf, fam,
                         vertices=problem.vertices)

    def finish(AK, BK, CK, DK, cert, diag, g, sc=problem.scale):
        info.diagnostics.append(", ".join(f"{k} = {v:.3g}" for k, v in diag.items()
                                          if isinstance(v, float | int)))
        info.lower_bound *= g
        info.scaling = sc.to_dict()
        AK, BK, CK, DK = unscale_controller(AK, BK, CK, DK, sc, sf)
        K = controller_system(AK, BK, CK, DK, problem.names, sf, opts.name)
        info.certificate = cert * g
        cls, gamma = verify(problem, K, info.certificate, info)
        if math.isfinite(info.lower_bound):
            info.diagnostics.append(
                f"optimality: γ > {info.lower_bound:.6g} for every controller ("
                + ("the γ-iteration found it infeasible" if info.family == "riccati" else
                   "the elimination LMIs' infimum, to the solver's accuracy")
                + f"); the verified γ {gamma:.6g} is "
                f"{100 * (gamma / info.lower_bound - 1):.3g} % above it"
                if info.lower_bound > 0 else "optimality: the lower bound of γ is 0")
        info.time_s = time.perf_counter() - t0
        return K, (cls if len(cls) > 1 else cls[0]), gamma, info

    g = problem.scale.g
    if plain and family in ("auto", "riccati"):
        # the central controller at γ·(1 + c); a larger c if the verification refuses it
        bracket = None
        for c in sorted({conditioning, max(5 * conditioning, 0.01), 0.03, 0.1}):
            fast = riccati_hinf_route(problem, c, info, bracket)
            if isinstance(fast, str):
                break
            bracket = fast[-1]["bracket"]
            try:
                return finish(*fast, g)
            except DesignError as e:
                fast = f"the verification refused the central controller ({e})"
                info.diagnostics.append(f"the central controller at γ·(1 + {c:g}) was "
                                        f"refused by the verification ({e})")
                info.lower_bound, info.certificate = math.nan, math.nan
                info.limits = {}
        if family == "riccati":
            raise DesignError(f"H∞ by the Riccati route: {fast}")
        info.diagnostics.append(f"Riccati route not taken: {fast}; LMIs")
    if plain and family in ("auto", "elimination"):
        try:
            return elimination_route(problem, conditioning, info, finish, g)
        except DesignError as e:
            if family == "elimination":
                raise DesignError(f"H∞ by the elimination LMIs: {e}") from None
            info.diagnostics.append(f"elimination LMIs failed ({e}); the classic LMIs")
            info.solves = [dict(x, chosen=False) for x in info.solves]
            info.lower_bound = math.nan
        info.family = fam
    if fam == "classic" and problem.robust_of:
        AK, BK, CK, DK, cert, diag = robust_of(problem, info)
        return finish(AK, BK, CK, DK, cert, diag, g)
    if fam == "classic":
        AK, BK, CK, DK, cert, diag, sc = classic_hinf(problem, info, conditioning)
        # the objective normalisation and the scaling the final solve used
        return finish(AK, BK, CK, DK, cert, diag, sc.g, sc)
    if problem.robust_of:
        raise ParameterError("P", "vertices", "one plant for finite-frequency output "
                             "feedback (robust output feedback uses the classic family)")
    AK, BK, CK, DK, cert, diag = dilated_hinf(problem, info)
    return finish(AK, BK, CK, DK, cert, diag, g)


@_one_blas_thread
def h2syn(P, nmeas: int, ncon: int, *, objective=None, constraints=(),
          state_feedback: bool | None = None, margin: float = 0.0,
          time_scale: float | None = None, conditioning: float = 1e-3, riccati=True,
          name: str = "K"):
    """H2 (LQG-optimal) synthesis by LMIs, verified: state feedback (LQR) or full-order output
    feedback, with hard limits and over vertex plants.

    Parameters
    ----------
    P : control.StateSpace or list of control.StateSpace
        Generalized plant (python-control's convention, see :func:`hinfsyn`).
    nmeas, ncon : int
    objective : list of str, optional
        Performance outputs whose H2 norm is minimised (default: all without a limit).
    constraints : sequence of OutputLimit
    state_feedback : bool, optional
    margin : float
        Stability margin, 1/s.
    time_scale : float, optional
        ω_s, rad/s.
    conditioning : float
        Output feedback: the controller is taken with an H2 certificate (1 + conditioning)
        above the optimum, from the most interior certificate (a well-conditioned controller).
    riccati : bool or "only"
        One plant: first solve by Riccati equations — the LQR (state feedback) or LQG
        (output feedback), with the H2 limits by Lagrange multipliers and the margin by
        shifted equations (docs/control.md) — the optimum over every stabilising controller
        (``info.family`` is ``"riccati"``); where that path does not apply (energy-to-peak
        limits, vertex plants, D11 or D22, a failed search) the LMIs are solved. False: always
        the LMIs. "only": never the LMIs (a ``DesignError`` names why the Riccati path
        failed) — for callers that try many candidates.
    name : str

    Returns
    -------
    K : control.StateSpace
    CL : control.StateSpace or list
    norm : float
        Verified closed-loop H2 norm of w → objective.
    info : SynthesisInfo

    Examples
    --------
    >>> import control
    >>> P = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]],
    ...                [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    ...                [[0, 0], [0, 1.0], [0, 0], [0, 0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "x1", "x2"])
    >>> K, CL, norm, info = h2syn(P, 2, 1)
    >>> Klqr, _, _ = control.lqr([[0, 1], [0, 0]], [[0], [1]], [[1, 0], [0, 0]], [[1]])
    >>> bool(abs(K.D + Klqr).max() < 1e-4)
    True
    """
    t0 = time.perf_counter()
    nmeas, ncon = check_int("nmeas", nmeas, minimum=0), check_int("ncon", ncon, minimum=1)
    if not (riccati is True or riccati is False or riccati == "only"):
        raise ParameterError("riccati", riccati, "True, False or 'only'")
    conditioning = check_real("conditioning", conditioning, minimum=0.0, maximum=1.0)
    problem = setup(P, nmeas, ncon, kind="h2", objective=objective, constraints=constraints,
                    state_feedback=state_feedback, margin=margin, time_scale=time_scale,
                    options=Options(family="classic", conditioning=conditioning, name=name))
    sf, ws = problem.sf, problem.ws
    if not sf:
        h2_feedthrough(problem.parts[0], list(problem.objective), problem.names)
    if riccati and problem.vertices == 1:
        fast = riccati_h2(problem, t0)
        if not isinstance(fast, str):
            return fast
        if riccati == "only":
            raise DesignError(f"H2 by Riccati equations: {fast}")
        why = f"Riccati path not taken: {fast}; LMIs"
    else:
        why = None
    info = SynthesisInfo("h2", math.nan, math.nan, None, sf, "classic",
                         vertices=problem.vertices)
    if why:
        info.diagnostics.append(why)
    if problem.robust_of:
        AK, BK, CK, DK, cert2, diag = robust_of(problem, info)
        sc = problem.scale
    else:
        AK, BK, CK, DK, cert2, diag, sc = classic_h2(problem, info, conditioning)
    info.diagnostics.append(", ".join(f"{k} = {v:.3g}" for k, v in diag.items()))
    info.scaling = sc.to_dict()
    AK, BK, CK, DK = unscale_controller(AK, BK, CK, DK, sc, sf)
    K = controller_system(AK, BK, CK, DK, problem.names, sf, name)
    info.certificate = math.sqrt(cert2 * ws)  # ‖G‖₂² scales with ω_s
    cls, norm = verify(problem, K, info.certificate, info)
    info.time_s = time.perf_counter() - t0
    return K, (cls if len(cls) > 1 else cls[0]), norm, info
