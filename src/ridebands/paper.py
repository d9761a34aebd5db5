"""``ridebands paper`` (layer 7): every table and figure of the paper that can be computed
(Table 1, Table 2, Figs. 4–10) by the same library functions the commands use, and
``paper.md`` setting each beside what the paper states."""

from __future__ import annotations

import numpy as np

from . import beam
from .analyses import dfd_analysis, rms_cases, simulation_summary
from .files import prepare_out, save_figure, write_text
from .scenario import Scenario
from .vehicles import HalfCar

__all__ = ["write_paper"]


def write_paper(out, progress=None) -> dict:
    """Compute the paper's tables and figures into ``out`` and write ``paper.md``.

    Parameters
    ----------
    out : str or Path
    progress : callable, optional

    Returns
    -------
    dict
        The JSON of each part (``simulate``, ``validate``, ``rms``, ``dfd_epsd``,
        ``dfd_realisation``).

    Examples
    --------
    >>> import tempfile
    >>> parts = write_paper(tempfile.mkdtemp())   # doctest: +SKIP
    >>> sorted(parts)   # doctest: +SKIP
    ['dfd_epsd', 'dfd_realisation', 'rms', 'simulate', 'validate']

    (About 15 s; ``ridebands paper`` runs the same, and the test suite runs it.)
    """
    import matplotlib.pyplot as plt

    from . import plotting

    out = prepare_out(out)
    say = progress or (lambda _msg: None)
    car = HalfCar()
    sc = Scenario()
    t1 = "\n".join(["| parameter | value |", "|---|---|"]
                   + [f"| {k} | {v:g} |" for k, v in car.to_dict().items()]
                   + [f"| wheelbase L | {car.wheelbase:g} |"])
    write_text(out / "table1.md", t1 + "\n")
    say("paper: Table 1")
    s = simulation_summary(sc)
    s.write(out / "simulate")
    sim = s.to_dict()
    say("paper: Figs. 6-8")
    v = beam.validate()
    (out / "validate").mkdir(exist_ok=True)
    windows = {4.0: ((0.0, 2.0), (0.275, 0.345)), 23.9: ((0.0, 0.8), (0.21, 0.26))}
    for hz in v.responses:
        fig, _ = plotting.plot_beam_validation(v, hz, full=windows[hz][0], window=windows[hz][1])
        save_figure(fig, out / "validate" / f"beam_response_{hz:g}hz.png")
        plt.close(fig)
    val = v.to_dict()
    say("paper: Table 2, Figs. 4-5")
    rc = rms_cases(sc)
    rc.write(out / "rms")
    rms = rc.to_dict()
    say("paper: Fig. 9")
    de = dfd_analysis(sc, source="epsd")
    de.write(out / "dfd_epsd")
    dr = dfd_analysis(sc, source="realisation")
    dr.write(out / "dfd_realisation")
    dfd_e, dfd_r = de.to_dict(), dr.to_dict()
    say("paper: Fig. 10")
    fr = val["natural_frequencies_hz"]
    t2 = "\n".join(["| mode | paper (Hz) | FE, 20 elements (Hz) | continuous beam (Hz) |",
                    "|---|---|---|---|"] + [
        f"| {i + 1} | {fr['paper'][i]:.2f} | {fr['fe'][i]:.3f} | {fr['analytic'][i]:.3f} |"
        for i in range(5)])
    worst_fe = 100 * max(abs(a / b - 1) for a, b in zip(fr["fe"], fr["paper"], strict=True))
    err = {(c["load_hz"], c["dt"]): c["errors"] for c in val["cases"]}
    e1 = err[(23.9, 1e-3)]
    last = {c["accel"]: c["rms"] for c in rms["cases"]}
    early = [f for t, f in zip(dfd_e["t"], dfd_e["f_peak"], strict=True)
             if f is not None and 0.5 < t < 4.0]
    late = [f for t, f in zip(dfd_e["t"], dfd_e["f_peak"], strict=True)
            if f is not None and t > 10.0]
    pade = [r for r in rms["pade_error"] if r["accel"] == 2.0]
    md = f"""# The paper's tables and figures, recomputed by ridebands

Source: "Dynamic Resonant Frequency Bands of Suspension System of Vehicles with Varying Speeds
Based on Time-Frequency Spectrum". Every item below was computed by `ridebands paper`; the
folders hold the PNGs and CSVs.

## Table 1 — half-car parameters (`table1.md`)

{t1}

The paper: these values. ridebands: the same defaults (`ridebands.HalfCar()`); its modes are
{", ".join(f"{f:.3f}" for f in sim["modes_hz"])} Hz.

## Table 2 — cantilever natural frequencies (`validate/`)

{t2}

The paper: "exactly according to analytical calculation". ridebands: the FE model agrees with
the table within {worst_fe:.2f} % (steel bar of 14.64 mm, docs/validation.md).

## Figs. 4–5 — PTIM against Newmark and Wilson-θ (`validate/beam_response_*.png`)

The paper: PTIM "has higher accuracy than the other two methods". ridebands: at 23.9 Hz and
Δt = 1 ms the relative RMS errors against the closed-form response are PTIM-GL3
{e1["ptim_gl3"]:.1e}, Newmark {e1["newmark"]:.1e}, Wilson-θ {e1["wilson"]:.1e}; observed
orders {", ".join(f"{k} {v:.2f}" if v is not None else f"{k} –" for k, v in val["orders"].items())}.
Agrees.

## Fig. 6 — road PSD and profile (`simulate/fig6_road.png`)

The paper: class C, G_q(n0) = 2.56e-4 m³, profile by the trigonometric series. ridebands: the
same class value, harmonic superposition by FFT; the Welch PSD of a 2 km profile stays within
±15 % of the ISO line in every octave (tested).

## Fig. 7 — front and rear inputs (`simulate/fig7_wheel_inputs.png`)

The paper: 196 m in 14 s from rest at 2 m/s², rear lag varying with speed. ridebands:
{sim["distance_m"]:.1f} m, {sim["final_speed_mps"]:.1f} m/s; exact rear delay q(s − L) (the paper's
Eq. 14 is a Padé approximation: at 2 m/s² its body-acceleration RMS error is
{", ".join(f"{100 * r['z_c_ddot']:+.0f} % at {r['speed']:g} m/s" for r in pade)},
docs/statistics.md).

## Fig. 8 — body and pitch accelerations (`simulate/fig8_body_response.png`)

The paper: vibration grows with speed, especially after 8 s. ridebands (one realisation): RMS
z̈_c {sim["rms"]["z_c_ddot"]:.3f} m/s², φ̈_c {sim["rms"]["phi_c_ddot"]:.3f} rad/s² over the run;
peaks {sim["peak"]["z_c_ddot"]:.2f} m/s², {sim["peak"]["phi_c_ddot"]:.2f} rad/s².

## Fig. 9 — RMS for 1, 2 and 3 m/s² (`rms/fig9_rms_time.png`, `fig9_rms_speed.png`)

The paper: the RMS of both accelerations increases with time and depends on the acceleration.
ridebands (exact, by pseudo-excitation, exact delay) at 14 s: z̈_c
{", ".join(f"{a:g} m/s²: {r['z_c_ddot'][-1]:.3f}" for a, r in last.items())} m/s²; φ̈_c
{", ".join(f"{a:g} m/s²: {r['phi_c_ddot'][-1]:.3f}" for a, r in last.items())} rad/s². Agrees.

## Fig. 10 — dynamic frequency domain (`dfd_epsd/`, `dfd_realisation/`)

The paper: central frequency about 8 Hz at the start, moving lower as the speed rises.
ridebands (Wk-weighted z̈_c, evolutionary PSD): median ridge {np.median(early):.2f} Hz over
0.5–4 s and {np.median(late):.2f} Hz after 10 s; summary band
{dfd_e["summary"]["f_lo"]:.2f}–{dfd_e["summary"]["f_hi"]:.2f} Hz (one realisation:
{dfd_r["summary"]["f_lo"]:.2f}–{dfd_r["summary"]["f_hi"]:.2f} Hz). About 8 Hz at the start:
agrees. Moving lower: only in steps, each time a wheelbase notch (2k+1)·v/(2L) crosses the wheel
hop, with recovery in between (docs/dfd.md).
"""
    write_text(out / "paper.md", md)
    say(f"paper: wrote paper.md and the figures to {out}")
    return {"simulate": sim, "validate": val, "rms": rms, "dfd_epsd": dfd_e,
            "dfd_realisation": dfd_r}
