"""An LQR and a finite-frequency H∞ active suspension, each verified on the case the user
runs — here class C and class D roads with another seed, not the paper's. A design that breaks
a limit there (after the synthesis tightened its energy bound) is reported with the limit and
the value.

Run: python examples/active_design.py
"""

import ridebands as rb
from ridebands.synthesis import Constraints, design

limits = Constraints(stroke=0.08, tire_load_ratio=1.0, force=2500.0)
for road in ("C", "D"):
    # the case every design reads: car, limits, band, the time-domain check on this road
    ctx = rb.Scenario(road_class=road, seed=7, duration=10.0,
                      constraints=limits).design_context(band_hz=(4.0, 7.0))
    for method in ("lqr", "ffhinf"):
        print(f"{method} on {ctx.check.label}:")
        try:
            d = design(method, ctx)
        except rb.LimitViolation as e:
            print(f"  {e.design.method}: breaks its limits on this road:",
                  ", ".join(f"{k} {v:.3g} > {lim:g}" for k, (v, lim) in e.broken.items()))
            continue
        v = d.verification
        print(f"  {d.method}: in-band peak {v.band_peak:.3f} (passive "
              f"{v.passive_band_peak:.3f}) over 4-7 Hz, stroke {v.stroke_peak_m:.3f} m, "
              f"tire-load ratio {v.tire_load_ratio_peak:.2f}, force {v.force_peak_n:.0f} N")
        print("  u = K x with K (N per state unit):")
        print(d.K.round(0))
