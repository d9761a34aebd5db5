"""PTIM against Newmark and Wilson-θ on the paper's cantilever (Table 2, Figs. 4-5).

Run: python examples/validate_ptim.py
"""

from ridebands import beam

v = beam.validate(load_hz=[23.9], dts=[1e-3, 5e-4], duration=1.0)
print("FE frequencies (Hz):", [round(f, 2) for f in v.natural_frequencies_hz["fe"]])
print("paper Table 2 (Hz): ", v.natural_frequencies_hz["paper"])
for c in v.cases:
    print(f"dt = {c['dt']:g} s:", ", ".join(f"{m} {e:.1e}" for m, e in c["errors"].items()))
pe, _ = beam.single_mode_properties("newmark")
print(f"Newmark period elongation at dt/T = 0.1: {pe:.2f} %")
