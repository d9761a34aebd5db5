"""The PEM kernel as it was before #17's last round (commit a4ab108), kept only so that the
benchmarks time the previous code path beside the new one in one process (benchmarks/README.md).
Not part of the package; it uses the package's own set-up helpers."""

import math

import numpy as np

from ridebands import ptim
from ridebands.checks import check_choice, check_int, check_memory
from ridebands.errors import ParameterError
from ridebands.stochastic import (
    EvolutionarySpectrum,
    RMSResult,
    _check_times,
    _directions,
    _grid_steps,
    _half_weights,
    _required_kappa,
    _setup,
    frequency_grid,
)


def _phi3(z, ez=None):
    """φ_3(z) = (e^z − 1 − z − z²/2)/z³ = Σ_m z^m/(m + 3)! for complex z.

    abs(z) < 0.2: the series (Horner, 13 terms, truncation < 1e-19); otherwise the closed form,
    which loses at most about two digits to cancellation there. ``ez``: e^z when the caller
    has it (PEM forms it as a product of a per-mode and a per-frequency factor, one complex
    exponential per mode and one per frequency instead of one per pair).
    """
    z = np.asarray(z, dtype=complex)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        em1 = np.expm1(z) if ez is None else ez - 1.0
        out = (em1 - z - 0.5 * z * z) / (z * z * z)
    small = np.abs(z) < 0.2
    if small.any():
        zs = z[small]
        acc = np.full(zs.shape, 1.0 / math.factorial(15), dtype=complex)
        for m in range(11, -1, -1):
            acc = acc * zs + 1.0 / math.factorial(m + 3)
        out[small] = acc
    return out


