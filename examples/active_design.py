"""An LQR and a finite-frequency H∞ active suspension, each verified on the case the user
runs — here class C and class D roads with another seed, not the paper's. A design that breaks
a limit there (after the synthesis tightened its energy bound) is reported with the limit and
the value.

Run: python examples/active_design.py
"""

import ridebands as rb
from ridebands.synthesis import Constraints, design_ffhinf, design_lqr

car = rb.HalfCar()
limits = Constraints(stroke=0.08, tire_load_ratio=1.0, force=2500.0)
cases = [(rb.Scenario(road_class=c, seed=7, duration=10.0).check(), m)
         for c in ("C", "D") for m in ("lqr", "ffhinf")]
for check, method in cases:
    print(f"{method} on {check.label}:")
    try:
        if method == "lqr":
            design = design_lqr(car, limits, report_band=(4.0, 7.0), check=check)
        else:
            design = design_ffhinf(car, limits, band_hz=(4.0, 7.0), check=check)
    except rb.LimitViolation as e:
        print(f"  {e.design.method}: breaks its limits on this road:",
              ", ".join(f"{k} {v:.3g} > {lim:g}" for k, (v, lim) in e.broken.items()))
        continue
    v = design.verified
    print(f"  {design.method}: in-band peak {v['band_peak']:.3f} (passive "
          f"{v['passive_band_peak']:.3f}) over 4-7 Hz, stroke {v['stroke_peak_m']:.3f} m, "
          f"tire-load ratio {v['tire_load_ratio_peak']:.2f}, force {v['force_peak_n']:.0f} N")
    print("  u = K x with K (N per state unit):")
    print(design.K.round(0))
