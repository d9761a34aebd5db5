"""The paper's PTIM validation (§2.1.3, Table 2, Figs. 4–5): a cantilever beam by finite
elements, integrated by Newmark, Wilson-θ and PTIM, against the closed-form modal solution.

* Euler–Bernoulli cantilever, Hermite cubic elements with consistent mass, clamped at x = 0.
* Material and section: the paper gives none. Table 2 is exactly the continuous-beam ratio
  series (β_iL)², so any pair with ``sqrt(EI/ρA) = c`` reproduces it; c is fitted to Table 2
  (21.855 m²/s) and realised as a steel flat bar (E = 210 GPa, ρ = 7850 kg/m³, 20 mm wide) of
  thickness h = c·sqrt(12ρ/E) = 14.64 mm.
* Integrators for ``M·ü + C·u̇ + K·u = b·f(t)`` with one interface (:func:`integrate`):
  Newmark (β = 1/4, γ = 1/2), Wilson-θ (θ = 1.4), PTIM-GL3 and PTIM linear-load (both through
  :mod:`ridebands.ptim` on the first-order form).
* Reference (:func:`modal_response`): every FE mode's closed-form response to a sinusoidal
  load from rest, transient plus steady state — no numerical integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from . import ptim
from .checks import check_int, check_memory, check_positive, check_real
from .errors import ParameterError, SimulationError

__all__ = [
    "PAPER_FREQUENCIES_HZ",
    "Cantilever",
    "continuous_frequencies",
    "fitted_wave_constant",
    "modal_response",
    "integrate",
    "METHODS",
    "newmark",
    "wilson_theta",
    "relative_rms_error",
    "observed_order",
]

PAPER_FREQUENCIES_HZ = (12.23, 76.65, 214.62, 420.59, 695.34)  #: Table 2
METHODS = ("ptim_gl3", "ptim_linear", "newmark", "wilson")

E_STEEL = 210e9  # Pa
RHO_STEEL = 7850.0  # kg/m³
WIDTH = 0.020  # m


def _beta_l(n: int) -> np.ndarray:
    """First n roots of 1 + cos(x)·cosh(x) = 0 (cantilever eigenvalues β_iL)."""
    f = lambda x: 1.0 + math.cos(x) * math.cosh(x)  # noqa: E731
    return np.array([scipy.optimize.brentq(f, (i + 0.5) * math.pi - 1.0, (i + 0.5) * math.pi + 1.0,
                                           xtol=1e-15) for i in range(n)])


def fitted_wave_constant() -> float:
    """sqrt(EI/ρA) (m²/s) fitted by least squares to Table 2 for L = 1 m.

    Examples
    --------
    >>> round(fitted_wave_constant(), 2)
    21.86
    """
    r = _beta_l(5) ** 2 / (2 * math.pi)
    f = np.array(PAPER_FREQUENCIES_HZ)
    return float(r @ f / (r @ r))


def continuous_frequencies(n: int = 5, length: float = 1.0, wave_constant: float | None = None
                           ) -> np.ndarray:
    """Natural frequencies of the continuous Euler–Bernoulli cantilever, Hz.

    Parameters
    ----------
    n : int
        Number of modes.
    length : float
        Beam length, m.
    wave_constant : float, optional
        sqrt(EI/ρA), m²/s; by default the value fitted to Table 2 (:func:`fitted_wave_constant`).

    Examples
    --------
    >>> [round(float(f), 2) for f in continuous_frequencies(2)]
    [12.23, 76.66]
    """
    c = fitted_wave_constant() if wave_constant is None else wave_constant
    return _beta_l(n) ** 2 / (2 * math.pi * length**2) * c


@dataclass(frozen=True)
class Cantilever:
    """A clamped–free Euler–Bernoulli beam by Hermite cubic finite elements.

    Parameters
    ----------
    length : float
        m.
    n_elements : int
        Number of equal elements (>= 2).
    EI : float, optional
        Bending stiffness, N·m² (default: the steel bar fitted to Table 2).
    rhoA : float, optional
        Mass per length, kg/m (default: the same bar).
    rayleigh : (float, float)
        Rayleigh damping C = α·M + β·K (α in 1/s, β in s); undamped by default.

    Examples
    --------
    >>> f, _ = Cantilever().modes()
    >>> [round(float(x), 1) for x in f[:3]]
    [12.2, 76.7, 214.6]
    """

    length: float = 1.0
    n_elements: int = 20
    EI: float | None = None
    rhoA: float | None = None
    rayleigh: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        check_positive("length", self.length)
        if not isinstance(self.n_elements, int | np.integer) or self.n_elements < 2:
            raise ParameterError("n_elements", self.n_elements, "an integer >= 2")
        if self.EI is None or self.rhoA is None:
            h = fitted_wave_constant() * math.sqrt(12 * RHO_STEEL / E_STEEL)
            object.__setattr__(self, "EI", E_STEEL * WIDTH * h**3 / 12 if self.EI is None
                               else check_positive("EI", self.EI))
            object.__setattr__(self, "rhoA", RHO_STEEL * WIDTH * h if self.rhoA is None
                               else check_positive("rhoA", self.rhoA))
        else:
            check_positive("EI", self.EI)
            check_positive("rhoA", self.rhoA)
        a, b = self.rayleigh
        check_positive("rayleigh[0]", a, allow_zero=True)
        check_positive("rayleigh[1]", b, allow_zero=True)

    @property
    def thickness(self) -> float:
        """Section thickness of the steel bar realising EI and ρA, m (default section)."""
        return (12 * self.EI / (E_STEEL * WIDTH)) ** (1 / 3)

    def matrices(self):
        """Global M, C, K (free DOFs: w, θ at nodes 1..n), kg, N·s/m, N/m."""
        n, l = self.n_elements, self.length / self.n_elements
        k = self.EI / l**3 * np.array([[12, 6 * l, -12, 6 * l],
                                       [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                                       [-12, -6 * l, 12, -6 * l],
                                       [6 * l, 2 * l * l, -6 * l, 4 * l * l]])
        m = self.rhoA * l / 420 * np.array([[156, 22 * l, 54, -13 * l],
                                            [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                                            [54, 13 * l, 156, -22 * l],
                                            [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
        ndof = 2 * (n + 1)
        K = np.zeros((ndof, ndof))
        M = np.zeros((ndof, ndof))
        for e in range(n):
            s = slice(2 * e, 2 * e + 4)
            K[s, s] += k
            M[s, s] += m
        K, M = K[2:, 2:], M[2:, 2:]  # clamp node 0
        a, b = self.rayleigh
        return M, a * M + b * K, K

    def shape_vector(self, x: float) -> np.ndarray:
        """Row mapping the free DOFs to the deflection at position x (m): w(x) = N·u.

        Parameters
        ----------
        x : float
            Position along the beam, m (0 < x <= length).
        """
        x = float(x)
        if not (0.0 < x <= self.length):
            raise ParameterError("x", x, f"a point on the beam, 0 < x <= {self.length} m")
        l = self.length / self.n_elements
        e = min(int(x / l), self.n_elements - 1)
        xi = x / l - e
        N = np.array([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                      3 * xi**2 - 2 * xi**3, l * (-(xi**2) + xi**3)])
        row = np.zeros(2 * (self.n_elements + 1))
        row[2 * e:2 * e + 4] = N
        return row[2:]

    def modes(self):
        """Natural frequencies (Hz) and mass-normalised mode shapes of the FE model."""
        M, _, K = self.matrices()
        w2, phi = scipy.linalg.eigh(K, M)
        return np.sqrt(w2) / (2 * math.pi), phi

    def modal_model(self, n_modes: int | None = 5):
        """The FE model in its first ``n_modes`` mass-normalised modal coordinates.

        Returns (M, C, K, Φ): M = I, K = diag(ω²), C = diag(2ζω) (Rayleigh damping stays
        diagonal), and the modes Φ (free DOFs × n_modes) to map loads (Φᵀ·b) and responses
        (N·Φ). ``n_modes=None`` keeps every mode: the full FE model in modal coordinates.

        Parameters
        ----------
        n_modes : int or None
            Modes kept (None: all).
        """
        f_hz, phi = self.modes()
        nm = f_hz.size if n_modes is None else int(n_modes)
        if not 1 <= nm <= f_hz.size:
            raise ParameterError("n_modes", n_modes, f"1 … {f_hz.size} (or None for all)")
        w = 2 * math.pi * f_hz[:nm]
        a, b = self.rayleigh
        return np.eye(nm), np.diag(a + b * w**2), np.diag(w**2), phi[:, :nm]


def _check_times(t) -> tuple[np.ndarray, float]:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise SimulationError("dt", "grid", "a step shorter than the duration")
    dt = t[1] - t[0]
    if not dt > 0:
        raise SimulationError("dt", dt, "a step > 0 s")
    return t, dt


def modal_response(beam: Cantilever, load_x: float, response_x: float, load_hz: float,
                   t, amplitude: float = 1.0, n_modes: int | None = None) -> np.ndarray:
    """Closed-form deflection (m) at ``response_x`` for ``amplitude·sin(2π·load_hz·t)`` N
    applied at ``load_x`` from rest: every mode of the model (all FE modes, or the first
    ``n_modes``), transient plus steady state.

    Mode j (ω, ζ from Rayleigh damping, p = φ_jᵀ·b): q = Im(G·p·e^{iΩt}) + e^{−ζωt}(A cos ω_d t +
    B sin ω_d t) with G = 1/(ω² − Ω² + 2iζωΩ) and A, B making q(0) = q̇(0) = 0.

    Parameters
    ----------
    beam : Cantilever
        The finite-element model whose modes are summed.
    load_x, response_x : float
        Positions of the load and of the response along the beam, m.
    load_hz : float
        Load frequency, Hz.
    t : array_like
        Times, s.
    amplitude : float
        Load amplitude, N.
    n_modes : int, optional
        Keep only the first ``n_modes`` modes (all by default).

    Examples
    --------
    >>> import numpy as np
    >>> y = modal_response(Cantilever(), 0.3, 0.7, 4.0, np.linspace(0, 0.1, 5))
    >>> y.shape
    (5,)
    """
    load_hz = check_positive("load_hz", load_hz)
    t = np.asarray(t, dtype=float)
    f_hz, phi = beam.modes()
    if n_modes is not None:
        f_hz, phi = f_hz[:n_modes], phi[:, :n_modes]
    w = 2 * math.pi * f_hz
    a, b = beam.rayleigh
    zeta = a / (2 * w) + b * w / 2
    if np.any(zeta >= 1):
        raise ParameterError("rayleigh", beam.rayleigh, "damping below critical for every mode")
    Om = 2 * math.pi * load_hz
    if np.min(np.abs(w - Om) / w) < 1e-9 and np.all(zeta == 0):
        raise ParameterError("load_hz", load_hz, "a frequency off the undamped resonances")
    p = amplitude * (phi.T @ beam.shape_vector(load_x))
    r = phi.T @ beam.shape_vector(response_x)  # w(x_r) = Σ r_j q_j
    G = 1.0 / (w**2 - Om**2 + 2j * zeta * w * Om)
    wd = w * np.sqrt(1 - zeta**2)
    A = -(G * p).imag
    B = (-(G * p).real * Om + zeta * w * A) / wd
    wt = np.outer(t, w)
    q = ((G * p)[None, :] * np.exp(1j * Om * t)[:, None]).imag \
        + np.exp(-zeta * wt) * (A * np.cos(wd * t[:, None]) + B * np.sin(wd * t[:, None]))
    return q @ r


def newmark(M, C, K, bvec, f, t, beta: float = 0.25, gamma: float = 0.5, u0=None, v0=None
            ) -> np.ndarray:
    """Newmark's method (β = 1/4, γ = 1/2: average acceleration); displacements (n, T).

    Starts from ``u0, v0`` (rest by default), ü0 from equilibrium at t = 0.

    ``f(t)`` is the scalar load history; the load vector is ``bvec·f(t)``. Constants as in
    docs/reference.md §3 (Bathe's notation).

    Parameters
    ----------
    M, C, K : ndarray
        Mass, damping and stiffness matrices (n × n).
    bvec : ndarray
        Load distribution vector (n,): the load is ``bvec·f(t)``.
    f : callable
        Scalar load history f(t), N, vectorised over the time grid.
    t : array_like
        Uniform time grid, s.
    beta, gamma : float
        Newmark parameters (1/4, 1/2: the unconditionally stable average acceleration rule).
    u0, v0 : array_like, optional
        Initial displacements and velocities (rest by default).

    Examples
    --------
    >>> import numpy as np
    >>> M, C, K = np.eye(1), np.zeros((1, 1)), np.eye(1) * (2 * np.pi) ** 2
    >>> t = np.linspace(0, 1.0, 1001)
    >>> u = newmark(M, C, K, np.ones(1), lambda s: np.zeros(np.size(s)), t,
    ...             u0=[1.0])
    >>> round(float(u[0, -1]), 3)   # one period of cos(2πt)
    1.0
    """
    t, dt = _check_times(t)
    a0, a1, a2 = 1 / (beta * dt**2), gamma / (beta * dt), 1 / (beta * dt)
    a3, a4, a5 = 1 / (2 * beta) - 1, gamma / beta - 1, dt / 2 * (gamma / beta - 2)
    a6, a7 = dt * (1 - gamma), gamma * dt
    lu = scipy.linalg.lu_factor(K + a0 * M + a1 * C)
    F = np.asarray(f(t), dtype=float).reshape(-1)
    U, u, v, acc = _start(M, C, K, bvec, F, t, u0, v0)
    for k in range(t.size - 1):
        R = bvec * F[k + 1] + M @ (a0 * u + a2 * v + a3 * acc) + C @ (a1 * u + a4 * v + a5 * acc)
        u_new = scipy.linalg.lu_solve(lu, R)
        acc_new = a0 * (u_new - u) - a2 * v - a3 * acc
        v = v + a6 * acc + a7 * acc_new
        u, acc = u_new, acc_new
        U[:, k + 1] = u
    return U


def wilson_theta(M, C, K, bvec, f, t, theta: float = 1.4, u0=None, v0=None) -> np.ndarray:
    """Wilson-θ (θ = 1.4); displacements (n, T). Constants as in docs/reference.md §3.

    Starts from ``u0, v0`` (rest by default), ü0 from equilibrium at t = 0.

    Parameters
    ----------
    M, C, K : ndarray
        Mass, damping and stiffness matrices (n × n).
    bvec : ndarray
        Load distribution vector (n,): the load is ``bvec·f(t)``.
    f : callable
        Scalar load history f(t), N, vectorised over the time grid.
    t : array_like
        Uniform time grid, s.
    theta : float
        Wilson's θ (>= 1.37 for unconditional stability).
    u0, v0 : array_like, optional
        Initial displacements and velocities (rest by default).

    Examples
    --------
    >>> import numpy as np
    >>> M, C, K = np.eye(1), np.zeros((1, 1)), np.eye(1) * (2 * np.pi) ** 2
    >>> t = np.linspace(0, 1.0, 1001)
    >>> u = wilson_theta(M, C, K, np.ones(1), lambda s: np.zeros(np.size(s)), t,
    ...             u0=[1.0])
    >>> bool(abs(u[0, -1] - 1.0) < 0.01)
    True
    """
    t, dt = _check_times(t)
    a0, a1 = 6 / (theta * dt) ** 2, 3 / (theta * dt)
    a2, a3 = 2 * a1, theta * dt / 2
    a4, a5, a6 = a0 / theta, -a2 / theta, 1 - 3 / theta
    a7, a8 = dt / 2, dt**2 / 6
    lu = scipy.linalg.lu_factor(K + a0 * M + a1 * C)
    F = np.asarray(f(t), dtype=float).reshape(-1)
    U, u, v, acc = _start(M, C, K, bvec, F, t, u0, v0)
    for k in range(t.size - 1):
        R = bvec * (F[k] + theta * (F[k + 1] - F[k])) + M @ (a0 * u + a2 * v + 2 * acc) \
            + C @ (a1 * u + 2 * v + a3 * acc)
        u_theta = scipy.linalg.lu_solve(lu, R)
        acc_new = a4 * (u_theta - u) + a5 * v + a6 * acc
        v_new = v + a7 * (acc_new + acc)
        u = u + dt * v + a8 * (acc_new + 2 * acc)
        v, acc = v_new, acc_new
        U[:, k + 1] = u
    return U


def _start(M, C, K, bvec, F, t, u0, v0):
    n = K.shape[0]
    u = np.zeros(n) if u0 is None else np.array(u0, dtype=float).reshape(n)
    v = np.zeros(n) if v0 is None else np.array(v0, dtype=float).reshape(n)
    U = np.zeros((n, t.size))
    U[:, 0] = u
    acc = np.linalg.solve(M, bvec * F[0] - C @ v - K @ u)  # equilibrium at t = 0
    return U, u, v, acc


def _first_order(M, C, K, bvec):
    n = K.shape[0]
    Minv = np.linalg.inv(M)
    H = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    B = np.concatenate([np.zeros(n), Minv @ bvec])[:, None]
    return H, B


def integrate(method: str, M, C, K, bvec, f, t, gl3_form: str = "quadrature") -> np.ndarray:
    """Displacements (n, T) of ``M·ü + C·u̇ + K·u = bvec·f(t)`` from rest by ``method``.

    Parameters
    ----------
    M, C, K : ndarray
        Mass, damping and stiffness matrices (n × n).
    bvec : ndarray
        Load distribution vector (n,): the load is ``bvec·f(t)``.
    method : {"ptim_gl3", "ptim_linear", "newmark", "wilson"}
    f : callable
        Scalar load history f(t) (N), vectorised; PTIM-GL3 reads it at the Gauss points,
        the others at the grid points.
    gl3_form : {"quadrature", "product"}
        PTIM-GL3 kernels: the paper's Eq. 8, or the product form that stays accurate for
        stiff modes (see :func:`ridebands.ptim.gl3_kernels`).
    t : array_like
        Uniform time grid, s.

    Examples
    --------
    >>> import numpy as np
    >>> M, C, K, Phi = Cantilever().modal_model(1)
    >>> t = np.linspace(0, 0.1, 101)
    >>> x = integrate("newmark", M, C, K, Phi.T @ Cantilever().shape_vector(0.3),
    ...               lambda s: np.sin(25.0 * np.asarray(s)), t)
    >>> x.shape
    (1, 101)
    """
    if method not in METHODS:
        raise ParameterError("method", method, "one of " + ", ".join(METHODS))
    t, _ = _check_times(t)
    if method == "newmark":
        return newmark(M, C, K, bvec, f, t)
    if method == "wilson":
        return wilson_theta(M, C, K, bvec, f, t)
    H, B = _first_order(M, C, K, bvec)
    n = K.shape[0]
    if method == "ptim_gl3":
        tg = ptim.gauss_times(t)
        ug = np.asarray(f(tg.ravel()), dtype=float).reshape(1, 1, *tg.shape)
        X = ptim.lti_gl3(H, B, t, ug, form=gl3_form)
    else:
        X = ptim.lti_linear(H, B, t, np.asarray(f(t), dtype=float).reshape(1, 1, -1))
    return X[0, :n]


def relative_rms_error(y, ref) -> float:
    """sqrt(mean((y − ref)²) / mean(ref²)).

    Parameters
    ----------
    y, ref : array_like
        Result and reference, same shape.

    Examples
    --------
    >>> import numpy as np
    >>> round(relative_rms_error(np.array([1.0, -1.0]) * 1.01, np.array([1.0, -1.0])), 12)
    0.01
    """
    y, ref = np.asarray(y), np.asarray(ref)
    return float(np.sqrt(np.mean((y - ref) ** 2) / np.mean(ref**2)))


def observed_order(dts, errors, floor: float = 1e-11) -> float | None:
    """Least-squares slope of log(error) against log(Δt), over errors above ``floor``
    (the rounding floor of double precision); None with fewer than two such points.

    Parameters
    ----------
    dts : array_like
        Step sizes.
    errors : array_like
        Errors at those steps.
    floor : float
        Errors at or below it are rounding, not truncation, and are left out.

    Examples
    --------
    >>> round(observed_order([1e-3, 5e-4], [1e-4, 2.5e-5]), 6)
    2.0
    """
    d = np.asarray(dts, dtype=float)
    e = np.asarray(errors, dtype=float)
    keep = e > floor
    if keep.sum() < 2:
        return None
    return float(np.polyfit(np.log(d[keep]), np.log(e[keep]), 1)[0])


# -- single-mode properties of the baselines -----------------------------------------------------

def single_mode_properties(method: str, dt_over_T: float = 0.1, cycles: int = 60):
    """Period elongation and amplitude decay per (numerical) cycle, in %, of ``method`` on an
    undamped single mode in free vibration (ω = 2π, Δt = dt_over_T).

    The free response is fitted by the two dominant eigenvalues λ = ρ·e^{iψ} of the method's
    amplification (least squares on u_{k+1} = a·u_k + b·u_{k−1}); PE = 2π·Δt/(ψ·T) − 1 and
    AD = 1 − ρ^{2π/ψ}. Bathe's charts give 3.2 % PE for the trapezoidal rule and 8.4 % AD for
    Wilson-θ (θ = 1.4) at Δt/T = 0.1.
    """
    if method not in ("newmark", "wilson"):
        raise ParameterError("method", method, "'newmark' or 'wilson'")
    dt_over_T = check_positive("dt_over_T", dt_over_T)
    M, C, K, b = np.eye(1), np.zeros((1, 1)), np.array([[(2 * math.pi) ** 2]]), np.zeros(1)
    t = np.arange(int(round(cycles / dt_over_T)) + 1) * dt_over_T
    fn = newmark if method == "newmark" else wilson_theta
    u = fn(M, C, K, b, lambda tt: np.zeros(np.size(tt)), t, u0=[1.0], v0=[0.0])[0]
    k = np.arange(20, u.size - 1)  # skip Wilson's spurious root, which dies within a few steps
    a1, a2 = np.linalg.lstsq(np.stack([u[k], u[k - 1]], axis=1), u[k + 1], rcond=None)[0]
    lam = np.roots([1.0, -a1, -a2])[0]
    rho, psi = abs(lam), abs(np.angle(lam))
    return 100 * (2 * math.pi / psi * dt_over_T - 1), 100 * (1 - rho ** (2 * math.pi / psi))


# -- the validation study (§2.1.3) --------------------------------------------------------------

@dataclass
class Validation:
    """Result of :func:`validate`: frequencies, error table, orders, and the responses at the
    coarsest step for the figures."""

    natural_frequencies_hz: dict
    cases: list
    orders: dict
    order_load_hz: float
    responses: dict
    settings: dict
    wall_time_s: float = 0.0

    def lines(self) -> list[str]:
        """What ``ridebands validate`` prints: the frequencies and the observed orders."""
        fr = self.natural_frequencies_hz
        return (["validate: natural frequencies (Hz)   FE        continuous   paper"]
                + [f"   mode {i + 1}                     {fr['fe'][i]:9.3f}  "
                   f"{fr['analytic'][i]:9.3f}  {fr['paper'][i]:9.2f}" for i in range(5)]
                + [f"validate: observed orders at {self.order_load_hz:g} Hz: " + ", ".join(
                    f"{m} {o:.2f}" if o is not None else f"{m} n/a (at the rounding floor)"
                    for m, o in self.orders.items()),
                   f"validate: {self.wall_time_s:.2f} s"])

    def write(self, out) -> list:
        """``errors.csv`` and the paper's Figs. 4–5 (one per load frequency) into ``out``.

        Parameters
        ----------
        out : str or Path
        """
        import matplotlib.pyplot as plt

        from . import plotting
        from .files import prepare_out, save_figure, write_text

        out = prepare_out(out)
        cols = [*METHODS, "ptim_gl3_product"]
        rows = ["load_hz,dt," + ",".join(cols)]
        rows += [f"{c['load_hz']:g},{c['dt']:g}," + ",".join(f"{c['errors'][m]:.3e}"
                                                             for m in cols) for c in self.cases]
        paths = [write_text(out / "errors.csv", "\n".join(rows) + "\n")]
        paper_windows = {4.0: ((0.0, 2.0), (0.275, 0.345)), 23.9: ((0.0, 0.8), (0.21, 0.26))}
        for hz in self.responses:
            full, window = paper_windows.get(hz, (None, None))
            t_end = self.responses[hz]["t"][-1]
            full = (full[0], min(full[1], t_end)) if full else None
            window = window if window and window[1] <= t_end else None
            fig, _ = plotting.plot_beam_validation(self, hz, full=full, window=window)
            paths.append(save_figure(fig, out / f"beam_response_{hz:g}hz.png"))
            plt.close(fig)
        return paths

    def to_dict(self) -> dict:
        """The JSON interface of ``ridebands validate --json``."""
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "cases": [{"load_hz": c["load_hz"], "dt": c["dt"],
                       "errors": {m: c["errors"][m] for m in METHODS}} for c in self.cases],
            "orders": self.orders,
        }


def rayleigh_for(zeta: float, f1_hz: float, f2_hz: float) -> tuple[float, float]:
    """Rayleigh (α, β) giving damping ratio ``zeta`` at f1 and f2."""
    w1, w2 = 2 * math.pi * f1_hz, 2 * math.pi * f2_hz
    return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)


def validate(*, load_hz=(4.0, 23.9), dts=(1e-3, 5e-4, 1e-4), duration: float = 2.0,
             n_elements: int = 20, n_modes: int | None = 5, damping: float = 0.0,
             load_x: float = 0.3, response_x: float = 0.7, amplitude: float = 1.0,
             progress=None) -> Validation:
    """The paper's cantilever validation: every method against the closed-form response.

    Parameters
    ----------
    load_hz : sequence of float
        Sinusoidal load frequencies, Hz (> 0).
    dts : sequence of float
        Time steps, s (0 < Δt <= duration).
    duration : float
        Simulated time, s.
    n_elements : int
        FE elements (>= 2); frequencies are reported from this model.
    n_modes : int or None
        Integrate the FE model in its first ``n_modes`` modal coordinates (default 5, the
        modes of Table 2); None integrates every FE mode (see docs/validation.md for what
        the stiff high modes do to each method).
    damping : float
        Damping ratio at modes 1 and 5 by Rayleigh damping (0: undamped).
    load_x, response_x : float
        Load and response points, m from the clamp.
    progress : callable, optional
        Called with a line of text per case.
    """
    import time

    t_start = time.perf_counter()
    loads = [check_positive("load_hz", f) for f in np.atleast_1d(load_hz)]
    duration = check_positive("duration", duration)
    steps = []
    for dt in np.atleast_1d(dts):
        dt = float(dt)
        if not (math.isfinite(dt) and 0 < dt <= duration):
            raise SimulationError("dt", dt, f"a step with 0 < dt <= duration = {duration} s")
        steps.append(dt)
    nyquist = 0.5 / max(steps)
    for f in loads:  # a load the coarsest step cannot sample: every response is aliased
        if f >= nyquist:
            raise ParameterError("load_hz", f, f"a frequency below the Nyquist frequency of "
                                 f"every step: < {nyquist:g} Hz (dt = {max(steps):g} s)")
    damping = check_real("damping", damping, minimum=0.0)
    if damping >= 1.0:
        raise ParameterError("damping", damping, "a damping ratio in [0, 1) (Rayleigh damping "
                             "of the first and fifth modes)")
    n_elements = check_int("n_elements", n_elements, minimum=2)
    n_dof = 2 * n_elements
    check_memory("n_elements", 8.0 * 8 * n_dof**2, "fewer elements (20 reproduce Table 2 "
                 "within 0.02 %)")
    n_states = 2 * (n_dof if n_modes is None else min(check_int("n_modes", n_modes, minimum=1),
                                                       n_dof))
    for dt in steps:
        check_memory("dt", 8.0 * 12 * n_states * (duration / dt + 1), "a larger step or a "
                     "shorter duration")
    ray = rayleigh_for(damping, PAPER_FREQUENCIES_HZ[0], PAPER_FREQUENCIES_HZ[-1]) \
        if damping else (0.0, 0.0)
    beam = Cantilever(n_elements=n_elements, rayleigh=ray)
    for name, x in (("load_x", load_x), ("response_x", response_x)):
        if isinstance(x, bool) or not (isinstance(x, int | float) and 0.0 < x <= beam.length):
            raise ParameterError(name, x, f"a point on the beam, 0 < x <= {beam.length:g} m")
    b_full = beam.shape_vector(load_x)
    r_full = beam.shape_vector(response_x)
    f_fe, _ = beam.modes()
    M, C, K, Phi = beam.modal_model(n_modes)
    bvec, rvec = Phi.T @ b_full, r_full @ Phi
    cases, responses = [], {}
    for hz in loads:
        def force(tt, hz=hz):
            return amplitude * np.sin(2 * math.pi * hz * np.asarray(tt, dtype=float))
        for dt in steps:
            n = int(round(duration / dt))
            t = np.arange(n + 1) * dt
            ref = modal_response(beam, load_x, response_x, hz, t, amplitude, n_modes=n_modes)
            ys = {m: rvec @ integrate(m, M, C, K, bvec, force, t) for m in METHODS}
            ys["ptim_gl3_product"] = rvec @ integrate("ptim_gl3", M, C, K, bvec, force, t,
                                                      gl3_form="product")
            errors = {m: relative_rms_error(y, ref) for m, y in ys.items()}
            cases.append({"load_hz": hz, "dt": dt, "errors": errors})
            if dt == max(steps):
                responses[hz] = {"t": t, "analytic": ref, **ys}
            if progress:
                progress(f"validate: {hz:g} Hz, dt = {dt:g} s: " + ", ".join(
                    f"{m} {e:.1e}" for m, e in errors.items()))
    hz_order = max(loads)
    sel = [c for c in cases if c["load_hz"] == hz_order]
    orders = {m: observed_order([c["dt"] for c in sel], [c["errors"][m] for c in sel])
              for m in METHODS}
    freqs = {"fe": [float(f) for f in f_fe[:5]],
             "analytic": [float(f) for f in continuous_frequencies(5, beam.length)],
             "paper": list(PAPER_FREQUENCIES_HZ)}
    settings = {"duration": duration, "n_elements": n_elements, "n_modes": n_modes,
                "damping": damping, "load_x": load_x, "response_x": response_x,
                "thickness_m": beam.thickness, "EI": beam.EI, "rhoA": beam.rhoA}
    return Validation(freqs, cases, orders, hz_order, responses, settings,
                      time.perf_counter() - t_start)
