"""The study's self-contained HTML report: figures embedded as base64 PNG, conclusions
computed from the numbers."""

from __future__ import annotations

import base64
import html
from pathlib import Path

__all__ = ["render_report", "conclusions"]

_LABELS = {
    "a_w": ("a_w (Wk, z̈_c)", "m/s²"), "a_w_exact": ("a_w exact (ensemble)", "m/s²"),
    "pitch_w": ("pitch (We × 0.40)", "m/s²"), "vdv": ("VDV", "m/s^1.75"),
    "mtvv": ("MTVV", "m/s²"), "stroke_peak_f_m": ("stroke front", "m"),
    "stroke_peak_r_m": ("stroke rear", "m"), "tire_load_ratio_peak": ("tire-load ratio", "–"),
    "force_peak_n": ("peak force", "N"), "force_rms_n": ("RMS force", "N"),
    "band_peak": ("in-band peak", "(m/s²)/(m/s)"), "hinf": ("H∞", "(m/s²)/(m/s)"),
}


def _fmt(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def conclusions(result) -> list[str]:
    """Sentences derived from the metrics (nothing written in advance)."""
    m = result.metrics
    p = m["passive"]
    out = []
    active = [k for k in m if k != "passive"]
    if not active:
        return ["Only the passive car was studied."]
    best = result.best_active()
    change = m[best]["a_w"] / p["a_w"] - 1
    out.append(f"The lowest Wk-weighted body acceleration comes from {best}: a_w "
               f"{m[best]['a_w']:.3f} m/s² against {p['a_w']:.3f} m/s² passive "
               f"({100 * change:+.0f} %{', a reduction' if change < 0 else ''}).")
    for k in active:
        d = m[k]["a_w"] / p["a_w"] - 1
        pitch = m[k]["pitch_w"] / p["pitch_w"] - 1
        out.append(f"{k}: a_w {100 * d:+.0f} %, weighted pitch {100 * pitch:+.0f} %, "
                   f"in-band peak {m[k]['band_peak']:.3f} (passive {p['band_peak']:.3f}), "
                   f"peak force {m[k]['force_peak_n']:.0f} N, tire-load ratio "
                   f"{m[k]['tire_load_ratio_peak']:.2f}.")
    worse = [k for k in active if m[k]["a_w"] > p["a_w"]]
    if worse:
        out.append("Worse than passive on a_w: " + ", ".join(worse) + ". An entire-frequency "
                   "bound is set by the tire-hop frequencies, which no controller moves much, "
                   "so such a design can lose body-mode damping without gaining a bound.")
    s = result.dfd["summary"]
    out.append(f"The passive car's dynamic frequency domain is {s['f_lo']:.2f}–{s['f_hi']:.2f} "
               f"Hz (centre {s['f_center']:.2f} Hz); the band designs aimed at "
               f"{result.band_hz[0]:.2f}–{result.band_hz[1]:.2f} Hz.")
    inside = [f for f in (8.11, 8.26) if result.band_hz[0] <= f <= result.band_hz[1]]
    if inside:
        out.append("That band contains the tire-hop frequencies "
                   + " and ".join(f"{f} Hz" for f in inside)
                   + ", where the body acceleration can only be lowered through the other "
                   "axle's tire: in-band reductions there stay modest.")
    return out


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(Path(path).stem)}">'


def render_report(result, figures: dict) -> str:
    """The HTML page. ``figures``: caption → PNG path."""
    sc = result.scenario
    m = result.metrics
    rows = "".join(
        "<tr><th>" + html.escape(name) + "</th>" + "".join(
            f"<td>{_fmt(m[name].get(k))}</td>" for k in _LABELS) + "</tr>" for name in m)
    head = "".join(f"<th>{html.escape(a)}<br><small>{html.escape(u)}</small></th>"
                   for a, u in _LABELS.values())
    car = "".join(f"<tr><td>{k}</td><td>{v:g}</td></tr>" for k, v in sc.vehicle.to_dict().items())
    designs = "".join(
        f"<tr><td>{html.escape(k)}</td><td>{_fmt(d.bound)}</td>"
        f"<td>{html.escape(str(d.solver.get('status')))}</td>"
        f"<td>{_fmt(d.solver.get('time_s'))}</td><td>{_fmt(d.verified['max_real_eig'])}</td></tr>"
        for k, d in result.designs.items())
    figs = "".join(f"<figure>{_img(p)}<figcaption>{html.escape(c)}</figcaption></figure>"
                   for c, p in figures.items())
    concl = "".join(f"<li>{html.escape(c)}</li>" for c in conclusions(result))
    mot = html.escape(str(sc.motion.to_dict()))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ridebands study</title>
<style>
body {{ font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; font-size: 0.85em; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: right; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; }}
figcaption {{ color: #555; font-size: 0.9em; }}
</style></head><body>
<h1>ridebands study: passive against active suspension</h1>
<h2>Scenario</h2>
<p>Class {html.escape(sc.road_class)} road (ISO 8608, seed {sc.seed}), motion {mot},
{sc.duration:g} s at {sc.fs:g} Hz, {html.escape(sc.delay)} rear-wheel delay. Limits: stroke
{sc.constraints['stroke']} m, tire-load ratio {sc.constraints['tire_load_ratio']}, force
{sc.constraints['force']} N.</p>
<h2>Model</h2><p>4-DOF half-car (paper Table 1 unless the scenario changes it):</p>
<table>{car}</table>
<h2>Dynamic frequency domain and designs</h2>
<p>Design band: {result.band_hz[0]:.2f}–{result.band_hz[1]:.2f} Hz.</p>
<table><tr><th>design</th><th>bound</th><th>solver status</th><th>solve time (s)</th>
<th>max Re λ (1/s)</th></tr>{designs}</table>
<h2>Comparison</h2>
<p>Time-domain metrics from one road realisation shared by every controller; “exact” a_w from
the pseudo-excitation method (scheduled: Monte Carlo).</p>
<table><tr><th>controller</th>{head}</tr>{rows}</table>
<h2>Conclusions</h2><ul>{concl}</ul>
<h2>Figures</h2>{figs}
<p><small>Generated by ridebands.</small></p>
</body></html>
"""
