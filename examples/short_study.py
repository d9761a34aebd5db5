"""A short passive-versus-active study with its report (the full one: `ridebands study`).

Run: python examples/short_study.py [OUT_DIR]
"""

import sys
import tempfile

from ridebands import study
from ridebands.scenario import Scenario

out = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp()
result = study.run_study(Scenario(duration=6.0), methods=["passive", "lqr"])
paths = study.write_study(result, out)
for name, m in result.metrics.items():
    print(f"{name:8s} a_w {m['a_w']:.3f} m/s², peak force {m['force_peak_n']:.0f} N")
print("report:", paths["report"])
