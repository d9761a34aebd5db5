"""The study's files (layer 8): ``write_study`` writes ``summary.json``, ``table.csv``, the
figures and a self-contained ``report.html`` (figures embedded as base64 PNG, conclusions
computed from the numbers) into a staging folder and swaps it in whole, so an interrupted
run never leaves a mixed folder.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

from .study import StudyResult, metric_keys

__all__ = ["render_report", "conclusions", "write_study"]

_LABELS = {
    "a_v": ("a_v (ISO 2631-1 total)", "m/s²"), "a_v_exact": ("a_v exact", "m/s²"),
    "a_w": ("a_w (Wk, vertical)", "m/s²"), "a_w_exact": ("a_w exact (ensemble)", "m/s²"),
    "pitch_w": ("pitch (We × 0.40)", "m/s²"), "pitch_w_exact": ("pitch exact", "m/s²"),
    "roll_w": ("roll (We × 0.63)", "m/s²"), "roll_w_exact": ("roll exact", "m/s²"),
    "vdv": ("VDV", "m/s^1.75"), "mtvv": ("MTVV", "m/s²"),
    "tire_load_ratio_peak": ("tire-load ratio", "–"), "force_peak_n": ("peak force", "N"),
    "force_rms_n": ("RMS force", "N"), "band_peak": ("in-band peak", "(m/s²)/(m/s)"),
    "hinf": ("H∞", "(m/s²)/(m/s)"),
}


def _label(key):
    if key.startswith("stroke_peak"):
        wheel = key[len("stroke_peak"):-2].strip("_") or "wheel"
        return (f"stroke {wheel}", "m")
    return _LABELS.get(key, (key, ""))


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def conclusions(result: StudyResult) -> list[str]:
    """Sentences derived from the metrics (nothing written in advance).

    Parameters
    ----------
    result : StudyResult

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0,
    ...                  controllers={"methods": ["passive"], "band": [1.0, 3.0]})
    >>> isinstance(conclusions(rb.run_study(sc)), list)
    True
    """
    m = result.metrics
    p = m["passive"]
    out = []
    if not result.linear_model_valid:
        out.append(f"Warning: the passive car lifts a wheel on this road (tire-load ratio "
                   f"{p['tire_load_ratio_peak']:.2f} > 1); the linear model does not hold for "
                   "this case.")
    active = [k for k in result.status if k != "passive"]
    if not active:
        return out + ["Only the passive car was studied."]
    best = result.recommended()
    ideal = result.best_ideal()
    if best is None:
        out.append("No buildable design (measured outputs through the scenario's sensors, its "
                   "actuator) stays within every limit on this scenario: none is recommended.")
    else:
        change = m[best]["a_v"] / p["a_v"] - 1
        out.append(f"Recommended: {best}, the buildable design (measured outputs through the "
                   f"scenario's sensors, its actuator) with the lowest comfort value within "
                   f"every limit: a_v {m[best]['a_v']:.3f} m/s² against {p['a_v']:.3f} m/s² "
                   f"passive ({100 * change:+.0f} %{', a reduction' if change < 0 else ''}).")
    if ideal is not None:
        out.append(f"Bound, not buildable: {ideal} measures every state through ideal "
                   f"actuators and reaches a_v {m[ideal]['a_v']:.3f} m/s² "
                   f"({100 * (m[ideal]['a_v'] / p['a_v'] - 1):+.0f} %): what better sensing "
                   "and actuation could add at most for that objective.")
    if "passive-opt" in m:
        po = result.designs.get("passive-opt")
        tuned = ", ".join(f"{n} {v:.0f} ({f:.2f}×)" for (n, v), f in zip(
            po.extra["parameters"].items(), po.extra["factors"].values(), strict=True)) \
            if po is not None else ""
        out.append(f"Against the best passive suspension within the same limits (passive-opt: "
                   f"{tuned}; a_v {m['passive-opt']['a_v']:.3f} m/s², "
                   f"{100 * (m['passive-opt']['a_v'] / p['a_v'] - 1):+.0f} % on the scenario's "
                   "car): " + ", ".join(
                       f"{k} {100 * (m[k]['a_v'] / m['passive-opt']['a_v'] - 1):+.0f} %"
                       for k in active if k in m and k != "passive-opt") + " on a_v.")
    for k, by in result.dominated().items():
        out.append(f"{k} is dominated: {by} is as good or better on every reported figure "
                   "(a_v, a_w, weighted pitch, strokes, tire load, force).")
    for k in active:
        st = result.status[k]
        if st["status"] != "ok":
            out.append(f"{k}: {st['status']} on this scenario — {st['message']}; not "
                       "recommended.")
        if k not in m:
            continue
        d = m[k]["a_v"] / p["a_v"] - 1
        parts = [f"a_v {100 * d:+.0f} %", f"a_w {100 * (m[k]['a_w'] / p['a_w'] - 1):+.0f} %"]
        if p.get("pitch_w"):
            parts.append(f"weighted pitch {100 * (m[k]['pitch_w'] / p['pitch_w'] - 1):+.0f} %")
        if m[k].get("band_peak") is not None:
            parts.append(f"in-band peak {m[k]['band_peak']:.3f} (passive {p['band_peak']:.3f})")
        parts.append(f"peak force {m[k]['force_peak_n']:.0f} N")
        parts.append(f"tire-load ratio {m[k]['tire_load_ratio_peak']:.2f}")
        out.append(f"{k}: " + ", ".join(parts) + ".")
    worse = [k for k in active if k in m and m[k]["a_v"] > p["a_v"]]
    if worse:
        out.append("Worse than passive on a_v: " + ", ".join(worse) + ". An entire-frequency "
                   "bound is set by the tire-hop frequencies, which no controller moves much, "
                   "so such a design can lose body-mode damping without gaining a bound.")
    s = result.dfd["summary"]
    out.append(f"The passive car's dynamic frequency domain is {s['f_lo']:.2f}–{s['f_hi']:.2f} "
               f"Hz (centre {s['f_center']:.2f} Hz); the band designs aimed at "
               f"{result.band_hz[0]:.2f}–{result.band_hz[1]:.2f} Hz.")
    return out


def _optimality_cell(o) -> str:
    """One sentence: a design's value against the limit of its own objective."""
    if not o:
        return ""
    if o.get("objective") is None or o.get("limit_upper") is None:
        return o.get("reason", "")
    up, lo = o["limit_upper"], o.get("limit_lower")
    what = "H2" if o["objective"] == "h2" else "H∞" + (" on the band" if o.get("band_hz")
                                                     else "")
    if o.get("gap") == 0.0 and lo:
        return f"{what} {o['value']:.4g}: at the optimum (lower bound {lo:.4g})"
    low = f"lower bound {lo:.4g}" if lo else "lower bound not informative (two actuators)"
    return (f"{what} {o['value']:.4g}: {100 * o['gap']:+.1f} % over the best controller found "
            f"({up:.4g}); {low}")


