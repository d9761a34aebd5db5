"""The study's files (layer 8): ``write_study`` writes ``summary.json``, ``table.csv``, the
figures and a self-contained ``report.html`` (figures embedded as base64 PNG, conclusions
computed from the numbers) into a staging folder and swaps it in whole, so an interrupted
run never leaves a mixed folder.
"""

from __future__ import annotations

import base64
import gc
import html
import json
import math
import time
from pathlib import Path

from .errors import ParameterError
from .files import json_default as _json_default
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
            po.details.parameters.items(), po.details.factors.values(), strict=True)) \
            if po is not None else ""
        within = ("within the same limits" if result.status["passive-opt"]["status"] == "ok"
                  else "the search found (it breaks the limits on this scenario)")
        out.append(f"Against the best passive suspension {within} (passive-opt: "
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
    exact_better = [k for k in worse if m[k].get("a_v_exact") is not None and
                    p.get("a_v_exact") is not None and m[k]["a_v_exact"] < p["a_v_exact"]]
    if exact_better:
        out.append("Worse than passive on this road realisation but better on the exact "
                   "(ensemble) a_v: " + ", ".join(
                       f"{k} ({100 * (m[k]['a_v'] / p['a_v'] - 1):+.0f} % on the realisation, "
                       f"{100 * (m[k]['a_v_exact'] / p['a_v_exact'] - 1):+.0f} % exact)"
                       for k in exact_better) + ": one realisation is one sample of the road; "
                   "passive-opt is tuned on the exact value.")
    worse = [k for k in worse if k not in exact_better]
    if worse:
        out.append("Worse than passive on a_v: " + ", ".join(worse) + ". An entire-frequency "
                   "bound is set by the tire-hop frequencies, which no controller moves much, "
                   "so such a design can lose body-mode damping without gaining a bound.")
    small = {k: mg["disk_margin"] for k, mg in getattr(result, "margins", {}).items()
             if "disk_margin" in mg and mg["disk_margin"] < 0.3}
    if small:
        out.append("Small stability margins at the plant input (disk margin α < 0.3, every "
                   "actuator at once): " + ", ".join(
                       f"{k} α = {a:.2f} (±{result.margins[k]['disk_gain_margin_db']:.1f} dB, "
                       f"±{result.margins[k]['disk_phase_margin_deg']:.0f}°)"
                       for k, a in small.items())
                   + " — an actuator gain or lag error of that size destabilises the loop.")
    s = result.dfd["summary"]
    out.append(f"The passive car's dynamic frequency domain (tracked on its evolutionary PSD, "
               f"the ensemble over roads) is {s['f_lo']:.2f}–{s['f_hi']:.2f} "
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
        "<tr><td class='txt'>" + html.escape(r["stage"]) + "</td><td>"
        + html.escape(r["method"]) + "</td><td>" + html.escape(r["status"]) + "</td>"
        + f"<td>{_fmt(r.get('a_v'))}</td><td>{_fmt(r.get('a_v_ratio'))}</td>"
        + "".join(f"<td>{_fmt(r.get(k + '_ratio'))}</td>" for k in rot)
        + f"<td>{_fmt(r.get('stroke_peak_m'))}</td><td>{_fmt(r.get('tire_load_ratio_peak'))}"
        + f"</td><td>{_fmt(r.get('force_peak_n'))}</td></tr>"
        for r in rows)
    notes = "".join(f"<p>{html.escape(r['stage'])}: {html.escape(r['note'])}.</p>"
                    for r in rows if r.get("note"))
    notes += "".join(f"<p class='warn'>{html.escape(r['stage'])} ({html.escape(r['method'])}):"
                     f" {html.escape(r['status'])} — {html.escape(r.get('message') or '')}"
                     + ("; its cells show “–”: no design was left to measure." if
                        r.get("a_v") is None else "; the row measures that design.") + "</p>"
                     for r in rows if r["status"] != "ok")
    notes += "".join(f"<p>{html.escape(c)}</p>" for c in _realism_comments(rows))
    return f"""<h2>The cost of realism</h2>
<p>The comfort-weighted H2 design, one step at a time from the ideal (every state, an ideal
force, no noise) to what an engineer can build; each verified on this scenario and judged by
its exact comfort value a_v (ISO 2631-1, by PEM, with the sensor noise's share). The robust
row gives its worst payload vertex, each vertex against the passive car at that payload.</p>
<table><tr><th>stage</th><th>design</th><th>status</th><th>a_v (m/s²)</th>
<th>a_v / passive</th>{head}<th>stroke peak (m)</th><th>tire-load ratio</th>
<th>force peak (N)</th></tr>{body}</table>{notes}"""


def _realism_comments(rows) -> list:
    """What a reader asks of consecutive stages: a step that costs nothing, a step that
    lowers a_v."""
    out = []
    for prev, r in zip(rows[:-1], rows[1:], strict=True):
        a, b = prev.get("a_v"), r.get("a_v")
        if a is None or b is None or r["method"] == "robust":
            continue
        if abs(b / a - 1) < 1e-3:
            out.append(f"“{r['stage']}” gives the a_v of the stage before it to within 0.1 % "
                       f"({b:.4f} against {a:.4f} m/s²): this step costs nothing measurable on "
                       "this scenario (its force peak "
                       f"{_fmt(prev.get('force_peak_n'))} → {_fmt(r.get('force_peak_n'))} N).")
        elif b < a:
            out.append(f"“{r['stage']}” has a lower a_v than the stage before it ({b:.4f} "
                       f"against {a:.4f} m/s²): every stage is a new synthesis, not the "
                       "previous controller with one defect more. The stages before it already "
                       "measure with 1 % of the sensor noise (a noise-free measurement makes "
                       "the H2 problem singular); this one adds the rest and its design, which "
                       "knows the noise, settles on other gains (force peak "
                       f"{_fmt(prev.get('force_peak_n'))} → {_fmt(r.get('force_peak_n'))} N).")
    return out


def _nonlinear_table(nonlinear: dict) -> str:
    """The nonlinear check (#27): every loop's Monte Carlo with the nonlinear elements beside
    its linear prediction."""
    rows = []
    for name, s in nonlinear.items():
        if s is None:
            rows.append(f"<tr><th>{html.escape(name)}</th><td colspan=9>not run: no linear "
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
            f"<td>{_fmt(s['tire_load_ratio_peak'])}</td><td>{_exceed_cell(s)}</td></tr>")
    if not rows:
        return ""
    first = next((s for s in nonlinear.values() if s), {})
    return f"""<h2>Nonlinear check</h2>
<p>Every loop again with the nonlinear elements ({html.escape(', '.join(
        first.get('elements', [])) or 'none')}; a semi-active loop also with its damper):
a Monte Carlo of {first.get('n_runs', 0)} road realisations by
<code>simulate_nonlinear</code>, beside the linear prediction (PEM). Probabilities are over the
run, with their 95 % Clopper–Pearson band for lift-off; the time fraction is the share of the
run with at least one command clipped. "Runs beyond a limit": the share of the runs whose
peak stroke or peak tire-load ratio broke its limit or that lifted a wheel; a semi-active law is
within the limits when it is at most the allowed share (the larger of
<code>[nonlinear] exceedance</code> and the passive car's).</p>
<table><tr><th>controller</th><th>a_v (m/s²)</th><th>a_v linear (m/s²)</th>
<th>a_w (m/s²)</th><th>wheel lift-off</th><th>bump-stop contact</th><th>saturation</th>
<th>time saturated</th><th>tire-load ratio peak</th><th>runs beyond a limit (allowed)</th>
</tr>{''.join(rows)}</table>"""


def _exceed_cell(s: dict) -> str:
    if s.get("limit_exceedance") is None:
        return "—"
    lo, hi = s["limit_exceedance_band"]
    return (f"{s['limit_exceedance']:.0%} ({lo:.0%}–{hi:.0%}; allowed "
            f"{s['limit_exceedance_allowed']:.0%})")


#: each method in one line: objective; measurements; actuator (the controller's order is
#: read from the design)
_METHODS = {
    "passive": ("the scenario's springs and dampers", "none", "none"),
    "passive-opt": ("the passive dampers (and springs) tuned for the lowest a_v within the "
                    "limits on this scenario", "none", "none"),
    "lqr": ("LQR: quadratic cost of body acceleration, strokes, tire loads and forces",
            "every state, exactly", "ideal force"),
    "hinf": ("H∞ of road velocity → body acceleration over all frequencies, with the hard "
             "limits", "every state, exactly", "ideal force"),
    "ffhinf": ("H∞ of road velocity → body acceleration on the design band only (finite "
               "frequency), with the hard limits", "every state, exactly", "ideal force"),
    "scheduled": ("a bank of finite-frequency H∞ gains, each for the band tracked at its "
                  "speed, interpolated at the current speed", "every state and the speed",
                  "ideal force"),
    "h2": ("H2 of the ISO 2631-1 comfort value (Wk vertical; We × 0.40 m pitch and We × "
           "0.63 m roll where the model has them), with H2 bounds on the limits",
           "every state, exactly", "ideal force"),
    "h2-of": ("the comfort H2 objective of h2", "{sensors}", "{actuator}"),
    "hinf-of": ("H∞ of road velocity → body acceleration over all frequencies",
                "{sensors}", "{actuator}"),
    "ffhinf-of": ("H∞ of road velocity → body acceleration on the design band",
                  "{sensors}", "{actuator}"),
    "robust": ("the comfort H2 objective of h2-of, stable and verified at every payload of "
               "{payload}", "{sensors}", "{actuator}"),
    "preview": ("H2 (LQ) with the road read ahead (wheelbase preview)",
                "every state and the road ahead", "ideal force"),
}

_MODEL_LEAVES_OUT = ("The model leaves out: it is linear (springs, dampers and tires "
                     "linear, small angles); no longitudinal load transfer and no pitch from "
                     "braking or accelerating (the speed only sets how fast the road passes); "
                     "the tires never leave the road (contact assumed — see the tire-load "
                     "ratio, which must stay below 1); no seat, no engine or body flexibility.")

#: parameter → (name, unit) of the vehicle tables
_PARAMS = {
    "m_s": ("sprung mass (body)", "kg"), "m_u": ("unsprung mass (wheel)", "kg"),
    "k_s": ("suspension spring", "N/m"), "c_s": ("suspension damper", "N·s/m"),
    "k_t": ("tire stiffness", "N/m"), "c_t": ("tire damping", "N·s/m"),
    "m_c": ("body mass", "kg"), "J_c": ("body pitch inertia", "kg·m²"),
    "J_pitch": ("body pitch inertia", "kg·m²"), "J_roll": ("body roll inertia", "kg·m²"),
    "m_tf": ("front wheel mass", "kg"), "m_tr": ("rear wheel mass", "kg"),
    "k_tf": ("front tire stiffness", "N/m"), "k_tr": ("rear tire stiffness", "N/m"),
    "k_f": ("front suspension spring", "N/m"), "k_r": ("rear suspension spring", "N/m"),
    "c_f": ("front damper", "N·s/m"), "c_r": ("rear damper", "N·s/m"),
    "a": ("centre of mass to front axle", "m"), "b": ("centre of mass to rear axle", "m"),
    "track_f": ("front track", "m"), "track_r": ("rear track", "m"),
    "k_arb_f": ("front anti-roll bar", "N·m/rad"), "k_arb_r": ("rear anti-roll bar", "N·m/rad"),
}

_MODEL_MEANING = {
    "quarter": "one corner of the car: a quarter of the body's mass on one wheel",
    "half": "the half car of one side (bicycle model): the masses, inertia, springs, dampers "
            "and tires of one side of the car, one actuator per wheel",
    "full": "the whole car: four corners, each with its own spring, damper, tire and actuator",
}


def _method_line(name: str, result: StudyResult) -> str:
    sc = result.scenario
    what = _METHODS.get(name.removeprefix("clipped-"))
    if what is None:
        return f"<li><b>{html.escape(name)}</b></li>"
    try:  # a clipped-<m> law is made from <m>'s design and hardware
        opts = sc.design_options(name.removeprefix("clipped-"))
    except (KeyError, ParameterError):  # a name the scenario gives no options
        opts = {}
    sens = opts.get("sensors")
    act = opts.get("actuator")
    pay = opts.get("payload")
    sensors = ("body accelerometers above each wheel (noise "
               f"{sens.body_accel:g} m/s²/√Hz) and deflection sensors (noise "
               f"{sens.deflection:g} m/√Hz)" if sens is not None else "the scenario's sensors")
    if sens is not None and (sens.wheel_accel or sens.pitch_rate or sens.roll_rate):
        sensors += ", with wheel accelerometers or rate gyros"
    actuator = (f"a force actuator with a first-order lag of {act.bandwidth:g} rad/s"
                if act is not None else "the scenario's actuator")
    payload = f"±{100 * pay.mass:g} % sprung mass" if pay is not None else "the payload range"
    obj, meas, acts = (x.format(sensors=sensors, actuator=actuator, payload=payload)
                       for x in what)
    d = result.designs.get(name)
    if name.startswith("passive"):  # passive-opt's "controller" is its dampers' change
        order = "none (a passive suspension)"
    elif name == "scheduled":
        order = "gains scheduled by speed"
    elif d is not None and hasattr(getattr(d, "controller", None), "nstates"):
        n = d.controller.nstates
        order = "a static gain" if n == 0 else f"{n} states"
    else:
        order = "– (no design was made)"
    return (f"<li><b>{html.escape(name)}</b>: {html.escape(obj)}. Measures: "
            f"{html.escape(meas)}; actuator: {html.escape(acts)}; controller: "
            f"{html.escape(order)}.</li>")


def _what_was_compared(result: StudyResult) -> str:
    sc = result.scenario
    c = sc.constraints
    car = sc.vehicle
    mass = getattr(car, "m_c", None) or getattr(car, "m_s", None)
    whole = {"half": f"body mass {mass:g} kg on this side, {2 * mass:g} kg for the whole car",
             "quarter": f"body mass {mass:g} kg on this corner"}.get(car.kind,
                                                                     f"body mass {mass:g} kg")
    names = [*result.metrics] + [k for k in result.status if k not in result.metrics]
    return (f"<h2>What was compared</h2><p>Car: the {html.escape(car.kind)} model "
            f"({html.escape(_MODEL_MEANING.get(car.kind, ''))}; {whole}). "
            f"Road and motion: {html.escape(sc.label())}. Limits every design must keep on "
            f"this run: suspension stroke ≤ {c.stroke:g} m, dynamic tire load ≤ "
            f"{c.tire_load_ratio:g} × the static load (the tire-load ratio), force ≤ "
            f"{c.force:g} N per actuator. The methods:</p><ul>"
            + "".join(_method_line(k, result) for k in names) + "</ul>"
            + _weights_note(sc, names) +
            f"<p>{html.escape(_MODEL_LEAVES_OUT)} Linear model valid on this run: "
            f"<b>{'yes' if result.linear_model_valid else 'no'}</b> (passive tire-load ratio "
            f"{result.metrics['passive']['tire_load_ratio_peak']:.2f}).</p>")


#: the methods whose objective takes ``[weights.lqr]`` and ``[weights.comfort]``
_LQR_WEIGHTED = ("lqr", "preview")
_COMFORT_WEIGHTED = ("h2", "h2-of", "hinf-of", "ffhinf-of", "robust")


def _weights_note(sc, names) -> str:
    """A sentence naming the objective weights the scenario changed from the defaults (and
    the methods they reach); empty when none was changed."""
    import dataclasses

    from .synthesis import DEFAULT_LQR_WEIGHTS, ComfortWeights

    parts = []
    lqr = {k: v for k, v in sc.lqr_weights.items() if v != DEFAULT_LQR_WEIGHTS[k]}
    reach = [m for m in names if m.removeprefix("clipped-") in _LQR_WEIGHTED]
    if lqr and reach:
        parts.append("LQR weights (" + ", ".join(reach) + "): " + ", ".join(
            f"{k} {v:g} (default {DEFAULT_LQR_WEIGHTS[k]:g})" for k, v in lqr.items()))
    default = ComfortWeights()
    comfort = {f.name: getattr(sc.comfort_weights, f.name)
               for f in dataclasses.fields(ComfortWeights)
               if getattr(sc.comfort_weights, f.name) != getattr(default, f.name)}
    reach = [m for m in names if m.removeprefix("clipped-") in _COMFORT_WEIGHTED]
    if comfort and reach:
        parts.append("comfort weights (" + ", ".join(reach) + "): " + ", ".join(
            f"{k} {v:g} (default {getattr(default, k):g})" for k, v in comfort.items()))
    if not parts:
        return ""
    return ("<p>Objective weights changed by the scenario ([weights]): "
            + html.escape("; ".join(parts)) + ".</p>")


def _vehicle_table(car) -> str:
    rows = "".join(
        f"<tr><td class='txt'>{html.escape(_PARAMS.get(k, (k, ''))[0])}</td>"
        f"<td><code>{html.escape(k)}</code></td><td>{v:g}</td>"
        f"<td class='txt'>{html.escape(_PARAMS.get(k, ('', ''))[1])}</td></tr>"
        for k, v in car.to_dict().items())
    return ("<table><tr><th>parameter</th><th>name</th><th>value</th><th>unit</th></tr>"
            f"{rows}</table>")


def raw_rms(result: StudyResult) -> dict:
    """Controller → axis output → the RMS of the unweighted acceleration on the shared
    realisation (the table shows it beside the ISO-weighted value).

    Parameters
    ----------
    result : StudyResult
    """
    import numpy as np

    from .comfort import seat_axes

    axes = [a[0] for a in seat_axes(result.scenario.vehicle)]
    return {k: {a: float(np.sqrt(np.mean(np.square(r[a])))) for a in axes if a in r}
            for k, r in result.responses.items()}


def _share_above(x, fs: float, f: float) -> float:
    """Share of the power of ``x`` above ``f`` Hz (Welch)."""
    import numpy as np
    from scipy.signal import welch

    fr, p = welch(np.asarray(x), fs=fs, nperseg=min(len(x), 4096))
    total = np.trapezoid(p, fr)
    return float(np.trapezoid(p[fr >= f], fr[fr >= f]) / total) if total > 0 else 0.0


_AXIS = {"z_c_ddot": ("vertical", "Wk", "m/s²", 1.0), "z_s_ddot": ("vertical", "Wk", "m/s²", 1.0),
         "phi_c_ddot": ("pitch", "We", "rad/s²", 0.40),
         "theta_c_ddot": ("roll", "We", "rad/s²", 0.63)}
_WEIGHTED_KEY = {"phi_c_ddot": "pitch_w", "theta_c_ddot": "roll_w"}


def _weighted_vs_raw(result: StudyResult, winner) -> str:
    """Both the ISO-weighted and the raw RMS of every axis, with why they can disagree."""
    from .comfort import seat_axes

    m = result.metrics
    raw = raw_rms(result)
    axes = [a[0] for a in seat_axes(result.scenario.vehicle)]
    head = "".join(
        f"<th>{_AXIS[a][0]} weighted<br><small>{'Wk' if _AXIS[a][1] == 'Wk' else 'We × '}"
        f"{'' if _AXIS[a][1] == 'Wk' else f'{_AXIS[a][3]:.2f} m/rad'}, m/s²</small></th>"
        f"<th>{_AXIS[a][0]} raw<br><small>{_AXIS[a][2]}</small></th>" for a in axes)
    rows = ""
    disagree = []
    for k in m:
        if k not in raw:
            continue
        cells = ""
        for a in axes:
            wk = "a_w" if _AXIS[a][1] == "Wk" else _WEIGHTED_KEY[a]
            wv, rv = m[k].get(wk), raw[k].get(a)
            pw, pr = m["passive"].get(wk), raw["passive"].get(a)
            cells += (f"<td>{_fmt(wv)}{_rel(wv, pw, k)}</td>"
                      f"<td>{_fmt(rv)}{_rel(rv, pr, k)}</td>")
            if k != "passive" and wv and pw and rv and pr and (wv < pw) != (rv < pr) and \
                    min(abs(wv / pw - 1), abs(rv / pr - 1)) >= 0.02:
                fs = result.scenario.fs
                disagree.append(
                    f"{k} {_AXIS[a][0]}: weighted {100 * (wv / pw - 1):+.0f} %, raw "
                    f"{100 * (rv / pr - 1):+.0f} %; its power above 2 Hz is "
                    f"{100 * _share_above(result.responses[k][a], fs, 2.0):.0f} % of the "
                    f"total against "
                    f"{100 * _share_above(result.responses['passive'][a], fs, 2.0):.0f} % passive")
        mark = " ★" if k == winner else ""
        rows += f"<tr{_row_class(k, winner)}><th>{html.escape(k)}{mark}</th>{cells}</tr>"
    if len(axes) == 1:
        why = ("The ISO 2631-1 weighting Wk counts each frequency by how much a seated person "
               "feels it (largest at 4–8 Hz, 0.48 at 1 Hz): the weighted and the raw RMS can "
               "change differently when a controller moves vibration between frequencies; the "
               "RMS(t) figure below shows the raw values.")
    else:
        why = ("The ISO 2631-1 weightings count each frequency by how much a seated person feels "
               "it: Wk (vertical) is largest at 4–8 Hz; We (pitch, roll) is flat to 1 Hz and "
               "falls as 1/f above it (0.51 at 2 Hz, 0.13 at 8 Hz), and the pitch acceleration "
               "in rad/s² is turned into a seat acceleration in m/s² by the ISO factor "
               "0.40 m/rad (roll 0.63 m/rad). A controller that removes the body's slow pitch "
               "(about 1 Hz) while letting more through near the wheel-hop frequencies "
               "(8–9 Hz) lowers the weighted value and can raise the raw RMS — the RMS(t) "
               "figure below shows the raw values.")
    if disagree:
        why += " Here: " + "; ".join(disagree) + "."
    return ("<h3>Weighted and raw RMS of every axis</h3>"
            "<p>Over the whole run, on the shared road realisation; in brackets the change "
            f"against passive.</p><table><tr><th>controller</th>{head}</tr>{rows}</table>"
            f"<p>{html.escape(why)}</p>")


def _rel(x, y, name) -> str:
    """`` (+12 %)`` against passive, nothing on the passive row itself."""
    if name == "passive" or x is None or not y:
        return ""
    return f" <small>({100 * (x / y - 1):+.0f} %)</small>"


def _row_class(name, winner) -> str:
    return " class='win'" if name == winner else ""


def _broken_cells(result: StudyResult, name: str) -> set:
    """The metric keys of ``name`` whose value on this run is over its limit."""
    c = result.scenario.constraints
    m = result.metrics.get(name, {})
    limit = {k: c.stroke for k in m if k.startswith("stroke_peak")}
    limit.update(tire_load_ratio_peak=c.tire_load_ratio, force_peak_n=c.force)
    return {k for k, lim in limit.items() if m.get(k) is not None and m[k] > lim}


def _has_scheduled(result: StudyResult) -> bool:
    """Whether the study has a time-varying (speed-scheduled) design: its exact values are a
    Monte Carlo (the controller interface, ``ridebands.synthesis.controller``)."""
    return any(not d.time_invariant for d in result.designs.values())


def _max_real_eig(d):
    """The slowest closed-loop pole's real part (the verification's, else from the loop)."""
    v = d.verified.get("max_real_eig")
    if v is None and getattr(getattr(d, "closed_loop", None), "A", None) is not None:
        import numpy as np

        A = np.asarray(d.closed_loop.A, dtype=float)
        v = float(np.max(np.linalg.eigvals(A).real)) if A.size else None
    return v


def _metric_table(result: StudyResult, keys, winner, title: str) -> str:
    m = result.metrics
    c = result.scenario.constraints
    limit = {"tire_load_ratio_peak": c.tire_load_ratio, "force_peak_n": c.force}
    head = "".join(f"<th>{html.escape(_label(k)[0])}<br><small>{html.escape(_label(k)[1])}"
                   + (f"; limit {limit.get(k, c.stroke):g}" if k in limit or
                      k.startswith("stroke") else "") + "</small></th>" for k in keys)
    rows = ""
    for name in m:
        bad = _broken_cells(result, name)
        cells = "".join(
            f"<td{' class=bad' if k in bad else ''}>{_fmt(m[name].get(k))}</td>" for k in keys)
        mark = " ★" if name == winner else ""
        rows += (f"<tr{_row_class(name, winner)}><th>{html.escape(name)}{mark}</th>"
                 f"<td>{html.escape(result.status[name]['status'])}</td>{cells}</tr>")
    return (f"<h3>{html.escape(title)}</h3><table><tr><th>controller</th><th>limits</th>"
            f"{head}</tr>{rows}</table>")


def _broken_list(result: StudyResult) -> str:
    items = [f"<li><b>{html.escape(k)}</b>: {html.escape(st['status'])} — "
             f"{html.escape(st.get('message') or '')}</li>"
             for k, st in result.status.items() if st["status"] != "ok"]
    return ("<p>Designs that broke a limit or failed, with the reason:</p><ul>"
            + "".join(items) + "</ul>") if items else ""


def _band_changes(band, modes=None) -> list:
    """Where the tracked ridge jumps between modes: (time, from Hz, to Hz) for each jump of
    more than a factor 2 between consecutive slices with power — with ``modes`` (the car's
    natural frequencies, Hz), only a jump whose two ends are nearest different modes."""
    import numpy as np

    def mode(x):
        return None if modes is None else int(np.argmin(np.abs(np.asarray(modes) - x)))

    f = np.asarray(band.f_peak, dtype=float)
    t = np.asarray(band.t, dtype=float)
    ok = np.flatnonzero(np.isfinite(f) & (f > 0))
    jumps = []
    for i, j in zip(ok[:-1], ok[1:], strict=True):
        if max(f[i], f[j]) / min(f[i], f[j]) > 2.0 and \
                (modes is None or mode(f[i]) != mode(f[j])):
            jumps.append((float(t[j]), float(f[i]), float(f[j])))
    return jumps


def _band_note(result: StudyResult) -> str:
    s = result.dfd["summary"]
    src = ("the passive car's evolutionary PSD (pseudo-excitation: the ensemble average over "
           "roads of this class, not one realisation), Wk-weighted body acceleration")
    fixed = result.scenario.controllers["band"] != "auto"
    text = (f"<p>The band is tracked on {src}: {s['f_lo']:.2f}–{s['f_hi']:.2f} Hz, centre "
            f"{s['f_center']:.2f} Hz (power-weighted medians over the run). The design band "
            f"{result.band_hz[0]:.2f}–{result.band_hz[1]:.2f} Hz is "
            + ("the scenario's fixed <code>[controllers] band</code>" if fixed else
               "that tracked band") + ". The spectrogram figure tracks the band on one road "
            "realisation instead, so its ridge wanders more than this one "
            "(<code>ridebands dfd --source epsd</code> gives this band).</p>")
    real = _realisation_band(result)
    if real is not None:
        text += (f"<p>On this run's road realisation (the spectrogram figure) the passive car's "
                 f"band is {real['f_lo']:.2f}–{real['f_hi']:.2f} Hz, centre "
                 f"{real['f_center']:.2f} Hz.</p>")
        ratio = real["f_center"] / s["f_center"]
        if not 0.5 <= ratio <= 2.0:
            text += ("<p class='warn'>Warning: the realisation and the ensemble put the band "
                     "in different modes (centres "
                     f"{real['f_center']:.2f} and {s['f_center']:.2f} Hz): the spectrogram of "
                     "one road over a finite window and the evolutionary PSD weigh the narrow "
                     "body resonance and the broad wheel-hop peak differently. "
                     + ("The designs use the scenario's fixed band" if fixed else
                        "The designs use the ensemble's band")
                     + "; of the comparison, only the band designs (ffhinf, ffhinf-of) and "
                     "the in-band peak depend on it.</p>")
    import numpy as np

    from .vehicles import modes_hz

    modes = np.asarray(modes_hz(result.scenario.model()), dtype=float)
    jumps = _band_changes(result.dfd["band"], modes)
    if jumps:

        def near(f):
            return f"{modes[np.argmin(np.abs(modes - f))]:.2f} Hz"

        t, f0, f1 = jumps[0]
        text += (f"<p class='warn'>Warning: the tracked band changes mode during the run "
                 f"({len(jumps)} jump{'s' if len(jumps) > 1 else ''}; the first at t = "
                 f"{t:.1f} s, from {f0:.2f} Hz, nearest the car's mode at {near(f0)}, to "
                 f"{f1:.2f} Hz, nearest its mode at {near(f1)}; the car's modes: "
                 + ", ".join(f"{m:.2f}" for m in sorted(modes)) + " Hz). A single design band "
                 "is a compromise here; the scheduled design follows the band with "
                 "speed.</p>")
    return text


def _margins_table(result: StudyResult) -> str:
    """The loops' margins at the plant input: disk margins (all inputs at once, then one
    actuator loop at a time with the others closed) and classical margins."""
    rows = ""
    reasons = []
    for k, mg in result.margins.items():
        if "reason" in mg:
            reasons.append(f"{k}: {mg['reason']}")
            continue
        loops = mg["loops"]
        first = True
        for u, lp in loops.items():
            head = (f"<th rowspan={len(loops)}>{html.escape(k)}</th>"
                    f"<td rowspan={len(loops)}>{mg['disk_margin']:.3f}</td>"
                    f"<td rowspan={len(loops)}>±{mg['disk_gain_margin_db']:.2f}</td>"
                    f"<td rowspan={len(loops)}>±{mg['disk_phase_margin_deg']:.1f}</td>"
                    if first else "")
            first = False
            gm = "none" if lp["gain_margin_db"] is None else f"{lp['gain_margin_db']:+.2f}"
            pm = "none" if lp["phase_margin_deg"] is None else f"{lp['phase_margin_deg']:.1f}"
            rows += (f"<tr>{head}<td>{html.escape(u)}</td><td>{lp['disk_margin']:.3f}</td>"
                     f"<td>±{lp['disk_gain_margin_db']:.2f}</td>"
                     f"<td>±{lp['disk_phase_margin_deg']:.1f}</td><td>{gm}</td><td>{pm}</td>"
                     "</tr>")
    if not rows and not reasons:
        return ""
    note = ("<p>Not analysed: " + html.escape("; ".join(reasons)) + ".</p>") if reasons else ""
    return f"""<h2>Loop margins at the plant input</h2>
<p>The loop is broken at the actuator command (the plant input), L = −K·P. The disk margin α
(balanced, <code>control.disk_margins</code>) is the largest simultaneous gain and phase change
the loop tolerates, given as the gain change in dB and the phase change in degrees: first with
every actuator perturbed at once, then one actuator loop at a time with the others closed,
beside that loop's classical gain margin (dB; negative: a gain <em>reduction</em>
destabilises; none: no phase crossover) and phase margin (<code>control.stability_margins</code>).
The classical margins are never below the disk ones (up to the resolution of the frequency
grid, 300 points from 0.05 to 200 Hz); a disk margin under about 0.3 (±2.6 dB,
±17°) is small for an active suspension.</p>
<table><tr><th>design</th><th>disk α, all</th><th>gain, dB</th><th>phase, °</th>
<th>actuator</th><th>disk α</th><th>gain, dB</th><th>phase, °</th><th>classical gain margin, dB</th>
<th>phase margin, °</th></tr>{rows}</table>{note}"""


def _realisation_band(result: StudyResult):
    """The passive car's band tracked on the shared realisation (the spectrogram figure's),
    summarised; None when there is no realisation."""
    from . import timefreq
    from .comfort import seat_axes

    z = seat_axes(result.scenario.vehicle)[0][0]
    y = result.responses.get("passive", {}).get(z)
    if y is None:
        return None
    sc = result.scenario
    tf = timefreq.spectrogram(y, sc.fs, speed=sc.motion.v)
    return timefreq.track_band(tf).summary()


def _provenance(result: StudyResult, command: str | None) -> str:
    import datetime

    from . import __version__

    total = result.timings.get("total", sum(v for v in result.timings.values()
                                            if isinstance(v, int | float)))
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    cmd = f"; command <code>{html.escape(command)}</code>" if command else ""
    return (f"<p><small>Generated by ridebands {html.escape(__version__)} on {when}{cmd}; the "
            f"study ran {total:.1f} s.</small></p>")


_BOUND = {"lqr": "LQR cost (trace, weighted)", "h2": "H2 norm (comfort, weighted)",
          "h2-of": "H2 norm (comfort, weighted)", "robust": "worst-vertex H2 norm",
          "hinf": "γ, H∞ of z̈ (m/s²)/(m/s)", "ffhinf": "γ on the band, (m/s²)/(m/s)",
          "hinf-of": "γ, H∞ of z̈ (m/s²)/(m/s)", "ffhinf-of": "γ on the band, (m/s²)/(m/s)",
          "passive-opt": "a_v of the tuned car, m/s²", "scheduled": "largest γ of the bank"}


def render_report(result: StudyResult, figures: dict, *, command: str | None = None) -> str:
    """The HTML page.

    Parameters
    ----------
    result : StudyResult
    figures : dict
        Caption → PNG path.
    command : str, optional
        The command line that made the study, for the provenance footer.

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
    keys = metric_keys(sc.vehicle)
    mc_note = " (the scheduled design's: Monte Carlo)" if _has_scheduled(result) else ""
    winner = result.recommended()
    comfort_keys = [k for k in keys if k.startswith(("a_v", "a_w", "pitch", "roll"))
                    or k in ("vdv", "mtvv")]
    limit_keys = [k for k in keys if k not in comfort_keys]
    designs = "".join(
        f"<tr><th>{html.escape(k)}</th><td class='txt'>"
        f"{html.escape(_BOUND.get(k, ''))}</td><td>{_fmt(d.bound)}</td>"
        f"<td class='txt'>{html.escape(str(d.solver.get('status')))}</td>"
        f"<td>{_fmt(d.solver.get('time_s'))}</td><td>{_fmt(_max_real_eig(d))}"
        f"</td><td>{html.escape(result.status[k]['status'])}</td>"
        f"<td class='txt'>{html.escape(_optimality_cell(result.optimality.get(k)))}"
        "</td></tr>"
        for k, d in result.designs.items())
    figs = "".join(f"<figure>{_img(p)}<figcaption>{html.escape(c)}</figcaption></figure>"
                   for c, p in figures.items())
    concl = "".join(f"<li>{html.escape(c)}</li>" for c in conclusions(result))
    realism = _realism_table(result.realism)
    cached = ("<p>From the design cache (the same scenario, band and ridebands version; "
              "<code>--no-cache</code> redoes them): "
              + html.escape(", ".join(result.from_cache)) + ".</p>") if result.from_cache else ""
    win = (f"<p>★ marks the recommended design: {html.escape(winner)} (the buildable design "
           "with the lowest a_v within every limit). Cells in red break a limit.</p>"
           if winner else "<p>No buildable design stays within every limit: none is "
           "recommended. Cells in red break a limit.</p>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ridebands study</title>
<style>
body {{ font-family: sans-serif; max-width: 860px; margin: 1em auto; padding: 0 1em;
        color: #222; line-height: 1.35; }}
table {{ border-collapse: collapse; font-size: 0.78em; margin: 0.8em 0; max-width: 100%; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.4em; text-align: right; }}
td {{ white-space: nowrap; }} td.txt {{ white-space: normal; text-align: left; }}
tr.win th, tr.win td {{ background: #e8f4e8; font-weight: bold; }}
td.bad {{ color: #b00; font-weight: bold; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; }}
figcaption {{ color: #555; font-size: 0.9em; }}
.warn {{ color: #a00; font-weight: bold; }}
</style></head><body>
<h1>ridebands study: passive against active suspension</h1>
{_LIFT_OFF if not result.linear_model_valid else ''}
{_what_was_compared(result)}
<h2>Model</h2><p>{html.escape(sc.vehicle.kind)} car — {html.escape(
        _MODEL_MEANING.get(sc.vehicle.kind, ''))}:</p>
{_vehicle_table(sc.vehicle)}
<h2>Dynamic frequency domain and designs</h2>
{_band_note(result)}
<p>Every design is verified on this scenario (its road realisation, car, motion and delay).
“bound” is each synthesis' own certified figure, in the units of its own objective (the
column before it says which), so bounds of different methods are not comparable with one
another; “max Re λ” is the real part of the slowest closed-loop pole (negative: stable; the
closer to 0, the slower the slowest mode decays); “limits on this run” is the time-domain check
of stroke, tire load and force on this scenario.</p>
<table><tr><th>design</th><th>what its bound is</th><th>bound</th><th>solver status</th>
<th>solve time (s)</th><th>max Re λ (1/s)</th><th>limits on this run</th>
<th>against the limit of performance</th></tr>{designs}</table>
<p>The limit of performance of a design's own objective and limits is bracketed by an upper
bound a real controller reaches (the Youla parametrization, verified) and a lower bound no
stabilising controller can beat (frequency-wise for H∞, the Riccati optimum or its Lagrangian
for H2); the design's gap is its value over the upper bound.</p>
{cached}
<h2>Comparison</h2>
<p>Time-domain metrics from one road realisation shared by every controller; “exact” values
are the ensemble over roads of this class by the pseudo-excitation method{mc_note}.
a_v is the ISO 2631-1 total value √(a_w² + pitch² + roll²) of the weighted axes; a_w
the Wk-weighted vertical acceleration; pitch and roll are We-weighted and multiplied by the
seat factors 0.40 and 0.63 m/rad, which turn rad/s² into m/s² at the seat.</p>
{win}
{_metric_table(result, comfort_keys, winner, "Comfort (ISO 2631-1)")}
{_metric_table(result, limit_keys, winner, "Limits and frequency-domain figures")}
{_weighted_vs_raw(result, winner)}
{_broken_list(result)}
{realism}
{_margins_table(result)}
{_nonlinear_table(result.nonlinear)}
<h2>Conclusions</h2><ul>{concl}</ul>
<h2>Figures</h2>{figs}
{_provenance(result, command)}
</body></html>
"""


#: the report's PNGs, dots per inch (a 10.5-inch figure is 1050 px, over the page's 860), and
#: their zlib level (3: a third less time than the default 6 for 2–10 % larger files)
FIGURE_DPI, PNG_COMPRESS = 100, 3


def _figure_jobs(result: StudyResult) -> list:
    """(file stem, caption, a function drawing the figure) of every figure of the report."""
    from . import plotting, timefreq

    sc = result.scenario
    jobs = []
    passive = sc.model(road_input="velocity")
    loops = {k: d.closed_loop for k, d in result.designs.items()}
    sched = [k for k, d in result.designs.items() if d.method == "scheduled"]
    sched_note = f" ({', '.join(sched)}: the gain at the mean speed)" if sched else ""
    jobs.append(("bode", "Bode plots (gain and phase) of the body accelerations per road "
                 "velocity, every controller, design band shaded: look for the gain inside the "
                 "band against passive (black), and what happens at the wheel hop (8–10 Hz)",
                 lambda: plotting.plot_design_bode(
                     loops, passive, band=result.band_hz,
                     title="Body accelerations per road velocity" + sched_note)[0]))
    jobs.append(("transmissibility", "Transmissibilities of the suspension strokes and the "
                 "dynamic tire loads, each per the road velocity under its wheel, every "
                 "controller against passive (black), design band shaded: what the comfort "
                 "costs in stroke and in grip, frequency by frequency (the limits are on their "
                 "peaks in the time domain: see the limits table)",
                 lambda: plotting.plot_transmissibility(
                     loops, passive, band=result.band_hz,
                     title="Suspension strokes and dynamic tire loads per the road velocity "
                     "under the same wheel" + sched_note)[0]))
    noisy = sorted(k for k, d in result.designs.items()
                   if getattr(d.closed_loop, "noise_inputs", None))
    caption = ("RMS(t) of the raw (unweighted) body accelerations, the ensemble over roads "
               + ("(PEM; scheduled: Monte Carlo, 99 % band)" if _has_scheduled(result)
                  else "(PEM)")
               + " — not the ISO-weighted values of "
               "the comfort table: see “Weighted and raw RMS” for why they can differ")
    if noisy:
        caption += (f"; {', '.join(noisy)} start above zero: the sensor noise reaches the "
                    "body through the controller from t = 0, the road's share builds up")
    jobs.append(("rms", caption, lambda: plotting.plot_rms(
        result.rms, outputs=list(result.rms["passive"].rms), x="time")[0]))
    best = result.recommended() or result.best_ideal() or "passive"
    which = ("the recommended design" if best == result.recommended() else
             "the best ideal design (a bound)" if best != "passive" else "no active design")

    def spectrograms():
        z = list(result.rms["passive"].rms)[0]
        tf = {k: timefreq.spectrogram(result.responses[k][z], sc.fs, speed=sc.motion.v)
              for k in {"passive", best}}
        bands = {k: timefreq.track_band(v) for k, v in tf.items()}
        return plotting.plot_spectrogram_pair(tf["passive"].weighted("Wk"), bands["passive"],
                                              tf[best].weighted("Wk"), bands[best],
                                              labels=("passive", best))[0]

    jobs.append(("spectrograms", f"Spectrograms of one road realisation, passive and {which} "
                 f"({best}), with the band tracked on it (red: the strongest frequency at each "
                 "time; white dashed: the band edges)", spectrograms))
    c = sc.constraints
    limits = {k: c.stroke for k in metric_keys(sc.vehicle) if k.startswith("stroke_peak")}
    limits.update(tire_load_ratio_peak=c.tire_load_ratio, force_peak_n=c.force)
    jobs.append(("metrics", "Every metric relative to the passive car (1 = passive, lower is "
                 "better); the dashed red lines are the limits in the same scale, a red ✕ marks "
                 "a bar that breaks one",
                 lambda: plotting.plot_metrics(result.metrics, limits=limits)[0]))
    jobs.append(("dfd", "Dynamic frequency domain of the passive car, tracked on its "
                 "evolutionary PSD (the ensemble over roads): the band the designs aim at, and "
                 "where it jumps between the car's modes as the speed changes",
                 lambda: plotting.plot_dfd(
                     result.dfd["tfr"].weighted("Wk"), result.dfd["band"],
                     title="Passive car: evolutionary PSD (Wk) and its DFD")[0]))
    poles = {"passive": None, **{k: mg["poles"] for k, mg in result.margins.items()
                                 if "poles" in mg}}
    if len(poles) > 1:
        poles["passive"] = next(mg["passive_poles"] for mg in result.margins.values()
                                if "passive_poles" in mg)
        jobs.append(("poles", "Closed-loop poles of every analysed design against the passive "
                     "car (crosses): further left is faster decay, the dotted lines are "
                     "constant damping ratios", lambda: plotting.plot_poles(poles)[0]))
    if any(result.nonlinear.values()):
        jobs.append(("nonlinear", "Event probabilities of the nonlinear loops (wheel lift-off, "
                     "bump stop, saturation)",
                     lambda: plotting.plot_nonlinear_events(result.nonlinear)[0]))
    return jobs


def _core_free() -> bool:
    """Whether a core is idle besides this process's (the last minute's load average below
    the cores less one half): only then do the figures gain from worker processes — on a
    loaded machine two workers take longer than this process alone (their start-up, and a
    share of the same cores)."""
    import os

    try:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else \
            (os.cpu_count() or 1)
        return os.getloadavg()[0] < cores - 0.5
    except OSError:
        return False


def _result_digest(result: StudyResult) -> str:
    """SHA-256 of what a study's figures are drawn from, as the design cache keys its
    entries: the scenario (its [run] time limit apart) and the band, which with the code and
    the libraries (in :meth:`~ridebands.cache.DesignCache.key`) determine every design,
    response and statistic, and the study's summary without its timings, notes and cache
    hits (the controllers, their figures and the realism stages: any difference is a miss)."""
    import hashlib

    def scrub(v):
        if isinstance(v, dict):
            return {k: scrub(x) for k, x in v.items()
                    if k not in ("timings_s", "from_cache", "notes") and not str(k).endswith(
                        "time_s")}
        if isinstance(v, list | tuple):
            return [scrub(x) for x in v]
        return v

    text = json.dumps(scrub(result.to_dict()), sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()


def _draw_figures(result: StudyResult, folder: Path, cache=None) -> dict:
    """Every figure of the report drawn and written as ``folder/<stem>.png``, on the worker
    processes when a core is free (:func:`_core_free`; the figures are independent):
    caption → path. With a :class:`ridebands.cache.DesignCache`, the PNGs of a study drawn
    before (the same scenario and summary, by the same code and libraries:
    :func:`_result_digest` in the cache key) are copied from it instead.
    The folder is the study's staging folder, swapped in whole, so each PNG is written
    directly (no temporary file of its own) and at its figure's size (no tight bounding
    box, which draws the figure twice)."""
    import matplotlib.pyplot as plt

    from . import plotting
    from .parallel import map_calls, workers_available

    jobs = _figure_jobs(result)
    key = None
    if cache is not None and cache.enabled:
        key = cache.key(kind="figures", result=_result_digest(result),
                        stems=[s for s, _, _ in jobs], dpi=FIGURE_DPI)
        pngs = cache.get(key, "figures", expect=dict)
        if pngs is not None and set(pngs) == {s for s, _, _ in jobs}:
            out = {}
            for stem, caption, _ in jobs:
                (folder / f"{stem}.png").write_bytes(pngs[stem])
                out[caption] = folder / f"{stem}.png"
            return out
    workers = None if _core_free() else 1
    if workers_available(len(jobs), workers) > 1:  # fonts and the mathtext parser loaded
        plotting.warm_up_text()  # once, here, not in each worker

    def draw(stem, make):
        # no cyclic garbage collection while drawing: matplotlib's many small objects set it
        # off again and again over the study's arrays (a tenth of the figures' time)
        was = gc.isenabled()
        gc.disable()
        try:
            with plt.rc_context(plotting.FIXED_TITLES):
                fig = make()
                path = folder / f"{stem}.png"
                try:
                    fig.savefig(path, dpi=FIGURE_DPI, format="png",
                                pil_kwargs={"compress_level": PNG_COMPRESS})
                finally:
                    plt.close(fig)
        finally:
            if was:
                gc.enable()
        return path

    paths = map_calls([lambda s=stem, m=make: draw(s, m) for stem, _, make in jobs],
                      workers=workers)
    if key is not None:
        cache.put(key, {stem: p.read_bytes() for (stem, _, _), p in zip(jobs, paths,
                                                                        strict=True)})
    return {caption: path for (_, caption, _), path in zip(jobs, paths, strict=True)}


def write_study(result: StudyResult, out, progress=None, *,
                command: str | None = None, cache=None) -> dict:
    """Write ``summary.json``, ``table.csv``, the PNGs and ``report.html`` into ``out``, all
    at once (a staging folder swapped in whole; :func:`ridebands.files.staging`).

    Parameters
    ----------
    result : StudyResult
    out : str or Path
    progress : callable, optional
    command : str, optional
        The command line that made the study, for the report's provenance footer.
    cache : ridebands.cache.DesignCache, optional
        Where the figures of a result drawn before are found (the study's cache; none:
        every figure is drawn).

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
    from .files import staging, write_text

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
        t_fig = time.perf_counter()
        hits = len(cache.hits) if cache is not None else 0
        figures = _draw_figures(result, tmp, cache)
        names.update({p.stem: p.name for p in figures.values()})
        cached = cache is not None and len(cache.hits) > hits
        if progress:
            progress(f"study: {len(figures)} figures{' (from the cache)' if cached else ''} "
                     f"[{time.perf_counter() - t_fig:.1f} s]")
        write_text(tmp / "report.html", render_report(result, figures, command=command))
        names["report"] = "report.html"
    out = Path(out)
    paths = {k: out / v for k, v in names.items()}
    if progress:
        progress(f"study: wrote summary.json, table.csv, {len(figures)} figures and report.html "
                 f"to {out}")
    return paths


