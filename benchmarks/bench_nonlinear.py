"""Nonlinear loops (#27): the batched nonlinear simulator against the linear ensemble, and the
paper case's semi-active laws against passive and the active ``h2-of``.

    python benchmarks/bench_nonlinear.py [--runs 100] [--timing-runs 1000] [--skip-full]

Prints (1) the time of 1000 nonlinear realisations of the paper case (half car, 14 s at
1 kHz, semi-active dampers with 15 Hz valves and tire contact) beside 1000 linear ones
(``simulate_ensemble``) in the same process, and the full car's; (2) on the paper case, a_v
of every law (a Monte Carlo of ``--runs`` realisations, the same roads for every law) against
passive, their stroke and tire-load peaks (the limits: stroke 0.08 m, tire-load ratio 1),
the gains tuned on 8 fixed realisations, the active ``h2-of``'s reduction (exact, PEM), and
for the best law the constraint that binds (each relaxed alone: dissipativity, c_max, valve
lag); (3) class E at 20 m/s: the probability of a wheel lift-off over the run for the passive
car and each law, beside the linear passive car's tire-load ratio.
"""

import argparse
import time

import numpy as np

import ridebands as rb
from ridebands import semiactive as sa
from ridebands.nonlinear_stats import nonlinear_statistics, tune_law


