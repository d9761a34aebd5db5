"""A small sweep run from Python on threads (the command line uses processes by default).

Run: python examples/small_sweep.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

from ridebands import sweep

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp()) / "sweep"
spec = out.parent / "small_sweep.toml"
spec.parent.mkdir(parents=True, exist_ok=True)
spec.write_text("""
[simulation]
duration = 2.0
[grid]
"vehicle.c_f" = [700.0, 1050.0, 1400.0]
"road.class" = ["B", "C"]
""")
counts = sweep.run_sweep(spec, out, scheduler="threads", workers=2, progress=False)
print(counts)
for row in sweep.read_results(out / "results.csv"):
    print(row["vehicle.c_f"], row["road.class"], f"a_v = {float(row['a_v']):.4f} m/s²")
