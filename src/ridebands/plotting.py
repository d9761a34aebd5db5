"""matplotlib figures (layer 5): the one module that makes them.

One rule for every plot function (python-control's): ``plot_x(data, …, *, ax=None)`` draws
``data`` on the caller's axes ``ax`` — one ``Axes``, or an array of the plot's panels in its
shape — or, when ``ax`` is None, on a new figure; it returns ``(figure, axes)``, never calls
``show()`` and works under the Agg backend. Result objects' ``plot`` methods delegate here;
file names live in each result's ``write()``. ``fig=`` (draw into a figure) is deprecated:
pass its axes as ``ax``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import math  # noqa: E402
import warnings  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402
from matplotlib.ticker import FixedLocator, NullLocator  # noqa: E402

from .checks import (  # noqa: E402
    check_band,
    check_bool,
    check_choice,
    check_int,
    check_positive,
    check_real,
)
from .errors import ParameterError, ParameterTypeError  # noqa: E402
from .response import sigma_max  # noqa: E402
from .road import RoadProfile, iso8608_psd  # noqa: E402

__all__ = ["plot_road", "plot_wheel_inputs", "plot_body_response", "plot_beam_validation",
           "plot_rms", "plot_tf_surface", "plot_dfd", "plot_design_bode", "plot_metrics",
           "plot_spectrogram_pair", "design_color", "metric_label", "plot_poles",
           "plot_transmissibility", "plot_time_frequency", "plot_band", "plot_heatmap",
           "plot_nonlinear_events", "plot_preview", "warm_up_text"]

#: rcParams of the report's figures: titles at a fixed height above the axes (no top tick
#: labels here to clear; matplotlib otherwise measures every axis' ticks at each draw to place
#: each title)
FIXED_TITLES = {"axes.titley": 1.0}

#: one colour per design in every figure (passive always black, its tuned version grey)
_DESIGN_COLORS = {
    "passive": "k", "passive-opt": "0.55", "lqr": "C0", "hinf": "C1", "ffhinf": "C2",
    "h2": "C3", "h2-of": "C4", "scheduled": "C5", "hinf-of": "C6", "ffhinf-of": "C8",
    "robust": "C9", "preview": "navy", "skyhook": "gold", "groundhook": "teal",
    "add": "salmon", "mixed-sh-add": "sienna", "hybrid": "olive",
}


def design_color(name: str, index: int = 0):
    """The colour of a design in every figure: fixed per method name (passive black),
    ``clipped-<m>`` as ``<m>``; another label (an acceleration, a case) takes ``C<index>``.

    Parameters
    ----------
    name : str
    index : int
        Position of a label that is not a design, for its default colour.

    Examples
    --------
    >>> design_color("passive"), design_color("clipped-lqr") == design_color("lqr")
    ('k', True)
    """
    index = check_int("index", index)
    return _DESIGN_COLORS.get(str(name).removeprefix("clipped-"), f"C{index % 10}")


#: study metric → (label, unit) for axes and ticks
_METRIC_LABELS = {
    "a_v": ("a_v, ISO total", "m/s²"), "a_w": ("a_w, vertical (Wk)", "m/s²"),
    "pitch_w": ("pitch (We × 0.40 m)", "m/s²"), "roll_w": ("roll (We × 0.63 m)", "m/s²"),
    "vdv": ("VDV", "m/s^1.75"), "mtvv": ("MTVV", "m/s²"),
    "stroke_peak_f_m": ("front stroke peak", "m"), "stroke_peak_r_m": ("rear stroke peak", "m"),
    "stroke_peak_m": ("stroke peak", "m"), "tire_load_ratio_peak": ("tire-load ratio peak", "–"),
    "force_peak_n": ("force peak", "N"), "band_peak": ("in-band peak", "(m/s²)/(m/s)"),
}


def metric_label(key: str) -> str:
    """A human label of a study metric (``stroke_peak_fl_m`` → "stroke peak fl").

    Parameters
    ----------
    key : str

    Examples
    --------
    >>> metric_label("tire_load_ratio_peak")
    'tire-load ratio peak'
    """
    if key in _METRIC_LABELS:
        return _METRIC_LABELS[key][0]
    if key.startswith("stroke_peak_"):
        return f"{key[len('stroke_peak_'):-2]} stroke peak"
    return key


_INPUT_LABELS = {"q_dot": "road velocity", "q_f_dot": "front road velocity",
                 "q_r_dot": "rear road velocity", "q_fl_dot": "front-left road velocity",
                 "q_fr_dot": "front-right road velocity", "q_rl_dot": "rear-left road velocity",
                 "q_rr_dot": "rear-right road velocity"}

_LABELS = {
    "z_c_ddot": ("body acceleration $\\ddot z_c$", "m/s²"),
    "phi_c_ddot": ("pitch acceleration $\\ddot\\varphi_c$", "rad/s²"),
    "defl_f": ("front suspension deflection", "m"),
    "defl_r": ("rear suspension deflection", "m"),
    "tire_f": ("front dynamic tire load", "N"),
    "tire_r": ("rear dynamic tire load", "N"),
    "z_s_ddot": ("body acceleration $\\ddot z_s$", "m/s²"),
    "theta_c_ddot": ("roll acceleration $\\ddot\\theta_c$", "rad/s²"),
}


def _axes(ax, fig, shape, figsize, margins: dict | None = None, *, own_layout=None,
          projection=None, **subplots):
    """The figure and the axes (an array of ``shape``) a plot draws on, and whether the
    figure is its own.

    ``ax`` given: the caller's axes (one ``Axes`` for a one-panel plot, else any nesting of
    as many as ``shape`` has panels), their figure left as the caller laid it out. Else a new
    figure of ``figsize`` laid out by the constrained layout engine, or, with ``margins``
    (inches, :func:`_adjust`), by fixed margins set once — the report's figures: the layout
    engine measures every tick label of every axis at every draw. ``own_layout`` (a callable
    ``fig -> axes``) builds the panels of a new figure itself. ``fig`` (deprecated) draws the
    panels into an existing figure with ``fig.subplots``."""
    shape = tuple(shape)
    n = math.prod(shape)
    if fig is not None:
        warnings.warn("fig= is deprecated: pass the figure's axes as ax= "
                      "(e.g. ax=fig.subplots(...))", DeprecationWarning, stacklevel=3)
        if ax is not None:
            raise ParameterError("fig", "a figure", "None when ax is given")
        if projection is not None:
            return fig, np.array([fig.add_subplot(projection=projection)]), False
        if own_layout is not None:
            return fig, np.asarray(own_layout(fig), dtype=object).reshape(shape), False
        axes = fig.subplots(*shape, squeeze=False, **subplots) if len(shape) == 2 else \
            np.atleast_1d(fig.subplots(shape[0], 1, **subplots))
        return fig, np.asarray(axes, dtype=object).reshape(shape), False
    if ax is None:
        fig = plt.figure(figsize=figsize, constrained_layout=margins is None
                         and own_layout is None)
        if own_layout is not None:
            axes = own_layout(fig)
        elif projection is not None:
            axes = np.array([fig.add_subplot(projection=projection)])
        else:
            axes = fig.subplots(*shape, squeeze=False, **subplots) if len(shape) == 2 else \
                np.atleast_1d(fig.subplots(shape[0], 1, **subplots))
            if margins is not None:
                _adjust(fig, *(shape if len(shape) == 2 else (shape[0], 1)), **margins)
        return fig, np.asarray(axes, dtype=object).reshape(shape), True
    flat = np.asarray(ax if isinstance(ax, list | tuple | np.ndarray) else [ax],
                      dtype=object).ravel()
    panels = f"{n} matplotlib Axes ({' × '.join(map(str, shape))}, the plot's panels)"
    for a in flat:
        if not isinstance(a, matplotlib.axes.Axes):
            raise ParameterTypeError("ax", a, panels)
        want = projection or "rectilinear"  # 2-D axes unless the plot asks for another kind
        if a.name != want:
            raise ParameterError("ax", f"{a.name} axes", f"{want} axes" + (
                f" (fig.add_subplot(projection={projection!r}))" if projection else
                " (plain 2-D axes: not 3-D, polar or a map projection)"))
    if flat.size != n:
        raise ParameterError("ax", f"{flat.size} axes", panels)
    return flat[0].figure, flat.reshape(shape), False


def warm_up_text() -> None:
    """Load the fonts and the mathtext parser once (a figure drawn and closed): the report
    calls it before it forks its figure workers, so that each does not load them again.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> before = len(plt.get_fignums())
    >>> warm_up_text()
    >>> len(plt.get_fignums()) == before   # nothing left open
    True
    """
    fig = plt.figure(figsize=(1, 1))
    fig.text(0.5, 0.5, r"a $\ddot z_c$ (m/s²)")
    fig.canvas.draw()
    plt.close(fig)


def _adjust(fig, nrows: int, ncols: int, *, left=0.8, right=0.2, top=0.4, bottom=0.55,
            hgap=0.55, wgap=0.8):
    """Fixed figure margins and gaps between the axes, inches (``subplots_adjust`` takes
    fractions of the figure and of the mean axes size)."""
    w, h = fig.get_size_inches()
    ax_h = (h - top - bottom - (nrows - 1) * hgap) / nrows
    ax_w = (w - left - right - (ncols - 1) * wgap) / ncols
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        hspace=hgap / ax_h if nrows > 1 else 0.0,
                        wspace=wgap / ax_w if ncols > 1 else 0.0)


def _log_ticks(axis, lo: float, hi: float) -> list:
    """Fixed major ticks of a log axis from ``lo`` to ``hi``, set once and labelled in plain
    numbers (1, 3, 10, … within three decades, the decades beyond), no minor ticks; returns
    the minor positions (2–9 × each decade) for :func:`_grid`. An autoscaled log axis
    recomputes its ticks, makes a Tick artist for each minor one and renders mathtext labels
    at every draw."""
    e0, e1 = int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi)))
    mult = (1, 3) if e1 - e0 <= 3 else (1,)
    major = [m * 10.0 ** e for e in range(e0, e1 + 1) for m in mult
             if lo * (1 - 1e-9) <= m * 10.0 ** e <= hi * (1 + 1e-9)]
    axis.set_major_locator(FixedLocator(major))
    axis.set_major_formatter(lambda v, _pos: f"{v:g}")
    axis.set_minor_locator(NullLocator())
    return [m * 10.0 ** e for e in range(e0, e1 + 1) for m in range(2, 10)
            if lo <= m * 10.0 ** e <= hi and m not in mult]


def _grid(ax, x_minor=(), y_minor=()) -> None:
    """The major grid, and the minor one of a log axis as one line collection per direction
    (the look of ``grid(which="both")`` without a Tick artist per minor line)."""
    ax.grid(True, which="major", alpha=0.3)
    style = dict(colors="#b0b0b0", alpha=0.3, lw=0.8, zorder=0.5)
    if len(x_minor):
        ax.vlines(x_minor, 0, 1, transform=ax.get_xaxis_transform(), **style)
    if len(y_minor):
        ax.hlines(y_minor, 0, 1, transform=ax.get_yaxis_transform(), **style)


def _log_limits(values, pad: float = 1.25) -> tuple[float, float]:
    """Limits of a log axis holding every positive value, with a margin."""
    v = np.concatenate([np.ravel(x) for x in values])
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        return 0.1, 10.0
    lo, hi = float(v.min()) / pad, float(v.max()) * pad
    return (lo, hi) if hi > lo * 1.01 else (lo / 2, hi * 2)


def _responses(systems: dict, outputs, inputs, f) -> dict:
    """Label → complex frequency response (outputs × inputs × frequencies) of each system,
    by ``control.frequency_response`` at 2πf."""
    import control

    out = {}
    for label, sys in systems.items():
        sub = sys[[sys.output_labels.index(o) for o in outputs],
                  [sys.input_labels.index(i) for i in inputs]]
        resp = control.frequency_response(sub, 2 * np.pi * np.asarray(f, dtype=float))
        out[label] = np.asarray(resp.complex).reshape(len(outputs), len(inputs), len(f))
    return out


def _of_type(field: str, value, kind, what: str):
    if not isinstance(value, kind):
        raise ParameterTypeError(field, value, what)
    return value


def _entries(field: str, value, kind=None, what: str = "", *, empty_ok: bool = False) -> dict:
    """A dict of labelled data (non-empty unless ``empty_ok``: an empty plot has nothing to
    show, and its legend warns), each value of ``kind`` when given."""
    if not isinstance(value, dict):
        raise ParameterTypeError(field, value, "a dict of label → " + (what or "data"))
    if not value and not empty_ok:
        raise ParameterError(field, "an empty dict", "at least one entry to plot")
    if kind is not None:
        for k, v in value.items():
            _of_type(f"{field}[{k!r}]", v, kind, what)
    return value


def _known(field: str, names, systems: dict, labels: str = "output_labels") -> list:
    """``names`` (a list of str) if every system has them."""
    if isinstance(names, str) or not isinstance(names, list | tuple) or not names:
        raise ParameterTypeError(field, names, "a non-empty list of signal names")
    for label, sys in systems.items():
        have = list(getattr(sys, labels))
        for n in names:
            if n not in have:
                raise ParameterError(field, n, f"signals of {label}: " + ", ".join(have))
    return list(names)


def _complex(field: str, value) -> np.ndarray:
    if isinstance(value, str) or np.asarray(value).dtype.kind not in "iufc":
        raise ParameterTypeError(field, value, "an array of complex poles, 1/s")
    p = np.atleast_1d(np.asarray(value, dtype=complex))
    if p.ndim != 1 or not np.all(np.isfinite(p)):
        raise ParameterError(field, value, "a 1-D array of finite poles, 1/s")
    return p


def _freq_range(fmin, fmax) -> tuple[float, float]:
    fmin, fmax = check_positive("fmin", fmin), check_positive("fmax", fmax)
    if not fmax > fmin:
        raise ParameterError("fmax", fmax, f"a frequency above fmin = {fmin:g} Hz")
    return fmin, fmax


def _state_space_type():
    import control

    return control.StateSpace


def _state_space(field: str, sys):
    import control

    return _of_type(field, sys, control.StateSpace, "a control.StateSpace")


def plot_road(profile: RoadProfile, x_range=None, *, ax=None, fig=None):
    """Paper Fig. 6: (a) Welch PSD of the profile against the ISO 8608 line, (b) the profile.

    Parameters
    ----------
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    profile : RoadProfile
        One realisation.
    x_range : (float, float), optional
        Distance shown in (b), m; the whole profile by default.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from ridebands.road import ISORoad
    >>> fig, (ax_psd, ax_x) = plot_road(ISORoad("C").profile(200.0, seed=1))
    >>> ax_psd.get_xscale(), ax_x.get_xlabel()
    ('log', 'distance x (m)')
    >>> plt.close(fig)
    """
    _of_type("profile", profile, RoadProfile, "a ridebands.RoadProfile")
    if x_range is not None:
        if isinstance(x_range, str) or not isinstance(x_range, list | tuple | np.ndarray) \
                or len(x_range) != 2:
            raise ParameterTypeError("x_range", x_range, "two distances (x0, x1), m")
        x_range = (check_real("x_range[0]", x_range[0]), check_real("x_range[1]", x_range[1]))
        if not x_range[1] > x_range[0]:
            raise ParameterError("x_range", x_range, "x0 < x1, m")
        if x_range[1] < profile.x_start or x_range[0] > profile.x_end:
            raise ParameterError("x_range", x_range, f"a range overlapping the profile "
                                 f"[{profile.x_start:g}, {profile.x_end:g}] m")
    fig, (ax1, ax2), _ = _axes(ax, fig, (2,), (7, 6.5))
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


def plot_wheel_inputs(t, q, names=("front", "rear"), speed=None, *, ax=None, fig=None):
    """Paper Fig. 7: the wheel inputs against time (speed on a second axis).

    Parameters
    ----------
    t : array_like
        Times, s.
    q : array_like (n_wheels, len t)
        Road heights under the wheels, m.
    names : sequence of str
        Wheel names.
    speed : array_like, optional
        Speed at t, m/s.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> t = np.linspace(0, 1, 101)
    >>> fig, ax = plot_wheel_inputs(t, np.vstack([np.sin(t), np.cos(t)]), speed=2 * t)
    >>> len(ax.get_lines())
    2
    >>> plt.close(fig)
    """
    from .checks import check_finite_array

    t = check_finite_array("t", t, ndim=1)
    q = np.atleast_2d(check_finite_array("q", q))
    if q.ndim != 2 or q.shape[1] != t.size:
        raise ParameterError("q", f"shape {q.shape}", f"(n_wheels, {t.size}): a row of heights "
                             "per wheel at the times t")
    if speed is not None:
        speed = check_finite_array("speed", speed, shape=t.shape)
    fig, (ax,), _ = _axes(ax, fig, (1,), (8, 3.8))
    for i, (row, name) in enumerate(zip(q, names, strict=False)):
        ax.plot(t, 1e3 * row, lw=0.8, alpha=1.0 if i == 0 else 0.8, label=name or "wheel")
    ax.set(xlabel="time t (s)", ylabel="input (mm)", title="Wheel inputs")
    ax.grid(True, alpha=0.3)
    if speed is not None:
        ax2 = ax.twinx()
        ax2.plot(t, np.asarray(speed) * 3.6, "k:", lw=1, label="speed")
        ax2.set_ylabel("speed (km/h)")
    ax.legend(loc="upper left")
    return fig, ax


def plot_body_response(response, outputs=("z_c_ddot", "phi_c_ddot"), speed=None, *,
                       ax=None, fig=None):
    """Paper Fig. 8: body and pitch accelerations of a ``TimeResponseData`` against time.

    Parameters
    ----------
    response : control.TimeResponseData
    outputs : sequence of str
    speed : array_like, optional
        Speed at the response's times, m/s.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> import ridebands as rb
    >>> sys = rb.half_car_model()
    >>> t = np.linspace(0, 1, 1001)
    >>> r = rb.simulate(sys, t, np.zeros((2, t.size)))
    >>> fig, axes = plot_body_response(r)
    >>> len(axes)
    2
    >>> plt.close(fig)
    """
    import control

    _of_type("response", response, control.TimeResponseData, "a control.TimeResponseData")
    outputs = _known("outputs", outputs, {"the response": response})
    fig, axes, _ = _axes(ax, fig, (len(outputs),), (8, 2.6 * len(outputs)))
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


_METHOD_STYLE = {
    "analytic": dict(color="k", lw=2.2, alpha=0.35, label="analytic (modal)"),
    "ptim_gl3": dict(color="C3", lw=1.0, ls="-", label="PTIM-GL3"),
    "ptim_linear": dict(color="C2", lw=0.9, ls=":", label="PTIM linear load"),
    "newmark": dict(color="C0", lw=0.9, ls="--", label="Newmark β=1/4"),
    "wilson": dict(color="C1", lw=0.9, ls="-.", label="Wilson-θ 1.4"),
}


def plot_beam_validation(validation, load_hz: float, full=None, window=None, *, ax=None,
                         fig=None):
    """Paper Figs. 4–5: the cantilever response at the response point by every method against
    the analytic solution, (a) over ``full`` = (t0, t1) s and (b) zoomed to ``window``.

    Parameters
    ----------
    validation : ridebands.beam.Validation
        The result of :func:`ridebands.beam.validate`.
    load_hz : float
        Which load case, Hz.
    full, window : (float, float), optional
        Time ranges of panels (a) and (b), s.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from ridebands.beam import validate
    >>> v = validate(load_hz=(4.0,), dts=(1e-3,), duration=0.2, n_modes=2)
    >>> fig, axes = plot_beam_validation(v, 4.0)
    >>> len(axes)
    3
    >>> plt.close(fig)
    """
    r = validation.responses[load_hz]
    t = r["t"]
    fig, (ax1, ax2, ax3), _ = _axes(ax, fig, (3,), (8, 9))
    full = full or (t[0], t[-1])
    window = window or (0.45 * t[-1], 0.5 * t[-1])
    dt = t[1] - t[0]
    for ax, (a, b), title in ((ax1, full, "(a) response"), (ax2, window, "(b) detail")):
        sel = (t >= a - 1e-12) & (t <= b + 1e-12)
        for name, style in _METHOD_STYLE.items():
            ax.plot(t[sel], 1e6 * r[name][sel], **style)
        ax.set(xlabel="time t (s)", ylabel="deflection at 0.7 m (µm per N)",
               title=f"{title}: {load_hz:g} Hz load, Δt = {1e3 * dt:g} ms")
        ax.grid(True, alpha=0.3)
    sel = (t >= full[0] - 1e-12) & (t <= full[1] + 1e-12)
    scale = np.max(np.abs(r["analytic"]))
    for name, style in _METHOD_STYLE.items():
        if name != "analytic":
            err = np.abs(r[name][sel] - r["analytic"][sel]) / scale
            ax3.semilogy(t[sel], np.maximum(err, 1e-17), **{**style, "lw": 0.7})
    ax3.set(xlabel="time t (s)", ylabel="|error| / max |analytic|",
            title="(c) error against the analytic solution", ylim=(1e-16, 1))
    ax3.grid(True, which="major", alpha=0.3)
    handles, labels = ax1.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=8)
    return fig, (ax1, ax2, ax3)


def plot_rms(results, outputs=("z_c_ddot", "phi_c_ddot"), x: str = "time", *, ax=None,
             fig=None):
    """Paper Fig. 9: RMS of the outputs against time (or speed) for several cases.

    Parameters
    ----------
    outputs : list of str
        Output names, one panel each.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    results : dict
        Label (e.g. the acceleration) → :class:`ridebands.stochastic.RMSResult`.
    x : {"time", "speed"}

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> import ridebands as rb
    >>> r = rb.stochastic.pem(rb.quarter_car_model(), "C", rb.ConstantAcceleration(2.0),
    ...                       np.linspace(0.1, 2, 20))
    >>> fig, axes = plot_rms({"2 m/s²": r}, outputs=["z_s_ddot"])
    >>> axes[0].get_xlabel()
    'time t (s)'
    >>> plt.close(fig)
    """
    from .stochastic import RMSResult

    _entries("results", results, RMSResult, "a ridebands.stochastic.RMSResult")
    check_choice("x", x, ("time", "speed"))
    if isinstance(outputs, str) or not isinstance(outputs, list | tuple) or not outputs:
        raise ParameterTypeError("outputs", outputs, "a non-empty list of output names")
    for label, r in results.items():
        for name in outputs:
            if name not in r.rms:
                raise ParameterError("outputs", name, f"outputs of {label}: "
                                     + ", ".join(r.rms))
    fig, axes, _ = _axes(ax, fig, (len(outputs),), (7.5, 3.2 * len(outputs)),
                         margins=dict(left=0.85, right=0.2, top=0.35, bottom=0.55, hgap=0.75))
    for ax, name in zip(axes, outputs, strict=True):
        title, unit = _LABELS.get(name, (name, ""))
        for i, (label, r) in enumerate(results.items()):
            xs = r.t if x == "time" else r.speed * 3.6
            c = design_color(label, i)
            ax.plot(xs, r.rms[name], color=c, lw=1.6 if label == "passive" else 1.3,
                    label=str(label))
            if r.lower:
                ax.fill_between(xs, r.lower[name], r.upper[name], color=c, alpha=0.2, lw=0)
        ax.set(xlabel="time t (s)" if x == "time" else "speed (km/h)",
               ylabel=f"RMS, unweighted ({unit})", title=f"RMS of {title}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return fig, axes


def plot_tf_surface(tfr, fmax: float = 20.0, *, ax=None, fig=None, title: str | None = None):
    """Paper Fig. 10(a): the time–frequency power as a 3-D surface (dB).

    Parameters
    ----------
    tfr : TimeFrequency
        The (weighted) time–frequency power.
    fmax : float
        Highest frequency shown, Hz.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    title : str, optional

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> from ridebands.timefreq import spectrogram
    >>> x = np.random.default_rng(0).standard_normal(20000)
    >>> fig, ax = plot_tf_surface(spectrogram(x, 1000.0))
    >>> ax.name
    '3d'
    >>> plt.close(fig)
    """
    fig, (ax,), _ = _axes(ax, fig, (1,), (8, 5.5), projection="3d")
    sel = tfr.f <= fmax
    step_t = max(1, tfr.t.size // 150)
    step_f = max(1, int(sel.sum()) // 150)
    T, F = np.meshgrid(tfr.t[::step_t], tfr.f[sel][::step_f])
    P = tfr.power[sel][::step_f, ::step_t]
    Z = 10 * np.log10(np.maximum(P, P.max() * 1e-5))
    ax.plot_surface(T, F, Z, cmap="viridis", linewidth=0, antialiased=True, rcount=150,
                    ccount=150)
    ax.set(xlabel="time (s)", ylabel="frequency (Hz)", zlabel="PSD (dB)",
           title=title or "Time–frequency spectrum")
    ax.view_init(elev=30, azim=-60)
    return fig, ax


def plot_dfd(tfr, band, fmax: float = 20.0, *, ax=None, fig=None, title: str | None = None,
             unit: str = "(m/s²)²/Hz"):
    """Paper Fig. 10 as a heat map with the tracked band (top) and the peak-frequency trend
    with the speed (bottom).

    Parameters
    ----------
    tfr : TimeFrequency
        The (weighted) time–frequency power.
    fmax : float
        Highest frequency shown, Hz.
    band : DynamicBand
        The tracked band drawn on the map.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    title : str, optional
    unit : str
        Unit of the PSD, the reference of its dB on the colourbar.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> from ridebands.timefreq import spectrogram, track_band
    >>> tfr = spectrogram(np.random.default_rng(0).standard_normal(20000), 1000.0)
    >>> fig, (ax_map, ax_trend) = plot_dfd(tfr, track_band(tfr, weighting=None))
    >>> ax_map.get_ylabel()
    'frequency f (Hz)'
    >>> plt.close(fig)
    """
    fig, (ax1, ax2), own = _axes(ax, fig, (2,), (8, 7), margins=dict(
        left=0.8, right=1.0, top=0.35, bottom=0.55, hgap=0.75))
    box = ax1.get_position()
    plot_time_frequency(tfr, ax=ax1, band=band, fmax=fmax)
    for a in fig.axes:  # the colourbar's dB with its reference
        if a.get_ylabel() == "PSD (dB)":
            a.set_ylabel(f"PSD, dB re 1 {unit}")
            if own:  # the map as wide as the trend below, its colourbar in the right margin
                w = fig.get_size_inches()[0]
                ax1.set_position(box)
                a.set_position((box.x1 + 0.1 / w, box.y0, 0.14 / w, box.height))
    ax1.set_title(title or "Time–frequency spectrum and dynamic frequency domain")
    plot_band(band, ax=ax2)
    ax2.set_xlim(ax1.get_xlim())
    return fig, (ax1, ax2)


def plot_design_bode(designs: dict, passive, band=None, fmin: float = 0.3, fmax: float = 30.0,
                     *, ax=None, fig=None, title: str | None = None, outputs=None, inputs=None,
                     phase: bool = True):
    """Bode plots of the body accelerations per road velocity for the passive car and each
    design, with the design band shaded: one panel per (output, input) for up to two road
    inputs — the gain and, below it, the phase (python-control's ``bode_plot`` layout) —
    the largest singular value over the inputs otherwise (the full car, gain only).

    Parameters
    ----------
    designs : dict
        Label → closed-loop StateSpace (road-velocity inputs).
    passive : control.StateSpace
        Velocity-form passive vehicle.
    band : (float, float), optional
        Band shaded, Hz.
    fmin, fmax : float
        Frequency range, Hz.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    title : str, optional
    outputs : list of str, optional
        Outputs (default: the passive car's accelerations).
    inputs : list of str, optional
        Road-velocity inputs (default: all of the passive car's).
    phase : bool
        Draw the phase under each gain (not for the singular value of several inputs).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import ridebands as rb
    >>> from ridebands.synthesis import design
    >>> car = rb.QuarterCar()
    >>> d = design("lqr", car, check=None)
    >>> fig, axes = plot_design_bode({"lqr": d.closed_loop}, rb.quarter_car_model(car,
    ...                              road_input="velocity"), band=(1.0, 3.0))
    >>> axes.shape   # the gain and the phase of the one road input
    (2, 1)
    >>> plt.close(fig)
    """
    _state_space("passive", passive)
    _entries("designs", designs, _state_space_type(), "a closed-loop control.StateSpace",
             empty_ok=True)
    fmin, fmax = _freq_range(fmin, fmax)
    band = None if band is None else check_band("band", band)
    phase = check_bool("phase", phase)
    systems = {"passive": passive, **designs}
    outs = _known("outputs", outputs, systems) if outputs is not None else [
        o for o in passive.output_labels if o.endswith("_ddot") and o.count("_") == 2]
    ins = _known("inputs", inputs, systems, "input_labels") if inputs is not None else \
        list(passive.input_labels)
    cols = len(ins) if len(ins) <= 2 else 1
    phase = phase and (cols > 1 or len(ins) == 1)  # σ̄ over several inputs has no phase
    rows = len(outs) * (2 if phase else 1)
    per = 2 if phase else 1

    def layout(fig):
        # a gain and its phase close together, an empty row (room for the next title)
        # between the pairs
        heights = []
        for i in range(len(outs)):
            heights += ([0.55] if i else []) + ([3.0, 1.6] if phase else [3.0])
        w_in, h_in = fig.get_size_inches()
        top, bottom = (0.75 if title else 0.35), 0.5
        gs = fig.add_gridspec(len(heights), cols, height_ratios=heights,
                              hspace=0.12 * len(heights) / sum(heights), wspace=0.8 / (
                                  (w_in - 1.0 - 0.8 * (cols - 1)) / cols),
                              left=0.85 / w_in, right=1 - 0.15 / w_in, top=1 - top / h_in,
                              bottom=bottom / h_in)
        axes = np.empty((rows, cols), dtype=object)
        for i in range(len(outs)):
            for p in range(per):
                for j in range(cols):
                    axes[i * per + p, j] = fig.add_subplot(
                        gs[i * (per + 1) + p, j],
                        sharex=None if axes[0, 0] is None else axes[0, 0])
        for a in axes[:-1].ravel():
            a.tick_params(labelbottom=False)
        return axes

    fig, axes, own = _axes(ax, fig, (rows, cols),
                           (5 * cols + 0.5, (2.9 + 1.5 * phase) * len(outs) + 0.4),
                           own_layout=layout, sharex=True)
    f = np.geomspace(fmin, fmax, 400)
    for a in (axes[:1, :1] if own else axes).ravel():  # the caller's axes may not share x
        a.set_xlim(fmin, fmax)
    x_minor = _log_ticks(axes[0, 0].xaxis, fmin, fmax)  # shared by every panel (sharex)
    systems = {"passive": passive, **designs}
    resp = _responses(systems, outs, ins, f) if cols > 1 or len(ins) == 1 else None
    for i, out in enumerate(outs):
        for j in range(cols):
            ax = axes[i * (2 if phase else 1), j]
            gains = []
            for k, (label, sys) in enumerate(systems.items()):
                H = np.abs(resp[label][i, j]) if resp is not None else \
                    sigma_max(sys, f, inputs=ins, outputs=[out])
                gains.append(H)
                c = design_color(label, k)
                ax.loglog(f, H, color=c, lw=1.6 if label == "passive" else 1.2, label=label)
                if phase:
                    ph = np.degrees(np.unwrap(np.angle(resp[label][i, j])))
                    axes[i * 2 + 1, j].semilogx(f, ph, color=c, lw=1.0)
            ax.set_ylim(*_log_limits(gains))
            _grid(ax, x_minor, _log_ticks(ax.yaxis, *ax.get_ylim()))
            if band is not None:
                for a in (axes[i * (2 if phase else 1):(i + 1) * (2 if phase else 1), j]):
                    a.axvspan(band[0], band[1], color="C3", alpha=0.12, lw=0)
            unit = "(m/s²)/(m/s)" if out.startswith("z") else "(rad/s²)/(m/s)"
            name = _LABELS.get(out, (out, ""))[0]
            inp = _INPUT_LABELS.get(ins[j], ins[j]) if (cols > 1 or len(ins) == 1) else \
                "road velocities (largest singular value)"
            ax.set(title=f"{name} per {inp}", ylabel=f"gain {unit}")
            if phase:
                pa = axes[i * 2 + 1, j]
                pa.set(ylabel="phase (°)")
                _grid(pa, x_minor)
    for a in (axes[:1, :1] if own else axes).ravel():
        _log_ticks(a.xaxis, fmin, fmax)  # again: each loglog call resets them
    for a in axes[-1]:
        a.set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=8)
    if title and own:
        fig.suptitle(title)
    elif title:
        axes[0, 0].set_title(f"{title}\n{axes[0, 0].get_title()}")
    return fig, axes


def plot_transmissibility(designs: dict, passive, band=None, fmin: float = 0.3,
                          fmax: float = 30.0, *, ax=None, fig=None, title: str | None = None):
    """Transmissibilities of the suspension strokes and the dynamic tire loads: the gain of
    each wheel's stroke and tire load per the road velocity under that wheel, for the passive
    car and each design (the strokes above the tire loads, two wheels a row), from the
    loops' frequency responses (``control.frequency_response``), design band shaded.

    Parameters
    ----------
    designs : dict
        Label → closed-loop StateSpace (road-velocity inputs).
    passive : control.StateSpace
        Velocity-form passive vehicle.
    band : (float, float), optional
        Band shaded, Hz.
    fmin, fmax : float
        Frequency range, Hz.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    title : str, optional
        Default: "Suspension strokes and dynamic tire loads per the road velocity under the
        same wheel".

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import ridebands as rb
    >>> fig, axes = plot_transmissibility({}, rb.half_car_model(road_input="velocity"))
    >>> axes.shape, axes[1, 0].get_ylabel()   # stroke and tire load of the front, the rear
    ((2, 2), 'gain N/(m/s)')
    >>> plt.close(fig)
    """
    _state_space("passive", passive)
    _entries("designs", designs, _state_space_type(), "a closed-loop control.StateSpace",
             empty_ok=True)
    fmin, fmax = _freq_range(fmin, fmax)
    band = None if band is None else check_band("band", band)
    title = title or ("Suspension strokes and dynamic tire loads per the road velocity under "
                      "the same wheel")
    strokes = [o for o in passive.output_labels if o == "defl" or o.startswith("defl_")]
    tires = [o for o in passive.output_labels if o == "tire" or o.startswith("tire_")]
    wheels = [o[len("defl"):] for o in strokes]          # "", "_f", "_fl", …
    ins = [f"q{w}_dot" for w in wheels]
    n = len(wheels)
    cols, per = min(n, 2), -(-n // 2)  # two wheels a row: the full car's left and right
    rows = 2 * per
    fig, axes, own = _axes(ax, fig, (rows, cols), (max(4.6 * cols + 0.6, 8.0),
                                                   3.2 * rows + 0.4 * bool(title)),
                           margins=dict(left=0.85, right=0.15, top=0.75 if title else 0.35,
                                        bottom=0.5, hgap=0.5, wgap=0.8), sharex=True)
    f = np.geomspace(fmin, fmax, 400)
    for a in (axes[:1, :1] if own else axes).ravel():  # the caller's axes may not share x
        a.set_xlim(fmin, fmax)
    x_minor = _log_ticks(axes[0, 0].xaxis, fmin, fmax)
    systems = {"passive": passive, **designs}
    resp = _responses(systems, strokes + tires, ins, f)
    for r, (kind, unit) in enumerate((("stroke", "m/(m/s)"), ("tire load", "N/(m/s)"))):
        for j in range(n):
            ax = axes[r * per + j // cols, j % cols]
            gains = []
            for k, label in enumerate(systems):
                H = np.abs(resp[label][r * n + j, j])
                gains.append(H)
                ax.loglog(f, H, color=design_color(label, k),
                          lw=1.6 if label == "passive" else 1.2, label=label)
            ax.set_ylim(*_log_limits(gains))
            _grid(ax, x_minor, _log_ticks(ax.yaxis, *ax.get_ylim()))
            if band is not None:
                ax.axvspan(band[0], band[1], color="C3", alpha=0.12, lw=0)
            wheel = _INPUT_LABELS.get(ins[j], ins[j]).removesuffix("road velocity").strip()
            name = "suspension stroke" if kind == "stroke" else "dynamic tire load"
            ax.set(title=f"{(wheel + ' ') if wheel else ''}{name}", ylabel=f"gain {unit}")
    for a in (axes[:1, :1] if own else axes).ravel():
        _log_ticks(a.xaxis, fmin, fmax)  # again: each loglog call resets them
    for a in axes[-1]:
        a.set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=8)
    if title and own:
        fig.suptitle(title)
    elif title:
        axes[0, 0].set_title(f"{title}\n{axes[0, 0].get_title()}")
    return fig, axes


def plot_metrics(metrics: dict, keys=None, *, ax=None, fig=None, limits: dict | None = None):
    """Bar chart of each controller's metrics relative to the passive car (passive = 1), with
    the limits as red lines and a red ✕ over a bar that breaks one.

    Parameters
    ----------
    metrics : dict
        Controller → metrics (``"passive"`` included).
    keys : list of str, optional
        Metrics shown (default: the comfort values, the peaks and the in-band peak).
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.
    limits : dict, optional
        Metric → its limit in the metric's own unit (strokes, tire-load ratio, force).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> m = {"passive": {"a_w": 0.5, "defl_max": 0.04}, "lqr": {"a_w": 0.3, "defl_max": 0.05}}
    >>> fig, ax = plot_metrics(m, keys=["a_w", "defl_max"], limits={"defl_max": 0.045})
    >>> len(ax.patches), [t.get_text() for t in ax.texts]   # lqr breaks the limit: ✕
    (2, ['✕'])
    >>> plt.close(fig)
    """
    _entries("metrics", metrics, dict, "a dict of metric → value")
    if "passive" not in metrics:
        raise ParameterError("metrics", sorted(metrics), "a 'passive' entry (every bar is a "
                             "value over the passive car's)")
    base = metrics["passive"]
    limits = {} if limits is None else _entries("limits", limits, empty_ok=True)
    keys = keys or [k for k in ("a_v", "a_w", "pitch_w", "roll_w", "vdv", "mtvv",
                                *sorted(k for k in base if k.startswith("stroke_peak")),
                                "tire_load_ratio_peak", "force_peak_n", "band_peak")
                    if base.get(k)]
    if isinstance(keys, str) or not isinstance(keys, list | tuple):
        raise ParameterTypeError("keys", keys, "a list of metric names")
    for k in keys:
        if not any(k in m for m in metrics.values()):
            raise ParameterError("keys", k, "metrics the entries have: " + ", ".join(
                sorted({j for m in metrics.values() for j in m})))
    for k in keys:  # the values drawn: numbers (None: not measured)
        for n, m in metrics.items():
            if m.get(k) is not None:
                check_real(f"metrics[{n!r}][{k!r}]", m[k], allow_inf=True)
        if k in limits:
            check_real(f"limits[{k!r}]", limits[k])
    fig, (ax,), _ = _axes(ax, fig, (1,), (10, 4.4), margins=dict(left=0.8, right=0.2,
                                                                 top=0.35, bottom=1.25))
    names = [n for n in metrics if n != "passive"]
    x = np.arange(len(keys))
    width = 0.8 / max(1, len(names))
    for i, n in enumerate(names):
        vals = [metrics[n][k] / base[k] if base.get(k) and metrics[n].get(k) is not None
                else np.nan for k in keys]
        xs = x + (i - (len(names) - 1) / 2) * width
        ax.bar(xs, vals, width, label=n, color=design_color(n, i + 1))
        for xi, k, v in zip(xs, keys, vals, strict=True):
            if k in limits and metrics[n].get(k) is not None and metrics[n][k] > limits[k]:
                ax.text(xi, v, "✕", color="red", ha="center", va="bottom", fontsize=11,
                        fontweight="bold")
    ax.axhline(1.0, color="k", lw=1.2, label="passive")
    tops = [metrics[n][k] / base[k] for n in names for k in keys
            if base.get(k) and metrics[n].get(k) is not None]
    tops += [limits[k] / base[k] for k in keys if k in limits and base.get(k)]
    ax.set_ylim(0, 1.3 * max([1.0, *tops]))  # every bar and limit line, room for the legend
    first = True
    for j, k in enumerate(keys):
        if k in limits and base.get(k):
            ax.hlines(limits[k] / base[k], j - 0.45, j + 0.45, colors="red", linestyles="--",
                      lw=1.4, label="limit" if first else None)
            first = False
    ax.set_xticks(x, [metric_label(k) for k in keys], rotation=25, ha="right")
    ax.set(ylabel="value / passive value", title="Controllers against the passive car "
           "(lower is better; limits dashed red, ✕ breaks one)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=min(len(names) + 2, 6))
    return fig, ax


def plot_spectrogram_pair(tfr_a, band_a, tfr_b, band_b, labels=("passive", "active"),
                          fmax: float = 20.0, *, ax=None, fig=None):
    """Two Wk-weighted spectrograms side by side, each with its tracked DFD band.

    Parameters
    ----------
    tfr_a, tfr_b : TimeFrequency
        The two (weighted) time–frequency distributions.
    band_a, band_b : DynamicBand
        Their tracked bands.
    labels : (str, str)
        Panel titles.
    fmax : float
        Highest frequency shown, Hz.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> from ridebands.timefreq import spectrogram, track_band
    >>> rng = np.random.default_rng(0)
    >>> a, b = (spectrogram(rng.standard_normal(20000), 1000.0) for _ in range(2))
    >>> fig, axes = plot_spectrogram_pair(a, track_band(a), b, track_band(b))
    >>> len(axes)
    2
    >>> plt.close(fig)
    """
    fig, axes, own = _axes(ax, fig, (1, 2), (12, 4.2), margins=dict(
        left=0.75, right=1.25, top=0.35, bottom=0.55, wgap=0.3), sharey=True)
    axes = axes[0]
    vmax = max(tfr_a.power.max(), tfr_b.power.max())
    for ax, tfr, band, label in zip(axes, (tfr_a, tfr_b), (band_a, band_b), labels,
                                    strict=True):
        sel = tfr.f <= fmax
        Z = 10 * np.log10(np.maximum(tfr.power[sel], vmax * 1e-6))
        mesh = ax.pcolormesh(tfr.t, tfr.f[sel], Z, shading="auto", cmap="viridis",
                             vmin=10 * np.log10(vmax) - 60, vmax=10 * np.log10(vmax))
        ax.plot(band.t, band.f_peak, "r-", lw=1.3, label="ridge (strongest frequency)")
        ax.plot(band.t, band.f_lo, "w--", lw=0.9, label="band edges (DFD)")
        ax.plot(band.t, band.f_hi, "w--", lw=0.9)
        ax.set(title=f"{label}: Wk-weighted body acceleration", xlabel="time t (s)")
    axes[0].set_ylabel("frequency f (Hz)")
    leg = axes[0].legend(fontsize=8, loc="upper right", framealpha=0.6)
    leg.get_frame().set_facecolor("0.3")
    for text in leg.get_texts():
        text.set_color("w")
    if own:  # the colourbar in the right margin, the two maps keep their widths
        w, h = fig.get_size_inches()
        cax = fig.add_axes((1 - 1.05 / w, 0.55 / h, 0.15 / w, 1 - 0.9 / h))
        fig.colorbar(mesh, cax=cax, label="PSD, dB re 1 (m/s²)²/Hz")
    else:
        fig.colorbar(mesh, ax=axes, label="PSD, dB re 1 (m/s²)²/Hz")
    return fig, axes


def plot_preview(responses: dict, vehicle, fs: float, *, ax=None, fig=None):
    """Running RMS (1 s, ISO 2631-1) of the preview loops against a reference: body
    acceleration (Wk), pitch (We × 0.40; not for a quarter car) and the rear tire load /
    static load (the worst rear wheel; the one wheel of a quarter car).

    Parameters
    ----------
    responses : dict
        Loop label → {"t", "z_c_ddot", "phi_c_ddot", "tire_r", ...} (as
        :func:`ridebands.synthesis.simulate_preview` returns).
    vehicle : QuarterCar, HalfCar or FullCar
    fs : float
        Sampling rate, Hz.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.

    Examples
    --------
    >>> import numpy as np, matplotlib.pyplot as plt, ridebands as rb
    >>> t = np.arange(0, 3, 1e-3); y = np.sin(2 * np.pi * 2 * t)
    >>> r = {"a": {"t": t, "z_c_ddot": y, "phi_c_ddot": y, "tire_f": y, "tire_r": 100 * y}}
    >>> fig, axes = plot_preview(r, rb.HalfCar(), 1000.0)
    >>> len(axes)
    3
    >>> plt.close(fig)
    """
    from . import comfort
    from .vehicles import VehicleParameters

    _of_type("vehicle", vehicle, VehicleParameters, "a QuarterCar, HalfCar or FullCar")
    fs = check_positive("fs", fs)
    quarter = vehicle.kind == "quarter"
    _entries("responses", responses, dict, "a dict of signal name → samples")
    for label, y in responses.items():
        for k in ["t", "z_s_ddot" if quarter else "z_c_ddot"]:
            if k not in y:
                raise ParameterError(f"responses[{label!r}]", sorted(y), f"a {k!r} entry")
    wheels = vehicle.wheels
    rear = [i for i, lag in enumerate(wheels.lags) if lag == max(wheels.lags)]
    tires = [("tire_" + wheels.names[i]) if wheels.names[i] else "tire" for i in rear]
    loads = [vehicle.static_tire_loads[i] for i in rear]
    fig, axes, _ = _axes(ax, fig, (2 if quarter else 3,), (9, 5.5 if quarter else 7.5))
    for i, (label, y) in enumerate(responses.items()):
        t = y["t"]
        sigs = [comfort.weight(y["z_s_ddot" if quarter else "z_c_ddot"], fs, "Wk")]
        if not quarter:
            sigs.append(0.40 * comfort.weight(y["phi_c_ddot"], fs, "We"))
        run = [comfort.running_rms(np.asarray(y[k]) / ld, fs)
               for k, ld in zip(tires, loads, strict=True)]
        for ax, s in zip(axes, sigs, strict=False):
            ax.plot(t, comfort.running_rms(s, fs), color=f"C{i}", label=label, lw=1.2)
        axes[-1].plot(t, np.max(run, axis=0), color=f"C{i}", label=label, lw=1.2)
    labels = ["body a_w (m/s²)"] + ([] if quarter else ["pitch a_w × 0.40 (m/s²)"]) + [
        "tire load / static" if quarter else "rear tire load / static"]
    for ax, lab in zip(axes, labels, strict=True):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    axes[0].set_title("Preview on the scenario: running RMS over 1 s")
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    return fig, axes


def plot_poles(poles: dict, *, ax=None, fig=None):
    """Pole map of the passive car and each closed loop: real part (1/s) against the damped
    frequency Im λ / 2π (Hz), with lines of constant damping ratio.

    Parameters
    ----------
    poles : dict
        Label → complex poles (1/s); ``"passive"`` is drawn as black crosses.
    ax : matplotlib Axes or array of them, optional
        The panels to draw on (a new figure by default).
    fig : matplotlib Figure, optional
        Deprecated (pass ``ax``): a figure to draw the panels into.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> fig, ax = plot_poles({"passive": np.array([-1 + 6j, -1 - 6j]), "lqr": np.array([-3.0])})
    >>> ax.get_xlabel()
    'real part Re λ (1/s)'
    >>> plt.close(fig)
    """
    _entries("poles", poles, what="complex poles")
    poles = {k: _complex(f"poles[{k!r}]", p) for k, p in poles.items()}
    fig, (ax,), _ = _axes(ax, fig, (1,), (8, 4.6), margins=dict(left=0.8, right=0.2, top=0.35,
                                                                bottom=0.55))
    fmax = 0.0
    for i, (label, p) in enumerate(poles.items()):
        up = p[p.imag >= 0]
        fmax = max(fmax, float(np.max(up.imag, initial=0.0)) / (2 * np.pi))
        ax.scatter(up.real, up.imag / (2 * np.pi), marker="x" if label == "passive" else "o",
                   s=50 if label == "passive" else 22, color=design_color(label, i),
                   facecolors=None if label == "passive" else "none", label=label, zorder=3,
                   linewidths=1.6 if label == "passive" else 1.1)
    lim = (min(ax.get_xlim()[0], -1.0), 0.5)
    for zeta in (0.1, 0.3, 0.7):
        f = np.linspace(0, max(fmax, 1.0) * 1.05, 50)
        ax.plot(-zeta / np.sqrt(1 - zeta**2) * 2 * np.pi * f, f, color="0.7", lw=0.8, ls=":")
        ax.annotate(f"ζ = {zeta:g}", (-zeta / np.sqrt(1 - zeta**2) * 2 * np.pi * f[-1], f[-1]),
                    fontsize=7, color="0.45", ha="center", va="bottom")
    ax.set_xlim(*lim)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set(xlabel="real part Re λ (1/s)", ylabel="damped frequency Im λ / 2π (Hz)",
           title="Closed-loop poles against the passive car (upper half plane)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    return fig, ax


def plot_time_frequency(tfr, *, band=None, fmax: float | None = None, db: bool = True,
                        ax=None):
    """Heat map of a time–frequency power over (t, f), optionally with a tracked band drawn
    on it (``TimeFrequency.plot``).

    Parameters
    ----------
    tfr : TimeFrequency
    band : DynamicBand, optional
        Drawn over the map.
    fmax : float, optional
        Highest frequency shown, Hz.
    db : bool
        Power in dB.
    ax : matplotlib Axes, optional
        Draw on these axes (a new figure by default).

    Returns
    -------
    (Figure, Axes)

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> from ridebands.timefreq import spectrogram
    >>> fig, ax = plot_time_frequency(spectrogram(np.ones(4000), 1000.0), fmax=50.0)
    >>> ax.get_ylabel(), bool(ax.get_ylim()[1] <= 50.0 + 1.0)
    ('frequency f (Hz)', True)
    >>> plt.close(fig)
    """
    fig, (ax,), _ = _axes(ax, None, (1,), (8, 4.5))
    sel = tfr.f <= (fmax if fmax is not None else tfr.f[-1])
    P = tfr.power[sel]
    Z = 10 * np.log10(np.maximum(P, P.max() * 1e-6)) if db else P
    mesh = ax.pcolormesh(tfr.t, tfr.f[sel], Z, shading="auto", cmap="viridis")
    ax.figure.colorbar(mesh, ax=ax, label="PSD (dB)" if db else "PSD")
    if band is not None:
        ax.plot(band.t, band.f_peak, "r-", lw=1.5, label="ridge (f_peak)")
        ax.plot(band.t, band.f_lo, "w--", lw=1.0, label="band edges")
        ax.plot(band.t, band.f_hi, "w--", lw=1.0)
        ax.legend(loc="upper right", fontsize=8)
    ax.set(xlabel="time t (s)", ylabel="frequency f (Hz)")
    return fig, ax


def plot_band(band, *, speed: bool = True, ax=None):
    """The peak-frequency trend of a dynamic band with the band shaded, and the speed on a
    second axis when known (``DynamicBand.plot``).

    Parameters
    ----------
    band : DynamicBand
    speed : bool
        The speed on a second axis, when the band knows it.
    ax : matplotlib Axes, optional
        Draw on these axes (a new figure by default).

    Returns
    -------
    (Figure, Axes)

    Examples
    --------
    >>> import matplotlib.pyplot as plt, numpy as np
    >>> from ridebands.timefreq import spectrogram, track_band
    >>> x = np.sin(2 * np.pi * 8.0 * np.arange(0, 4, 1e-3))
    >>> fig, ax = plot_band(track_band(spectrogram(x, 1000.0), weighting=None))
    >>> ax.get_ylabel()
    'frequency (Hz)'
    >>> plt.close(fig)
    """
    from .timefreq import DynamicBand

    _of_type("band", band, DynamicBand, "a ridebands.timefreq.DynamicBand (track_band)")
    fig, (ax,), _ = _axes(ax, None, (1,), (8, 3.8))
    ax.fill_between(band.t, band.f_lo, band.f_hi, color="C0", alpha=0.25, lw=0,
                    label=f"band ({band.rule})")
    ax.plot(band.t, band.f_peak, "C0-", lw=1.5, label="f_peak")
    s = band.summary()
    ax.axhspan(s["f_lo"], s["f_hi"], color="C3", alpha=0.08, lw=0,
               label=f"summary {s['f_lo']:.2f}–{s['f_hi']:.2f} Hz")
    ax.set(xlabel="time t (s)", ylabel="frequency (Hz)",
           title="Dynamic frequency domain" + (f" ({band.weighting}-weighted)"
                                               if band.weighting else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    if speed and band.speed is not None:
        ax2 = ax.twinx()
        ax2.plot(band.t, 3.6 * band.speed, "k:", lw=1)
        ax2.set_ylabel("speed (km/h)")
    return fig, ax


def plot_heatmap(rows: list, grid: dict, metric: str = "a_w", *, ax=None):
    """Heat maps of a sweep's ``metric`` over the first two numeric grid keys, one panel per
    combination of the other keys (controller, road class, …), three panels a row.

    Parameters
    ----------
    rows : list of dict
        Result rows (:func:`ridebands.sweep.read_results`).
    grid : dict
        The sweep's grid.
    metric : str
        Column shown.
    ax : array of matplotlib Axes, optional
        (rows, columns) of panels: as many as the combinations, up to three a row.

    Returns
    -------
    (Figure, ndarray of Axes)

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> rows = [{"status": "ok", "vehicle.k_s": k, "vehicle.c_s": c, "a_w": k * 1e-5 + c * 1e-4}
    ...         for k in (15000.0, 20000.0) for c in (1000.0, 1500.0)]
    >>> fig, axes = plot_heatmap(rows, {"vehicle.k_s": [15000.0, 20000.0],
    ...                                 "vehicle.c_s": [1000.0, 1500.0]})
    >>> axes.shape, axes[0, 0].texts[0].get_text()   # (k_s, c_s) = (15000, 1000)
    ((1, 1), '0.250')
    >>> plt.close(fig)
    """
    import itertools

    numeric = [k for k, v in grid.items() if all(isinstance(x, int | float) and
                                                 not isinstance(x, bool) for x in v)]
    if len(numeric) < 2:
        raise ParameterError("grid", list(grid), "two numeric keys for a heat map")
    kx, ky = numeric[:2]
    others = [k for k in grid if k not in (kx, ky)]
    facets = list(itertools.product(*(grid[k] for k in others))) or [()]
    n = len(facets)
    cols = min(n, 3)
    rws = math.ceil(n / cols)
    fig, axes, own = _axes(ax, None, (rws, cols), (4.6 * cols, 3.8 * rws))
    xs, ys = sorted(grid[kx]), sorted(grid[ky])
    vals = [float(r[metric]) for r in rows if r.get("status") == "ok" and r.get(metric)]
    vmin, vmax = (min(vals), max(vals)) if vals else (0, 1)
    for i, facet in enumerate(facets):
        a = axes[i // cols, i % cols]
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if r.get("status") != "ok" or any(str(r[k]) != str(v) for k, v in
                                              zip(others, facet, strict=True)):
                continue
            Z[ys.index(float(r[ky])), xs.index(float(r[kx]))] = float(r[metric])
        im = a.imshow(Z, origin="lower", aspect="auto", cmap="viridis_r", vmin=vmin, vmax=vmax)
        for (yi, xi), z in np.ndenumerate(Z):
            if np.isfinite(z):  # dark text on the light (low) end of viridis_r
                light = (z - vmin) / max(vmax - vmin, 1e-300) < 0.5
                a.text(xi, yi, f"{z:.3f}", ha="center", va="center", fontsize=8,
                       color="k" if light else "w")
        a.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        a.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        a.set(xlabel=kx, ylabel=ky, title=", ".join(f"{k}={v}" for k, v in
                                                     zip(others, facet, strict=True)) or metric)
    for j in range(n, rws * cols):
        axes[j // cols, j % cols].axis("off")
    fig.colorbar(im, ax=list(axes.ravel()), label=metric)
    return fig, axes


def plot_nonlinear_events(nonlinear: dict, *, ax=None):
    """Bars of the event probabilities of every nonlinear loop (wheel lift-off with its 95 %
    band, bump-stop contact, saturation and the time fraction saturated).

    Parameters
    ----------
    nonlinear : dict
        Loop → its Monte Carlo summary (``*_probability``, ``saturation_fraction``,
        ``lift_off_probability_band``), None for a loop not checked.
    ax : matplotlib Axes, optional
        Draw on these axes (a new figure by default).

    Returns
    -------
    (Figure, Axes)

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> e = {"lift_off_probability": 0.2, "lift_off_probability_band": (0.1, 0.3),
    ...      "bump_stop_probability": 0.0, "saturation_probability": 0.5,
    ...      "saturation_fraction": 0.01}
    >>> fig, ax = plot_nonlinear_events({"lqr": e, "h2": None})
    >>> len(ax.patches), [t.get_text() for t in ax.get_xticklabels()]
    (4, ['lqr'])
    >>> plt.close(fig)
    """
    keys = [("lift_off_probability", "wheel lift-off"),
            ("bump_stop_probability", "bump-stop contact"),
            ("saturation_probability", "saturated command"),
            ("saturation_fraction", "time fraction saturated")]
    _entries("nonlinear", nonlinear, what="a Monte Carlo summary (a dict) or None")
    for n, v in nonlinear.items():
        if v is not None:
            _of_type(f"nonlinear[{n!r}]", v, dict, "a Monte Carlo summary (dict) or None")
    names = [k for k, v in nonlinear.items() if v]  # None or empty: not checked
    if not names:
        raise ParameterError("nonlinear", "no loop checked", "at least one summary to plot")
    for n in names:
        v = nonlinear[n]
        for k, _ in keys:
            check_real(f"nonlinear[{n!r}][{k!r}]", v.get(k), minimum=0.0, maximum=1.0)
        b = v.get("lift_off_probability_band")
        if not isinstance(b, list | tuple) or len(b) != 2:
            raise ParameterTypeError(f"nonlinear[{n!r}]['lift_off_probability_band']", b,
                                     "(low, high) probabilities")
    fig, (ax,), _ = _axes(ax, None, (1,), (max(6.0, 1.1 * len(names) + 2), 3.8),
                          margins=dict(left=0.8, right=0.2, top=0.35, bottom=1.0))
    x = np.arange(len(names))
    w = 0.8 / len(keys)
    for i, (k, label) in enumerate(keys):
        ax.bar(x + (i - 1.5) * w, [nonlinear[n][k] for n in names], w, label=label)
    lo = np.array([nonlinear[n]["lift_off_probability_band"][0] for n in names])
    hi = np.array([nonlinear[n]["lift_off_probability_band"][1] for n in names])
    p = np.array([nonlinear[n]["lift_off_probability"] for n in names])
    ax.errorbar(x - 1.5 * w, p, yerr=[p - lo, hi - p], fmt="none", ecolor="k", capsize=3)
    ax.set_xticks(x, names, rotation=20, ha="right")
    ax.set_ylim(0, 1.3)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_ylabel("probability over the run")
    ax.set_title("Events of the nonlinear loops (Monte Carlo; lift-off with its 95 % band)")
    ax.legend(fontsize=8, ncol=4, loc="upper center")
    return fig, ax