def timing(car, n, label, chunk=None):
    t = np.arange(14001) / 1000.0
    road = rb.RandomInputs("C", rb.ConstantAcceleration(2.0), car, seed=0)
    outs = ["z_c_ddot", "phi_c_ddot"] if car.kind != "full" else ["z_c_ddot", "phi_c_ddot",
                                                                     "theta_c_ddot"]
    sys = rb.vehicle_model(car, road_input="velocity")
    t0 = time.perf_counter()
    lin = rb.simulate_ensemble(sys, t, road, n_runs=n, outputs=outs)
    t_lin = time.perf_counter() - t0
    del lin
    nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0, valve_hz=15.0),
                           tire_contact=rb.TireContact())
    law = sa.Skyhook(car, mode="linear", c_sky=3.0)
    t0 = time.perf_counter()
    r = rb.simulate_nonlinear(car, t, road, n_runs=n, law=law, elements=nl, outputs=outs,
                              chunk=chunk)
    t_nl = time.perf_counter() - t0
    print(f"{label}: {n} runs, linear simulate_ensemble {t_lin:.1f} s, simulate_nonlinear "
          f"{t_nl:.1f} s: ratio {t_nl / t_lin:.2f} (lift-off in {r.events['lift_off'].mean():.0%}"
          " of the runs)", flush=True)
    return t_lin, t_nl


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--timing-runs", type=int, default=1000)
    ap.add_argument("--skip-full", action="store_true")
    ap.add_argument("--skip-timing", action="store_true")
    ap.add_argument("--timing-only", action="store_true")
    ap.add_argument("--c-sky", type=float, default=None, help="skip the skyhook tuning")
    ap.add_argument("--alpha", type=float, default=None, help="skip the mixed tuning")
    a = ap.parse_args()
    print("machine:", rb.__version__, flush=True)
    if not a.skip_timing:
        timing(rb.HalfCar(), a.timing_runs, "paper case (half car, 14 s at 1 kHz)")
        if not a.skip_full:
            timing(rb.FullCar(), a.timing_runs, "full car (14 s at 1 kHz)", chunk=500)
    if a.timing_only:
        return

    sc = rb.Scenario()
    car, t, road = sc.vehicle, sc.time_grid(), sc.random_inputs()
    lim = sc.constraints
    semi = rb.SemiActiveDamper(0.2, 3.0, valve_hz=15.0)
    contact = rb.TireContact()
    nl = rb.Nonlinearities(damper=semi, tire_contact=contact)
    N = a.runs

    def stats(law, el, n=N, roads=road, tt=t):
        try:
            return nonlinear_statistics(car, tt, roads, n_runs=n, law=law,
                                        elements=el).summary()
        except rb.SimulationError as e:
            print(f"| (diverged: {e}) |", flush=True)
            return None

    def within(s):  # a run's expected peaks (the mean over the runs), as the study's check
        return (s["stroke_peak_mean_m"] <= lim.stroke
                and s["tire_load_ratio_peak_mean"] <= lim.tire_load_ratio)

    def tuned(make, bounds):
        t0 = time.perf_counter()
        r = tune_law(make, bounds, car, t, road, n_runs=8, elements=nl, maxiter=10,
                     stroke=lim.stroke, tire_load_ratio=lim.tire_load_ratio)
        print(f"  tuned {r['gains']} in {r['evaluations']} trials ({time.perf_counter() - t0:.0f}"
              f" s), a_v on the 8 tuning roads {r['value']:.4f}", flush=True)
        return r["gains"]

    print("\npaper case: tuning on 8 fixed realisations (penalty beyond the limits)", flush=True)
    g_sky = {"c_sky": a.c_sky} if a.c_sky else tuned(
        lambda c_sky: sa.Skyhook(car, mode="linear", c_sky=c_sky), {"c_sky": (1.0, 8.0)})
    g_mix = {"alpha": a.alpha} if a.alpha else tuned(
        lambda alpha: sa.MixedSHADD(car, alpha=alpha), {"alpha": (3.0, 40.0)})
    designs = {}
    for m in ("lqr", "h2-of"):
        designs[m] = rb.synthesis.design(m, car, lim, road=sc.road, speed=sc.design_speed,
                                         actuator=sc.actuator, sensors=sc.sensors)
    laws = {
        "skyhook (two-state)": sa.Skyhook(car),
        f"skyhook (linear, c_sky {g_sky['c_sky']:.2f})": sa.Skyhook(car, mode="linear", **g_sky),
        "groundhook": sa.Groundhook(car),
        "add": sa.ADD(car),
        f"mixed-sh-add (alpha {g_mix['alpha']:.1f} rad/s)": sa.MixedSHADD(car, **g_mix),
        "clipped-lqr": sa.make_law("clipped-lqr", car, design=designs["lqr"]),
        "clipped-h2-of": sa.make_law("clipped-h2-of", car, design=designs["h2-of"]),
    }
    p = stats(None, rb.Nonlinearities(tire_contact=contact))
    axes = rb.comfort.seat_axes(car)
    pem_p = rb.stochastic.comfort_value(sc.model(road_input="velocity"), axes, sc.road,
                                        sc.motion, np.linspace(0, sc.duration, 701))
    d = designs["h2-of"]
    noise = rb.study.loop_noise(d.closed_loop, sc)
    pem_a = rb.stochastic.comfort_value(d.closed_loop, axes, sc.road, sc.motion,
                                        np.linspace(0, sc.duration, 701), noise=noise)
    red_a = 1 - pem_a["a_v"] / pem_p["a_v"]
    print(f"\npaper case, {N} realisations (same roads for every law); passive a_v "
          f"{p['a_v']:.4f} (PEM of the linear car {pem_p['a_v']:.4f}); active h2-of a_v "
          f"{pem_a['a_v']:.4f} by PEM: {red_a:.1%} lower than passive")
    print("| law | a_v | vs passive | share of h2-of's reduction | stroke peak (m), mean "
          "/ max over runs | tire-load ratio peak, mean / max | lift-off | within limits |")
    print("|---|---|---|---|---|---|---|---|")
    print(f"| passive | {p['a_v']:.4f} | 1 | — | {p['stroke_peak_mean_m']:.4f} / "
          f"{p['stroke_peak_m']:.4f} | {p['tire_load_ratio_peak_mean']:.3f} / "
          f"{p['tire_load_ratio_peak']:.3f} | {p['lift_off_probability']:.0%} | "
          f"{'yes' if within(p) else 'no'} |")
    best = None
    for name, law in laws.items():
        s = stats(law, nl)
        if s is None:
            continue
        red = 1 - s["a_v"] / p["a_v"]
        ok = within(s)
        print(f"| {name} | {s['a_v']:.4f} | {s['a_v'] / p['a_v']:.3f} | {red / red_a:.0%} | "
              f"{s['stroke_peak_mean_m']:.4f} / {s['stroke_peak_m']:.4f} | "
              f"{s['tire_load_ratio_peak_mean']:.3f} / {s['tire_load_ratio_peak']:.3f} | "
              f"{s['lift_off_probability']:.0%} | {'yes' if ok else 'no'} |", flush=True)
        if ok and (best is None or s["a_v"] < best[1]["a_v"]):
            best = (name, s, law)
    if best is None:
        best = min(((k, stats(v, nl), v) for k, v in list(laws.items())[:2]),
                   key=lambda e: e[1]["a_v"])
        print("no law is within the limits; the best skyhook instead")
    name, s, law = best
    print(f"\nbest within the limits: {name}, a_v {1 - s['a_v'] / p['a_v']:.1%} lower than "
          f"passive ({(1 - s['a_v'] / p['a_v']) / red_a:.0%} of h2-of's reduction); tire-load "
          f"price {s['tire_load_ratio_peak_mean'] / p['tire_load_ratio_peak_mean']:.2f}× "
          f"passive's peak, stroke {s['stroke_peak_mean_m'] / p['stroke_peak_mean_m']:.2f}×")
    # relax one constraint at a time (the best skyhook gains)
    c_sky = g_sky["c_sky"]
    cn = rb.nonlinear.corner_damping(car)

    class IdealSky:  # the passive damper cancelled: the whole damper force is −c_sky·ż_s
        kind = "force"

        def __call__(self, t_, sg):
            return -c_sky * cn * sg.body_vel + cn * sg.rel_vel

    relax = {
        "dissipativity (an ideal force actuator: damper force −c_sky·ż_s)":
            (IdealSky(), rb.Nonlinearities(tire_contact=contact)),
        "c_max 3 → 10": (sa.Skyhook(car, mode="linear", c_sky=c_sky, c_max=10.0),
                         rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 10.0, valve_hz=15.0),
                                           tire_contact=contact)),
        "c_min 0.2 → 0": (sa.Skyhook(car, mode="linear", c_sky=c_sky, c_min=0.0),
                          rb.Nonlinearities(damper=rb.SemiActiveDamper(0.0, 3.0, valve_hz=15.0),
                                            tire_contact=contact)),
        "valve lag 15 Hz → none": (sa.Skyhook(car, mode="linear", c_sky=c_sky),
                                   rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0),
                                                     tire_contact=contact)),
    }
    print(f"\nlinear skyhook (c_sky {c_sky:.2f}), one constraint relaxed at a time:")
    print("| relaxed | a_v | vs passive | stroke peak (m) | tire-load ratio peak |")
    print("|---|---|---|---|---|")
    for nm, (lw, el) in relax.items():
        s2 = stats(lw, el)
        if s2 is not None:
            print(f"| {nm} | {s2['a_v']:.4f} | {s2['a_v'] / p['a_v']:.3f} | "
                  f"{s2['stroke_peak_mean_m']:.4f} | {s2['tire_load_ratio_peak_mean']:.3f} |",
                  flush=True)

    # class E at 20 m/s
    scE = rb.Scenario(road_class="E", motion=rb.ConstantSpeed(20.0), duration=10.0)
    tE, roadE = scE.time_grid(), scE.random_inputs()
    lin = nonlinear_statistics(car, tE, roadE, n_runs=N).summary()
    print(f"\nclass E, 20 m/s, 10 s, {N} realisations: the linear passive car's tire-load ratio "
          f"peak {lin['tire_load_ratio_peak']:.2f} (mean over runs "
          f"{lin['tire_load_ratio_peak_mean']:.2f})")
    print("| law | lift-off probability (95 % band) | time airborne | a_v |")
    print("|---|---|---|---|")
    for nm, lw, el in [("passive", None, rb.Nonlinearities(tire_contact=contact))] + \
            [(k, v, nl) for k, v in laws.items()]:
        s3 = stats(lw, el, roads=roadE, tt=tE)
        if s3 is None:
            continue
        lo, hi = s3["lift_off_probability_band"]
        print(f"| {nm} | {s3['lift_off_probability']:.0%} ({lo:.0%}–{hi:.0%}) | "
              f"{s3['airborne_fraction']:.2%} | {s3['a_v']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
