"""Nonlinear loops (#27): the batched nonlinear simulator against the linear ensemble, and the
paper case's semi-active laws against passive and the active ``h2-of``.

    python benchmarks/bench_nonlinear.py [--runs 100] [--timing-runs 1000] [--skip-full]
        [--skip-timing] [--skip-class-e] [--tune-runs 40]

Prints (1) the time of 1000 nonlinear realisations of the paper case (half car, 14 s at
1 kHz, semi-active dampers with 15 Hz valves and tire contact; ``order=2`` and ``order=4``)
beside 1000 linear ones (``simulate_ensemble``) in the same process, and the full car's;
(2) on the paper case, a_v of every law (a Monte Carlo of ``--runs`` realisations, the same
roads for every law) against passive, their stroke and tire-load peaks and the share of runs
beyond a limit (stroke 0.08 m, tire-load ratio 1, a wheel off the road): within the limits
when at most ``--exceedance`` (5 %) of the runs are, or the passive car's share; the gains
(skyhook: c_sky and its floor c_min; mixed: alpha and c_min; hybrid: c_sky, c_ground,
c_hot, r_on) tuned on ``--tune-runs`` fixed realisations of another seed, of which at most
``--tune-exceedance`` may break a limit; the active ``h2-of``'s
reduction (exact, PEM); and for the linear skyhook the constraint that binds (each relaxed
alone: the criterion, the valve lag, c_max, dissipativity); (3) class E at 20 m/s: the
probability of a wheel lift-off over the run for the passive car and each law, beside the
linear passive car's tire-load ratio.
"""

import argparse
import time

import numpy as np

import ridebands as rb
from ridebands import semiactive as sa
from ridebands.nonlinear_stats import nonlinear_statistics, probability_band, tune_law


