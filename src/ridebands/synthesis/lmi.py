"""cvxpy helpers of the synthesis (layer 6): symmetric blocks by construction, and one way to
solve an LMI problem with Clarabel that never lets a solver warning reach the user.

Solve policy (:func:`solve`): Clarabel only (docs/reference.md §7: cvxpy otherwise picks SCS,
which reported "optimal" with wrong values on these problems). ``optimal`` is accepted;
``optimal_inaccurate`` is re-solved once with twice the iterations and the KKT refinement on
(:data:`RESOLVE_OPTIONS`) and the status of the re-solve kept; a failure or any other status of
a fast solve (:data:`FAST_OPTIONS`) is solved again with the refinement on, and only then does
a status other than optimal raise :class:`ridebands.DesignError`, naming it and what to
relax. cvxpy's and Clarabel's warnings are captured and returned with the status, so a caller
records them (``info["solver"]``) instead of printing them.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from ..errors import DesignError
from ..parallel import note_native_threads

__all__: list[str] = []  # internal helpers, imported by name

#: Clarabel settings of every solve: one thread (the problems are small and several solves
#: run in parallel processes; 1e-8 gaps, the defaults of Clarabel, make the certificates
#: reproducible across runs and thread counts)
CLARABEL_OPTIONS = {"max_threads": 1}

#: on top of them for the many solves of a scalar search (the FF-H∞ designs and the bank): no
#: iterative refinement of the KKT solves — a third of the time of those LMIs, the same
#: iterations, objectives equal to the refined ones to ~1e-8 relative (issue #17). Not the
#: default: the robust V–K iteration's analysis failed from a start solved this way.
FAST_OPTIONS = {"iterative_refinement_enable": False}

#: on top of them for the re-solve of an ``optimal_inaccurate`` result, or of a fast solve
#: that did not end optimal: Clarabel's refinement on (twice the iterations for the former)
RESOLVE_OPTIONS = {"iterative_refinement_enable": True}


def He(X):
    """X + Xᵀ (X + Xᴴ for complex expressions)."""
    return X + X.H if X.is_complex() else X + X.T


@dataclass
class SolveResult:
    """What a solve returned: cvxpy's status, the wall time, iterations and the warnings the
    solver raised (captured, not printed)."""

    status: str
    time_s: float
    iterations: int | None = None
    warnings: list = field(default_factory=list)
    resolved: bool = False

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"status": self.status, "time_s": self.time_s, "iterations": self.iterations,
                "warnings": list(self.warnings), "resolved": self.resolved}


def solve(problem: cp.Problem, what: str, relax: str, options: dict | None = None,
          *, accept_inaccurate: bool = True, resolve_if=None) -> SolveResult:
    """Solve ``problem`` with Clarabel under the policy of the module docstring.

    Parameters
    ----------
    problem : cvxpy.Problem
    what : str
        What is being solved, for messages.
    relax : str
        What the user can relax if it fails.
    options : dict, optional
        Clarabel settings on top of :data:`CLARABEL_OPTIONS`.
    accept_inaccurate : bool
        Accept ``optimal_inaccurate`` after the re-solve (the caller verifies the result
        independently); False raises instead.
    resolve_if : callable, optional
        ``resolve_if(problem)`` after an ``optimal_inaccurate`` first solve: re-solve only if
        it returns True (a search skips the re-solve of a point that is not better than its
        best anyway; the point is then returned as ``optimal_inaccurate``).

    Returns
    -------
    SolveResult
    """
    if "CLARABEL" not in cp.installed_solvers():
        raise DesignError("the Clarabel solver is not installed (pip install clarabel)")
    opts = {**CLARABEL_OPTIONS, **(options or {})}
    if opts.get("max_threads", 0) != 1:  # Clarabel's default 0 is every core
        note_native_threads()
    t0 = time.perf_counter()
    caught: list[str] = []
    refined = opts.get("iterative_refinement_enable", True)
    try:
        status = _once(problem, opts, caught, what, relax)
    except DesignError:
        if refined:
            raise
        status = None
    resolved = False
    if not refined and status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        # a failure or another status without the refinement: once more with it, before
        # anything is reported (the fast setting must never decide a failure)
        opts = {**opts, **RESOLVE_OPTIONS}
        status = _once(problem, opts, caught, what, relax)
        resolved = True
    if status == cp.OPTIMAL_INACCURATE and (resolve_if is None or resolve_if(problem)):
        opts2 = {**opts, **RESOLVE_OPTIONS, "max_iter": 2 * int(opts.get("max_iter", 200))}
        status = _once(problem, opts2, caught, what, relax)
        resolved = True
    elapsed = time.perf_counter() - t0
    stats = problem.solver_stats
    iters = getattr(stats, "num_iters", None) if stats is not None else None
    result = SolveResult(str(status), elapsed, iters, caught, resolved)
    if status == cp.OPTIMAL or (status == cp.OPTIMAL_INACCURATE and accept_inaccurate):
        return result
    raise DesignError(f"{what}: Clarabel's status is {status!r}; {relax}")


def _once(problem, opts, caught, what, relax) -> str:
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        try:
            problem.solve(solver=cp.CLARABEL, **opts)
        except cp.error.SolverError as e:
            raise DesignError(f"{what}: Clarabel failed ({e}); {relax}") from None
        except (ValueError, np.linalg.LinAlgError) as e:
            raise DesignError(f"{what}: the problem could not be set up ({e}); {relax}") \
                from None
    for w in got:
        msg = str(w.message).split("\n")[0].strip()
        if msg and msg not in caught:
            caught.append(msg)
    return problem.status


def sym(M: np.ndarray) -> np.ndarray:
    """(M + Mᵀ)/2 of a numeric matrix."""
    M = np.asarray(M)
    return 0.5 * (M + M.conj().T)
