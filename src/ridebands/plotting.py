"""matplotlib figures. Every function takes an optional ``fig``/``ax``, returns the figure
objects, never calls ``show()`` and works under the Agg backend."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402

from .road import RoadProfile, iso8608_psd  # noqa: E402

__all__ = ["plot_road", "plot_wheel_inputs", "plot_body_response"]

_LABELS = {
    "z_c_ddot": ("body acceleration $\\ddot z_c$", "m/s²"),
    "phi_c_ddot": ("pitch acceleration $\\ddot\\varphi_c$", "rad/s²"),
    "defl_f": ("front suspension deflection", "m"),
    "defl_r": ("rear suspension deflection", "m"),
    "tire_f": ("front dynamic tire load", "N"),
    "tire_r": ("rear dynamic tire load", "N"),
}


def _figure(fig, nrows: int, figsize):
    if fig is None:
        fig, axes = plt.subplots(nrows, 1, figsize=figsize, constrained_layout=True)
    else:
        axes = fig.subplots(nrows, 1)
    return fig, np.atleast_1d(axes)


def plot_road(profile: RoadProfile, x_range=None, fig=None):
    """Paper Fig. 6: (a) Welch PSD of the profile against the ISO 8608 line, (b) the profile.

    Parameters
    ----------
    profile : RoadProfile
        One realisation.
    x_range : (float, float), optional
        Distance shown in (b), m; the whole profile by default.
    """
    fig, (ax1, ax2) = _figure(fig, 2, (7, 6.5))
    dx = 0.02
    x = np.arange(max(profile.x_start, 0.0), profile.x_end, dx)
    q = profile.height(x)
    nper = min(q.size, 2 ** int(np.floor(np.log2(max(q.size / 4, 16)))))
    n, G = scipy.signal.welch(q, fs=1 / dx, nperseg=nper)
    keep = (n >= profile.n.min()) & (n <= profile.n.max())
    ax1.loglog(n[keep], G[keep], lw=1, label="profile (Welch)")
    nn = np.geomspace(profile.n.min(), profile.n.max(), 200)
    cls = profile.road_class or "C"
    ax1.loglog(nn, iso8608_psd(nn, cls), "k--", lw=1.5, label=f"ISO 8608 class {cls}")
    ax1.set(xlabel="spatial frequency n (cycles/m)", ylabel="$G_d(n)$ (m³)",
            title="(a) road PSD")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend()
    x0, x1 = x_range if x_range is not None else (x[0], x[-1])
    sel = (x >= x0) & (x <= x1)
    ax2.plot(x[sel], 1e3 * q[sel], lw=0.8)
    ax2.set(xlabel="distance x (m)", ylabel="height q (mm)", title="(b) road profile")
    ax2.grid(True, alpha=0.3)
    return fig, (ax1, ax2)


def plot_wheel_inputs(t, q_f, q_r, speed=None, fig=None):
    """Paper Fig. 7: front and rear wheel inputs against time (speed on a second axis)."""
    fig, (ax,) = _figure(fig, 1, (8, 3.8))
    ax.plot(t, 1e3 * np.asarray(q_f), lw=0.8, label="front $q_f$")
    ax.plot(t, 1e3 * np.asarray(q_r), lw=0.8, label="rear $q_r$", alpha=0.8)
    ax.set(xlabel="time t (s)", ylabel="input (mm)", title="Wheel inputs")
    ax.grid(True, alpha=0.3)
    if speed is not None:
        ax2 = ax.twinx()
        ax2.plot(t, np.asarray(speed) * 3.6, "k:", lw=1, label="speed")
        ax2.set_ylabel("speed (km/h)")
    ax.legend(loc="upper left")
    return fig, ax


def plot_body_response(response, outputs=("z_c_ddot", "phi_c_ddot"), speed=None, fig=None):
    """Paper Fig. 8: body and pitch accelerations of a ``TimeResponseData`` against time."""
    fig, axes = _figure(fig, len(outputs), (8, 2.6 * len(outputs)))
    labels = list(response.output_labels)
    for ax, name in zip(axes, outputs, strict=True):
        title, unit = _LABELS.get(name, (name, ""))
        ax.plot(response.time, response.outputs[labels.index(name)], lw=0.6)
        ax.set(xlabel="time t (s)", ylabel=unit, title=title)
        ax.grid(True, alpha=0.3)
        if speed is not None:
            ax2 = ax.twinx()
            ax2.plot(response.time, np.asarray(speed) * 3.6, "k:", lw=1)
            ax2.set_ylabel("speed (km/h)")
    return fig, axes
