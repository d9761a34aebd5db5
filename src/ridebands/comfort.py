"""ISO 2631-1:1997 whole-body vibration: frequency weightings (Annex A) and comfort metrics.

Each weighting is the product of a band limit (high-pass f1, low-pass f2, both second-order
Butterworth), an acceleration–velocity transition (f3, f4, Q4) and an upward step
(f5, Q5, f6, Q6), with p = j2πf (docs/reference.md §6):

    H_h = 1/(1 + √2·ω1/p + (ω1/p)²)        H_l = 1/(1 + √2·p/ω2 + (p/ω2)²)
    H_t = (1 + p/ω3)/(1 + p/(Q4ω4) + (p/ω4)²)
    H_s = (1 + p/(Q5ω5) + (p/ω5)²)/(1 + p/(Q6ω6) + (p/ω6)²)·(ω5/ω6)²

:func:`weighting` returns it as a ``control.TransferFunction``; :func:`weight` applies it to a
sampled signal. Metrics: weighted RMS a_w, running RMS (τ = 1 s) and its maximum MTVV, VDV,
crest factor, and the comfort reactions of Annex C.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.signal

from .checks import check_finite_array, check_positive
from .errors import ParameterError, ParameterTypeError

__all__ = [
    "WEIGHTINGS",
    "PITCH_SEAT_FACTOR",
    "ROLL_SEAT_FACTOR",
    "seat_axes",
    "point_vibration_total",
    "weighting_zpk",
    "weighting",
    "weighting_magnitude",
    "weight",
    "a_w",
    "running_rms",
    "mtvv",
    "vdv",
    "crest_factor",
    "comfort_reaction",
    "metrics",
]

#: Annex A parameters: f1, f2, f3, f4, Q4, f5, Q5, f6, Q6 (Hz; None: that stage absent)
WEIGHTINGS = {
    "Wk": (0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
    "Wd": (0.4, 100.0, 2.0, 2.0, 0.63, None, None, None, None),
    "We": (0.4, 100.0, 1.0, 1.0, 0.63, None, None, None, None),
    "Wf": (0.08, 0.63, math.inf, 0.25, 0.86, 0.0625, 0.80, 0.1, 0.80),
}
PITCH_SEAT_FACTOR = 0.40  #: m/rad, ry: multiplying We-weighted pitch acceleration on a seat
ROLL_SEAT_FACTOR = 0.63  #: m/rad, rx: multiplying We-weighted roll acceleration on a seat

#: the comfort axes of each vehicle kind at the body centre: (output, weighting, factor)
_SEAT_AXES = {
    "quarter": [("z_s_ddot", "Wk", 1.0)],
    "half": [("z_c_ddot", "Wk", 1.0), ("phi_c_ddot", "We", PITCH_SEAT_FACTOR)],
    "full": [("z_c_ddot", "Wk", 1.0), ("phi_c_ddot", "We", PITCH_SEAT_FACTOR),
             ("theta_c_ddot", "We", ROLL_SEAT_FACTOR)],
}


def seat_axes(vehicle) -> list[tuple[str, str, float]]:
    """The ISO 2631-1 (§8.2) comfort axes of a vehicle at the body centre: vertical z̈ with Wk
    (k = 1), pitch with We × 0.40 m/rad (ry), roll with We × 0.63 m/rad (rx).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar, FullCar or str
        A vehicle or its kind ("quarter", "half", "full").

    Returns
    -------
    list of (output, weighting, factor)

    Examples
    --------
    >>> seat_axes("half")
    [('z_c_ddot', 'Wk', 1.0), ('phi_c_ddot', 'We', 0.4)]
    """
    kind = vehicle if isinstance(vehicle, str) else getattr(vehicle, "kind", None)
    if kind not in _SEAT_AXES:
        raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar, FullCar or one "
                                 "of 'quarter', 'half', 'full'")
    return list(_SEAT_AXES[kind])


def point_vibration_total(a_w) -> float:
    """a_v = sqrt(Σ a_wi²) of axis values already multiplied by their factors k_i (m/s²).

    Parameters
    ----------
    a_w : iterable of float
        k_i·a_wi of every axis.

    Examples
    --------
    >>> point_vibration_total([0.3, 0.4])
    0.5
    """
    vals = [check_positive("a_w", v, allow_zero=True) for v in a_w]
    return float(math.sqrt(sum(v * v for v in vals)))

_REACTIONS = [  # Annex C: overlapping ranges, m/s²
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
]


def _check_name(name: str) -> tuple:
    if name not in WEIGHTINGS:
        raise ParameterError("weighting", name, "one of " + ", ".join(WEIGHTINGS))
    return WEIGHTINGS[name]


def _quad_roots(w: float, q: float) -> np.ndarray:
    """Roots of s² + (w/q)·s + w²."""
    return np.roots([1.0, w / q, w * w])


def weighting_zpk(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    """Analog zeros, poles (rad/s) and gain of weighting ``name``, stage by stage.

    Parameters
    ----------
    name : {"Wk", "Wd", "We", "Wf"}
        The ISO 2631-1 weighting.

    Examples
    --------
    >>> z, p, k = weighting_zpk("We")
    >>> len(z), len(p)
    (3, 6)
    """
    f1, f2, f3, f4, q4, f5, q5, f6, q6 = _check_name(name)
    w1, w2, w4 = 2 * math.pi * f1, 2 * math.pi * f2, 2 * math.pi * f4
    q_b = 1 / math.sqrt(2)  # Butterworth band limits
    zeros = [0.0, 0.0]  # high-pass s²/(s² + √2ω1 s + ω1²)
    poles = [*_quad_roots(w1, q_b), *_quad_roots(w2, q_b), *_quad_roots(w4, q4)]
    gain = w2 * w2 * w4 * w4  # low-pass ω2²/(…), transition ω4²/(…)
    if math.isfinite(f3):  # (1 + s/ω3) = (s + ω3)/ω3
        w3 = 2 * math.pi * f3
        zeros.append(-w3)
        gain /= w3
    if f5 is not None:  # step: (s² + ω5/Q5 s + ω5²)/(s² + ω6/Q6 s + ω6²)
        zeros += list(_quad_roots(2 * math.pi * f5, q5))
        poles += list(_quad_roots(2 * math.pi * f6, q6))
    return np.array(zeros, dtype=complex), np.array(poles, dtype=complex), gain


def weighting(name: str) -> control.TransferFunction:
    """ISO 2631-1 weighting ``name`` ("Wk", "Wd", "We", "Wf") as a continuous TransferFunction.

    Input and output in the same units (acceleration); ``weighting("Wk")(2j*pi*f)`` is the
    weighting factor at f Hz.

    Parameters
    ----------
    name : {"Wk", "Wd", "We", "Wf"}
        The ISO 2631-1 weighting.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(abs(weighting("Wk")(2j * np.pi * 6.3))), 2)   # ISO Table 3: 1.05 at 6.3 Hz
    1.05
    """
    z, p, k = weighting_zpk(name)
    return control.zpk(z, p, k, name=name)


def weighting_magnitude(name: str, f) -> np.ndarray:
    """abs(W(j2πf)) of ``name`` at frequencies ``f`` (Hz).

    Parameters
    ----------
    name : {"Wk", "Wd", "We", "Wf"}
        The ISO 2631-1 weighting.
    f : array_like
        Frequencies, Hz.

    Examples
    --------
    >>> [round(float(w), 3) for w in weighting_magnitude("Wk", [1.0, 8.0])]
    [0.482, 1.036]
    """
    f = check_finite_array("f", f)
    if np.any(f < 0):
        raise ParameterError("f", float(f.min()), "frequencies >= 0 Hz")
    return np.abs(weighting(name)(2j * np.pi * f))


def _check_signal(x, fs, batch: bool = False, field: str = "signal"
                  ) -> tuple[np.ndarray, float]:
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(field, x, "samples (real numbers)") from None
    fs = check_positive("fs", fs)
    if (x.ndim != 1 and not (batch and x.ndim >= 1)) or x.shape[-1] < 2:
        raise ParameterError(field, f"shape {x.shape}", "a 1-D signal of at least 2 samples"
                             + (" (or signals along the last axis)" if batch else ""))
    if not np.all(np.isfinite(x)):
        raise ParameterError(field, "NaN or inf", "finite samples")
    return x, fs


def weight(signal, fs: float, name: str = "Wk") -> np.ndarray:
    """Apply weighting ``name`` to a signal sampled at ``fs`` Hz (causal, zero initial state).

    Digital form: the signal is upsampled (polyphase FIR, ``scipy.signal.resample_poly``) to at
    least 4 kHz, filtered by the bilinear transform of the analog weighting as second-order
    sections, and brought back to ``fs``. Its magnitude matches the analog within 2 % over
    0.5–80 Hz for fs >= 500 Hz (tested); the upsampling keeps the bilinear frequency warping
    below 0.1 % there. Several signals can be weighted at once along the last axis.

    Parameters
    ----------
    signal : array_like (..., N)
        Acceleration samples.
    fs : float
        Sampling rate, Hz.
    name : {"Wk", "Wd", "We", "Wf"}

    Returns
    -------
    ndarray, shaped like ``signal``

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 10, 1e-3)
    >>> y = weight(np.sin(2 * np.pi * 1.0 * t), 1000.0, "Wk")
    >>> round(float(np.abs(y[5000:]).max()), 2)   # abs(Wk) at 1 Hz
    0.48
    """
    x, fs = _check_signal(signal, fs, batch=True)
    z, p, k = weighting_zpk(name)
    up = max(1, math.ceil(4000.0 / fs))
    fs_int = fs * up
    zd, pd, kd = scipy.signal.bilinear_zpk(z, p, k, fs_int)
    sos = scipy.signal.zpk2sos(zd, pd, kd)
    xu = scipy.signal.resample_poly(x, up, 1, axis=-1) if up > 1 else x
    yu = scipy.signal.sosfilt(sos, xu, axis=-1)
    return scipy.signal.resample_poly(yu, 1, up, axis=-1)[..., : x.shape[-1]] if up > 1 else yu


def a_w(signal, fs: float, name: str | None = "Wk", factor: float = 1.0) -> float:
    """Frequency-weighted RMS (m/s²): RMS of ``weight(signal)`` times ``factor``
    (``name=None``: the signal is already weighted).

    Parameters
    ----------
    signal : array_like
        Acceleration, m/s² (or rad/s² for the rotational axes), uniformly sampled.
    fs : float
        Sampling rate, Hz.
    name : {"Wk", "Wd", "We", "Wf"} or None
        The ISO 2631-1 weighting, or None for a signal that is already weighted.
    factor : float
        Multiplying factor k of ISO 2631-1 §8.2 (e.g. 0.40 m/rad for seat pitch).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 20, 1e-3)
    >>> round(a_w(np.sin(2 * np.pi * 6.3 * t), 1000.0), 3)   # abs(Wk(6.3 Hz))/√2
    0.745
    """
    x, fs = _check_signal(signal, fs)
    factor = check_positive("factor", factor)
    y = weight(x, fs, name) if name else x
    return float(factor * np.sqrt(np.mean(y**2)))


def running_rms(weighted, fs: float, tau: float = 1.0) -> np.ndarray:
    """ISO 2631-1 running RMS with linear integration over the last ``tau`` s (§6.3.1).

    Parameters
    ----------
    weighted : array_like
        The frequency-weighted acceleration, m/s², uniformly sampled.
    fs : float
        Sampling rate, Hz.
    tau : float
        Integration time, s (1 s in the standard).

    Examples
    --------
    >>> import numpy as np
    >>> r = running_rms(np.ones(3000), 1000.0)
    >>> round(float(r[-1]), 6), round(float(r[499]), 3)
    (1.0, 0.707)
    """
    y, fs = _check_signal(weighted, fs)
    n = max(1, int(round(check_positive("tau", tau) * fs)))
    c = np.concatenate([[0.0], np.cumsum(y * y)])
    k = np.arange(1, y.size + 1)
    lo = np.maximum(k - n, 0)
    return np.sqrt((c[k] - c[lo]) / n)


def mtvv(weighted, fs: float, tau: float = 1.0) -> float:
    """Maximum transient vibration value: the maximum of the running RMS (m/s²).

    Parameters
    ----------
    weighted : array_like
        The frequency-weighted acceleration, m/s², uniformly sampled.
    fs : float
        Sampling rate, Hz.
    tau : float
        Integration time of the running RMS, s.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.zeros(5000); x[2000:2500] = 2.0
    >>> round(mtvv(x, 1000.0), 3)   # 0.5 s of 2 m/s² in a 1 s window
    1.414
    """
    return float(np.max(running_rms(weighted, fs, tau)))


def vdv(weighted, fs: float) -> float:
    """Vibration dose value (∫ a_w⁴ dt)^¼, m/s^1.75.

    Parameters
    ----------
    weighted : array_like
        The frequency-weighted acceleration, m/s², uniformly sampled.
    fs : float
        Sampling rate, Hz.

    Examples
    --------
    >>> import numpy as np
    >>> round(vdv(np.ones(16000), 1000.0), 3)   # (16 s × 1)^¼
    2.0
    """
    y, fs = _check_signal(weighted, fs)
    return float((np.sum(y**4) / fs) ** 0.25)


def crest_factor(weighted) -> float:
    """Peak abs(a_w) over its RMS.

    Parameters
    ----------
    weighted : array_like
        The frequency-weighted acceleration, m/s², uniformly sampled.

    Examples
    --------
    >>> import numpy as np
    >>> round(crest_factor(np.sin(np.linspace(0, 20 * np.pi, 10001))), 3)
    1.414
    """
    y, _ = _check_signal(weighted, 1.0, field="weighted")
    rms = float(np.sqrt(np.mean(y**2)))
    if rms == 0:
        raise ParameterError("weighted", "all zero", "a signal that is not zero everywhere "
                             "(its crest factor, peak/RMS, is 0/0)")
    return float(np.max(np.abs(y)) / rms)


def comfort_reaction(aw: float) -> list[str]:
    """Annex C reactions whose range holds ``aw`` (m/s²); the ranges overlap, so one or two.

    Parameters
    ----------
    aw : float
        Overall weighted acceleration, m/s².

    Examples
    --------
    >>> comfort_reaction(0.55)
    ['a little uncomfortable', 'fairly uncomfortable']
    """
    aw = check_positive("a_w", aw, allow_zero=True)
    return [label for lo, hi, label in _REACTIONS if lo <= aw < hi or (aw == 0 and lo == 0)]


def metrics(signal, fs: float, name: str = "Wk", factor: float = 1.0) -> dict:
    """a_w, MTVV, VDV, crest factor and comfort reaction of one signal (weighted by ``name``).

    Parameters
    ----------
    signal : array_like
        Acceleration, m/s² (or rad/s² for the rotational axes), uniformly sampled.
    fs : float
        Sampling rate, Hz.
    name : {"Wk", "Wd", "We", "Wf"}
        The ISO 2631-1 weighting.
    factor : float
        Multiplying factor k of ISO 2631-1 §8.2 (> 0).

    Returns
    -------
    dict
        ``a_w``, ``mtvv``, ``vdv``, ``crest_factor`` (NaN for a signal zero everywhere, whose
        peak/RMS is 0/0) and ``reaction``.

    Examples
    --------
    >>> import numpy as np
    >>> m = metrics(np.random.default_rng(0).standard_normal(20000), 1000.0)
    >>> sorted(m)
    ['a_w', 'crest_factor', 'mtvv', 'reaction', 'vdv']
    """
    x, fs = _check_signal(signal, fs)
    y = check_positive("factor", factor) * weight(x, fs, name)
    aw = float(np.sqrt(np.mean(y**2)))
    # the crest factor of a signal zero everywhere is 0/0: NaN here, refused by crest_factor
    return {"a_w": aw, "mtvv": mtvv(y, fs), "vdv": vdv(y, fs),
            "crest_factor": crest_factor(y) if aw > 0 else math.nan,
            "reaction": comfort_reaction(aw)}