def harmonic_modal_response(lam, beta, n, motion, timepts, *,
                            velocity: bool = False) -> np.ndarray:
    """The code of ridebands 0.2 before this round (a4ab108)."""
    t = np.asarray(timepts, dtype=float)
    lam = np.asarray(lam, dtype=complex)
    beta = np.asarray(beta, dtype=complex)
    n = np.asarray(n, dtype=float)
    J, N, K = lam.size, n.size, t.size - 1
    dts = np.diff(t)
    # distance along the step at the Gauss points, and its deviation from the secant
    tg = t[:-1, None] + 0.5 * dts[:, None] * (1.0 + ptim.GL3_NODES)[None, :]  # (K, 3)
    s = motion.s(t)
    sg = motion.s(tg)
    sig = 0.5 * (1.0 + ptim.GL3_NODES)
    ds = s[1:] - s[:-1]
    dev = sg - s[:-1, None] - sig[None, :] * ds[:, None]  # (K, 3)
    mod = motion.v(tg) if velocity else np.ones_like(tg)
    Vand = np.linalg.inv(np.vander(sig, 3, increasing=True))  # samples -> σ^j coefficients
    z = np.empty((J, K + 1, N), dtype=complex)
    v0 = float(motion.v(t[0]))
    w0 = 2 * np.pi * n[:, None] * v0  # (N, 1)
    den = 1j * w0 - lam[None, :]  # (N, J)
    with np.errstate(divide="ignore", invalid="ignore"):
        start = (v0 if velocity else 1.0) * beta / den
    if velocity:  # λ = 0: the v → 0 limit of v·β/(i2πnv)
        zero = np.abs(lam) <= 1e-9 * max(float(np.max(np.abs(lam), initial=0.0)), 1e-300)
        start[:, zero] = beta[:, zero] / (2j * np.pi * n[:, None])
    z[:, 0] = (start * np.exp(2j * np.pi * n * s[0])[:, None]).T
    block = max(1, int(1.5e5 // (N * J)))  # cache-sized blocks of steps
    for k0 in range(0, K, block):
        k1 = min(K, k0 + block)
        dt = dts[k0:k1, None]  # (b, 1)
        wbar = 2 * np.pi * n[None, :] * (ds[k0:k1, None] / dt)  # (b, N) secant frequency
        zz = (lam[:, None, None] - 1j * wbar[None]) * dt[None]  # (J, b, N)
        # e^{zz} = e^{λ·Δt}·e^{−i·w̄·Δt}: the phase factor shared by every mode
        ez = np.exp(lam[:, None, None] * dt[None]) * np.exp(-1j * wbar * dt)[None]
        g = mod[k0:k1, None, :] * np.exp(2j * np.pi * n[None, :, None] * dev[k0:k1, None, :])
        c0, c1, c2 = np.einsum("ji,bni->jbn", Vand, g)  # g(σ) ≈ c0 + c1·σ + c2·σ²
        # ∫_0^1 e^{z(1−σ)}(c0 + c1σ + c2σ²)dσ = c0φ1 + c1φ2 + 2c2φ3, written with φ3 alone
        u = c0 * zz + c1
        integ = c0 + 0.5 * u + (u * zz + 2.0 * c2) * _phi3(zz, ez)
        theta1 = 2 * np.pi * n[None, :] * s[k0 + 1:k1 + 1, None]  # θ_{k+1}
        z[:, k0 + 1:k1 + 1] = beta.T[:, None, :] * (dt * np.exp(1j * theta1))[None] * integ
    # z_{k+1} = a_j·z_k + p_k: one step for every mode and frequency at once (a J × N
    # product a step costs less than one lfilter per mode along the strided time axis)
    a = np.exp(lam[:, None] * dts[None, :])  # (J, K)
    for k in range(K):
        z[:, k + 1] += a[:, k, None] * z[:, k]
    return z


def pem_before(sys, road, motion, timepts, *, outputs=None,
        wheels=None, delay="exact", n_freq: int | None = None,
        keep_spectrum: bool = True):
    """The code of ridebands 0.2 before this round (a4ab108)."""
    road, wheels, names, rows, cols, kind = _setup(sys, road, wheels, outputs)
    t = _check_times(motion, timepts)
    check_choice("delay", delay, ("exact", "pade"))
    n_lo, n_hi = road.band
    L = wheels.wheelbase
    h_max = 1.0 / (8.0 * L) if (delay == "exact" and L > 0) else math.inf
    A = np.asarray(sys.A, dtype=float)
    need = _required_kappa(A)
    required = (math.ceil(_grid_steps(n_lo, n_hi, need, h_max)) + 1) | 1
    n_freq = max(401, required) if n_freq is None else check_int("n_freq", n_freq, minimum=5)
    n, w, kappa = frequency_grid(n_lo, n_hi, n_freq, h_max)
    if kappa > need * (1 + 1e-9):
        raise ParameterError("n_freq", n_freq, f">= {required} to resolve the modes (relative "
                             f"step <= {need:.3f}) and the wheelbase ripple over "
                             f"{n_lo:g}-{n_hi:g} cycles/m")
    B = np.asarray(sys.B, dtype=float)
    C = np.asarray(sys.C, dtype=float)[rows]
    D = np.asarray(sys.D, dtype=float)[rows]
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    if np.linalg.norm((V * lam) @ Vinv - A) > 1e-9 * np.linalg.norm(A):
        raise ParameterError("sys.A", "defective", "a diagonalisable system matrix")
    # the modal responses are formed a block of frequencies at a time (each frequency is
    # independent): at most ~128 MB of them, whatever the model and the grid
    nb = max(1, min(n.size, int(1.28e8 // (16.0 * lam.size * t.size))))
    check_memory("pem", 16.0 * lam.size * nb * t.size + 24.0 * len(names) * n.size * t.size,
                 "ask for fewer times or outputs")
    bdir, ddir = _directions(B, D, cols, kind, road, wheels, n, delay)
    CV = C @ V  # (p, J)
    theta = 2 * np.pi * n[None, :] * motion.s(t)[:, None]  # (K+1, N)
    m_grid = motion.v(t) if kind == "velocity" else np.ones_like(t)
    dens = np.zeros((len(names), n.size, t.size))
    for c in range(bdir.shape[0]):
        beta = bdir[c] @ Vinv.T  # (N, J) modal input of each frequency
        if not np.any(beta) and not np.any(ddir[c]):
            continue
        for i0 in range(0, n.size, nb):
            sl = slice(i0, min(n.size, i0 + nb))
            z = harmonic_modal_response(lam, beta[sl], n[sl], motion, t,
                                        velocity=kind == "velocity")
            y = np.einsum("jkn,pj->pnk", z, CV, optimize=True)
            del z
            if np.any(ddir[c] != 0):  # direct feedthrough (tire loads in displacement form)
                y += ddir[c][sl].T[:, :, None] * (np.exp(1j * theta[:, sl])
                                                  * m_grid[:, None]).T[None]
            dens[:, sl] += y.real**2 + y.imag**2
    var = np.einsum("n,pnk->pk", w, dens)
    w_half = _half_weights(n, kappa, h_max)
    var_half = np.einsum("n,pnk->pk", w_half, dens[:, ::2])
    scale = np.maximum(var.max(axis=1, keepdims=True), 1e-300)
    conv = float(np.max(np.abs(np.sqrt(var_half) - np.sqrt(var)) /
                        np.sqrt(np.maximum(var, 1e-6 * scale))))
    speed = motion.v(t)
    epsd = EvolutionarySpectrum(n, w, t, speed, {nm: dens[i] for i, nm in enumerate(names)}) \
        if keep_spectrum else None
    return RMSResult(t, speed, {nm: np.sqrt(np.maximum(var[i], 0.0)) for i, nm in enumerate(names)},
                     "pem", delay, epsd=epsd,
                     info={"n_freq": int(n.size), "band": [n_lo, n_hi], "road": road.to_dict(),
                           "relative_step": kappa, "convergence": conv,
                           "start": "steady state at the first speed"})