_LIFT_OFF = ('<p class="warn">The passive car lifts a wheel on this road: the linear model '
             'does not hold for this case.</p>')


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(Path(path).stem)}">'


def _realism_table(rows) -> str:
    """The cost of realism: one comfort H2 design from the ideal to the buildable one."""
    if not rows:
        return ""
    rot = [k for k in ("pitch", "roll") if any(f"{k}_ratio" in r for r in rows)]
    head = "".join(f"<th>{k} a_w / passive</th>" for k in rot)
    body = "".join(
        "<tr><td style='text-align:left'>" + html.escape(r["stage"]) + "</td><td>"
        + html.escape(r["method"]) + "</td><td>" + html.escape(r["status"]) + "</td>"
        + f"<td>{_fmt(r.get('a_v'))}</td><td>{_fmt(r.get('a_v_ratio'))}</td>"
        + "".join(f"<td>{_fmt(r.get(k + '_ratio'))}</td>" for k in rot)
        + f"<td>{_fmt(r.get('stroke_peak_m'))}</td><td>{_fmt(r.get('tire_load_ratio_peak'))}"
        + f"</td><td>{_fmt(r.get('force_peak_n'))}</td></tr>"
        for r in rows)
    notes = "".join(f"<p>{html.escape(r['stage'])}: {html.escape(r['note'])}.</p>"
                    for r in rows if r.get("note"))
    return f"""<h2>The cost of realism</h2>
<p>The comfort-weighted H2 design, one step at a time from the ideal (every state, an ideal
force, no noise) to what an engineer can build; each verified on this scenario and judged by
its exact comfort value a_v (ISO 2631-1, by PEM, with the sensor noise's share). The robust
row gives its worst payload vertex, each vertex against the passive car at that payload.</p>
<table><tr><th>stage</th><th>design</th><th>status</th><th>a_v (m/s²)</th>
<th>a_v / passive</th>{head}<th>stroke peak (m)</th><th>tire-load ratio</th>
<th>force peak (N)</th></tr>{body}</table>{notes}"""


