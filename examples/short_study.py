"""A short passive-versus-active study with its report (the full one: `ridebands study`).

Run: python examples/short_study.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

from ridebands import report, study
from ridebands.scenario import Scenario

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp()) / "study"
result = study.run_study(Scenario(duration=6.0), methods=["passive", "lqr"])
paths = report.write_study(result, out)
for name, m in result.metrics.items():
    print(f"{name:8s} {result.status[name]['status']:3s} a_v {m['a_v']:.3f} m/s², "
          f"peak force {m['force_peak_n']:.0f} N")
print("recommended:", result.recommended())
print("report:", paths["report"])
