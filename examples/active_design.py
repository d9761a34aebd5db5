"""An LQR and a finite-frequency H∞ active suspension, verified on the paper's case.

Run: python examples/active_design.py
"""

from ridebands.synthesis import Constraints, design_ffhinf, design_lqr

limits = Constraints(stroke=0.08, tire_load_ratio=1.0, force=2500.0)
for design in (design_lqr(constraints=limits), design_ffhinf(constraints=limits,
                                                             band_hz=(4.0, 7.0))):
    v = design.verified
    print(f"{design.method}: in-band peak {v['band_peak']:.3f} (passive "
          f"{v['passive_band_peak']:.3f}) over 4-7 Hz, stroke {v['stroke_peak_m']:.3f} m, "
          f"tire-load ratio {v['tire_load_ratio_peak']:.2f}, force {v['force_peak_n']:.0f} N")
print("u = K x with K (N per state unit):")
print(design.K.round(0))