def _nonlinear_table(nonlinear: dict) -> str:
    """The nonlinear check (#27): every loop's Monte Carlo with the nonlinear elements beside
    its linear prediction."""
    rows = []
    for name, s in nonlinear.items():
        if s is None:
            rows.append(f"<tr><th>{html.escape(name)}</th><td colspan=8>not run: no linear "
                        "controller (scheduled, preview), or the loop diverged (its status)"
                        "</td></tr>")
            continue
        lo, hi = s["lift_off_probability_band"]
        rows.append(
            f"<tr><th>{html.escape(name)}</th><td>{_fmt(s['a_v'])}</td>"
            f"<td>{_fmt(s.get('a_v_linear'))}</td><td>{_fmt(s['a_w'])}</td>"
            f"<td>{s['lift_off_probability']:.0%} ({lo:.0%}–{hi:.0%})</td>"
            f"<td>{s['bump_stop_probability']:.0%}</td><td>{s['saturation_probability']:.0%}"
            f"</td><td>{s['saturation_fraction']:.1%}</td>"
            f"<td>{_fmt(s['tire_load_ratio_peak'])}</td></tr>")
    if not rows:
        return ""
    first = next((s for s in nonlinear.values() if s), {})
    return f"""<h2>Nonlinear check</h2>
<p>Every loop again with the nonlinear elements ({html.escape(', '.join(
        first.get('elements', [])) or 'none')}; a semi-active loop also with its damper):
a Monte Carlo of {first.get('n_runs', 0)} road realisations by
<code>simulate_nonlinear</code>, beside the linear prediction (PEM). Probabilities are over the
run, with their 95 % Clopper–Pearson band for lift-off; the time fraction is the share of the
run with at least one command clipped.</p>
<table><tr><th>controller</th><th>a_v (m/s²)</th><th>a_v linear (m/s²)</th>
<th>a_w (m/s²)</th><th>wheel lift-off</th><th>bump-stop contact</th><th>saturation</th>
<th>time saturated</th><th>tire-load ratio peak</th></tr>{''.join(rows)}</table>"""


def _nonlinear_figure(nonlinear: dict):
    """Bars of the event probabilities of every loop."""
    import matplotlib.pyplot as plt
    import numpy as np

    names = [k for k, v in nonlinear.items() if v]
    keys = [("lift_off_probability", "wheel lift-off"),
            ("bump_stop_probability", "bump-stop contact"),
            ("saturation_probability", "saturated command"),
            ("saturation_fraction", "time fraction saturated")]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(names) + 2), 3.8))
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
    fig.tight_layout()
    return fig


