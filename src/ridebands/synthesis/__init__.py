"""Active-suspension synthesis with cvxpy LMIs solved by Clarabel (layer 6; docs/control.md).

The engine (plant-agnostic, python-control's conventions):

* :func:`hinfsyn` — H∞ (entire band) or finite-frequency H∞ (``band_hz``), state or
  output feedback, hard limits (:class:`OutputLimit`), robust over vertex plants;
* :func:`h2syn` — H2 (LQG/LQR), the same options;
* :func:`lft` — the closed loop u = K·y; :mod:`~ridebands.synthesis.norms` — the
  independent norms; :mod:`~ridebands.synthesis.riccati` — the Riccati references.

Its first client, the vehicle family: :func:`suspension_plant` and :class:`Constraints`, the
designs :func:`design_lqr`, :func:`design_hinf`, :func:`design_ffhinf`,
:func:`design_scheduled`, each a verified :class:`Design`; :func:`design` dispatches by name;
:func:`verify_design` checks a closed loop on the caller's :class:`TimeDomainCheck`.
"""

from . import norms, riccati
from .designs import (
    DEFAULT_LQR_WEIGHTS,
    Design,
    design_ffhinf,
    design_hinf,
    design_lqr,
    state_feedback_loop,
)
from .engine import OutputLimit, SynthesisInfo, h2syn, hinfsyn, lft
from .methods import METHODS, design
from .norms import band_peak, h2_norm, hinf_norm, peak_gains
from .plants import Constraints, limit_outputs, performance_outputs, suspension_plant
from .scheduled import ScheduledDesign, design_scheduled, scheduled_response
from .verify import TimeDomainCheck, check_limits, verify_design

__all__ = [
    "Constraints",
    "DEFAULT_LQR_WEIGHTS",
    "Design",
    "METHODS",
    "OutputLimit",
    "ScheduledDesign",
    "SynthesisInfo",
    "TimeDomainCheck",
    "band_peak",
    "check_limits",
    "design",
    "design_ffhinf",
    "design_hinf",
    "design_lqr",
    "design_scheduled",
    "h2_norm",
    "h2syn",
    "hinf_norm",
    "hinfsyn",
    "lft",
    "limit_outputs",
    "norms",
    "peak_gains",
    "performance_outputs",
    "riccati",
    "scheduled_response",
    "state_feedback_loop",
    "suspension_plant",
    "verify_design",
]