def timing(car, n, label, chunk=None):
    t = np.arange(14001) / 1000.0
    road = rb.RandomInputs("C", rb.ConstantAcceleration(2.0), car, seed=0)
    outs = ["z_c_ddot", "phi_c_ddot"] if car.kind != "full" else ["z_c_ddot", "phi_c_ddot",
                                                                     "theta_c_ddot"]
    sys = rb.vehicle_model(car, road_input="velocity")
    t0, c0 = time.perf_counter(), time.process_time()
    lin = rb.simulate_ensemble(sys, t, road, n_runs=n, outputs=outs)
    t_lin, c_lin = time.perf_counter() - t0, time.process_time() - c0
    del lin
    nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0, valve_hz=15.0),
                           tire_contact=rb.TireContact())
    law = sa.Skyhook(car, mode="linear", c_sky=3.0)
    t_nl, c_nl = {}, {}
    for order in (2, 4):
        t0, c0 = time.perf_counter(), time.process_time()
        r = rb.simulate_nonlinear(car, t, road, n_runs=n, law=law, elements=nl, outputs=outs,
                                  chunk=chunk, order=order)
        t_nl[order], c_nl[order] = time.perf_counter() - t0, time.process_time() - c0
    print(f"{label}: {n} runs, linear simulate_ensemble {t_lin:.1f} s, simulate_nonlinear "
          f"order 2 (default) {t_nl[2]:.1f} s: ratio {t_nl[2] / t_lin:.2f}; order 4 "
          f"{t_nl[4]:.1f} s: ratio {t_nl[4] / t_lin:.2f} (lift-off in "
          f"{r.events['lift_off'].mean():.0%} of the runs); CPU time (the process's, less "
          f"the waits of a shared machine) {c_lin:.1f} / {c_nl[2]:.1f} / {c_nl[4]:.1f} s: "
          f"ratios {c_nl[2] / c_lin:.2f} / {c_nl[4] / c_lin:.2f}", flush=True)
    return t_lin, t_nl


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--tune-runs", type=int, default=40)
    ap.add_argument("--exceedance", type=float, default=0.05,
                    help="the share of runs allowed to break a limit")
    ap.add_argument("--tune-exceedance", type=float, default=0.0,
                    help="the same on the tuning's roads")
    ap.add_argument("--timing-runs", type=int, default=1000)
    ap.add_argument("--skip-full", action="store_true")
    ap.add_argument("--skip-timing", action="store_true")
    ap.add_argument("--timing-only", action="store_true")
    ap.add_argument("--skip-class-e", action="store_true")
    ap.add_argument("--c-sky", type=float, default=None, help="skip the skyhook tuning")
    ap.add_argument("--alpha", type=float, default=None, help="skip the mixed tuning")
    ap.add_argument("--hybrid", type=float, nargs=4, default=None,
                    metavar=("C_SKY", "C_GROUND", "C_HOT", "R_ON"),
                    help="skip the hybrid tuning")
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

    def full(law, el, n=N, roads=road, tt=t):
        try:
            return nonlinear_statistics(car, tt, roads, n_runs=n, law=law, elements=el)
        except rb.SimulationError as e:
            print(f"| (diverged: {e}) |", flush=True)
            return None

    def stats(law, el, n=N, roads=road, tt=t):
        st = full(law, el, n, roads, tt)
        return None if st is None else st.summary()

    def exceed(st):  # the share of runs that broke a limit, and its 95 % band
        k = st.exceeding(lim.stroke, lim.tire_load_ratio)
        return float(k.mean()), probability_band(int(k.sum()), st.n_runs)

    def tuned(make, bounds, x0):
        t0 = time.perf_counter()
        r = tune_law(make, bounds, car, t, tune_road, n_runs=a.tune_runs, elements=nl,
                     maxiter=24, stroke=lim.stroke, tire_load_ratio=lim.tire_load_ratio,
                     exceedance=a.tune_exceedance, x0=x0)
        print(f"  tuned {r['gains']} in {r['evaluations']} trials "
              f"({time.perf_counter() - t0:.0f} s), on the {a.tune_runs} tuning roads a_v "
              f"{r['value']:.4f}, runs beyond a limit {r['summary']['limit_exceedance']:.0%} "
              f"(feasible: {r['feasible']})", flush=True)
        return r["gains"]

    # the tuning's roads are others than the evaluation's (another seed), and on them no
    # more than --tune-exceedance of the runs may break a limit (a margin below --exceedance)
    tune_road = sc.random_inputs(road.seed + 1)
    print(f"\npaper case: tuning on {a.tune_runs} fixed realisations of another seed (at most "
          f"{a.tune_exceedance:.0%} of them may break the stroke or tire-load limit)",
          flush=True)
    g_sky = {"c_sky": a.c_sky, "c_min": 0.4} if a.c_sky else tuned(
        lambda c_sky, c_min: sa.Skyhook(car, mode="linear", c_sky=c_sky, c_min=c_min),
        {"c_sky": (0.8, 6.0), "c_min": (0.2, 0.8)}, {"c_sky": 1.8, "c_min": 0.35})
    g_mix = {"alpha": a.alpha, "c_min": 0.3} if a.alpha else tuned(
        lambda alpha, c_min: sa.MixedSHADD(car, alpha=alpha, c_min=c_min),
        {"alpha": (3.0, 40.0), "c_min": (0.2, 0.8)}, {"alpha": 5.0, "c_min": 0.3})
    # the hybrid: sky and ground gains, and the floor c_hot reached as the tire load nears
    # the static load (from c_min at the ratio r_on)
    names = ("c_sky", "c_ground", "c_hot", "r_on")
    g_hyb = dict(zip(names, a.hybrid, strict=True)) if a.hybrid else tuned(
        lambda c_sky, c_ground, c_hot, r_on: sa.Hybrid(car, c_sky=c_sky, c_ground=c_ground,
                                                       c_hot=c_hot, r_on=r_on),
        {"c_sky": (0.8, 6.0), "c_ground": (0.01, 3.0), "c_hot": (0.3, 3.0),
         "r_on": (0.2, 0.95)}, {"c_sky": 1.8, "c_ground": 0.05, "c_hot": 1.5, "r_on": 0.5})
    designs = {m: rb.synthesis.design(m, sc.design_context()) for m in ("lqr", "h2-of")}
    # the clipped LQR of a heavier tire-load weight (the scenario's [weights.lqr] load 1 → 5)
    designs["lqr (load 5)"] = rb.synthesis.design(
        "lqr", sc.replace(lqr_weights={"load": 5.0}).design_context())
    laws = {
        "skyhook (two-state)": sa.Skyhook(car),
        "skyhook (linear, c_sky 1.79: the mean-peak tuning)": sa.Skyhook(car, mode="linear",
                                                                          c_sky=1.79),
        f"skyhook (linear, c_sky {g_sky['c_sky']:.2f}, floor c_min {g_sky['c_min']:.2f})":
            sa.Skyhook(car, mode="linear", **g_sky),
        "groundhook": sa.Groundhook(car),
        "add": sa.ADD(car),
        f"mixed-sh-add (alpha {g_mix['alpha']:.1f} rad/s, c_min {g_mix['c_min']:.2f})":
            sa.MixedSHADD(car, **g_mix),
        "clipped-lqr": sa.make_law("clipped-lqr", car, design=designs["lqr"]),
        "clipped-lqr, [weights.lqr] load 5": sa.make_law("clipped-lqr", car,
                                                         design=designs["lqr (load 5)"]),
        "clipped-h2-of": sa.make_law("clipped-h2-of", car, design=designs["h2-of"]),
        "hybrid ([semiactive.hybrid] defaults)": sa.Hybrid(car),
        "hybrid (c_sky {c_sky:.2f}, c_ground {c_ground:.3f}, c_hot {c_hot:.2f}, r_on "
        "{r_on:.2f})".format(**g_hyb): sa.Hybrid(car, **g_hyb),
    }
    pst = full(None, rb.Nonlinearities(tire_contact=contact))
    p = pst.summary()
    allowed = max(a.exceedance, exceed(pst)[0])
    axes = rb.comfort.seat_axes(car)
    pem_p = rb.stochastic.comfort_value(sc.model(road_input="velocity"), axes, sc.road,
                                        sc.motion, np.linspace(0, sc.duration, 701))
    d = designs["h2-of"]
    noise = rb.study.loop_noise(d.closed_loop, sc)
    pem_a = rb.stochastic.comfort_value(d.closed_loop, axes, sc.road, sc.motion,
                                        np.linspace(0, sc.duration, 701), noise=noise)
    red_a = 1 - pem_a["a_v"] / pem_p["a_v"]
    print(f"\npaper case, {N} realisations (same roads for every law, not the tuning's); "
          f"passive a_v {p['a_v']:.4f} (PEM of the linear car "
          f"{pem_p['a_v']:.4f}); active h2-of a_v {pem_a['a_v']:.4f} by PEM: {red_a:.1%} lower "
          f"than passive. Within the limits: at most {allowed:.0%} of the runs (the larger of "
          f"{a.exceedance:.0%} and the passive car's share) break the stroke limit "
          f"{lim.stroke} m or the tire-load ratio {lim.tire_load_ratio:g} (a wheel off the "
          "road included)")
    print("| law | a_v | vs passive | share of h2-of's reduction | stroke peak (m), mean "
          "/ max over runs | tire-load ratio peak, mean / max | lift-off | runs beyond a "
          "limit (95 % band) | within limits | (mean peaks within) |")
    print("|---|---|---|---|---|---|---|---|---|---|")

    def row(name, st):
        s = st.summary()
        share, (lo, hi) = exceed(st)
        ok = share <= allowed + 1e-12
        old = (s["stroke_peak_mean_m"] <= lim.stroke
               and s["tire_load_ratio_peak_mean"] <= lim.tire_load_ratio)
        red = 1 - s["a_v"] / p["a_v"]
        print(f"| {name} | {s['a_v']:.4f} | {s['a_v'] / p['a_v']:.3f} | {red / red_a:.0%} | "
              f"{s['stroke_peak_mean_m']:.4f} / {s['stroke_peak_m']:.4f} | "
              f"{s['tire_load_ratio_peak_mean']:.3f} / {s['tire_load_ratio_peak']:.3f} | "
              f"{s['lift_off_probability']:.0%} | {share:.0%} ({lo:.0%}–{hi:.0%}) | "
              f"{'yes' if ok else 'no'} | {'yes' if old else 'no'} |", flush=True)
        return ok, old, s

    row("passive", pst)
    best = best_old = None
    for name, law in laws.items():
        st = full(law, nl)
        if st is None:
            continue
        ok, old, s = row(name, st)
        if ok and (best is None or s["a_v"] < best[1]["a_v"]):
            best = (name, s)
        if old and (best_old is None or s["a_v"] < best_old[1]["a_v"]):
            best_old = (name, s)
    for label, b in (("within the limits", best), ("by the mean peaks (the former criterion)",
                                                  best_old)):
        if b is None:
            print(f"\nno law is {label}")
            continue
        name, s = b
        tl = s["tire_load_ratio_peak_mean"] / p["tire_load_ratio_peak_mean"]
        sp = s["stroke_peak_mean_m"] / p["stroke_peak_mean_m"]
        print(f"\nbest {label}: {name}, a_v {1 - s['a_v'] / p['a_v']:.1%} lower than "
              f"passive ({(1 - s['a_v'] / p['a_v']) / red_a:.0%} of h2-of's reduction); "
              f"tire-load price {tl:.2f}× passive's peak, stroke {sp:.2f}×", flush=True)

    # which constraint binds: the linear skyhook (c_sky, floor c_min on a grid), the best
    # within the limits, with one constraint relaxed at a time
    cn = rb.nonlinear.corner_damping(car)

    class IdealSky:  # dissipativity relaxed: an ideal actuator, −c_sky·ż_s and a floor damper
        kind = "force"

        def __init__(self, c_sky, c_min):
            self.c_sky, self.c_min = c_sky, c_min

        def __call__(self, t_, sg):  # the passive damper cancelled, c_min·c_passive left
            return -self.c_sky * cn * sg.body_vel + (1.0 - self.c_min) * cn * sg.rel_vel

    def damper(c_min=0.2, c_max=3.0, valve=15.0):
        return rb.Nonlinearities(damper=rb.SemiActiveDamper(c_min, c_max, valve_hz=valve),
                                 tire_contact=contact)

    relax = {
        "none": lambda g, f: (sa.Skyhook(car, mode="linear", c_sky=g, c_min=f), nl, allowed),
        "the limits' criterion (mean peaks)":
            lambda g, f: (sa.Skyhook(car, mode="linear", c_sky=g, c_min=f), nl, None),
        "valve lag 15 Hz → none":
            lambda g, f: (sa.Skyhook(car, mode="linear", c_sky=g, c_min=f),
                          damper(valve=np.inf), allowed),
        "c_max 3 → 10": lambda g, f: (sa.Skyhook(car, mode="linear", c_sky=g, c_min=f,
                                                 c_max=10.0), damper(c_max=10.0), allowed),
        "dissipativity (an ideal actuator: −c_sky·ż_s, a floor damper c_min)":
            lambda g, f: (IdealSky(g, f), rb.Nonlinearities(tire_contact=contact), allowed),
    }
    print(f"\nlinear skyhook, best on a grid (c_sky 1, 1.8, 3; floor c_min 0.2, 0.3, 0.4, 0.5) "
          f"within the limits, one constraint relaxed at a time ({N} runs):")
    print("| relaxed | c_sky, c_min | a_v | vs passive | runs beyond a limit | lift-off |")
    print("|---|---|---|---|---|---|")
    for nm, mk in relax.items():
        found = None
        for f in (0.2, 0.3, 0.4, 0.5):
            for g in (1.0, 1.8, 3.0):
                lw, el, allow = mk(g, f)
                st = full(lw, el)
                if st is None:
                    continue
                s2 = st.summary()
                if allow is None:
                    ok = (s2["stroke_peak_mean_m"] <= lim.stroke
                          and s2["tire_load_ratio_peak_mean"] <= lim.tire_load_ratio)
                else:
                    ok = exceed(st)[0] <= allow + 1e-12
                if ok and (found is None or s2["a_v"] < found[2]["a_v"]):
                    found = (g, f, s2, exceed(st)[0])
        if found is None:
            print(f"| {nm} | none within | — | — | — | — |", flush=True)
            continue
        g, f, s2, share = found
        print(f"| {nm} | {g:g}, {f:g} | {s2['a_v']:.4f} | {s2['a_v'] / p['a_v']:.3f} | "
              f"{share:.0%} | {s2['lift_off_probability']:.0%} |", flush=True)

    if a.skip_class_e:
        return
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