def render_report(result: StudyResult, figures: dict) -> str:
    """The HTML page.

    Parameters
    ----------
    result : StudyResult
    figures : dict
        Caption → PNG path.

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0,
    ...                  controllers={"methods": ["passive"], "band": [1.0, 3.0]})
    >>> html = render_report(rb.run_study(sc), {})
    >>> html.startswith("<!DOCTYPE html>")
    True
    """
    sc = result.scenario
    m = result.metrics
    keys = metric_keys(sc.vehicle)
    rows = "".join(
        "<tr><th>" + html.escape(name) + "</th><td>" + html.escape(result.status[name]["status"])
        + "</td>" + "".join(f"<td>{_fmt(m[name].get(k))}</td>" for k in keys) + "</tr>"
        for name in m)
    head = "".join(f"<th>{html.escape(_label(k)[0])}<br><small>{html.escape(_label(k)[1])}"
                   "</small></th>" for k in keys)
    car = "".join(f"<tr><td>{k}</td><td>{v:g}</td></tr>" for k, v in sc.vehicle.to_dict().items())
    designs = "".join(
        f"<tr><td>{html.escape(k)}</td><td>{_fmt(d.bound)}</td>"
        f"<td>{html.escape(str(d.solver.get('status')))}</td>"
        f"<td>{_fmt(d.solver.get('time_s'))}</td><td>{_fmt(d.verification.max_real_eig)}"
        f"</td><td>{html.escape(result.status[k]['status'])}</td>"
        f"<td style='text-align:left'>{html.escape(_optimality_cell(result.optimality.get(k)))}"
        "</td></tr>"
        for k, d in result.designs.items())
    figs = "".join(f"<figure>{_img(p)}<figcaption>{html.escape(c)}</figcaption></figure>"
                   for c, p in figures.items())
    concl = "".join(f"<li>{html.escape(c)}</li>" for c in conclusions(result))
    realism = _realism_table(result.realism)
    cached = ("<p>From the design cache (the same scenario, band and ridebands version; "
              "<code>--no-cache</code> redoes them): "
              + html.escape(", ".join(result.from_cache)) + ".</p>") if result.from_cache else ""

    c = sc.constraints
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ridebands study</title>
<style>
body {{ font-family: sans-serif; max-width: 1300px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; font-size: 0.82em; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: right; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; }}
figcaption {{ color: #555; font-size: 0.9em; }}
.warn {{ color: #a00; font-weight: bold; }}
</style></head><body>
<h1>ridebands study: passive against active suspension</h1>
<h2>Scenario</h2>
<p>{html.escape(sc.label())}. Limits: stroke {c.stroke:g} m, tire-load ratio
{c.tire_load_ratio:g}, force {c.force:g} N.</p>
{_LIFT_OFF if not result.linear_model_valid else ''}
<h2>Model</h2><p>{html.escape(sc.vehicle.kind)} car:</p>
<table>{car}</table>
<h2>Dynamic frequency domain and designs</h2>
<p>Design band: {result.band_hz[0]:.2f}–{result.band_hz[1]:.2f} Hz. Every design is verified
on this scenario (its road realisation, car, motion and delay); a scheduled bank has no single
band, so its in-band and H∞ cells are empty.</p>
<table><tr><th>design</th><th>bound</th><th>solver status</th><th>solve time (s)</th>
<th>max Re λ (1/s)</th><th>on this scenario</th><th>against the limit of performance</th>
</tr>{designs}</table>
<p>The limit of performance of a design's own objective and limits is bracketed by an upper
bound a real controller reaches (the Youla parametrization, verified) and a lower bound no
stabilising controller can beat (frequency-wise for H∞, the Riccati optimum or its Lagrangian
for H2); the design's gap is its value over the upper bound.</p>
{cached}
<h2>Comparison</h2>
<p>Time-domain metrics from one road realisation shared by every controller; “exact” values
from the pseudo-excitation method (scheduled: Monte Carlo).</p>
<table><tr><th>controller</th><th>status</th>{head}</tr>{rows}</table>
{realism}
{_nonlinear_table(result.nonlinear)}
<h2>Conclusions</h2><ul>{concl}</ul>
<h2>Figures</h2>{figs}
<p><small>Generated by ridebands.</small></p>
</body></html>
"""


def write_study(result: StudyResult, out, progress=None) -> dict:
    """Write ``summary.json``, ``table.csv``, the PNGs and ``report.html`` into ``out``, all
    at once (a staging folder swapped in whole; :func:`ridebands.files.staging`).

    Parameters
    ----------
    result : StudyResult
    out : str or Path
    progress : callable, optional

    Returns
    -------
    dict
        Name → path written.

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0,
    ...                  controllers={"methods": ["passive"], "band": [1.0, 3.0]})
    >>> files = write_study(rb.run_study(sc), "study_out")
    >>> sorted(files)[:2]
    ['bode', 'dfd']
    """
    import matplotlib.pyplot as plt

    from . import plotting, timefreq
    from .files import save_figure, staging, write_text

    sc = result.scenario
    keys = metric_keys(sc.vehicle)
    with staging(out, kind="study") as tmp:
        names = {}
        write_text(tmp / "summary.json", json.dumps(result.to_dict(), indent=2,
                                                    default=_json_default))
        names["summary"] = "summary.json"
        lines = ["controller,status," + ",".join(keys)]
        for name, m in result.metrics.items():
            lines.append(f"{name},{result.status[name]['status']}," + ",".join(
                "" if m.get(k) is None else f"{m[k]:.6g}" for k in keys))
        write_text(tmp / "table.csv", "\n".join(lines) + "\n")
        names["table"] = "table.csv"
        figures = {}
        passive = sc.model(road_input="velocity")
        loops = {k: d.closed_loop for k, d in result.designs.items()}
        fig, _ = plotting.plot_design_bode(
            loops, passive, band=result.band_hz,
            title="Frequency responses (scheduled: gain at the mean speed); design band shaded")
        figures["Bode magnitudes of every controller, design band shaded"] = \
            save_figure(fig, tmp / "bode.png")
        plt.close(fig)
        fig, _ = plotting.plot_rms(result.rms, outputs=list(result.rms["passive"].rms), x="time")
        noisy = sorted(k for k, d in result.designs.items()
                       if getattr(d.closed_loop, "noise_inputs", None))
        caption = "RMS(t) of the body accelerations (PEM; scheduled: Monte Carlo, 99 % band)"
        if noisy:
            caption += (f"; {', '.join(noisy)} start above zero: the sensor noise reaches the "
                        "body through the controller from t = 0, the road's share builds up")
        figures[caption] = save_figure(fig, tmp / "rms.png")
        plt.close(fig)
        best = result.recommended() or result.best_ideal() or "passive"
        which = ("the recommended design" if best == result.recommended() else
                 "the best ideal design (a bound)" if best != "passive" else "no active design")
        z = list(result.rms["passive"].rms)[0]
        tf = {k: timefreq.spectrogram(result.responses[k][z], sc.fs, speed=sc.motion.v)
              for k in {"passive", best}}
        bands = {k: timefreq.track_band(v) for k, v in tf.items()}
        fig, _ = plotting.plot_spectrogram_pair(tf["passive"].weighted("Wk"), bands["passive"],
                                                tf[best].weighted("Wk"), bands[best],
                                                labels=("passive", best))
        figures[f"Spectrograms of the realisation, passive and {which} ({best}), "
                "with the tracked DFD"] = save_figure(fig, tmp / "spectrograms.png")
        plt.close(fig)
        fig, _ = plotting.plot_metrics(result.metrics)
        figures["Metrics relative to the passive car"] = save_figure(fig, tmp / "metrics.png")
        plt.close(fig)
        fig, _ = plotting.plot_dfd(result.dfd["tfr"].weighted("Wk"), result.dfd["band"],
                                   title="Passive car: evolutionary PSD (Wk) and its DFD")
        figures["Dynamic frequency domain of the passive car (evolutionary PSD)"] = \
            save_figure(fig, tmp / "dfd.png")
        plt.close(fig)
        if any(result.nonlinear.values()):
            fig = _nonlinear_figure(result.nonlinear)
            figures["Event probabilities of the nonlinear loops (wheel lift-off, bump stop, "
                    "saturation)"] = save_figure(fig, tmp / "nonlinear.png")
            plt.close(fig)
        names.update({p.stem: p.name for p in figures.values()})
        write_text(tmp / "report.html", render_report(result, figures))
        names["report"] = "report.html"
    out = Path(out)
    paths = {k: out / v for k, v in names.items()}
    if progress:
        progress(f"study: wrote summary.json, table.csv, {len(figures)} figures and report.html "
                 f"to {out}")
    return paths


def _json_default(v):
    import numpy as np

    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)
