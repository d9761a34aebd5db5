"""Non-stationary statistics of the response: pseudo-excitation (PEM), covariance propagation
and Monte Carlo (REFERENCE.md §4; paper Fig. 9).

* :func:`pem` — for each spatial frequency n the vehicle is driven by the deterministic
  pseudo-inputs ``q̃_f = sqrt(G(n))·e^{i2πn·s(t)}`` and ``q̃_r = q̃_f·c(n)`` (c = e^{−i2πnL} for
  the exact delay, the Padé factor (1 − iπnL)/(1 + iπnL) for Eq. 14), and
  ``E[y²(t)] = ∫ |ỹ(n, t)|² dn``. Exact for any speed history, including a start from rest.
  ``|ỹ(n, t)|²`` read at f = n·v(t) is the evolutionary PSD.
* :func:`covariance` — the paper's own model: the filtered-white-noise road (Eq. 2) with the
  Padé rear wheel (Eq. 14) as a road subsystem interconnected with the half-car, and
  ``P_{k+1} = Φ·P_k·Φᵀ + Q_d`` with Φ, Q_d from Van Loan's block exponential per step.
* :func:`monte_carlo` — the ensemble RMS of simulated realisations with confidence bands.

Integration of the pseudo-excitation (PTIM-GL3, product form, per mode): with A = VΛV⁻¹,
each modal coordinate obeys ż = λz + β·m(t)·e^{iθ(t)}, θ = 2πn·s(t). Over a step the phase is
split into its secant part ω̄·τ, integrated exactly against e^{λ(Δt−τ)}, and a smooth remainder
g(τ) = m·e^{i(θ − θ_k − ω̄τ)} read at the three Gauss points and integrated exactly through its
quadratic interpolant (φ-functions). The homogeneous part is exact, so the step is limited only
by how fast the speed changes (remainder phase ≤ 2πn·|a|·Δt²/8), not by the oscillation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.optimize
import scipy.stats

from . import ptim
from .errors import ParameterError, SimulationError, check_choice, check_positive
from .motion import SpeedProfile
from .road import N0, N_C, class_value, filter_gain
from .vehicle import HalfCar

__all__ = [
    "RMSResult",
    "EvolutionarySpectrum",
    "frequency_grid",
    "pem",
    "stationary_rms",
    "road_subsystem",
    "covariance",
    "monte_carlo",
]

_SPECTRA = ("iso", "filtered")


# -- results ------------------------------------------------------------------------------------

@dataclass
class EvolutionarySpectrum:
    """Evolutionary spectrum of the outputs from PEM.

    ``density[name][i, k]`` is |ỹ(n_i, t_k)|²: the contribution to E[y²(t_k)] per unit spatial
    frequency (units of y² per cycle/m). :meth:`psd` maps it to temporal frequency.
    """

    n: np.ndarray
    weights: np.ndarray
    t: np.ndarray
    speed: np.ndarray
    density: dict

    def variance(self, name: str) -> np.ndarray:
        """E[y²(t)] = ∫ |ỹ|² dn (the quadrature used by :func:`pem`)."""
        return self.weights @ self.density[name]

    def psd(self, name: str, f) -> np.ndarray:
        """One-sided evolutionary PSD S_y(f, t) = |ỹ(f/v, t)|²/v(t) on a frequency grid (Hz).

        Returns (len f, len t); zero where v = 0 (all power then sits at f = 0) and where
        f/v lies outside the spatial band.
        """
        f = np.asarray(f, dtype=float)
        out = np.zeros((f.size, self.t.size))
        dens = self.density[name]
        for k, v in enumerate(self.speed):
            if v > 0:
                out[:, k] = np.interp(f / v, self.n, dens[:, k], left=0.0, right=0.0) / v
        return out


@dataclass
class RMSResult:
    """Time-varying RMS of named outputs.

    Attributes
    ----------
    t, speed : ndarray
        Times (s) and speed (m/s).
    rms : dict
        Output name → RMS(t).
    method, delay : str
    lower, upper : dict
        Confidence band of the RMS (Monte Carlo only).
    epsd : EvolutionarySpectrum, optional
        PEM only.
    info : dict
        Method details (grid, convergence estimate, runs, confidence …).
    """

    t: np.ndarray
    speed: np.ndarray
    rms: dict
    method: str
    delay: str
    lower: dict = field(default_factory=dict)
    upper: dict = field(default_factory=dict)
    epsd: EvolutionarySpectrum | None = None
    info: dict = field(default_factory=dict)

    def to_dict(self, max_points: int = 200) -> dict:
        """JSON-ready: the RMS on at most ``max_points`` evenly chosen time points."""
        idx = np.unique(np.linspace(0, self.t.size - 1, min(max_points, self.t.size))
                        .round().astype(int))
        d = {"t": self.t[idx].tolist(), "speed": self.speed[idx].tolist(),
             "rms": {k: v[idx].tolist() for k, v in self.rms.items()}}
        if self.lower:
            d["lower"] = {k: v[idx].tolist() for k, v in self.lower.items()}
            d["upper"] = {k: v[idx].tolist() for k, v in self.upper.items()}
        return d


# -- spectra and the spatial frequency grid -----------------------------------------------------

def _spectrum(kind: str, road_class: str, gain: str, n_c: float):
    check_choice("spectrum", kind, _SPECTRA)
    G0 = class_value(road_class)
    if kind == "iso":
        return lambda n: G0 * (n / N0) ** -2.0
    scale = 1.0 if check_choice("gain", gain, ("iso", "paper")) == "iso" else 1.0 / math.pi
    return lambda n: scale * G0 * N0**2 / (n * n + n_c * n_c)


def _default_band(kind: str):
    # "filtered": wide enough that a start from rest keeps its high spatial frequencies (at
    # 0.01 s the wheel hop sits at n ≈ 400 cycles/m)
    return (0.011, 11.0) if kind == "iso" else (1e-4, 2e4)


def _grid_steps(n_lo: float, n_hi: float, kappa: float, h_max: float) -> float:
    """Number of steps of the grid with spacing min(κ·n, h_max) over [n_lo, n_hi]."""
    n_c = min(h_max / kappa, n_hi)
    return math.log(max(n_c, n_lo) / n_lo) / kappa + max(n_hi - n_c, 0.0) / h_max


def frequency_grid(n_lo: float, n_hi: float, n_freq: int, h_max: float = math.inf):
    """Spatial frequencies (cycles/m) and Simpson weights for ∫ · dn over [n_lo, n_hi].

    Spacing h(n) = min(κ·n, h_max): logarithmic (relative step κ) where the modes need it,
    capped at ``h_max`` where the wheelbase ripple of period 1/L must be resolved. κ is chosen
    so that the grid has ``n_freq`` points (odd; Simpson's rule in the mapped variable
    u = ∫ dn/h).

    Returns
    -------
    n, weights : ndarray
    kappa : float
        The relative step achieved.
    """
    if not (isinstance(n_freq, int | np.integer) and n_freq >= 5):
        raise ParameterError("n_freq", n_freq, "an integer >= 5")
    n_freq = int(n_freq) | 1  # odd for Simpson
    steps = n_freq - 1
    kappa_max = 2.0
    if _grid_steps(n_lo, n_hi, kappa_max, h_max) > steps:
        need = math.ceil(_grid_steps(n_lo, n_hi, kappa_max, h_max)) + 1
        raise ParameterError("n_freq", n_freq, f">= {need | 1} to keep the spacing <= "
                             f"{h_max:.4g} cycles/m over {n_lo:g}-{n_hi:g} cycles/m")
    kappa = scipy.optimize.brentq(lambda k: _grid_steps(n_lo, n_hi, k, h_max) - steps,
                                  1e-7, kappa_max, xtol=1e-14)
    n_c = min(h_max / kappa, n_hi)
    u_c = math.log(max(n_c, n_lo) / n_lo) / kappa
    u = np.linspace(0.0, _grid_steps(n_lo, n_hi, kappa, h_max), n_freq)
    with np.errstate(invalid="ignore"):  # the linear branch is unused when h_max = inf
        n = np.where(u <= u_c, n_lo * np.exp(kappa * u), n_c + (u - u_c) * h_max)
    h = np.minimum(kappa * n, h_max)  # dn/du
    du = u[1] - u[0]
    simpson = np.ones(n_freq)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    return n, simpson * du / 3.0 * h, kappa


def _required_kappa(sys) -> float:
    """Four points per modal half-power bandwidth (2ζ in log frequency)."""
    lam = np.linalg.eigvals(np.asarray(sys.A))
    lam = lam[np.abs(lam) > 0]
    zeta = np.clip(-lam.real / np.abs(lam), 0.01, 1.0)
    return float(np.min(zeta)) / 2.0


# -- φ-functions --------------------------------------------------------------------------------

def _phi3(z):
    """φ_3(z) = (e^z − 1 − z − z²/2)/z³ = Σ_m z^m/(m + 3)! for complex z.

    |z| < 0.2: the series (Horner, 13 terms, truncation < 1e-19); otherwise the closed form,
    which loses at most about two digits to cancellation there.
    """
    z = np.asarray(z, dtype=complex)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (np.expm1(z) - z - 0.5 * z * z) / (z * z * z)
    small = np.abs(z) < 0.2
    if small.any():
        zs = z[small]
        acc = np.full(zs.shape, 1.0 / math.factorial(15), dtype=complex)
        for m in range(11, -1, -1):
            acc = acc * zs + 1.0 / math.factorial(m + 3)
        out[small] = acc
    return out


# -- the pseudo-excitation method ---------------------------------------------------------------

def _road_columns(sys):
    names = list(sys.input_labels)
    if "q_f" in names and "q_r" in names:
        return names.index("q_f"), names.index("q_r"), "displacement"
    if "q_f_dot" in names and "q_r_dot" in names:
        return names.index("q_f_dot"), names.index("q_r_dot"), "velocity"
    raise ParameterError("sys.inputs", names, "a system with inputs q_f, q_r or q_f_dot, q_r_dot")


def _output_rows(sys, outputs):
    labels = list(sys.output_labels)
    names = labels if outputs is None else list(outputs)
    for name in names:
        if name not in labels:
            raise ParameterError("outputs", name, "outputs of the system: " + ", ".join(labels))
    return names, [labels.index(n) for n in names]


def _check_motion(motion, t):
    if not isinstance(motion, SpeedProfile):
        raise ParameterError("motion", motion, "a ridebands SpeedProfile")
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise SimulationError("t", "grid", "increasing times, at least two")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(1.0, t[-1]):
        raise SimulationError("t", "uneven", "evenly spaced times")
    if float(motion.s(t[-1]) - motion.s(t[0])) <= 0:
        raise ParameterError("motion", repr(motion), "a speed history that moves within t")
    return t, dt


def pem(sys: control.StateSpace, road_class: str, motion: SpeedProfile, t, outputs=None,
        delay: str = "exact", n_freq: int | None = None, wheelbase: float | None = None,
        spectrum: str = "iso", band: tuple[float, float] | None = None, gain: str = "iso",
        n_c: float = N_C, keep_spectrum: bool = True) -> RMSResult:
    """Time-varying RMS and evolutionary spectrum by the pseudo-excitation method.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous system with road inputs ``q_f, q_r`` or ``q_f_dot, q_r_dot`` (any other
        inputs, e.g. actuator forces of an open loop, are zero).
    road_class : str
        ISO 8608 class.
    motion : SpeedProfile
        Speed history (t = 0 at s = 0).
    t : array_like
        Evenly spaced output times, s; also the integration step (a 10 ms step is enough for
        the paper's case to 1e-4, see docs/statistics.md).
    outputs : list of str, optional
        Outputs wanted (all by default).
    delay : {"exact", "pade"}
        Rear-wheel model.
    n_freq : int, optional
        Number of spatial frequencies (odd; see :func:`frequency_grid`). Too few to resolve
        the modes (4 points per half-power bandwidth) or the wheelbase ripple (8 per 1/L) is
        an error. Default: 401, or more where the system's damping needs it.
    wheelbase : float, optional
        L, m; Table 1's 2.8 m by default.
    spectrum : {"iso", "filtered"}
        ``"iso"``: G_d(n) of ISO 8608 on ``band`` (default 0.011–11 cycles/m, the band of
        :class:`ridebands.RoadProfile`). ``"filtered"``: the spectrum of the Eq. 2 road,
        G_d(n0)·n0²/(n² + n_c²) (× 1/π for ``gain="paper"``), on 1e-4–2e4 cycles/m.
    band : (float, float), optional
        Spatial band, cycles/m.
    keep_spectrum : bool
        Keep |ỹ(n, t)|² (the evolutionary spectrum) in the result.

    Returns
    -------
    RMSResult
        With ``epsd`` and ``info["convergence"]``: the largest relative change of the RMS when
        every other frequency is dropped (an estimate of the grid error, pessimistic).
    """
    t, dt = _check_motion(motion, t)
    check_choice("delay", delay, ("exact", "pade"))
    L = HalfCar().wheelbase if wheelbase is None else check_positive("wheelbase", wheelbase)
    G = _spectrum(spectrum, road_class, gain, n_c)
    n_lo, n_hi = _default_band(spectrum) if band is None else band
    n_lo, n_hi = check_positive("band[0]", n_lo), check_positive("band[1]", n_hi)
    if n_hi <= n_lo:
        raise ParameterError("band", band, "(n_lo, n_hi) with 0 < n_lo < n_hi cycles/m")
    h_max = 1.0 / (8.0 * L) if delay == "exact" else math.inf
    need = _required_kappa(sys)
    if n_freq is None:
        n_freq = max(401, (math.ceil(_grid_steps(n_lo, n_hi, need, h_max)) + 1) | 1)
    n, w, kappa = frequency_grid(n_lo, n_hi, n_freq, h_max)
    if kappa > need:
        required = (math.ceil(_grid_steps(n_lo, n_hi, need, h_max)) + 1) | 1
        raise ParameterError("n_freq", n_freq, f">= {required}"
                             f" to resolve the modes (relative step <= {need:.3f}) and the "
                             f"wheelbase ripple over {n_lo:g}-{n_hi:g} cycles/m")
    names, rows = _output_rows(sys, outputs)
    i_f, i_r, kind = _road_columns(sys)

    A = np.asarray(sys.A, dtype=float)
    B = np.asarray(sys.B, dtype=float)
    C = np.asarray(sys.C, dtype=float)[rows]
    D = np.asarray(sys.D, dtype=float)[rows]
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    if np.linalg.norm((V * lam) @ Vinv - A) > 1e-9 * np.linalg.norm(A):
        raise ParameterError("sys.A", "defective", "a diagonalisable system matrix")
    rear = np.exp(-2j * np.pi * n * L) if delay == "exact" else \
        (1 - 1j * np.pi * n * L) / (1 + 1j * np.pi * n * L)
    amp = np.sqrt(G(n))
    # input direction per frequency: b(n) = sqrt(G)·[1, c(n)] on the road columns
    bdir = (B[:, i_f][None, :] + B[:, i_r][None, :] * rear[:, None]) * amp[:, None]  # (N, n)
    ddir = (D[:, i_f][None, :] + D[:, i_r][None, :] * rear[:, None]) * amp[:, None]  # (N, p)
    if kind == "velocity":  # q̇ = i2πn·v·q: factor i2πn here, v(t) in the modulation m(t)
        bdir = bdir * (2j * np.pi * n)[:, None]
        ddir = ddir * (2j * np.pi * n)[:, None]
    beta = bdir @ Vinv.T  # (N, J) modal input of each frequency
    CV = C @ V  # (p, J)

    # distance along the step at the Gauss points, and its deviation from the secant
    tg = ptim.gauss_times(t)  # (K, 3)
    s = motion.s(t)
    sg = motion.s(tg)
    sig = 0.5 * (1.0 + ptim.GL3_NODES)
    ds = s[1:] - s[:-1]
    dev = sg - s[:-1, None] - sig[None, :] * ds[:, None]  # (K, 3)
    mod = motion.v(tg) if kind == "velocity" else np.ones_like(tg)
    Vand = np.linalg.inv(np.vander(sig, 3, increasing=True))  # samples -> σ^j coefficients
    K = t.size - 1
    J = lam.size
    N = n.size
    a = np.exp(lam * dt)
    # modal coordinates z (J, K+1, N): initial steady harmonic state, then the particular terms
    zk = np.empty((J, K + 1, N), dtype=complex)
    v0 = float(motion.v(t[0]))
    m0 = v0 if kind == "velocity" else 1.0
    zk[:, 0] = (m0 * beta / (2j * np.pi * n[:, None] * v0 - lam[None, :])).T
    block = max(1, int(1.5e5 // (N * J)))  # cache-sized blocks of steps
    for k0 in range(0, K, block):
        k1 = min(K, k0 + block)
        wbar = 2 * np.pi * n[None, :] * (ds[k0:k1, None] / dt)  # (b, N) secant frequency
        zz = (lam[:, None, None] - 1j * wbar[None]) * dt  # (J, b, N)
        g = mod[k0:k1, None, :] * np.exp(2j * np.pi * n[None, :, None] * dev[k0:k1, None, :])
        c0, c1, c2 = np.einsum("ji,bni->jbn", Vand, g)  # g(σ) ≈ c0 + c1·σ + c2·σ²
        # ∫_0^1 e^{z(1−σ)}(c0 + c1σ + c2σ²)dσ = c0φ1 + c1φ2 + 2c2φ3, written with φ3 alone
        u = c0 * zz + c1
        integ = c0 + 0.5 * u + (u * zz + 2.0 * c2) * _phi3(zz)
        theta1 = 2 * np.pi * n[None, :] * s[k0 + 1:k1 + 1, None]  # θ_{k+1}
        zk[:, k0 + 1:k1 + 1] = beta.T[:, None, :] * (dt * np.exp(1j * theta1))[None] * integ
    for j in range(J):  # z_{k+1} = a_j·z_k + p_k
        zk[j] = _lfilter(a[j], zk[j])
    theta = 2 * np.pi * n[None, :] * s[:, None]  # (K+1, N)
    m_grid = motion.v(t) if kind == "velocity" else np.ones_like(t)
    y = np.einsum("jkn,pj->pnk", zk, CV, optimize=True)
    if np.any(ddir != 0):  # direct feedthrough (tire loads in displacement form)
        y += ddir.T[:, :, None] * (np.exp(1j * theta) * m_grid[:, None]).T[None]
    dens = (y.real**2 + y.imag**2)  # (p, N, K+1)
    var = np.einsum("n,pnk->pk", w, dens)
    w_half, _ = _half_weights(n, kappa, h_max)
    var_half = np.einsum("n,pnk->pk", w_half, dens[:, ::2])
    scale = np.maximum(var.max(axis=1, keepdims=True), 1e-300)
    conv = float(np.max(np.abs(np.sqrt(var_half) - np.sqrt(var)) /
                        np.sqrt(np.maximum(var, 1e-6 * scale))))
    speed = motion.v(t)
    epsd = EvolutionarySpectrum(n, w, t, speed, {nm: dens[i] for i, nm in enumerate(names)}) \
        if keep_spectrum else None
    return RMSResult(t, speed, {nm: np.sqrt(np.maximum(var[i], 0.0)) for i, nm in enumerate(names)},
                     "pem", delay, epsd=epsd,
                     info={"n_freq": int(N), "band": [n_lo, n_hi], "spectrum": spectrum,
                           "gain": gain, "relative_step": kappa, "convergence": conv})


def _half_weights(n, kappa, h_max):
    """Quadrature weights on every other point of the grid (twice the step in the mapped
    variable), for the convergence estimate: Simpson when possible, else trapezoid."""
    sub = n[::2]
    m = sub.size
    h = np.minimum(kappa * sub, h_max)
    u = np.concatenate([[0.0], np.cumsum(np.diff(sub) * 2.0 / (h[1:] + h[:-1]))])
    du = u[-1] / (m - 1)
    if (m - 1) % 2 == 0:
        c = np.ones(m)
        c[1:-1:2], c[2:-1:2] = 4.0, 2.0
        return c * du / 3.0 * h, sub
    c = np.ones(m)
    c[0] = c[-1] = 0.5
    return c * du * h, sub


def _lfilter(a: complex, x: np.ndarray) -> np.ndarray:
    """y_k = a·y_{k−1} + x_k along axis 0 (x_0 is the initial value)."""
    import scipy.signal

    return scipy.signal.lfilter([1.0], [1.0, -a], x, axis=0)


def stationary_rms(sys: control.StateSpace, road_class: str, v: float, outputs=None,
                   delay: str = "exact", wheelbase: float | None = None,
                   spectrum: str = "iso", band=None, gain: str = "iso", n_c: float = N_C,
                   points: int = 200001) -> dict:
    """Stationary RMS at constant speed from the frequency response (the reference for PEM).

    ``E[y²] = ∫ |H_f(j2πnv) + H_r(j2πnv)·c(n)|²·G(n) dn`` evaluated with python-control's
    ``frequency_response`` on a very fine logarithmic grid (trapezoid in log n).
    """
    v = check_positive("v", v)
    L = HalfCar().wheelbase if wheelbase is None else wheelbase
    G = _spectrum(spectrum, road_class, gain, n_c)
    n_lo, n_hi = _default_band(spectrum) if band is None else band
    names, rows = _output_rows(sys, outputs)
    i_f, i_r, kind = _road_columns(sys)
    n = np.geomspace(n_lo, n_hi, points)
    resp = control.frequency_response(sys, 2 * np.pi * n * v)
    H = np.asarray(resp.complex)  # (p, m, len)
    rear = np.exp(-2j * np.pi * n * L) if delay == "exact" else \
        (1 - 1j * np.pi * n * L) / (1 + 1j * np.pi * n * L)
    fac = (2j * np.pi * n * v) if kind == "velocity" else 1.0
    out = {}
    for name, r in zip(names, rows, strict=True):
        Y = (H[r, i_f] + H[r, i_r] * rear) * fac
        integrand = np.abs(Y) ** 2 * G(n) * n  # d(log n)
        out[name] = float(np.sqrt(np.trapezoid(integrand, np.log(n))))
    return out


# -- covariance propagation of the paper's model ------------------------------------------------

def road_subsystem(v: float, road_class: str = "C", wheelbase: float = 2.8, gain: str = "iso",
                   n_c: float = N_C) -> control.StateSpace:
    """Eq. 2 (front) and Eq. 14 (Padé rear) at a frozen speed as one StateSpace.

    States ``q_f, q_r``; input ``w`` (unit-intensity white noise); outputs ``q_f, q_r``:
    q̇_f = −α·q_f + K·w, q̇_r = −(2v/L)·q_r − q̇_f + (2v/L)·q_f, α = 2π·n_c·v.
    """
    v = check_positive("v", v, allow_zero=True)
    alpha = 2 * np.pi * n_c * v
    K = float(filter_gain(v, road_class, gain))
    r = 2 * v / wheelbase
    A = np.array([[-alpha, 0.0], [alpha + r, -r]])
    B = np.array([[K], [-K]])
    return control.ss(A, B, np.eye(2), np.zeros((2, 1)), states=["q_f", "q_r"], inputs=["w"],
                      outputs=["q_f", "q_r"], name="road")


def _van_loan(A, BBt, dt):
    """Φ = e^{AΔt} and Q_d = ∫ e^{Aτ}BBᵀe^{Aᵀτ}dτ from expm([[−A, BBᵀ], [0, Aᵀ]]Δt) (stacked)."""
    n = A.shape[-1]
    M = np.zeros(A.shape[:-2] + (2 * n, 2 * n))
    M[..., :n, :n] = -A
    M[..., :n, n:] = BBt
    M[..., n:, n:] = np.swapaxes(A, -1, -2)
    E = ptim.expm_2n(M, dt)
    Phi = np.swapaxes(E[..., n:, n:], -1, -2)
    return Phi, Phi @ E[..., :n, n:]


def covariance(car: HalfCar | None, road_class: str, motion: SpeedProfile, t, outputs=None,
               gain: str = "iso", n_c: float = N_C, sys: control.StateSpace | None = None
               ) -> RMSResult:
    """Exact RMS(t) of the paper's model by Lyapunov (covariance) propagation.

    The road subsystem (:func:`road_subsystem`) is interconnected with the half-car
    (``sys``, displacement inputs q_f, q_r; :func:`ridebands.half_car_model` of ``car`` by
    default) with ``control.interconnect``; per step the speed is frozen at the step midpoint
    and Φ, Q_d come from Van Loan's block exponential — exact for that piecewise-constant speed,
    second order in the speed change within a step. The start is the stationary state of the
    road (in distance) with the vehicle at rest on it (equilibrium), or the stationary state
    of the whole system when v(0) > 0.
    """
    from .vehicle import half_car_model

    t, dt = _check_motion(motion, t)
    car = HalfCar() if car is None else car
    sys = half_car_model(car) if sys is None else sys
    if not {"q_f", "q_r"} <= set(sys.input_labels):
        raise ParameterError("sys.inputs", sys.input_labels, "displacement inputs q_f, q_r")
    names, _ = _output_rows(sys, outputs)
    L = car.wheelbase

    def closed(v):
        road = road_subsystem(v, road_class, L, gain, n_c)
        return control.interconnect([road, sys], inputs=["w"], outputs=names,
                                    name="road+car", check_unused=False)

    base = closed(1.0)
    # the road part is linear in (v, sqrt(v)): A(v) = A0 + v·A1, B(v) = sqrt(v)·B1
    A0 = np.asarray(closed(0.0).A)
    A1 = np.asarray(base.A) - A0
    B1 = np.asarray(base.B)
    Cy = np.asarray(base.C)
    vm = motion.v(0.5 * (t[1:] + t[:-1]))
    As = A0[None] + vm[:, None, None] * A1[None]
    BBt = vm[:, None, None] * (B1 @ B1.T)[None]
    Phi, Qd = _van_loan(As, BBt, dt)
    P = _initial_covariance(base, A0, A1, B1, float(motion.v(t[0])), road_class, L, gain, n_c,
                            sys)
    var = np.empty((len(names), t.size))
    var[:, 0] = np.einsum("pi,ij,pj->p", Cy, P, Cy)
    for k in range(t.size - 1):
        P = Phi[k] @ P @ Phi[k].T + Qd[k]
        P = 0.5 * (P + P.T)
        var[:, k + 1] = np.einsum("pi,ij,pj->p", Cy, P, Cy)
    return RMSResult(t, motion.v(t), {nm: np.sqrt(np.maximum(var[i], 0.0))
                                      for i, nm in enumerate(names)},
                     "covariance", "pade", info={"gain": gain, "states": base.state_labels})


def _initial_covariance(base, A0, A1, B1, v0, road_class, L, gain, n_c, sys):
    labels = list(base.state_labels)
    road_idx = [i for i, s in enumerate(labels) if s.startswith("road")]
    car_idx = [i for i, s in enumerate(labels) if not s.startswith("road")]
    if v0 > 0:  # stationary state of the whole system at the initial speed
        A = A0 + v0 * A1
        return control.lyap(A, v0 * B1 @ B1.T)
    # at rest: the road states have their stationary law in distance (the v = 1 system), the car
    # stands on the road in equilibrium
    road1 = road_subsystem(1.0, road_class, L, gain, n_c)
    S = control.lyap(np.asarray(road1.A), np.asarray(road1.B) @ np.asarray(road1.B).T)
    Acar, Bcar = np.asarray(sys.A), np.asarray(sys.B)
    cols = [list(sys.input_labels).index("q_f"), list(sys.input_labels).index("q_r")]
    Tcar = -np.linalg.solve(Acar, Bcar[:, cols])
    T = np.zeros((len(labels), 2))
    T[road_idx, :] = np.eye(2)
    T[car_idx, :] = Tcar
    return T @ S @ T.T


# -- Monte Carlo --------------------------------------------------------------------------------

def monte_carlo(sys: control.StateSpace, scenario, n_runs: int, seed: int | None = None,
                outputs=None, confidence: float = 0.99, progress: bool = True,
                method: str = "linear") -> RMSResult:
    """Ensemble RMS(t) of ``n_runs`` ISO 8608 road realisations, with a confidence band.

    Built on :func:`ridebands.simulate_ensemble` (batched PTIM). The band for the RMS comes
    from the χ² law of the mean of y² over N Gaussian samples:
    RMS·sqrt(N/χ²_{N, 1−α/2}) … RMS·sqrt(N/χ²_{N, α/2}).
    """
    from .simulate import simulate_ensemble

    if not (isinstance(n_runs, int | np.integer) and n_runs >= 2):
        raise ParameterError("n_runs", n_runs, "an integer >= 2")
    if not 0 < confidence < 1:
        raise ParameterError("confidence", confidence, "a probability in (0, 1)")
    names, _ = _output_rows(sys, outputs)
    r = simulate_ensemble(sys, scenario, int(n_runs), outputs=names, seed=seed,
                          progress=progress, method=method)
    ms = np.mean(r.outputs**2, axis=1)  # (p, T)
    N = int(n_runs)
    lo_q, hi_q = scipy.stats.chi2.ppf([(1 + confidence) / 2, (1 - confidence) / 2], N)
    t = np.asarray(r.time)
    rms = {nm: np.sqrt(ms[i]) for i, nm in enumerate(names)}
    return RMSResult(t, scenario.motion.v(t), rms, "montecarlo", scenario.delay,
                     lower={nm: rms[nm] * math.sqrt(N / lo_q) for nm in names},
                     upper={nm: rms[nm] * math.sqrt(N / hi_q) for nm in names},
                     info={"n_runs": N, "confidence": confidence,
                           "seed": scenario.seed if seed is None else seed})


def weighted_system(sys: control.StateSpace, output: str, weighting: str,
                    factor: float = 1.0) -> control.StateSpace:
    """``sys`` followed by the ISO 2631-1 weighting ``weighting`` on ``output``: a StateSpace
    with the road inputs of ``sys`` and the single output ``"<output>_w"`` (× ``factor``)."""
    from .comfort import weighting as iso_weighting

    names, _ = _output_rows(sys, [output])
    W = control.ss(iso_weighting(weighting) * factor)
    W = control.ss(W.A, W.B, W.C, W.D, inputs=[output], outputs=[f"{output}_w"],
                   name=f"{weighting}")
    road = [n for n in sys.input_labels if n in ("q_f", "q_r", "q_f_dot", "q_r_dot")]
    return control.interconnect([sys, W], inputs=road, outputs=[f"{output}_w"],
                                name=f"{sys.name}_{weighting}", check_unused=False)


def weighted_rms(sys: control.StateSpace, output: str, weighting: str, road_class: str,
                 motion: SpeedProfile, t, factor: float = 1.0, **pem_options) -> dict:
    """Exact ISO-weighted RMS of ``output`` over a speed history, by PEM on the system with
    the weighting filter in series (no stationarity assumption).

    Returns ``{"t", "rms_t"}`` (RMS(t) of the weighted signal) and ``"overall"``: the RMS
    over the whole run, sqrt(mean_t E[a_w²(t)]) — the ensemble a_w of the manoeuvre.
    """
    ws = weighted_system(sys, output, weighting, factor)
    r = pem(ws, road_class, motion, t, [f"{output}_w"], keep_spectrum=False, **pem_options)
    y = r.rms[f"{output}_w"]
    return {"t": r.t, "rms_t": y, "overall": float(np.sqrt(np.mean(y**2)))}
