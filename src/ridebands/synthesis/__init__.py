"""Active-suspension synthesis with cvxpy LMIs solved by Clarabel (layer 6; docs/control.md).

The engine (plant-agnostic, python-control's conventions):

* :func:`hinfsyn` — H∞ (entire band) or finite-frequency H∞ (``band_hz``), state or
  output feedback, hard limits (:class:`OutputLimit`), robust over vertex plants;
* :func:`h2syn` — H2 (LQG/LQR), the same options;
* :func:`performance_limit` — the limit of performance (Youla/Q parametrization: a
  verified upper bound and a lower bound for every stabilising controller), :func:`optimality`;
* :func:`lft` — the closed loop u = K·y; :mod:`~ridebands.synthesis.norms` — the
  independent norms; :mod:`~ridebands.synthesis.riccati` — the Riccati references.

Its first client, the vehicle family: :func:`suspension_plant` and :class:`Constraints`, the
designs :func:`design_lqr`, :func:`design_hinf`, :func:`design_ffhinf`,
:func:`design_scheduled`, and the tuned passive baseline :func:`design_passive_opt`, each
a verified :class:`Design` (its per-method results typed, :class:`DesignDetails`,
:mod:`~ridebands.synthesis.details`); :func:`design` dispatches by name through the method registry
(:data:`REGISTRY`, :mod:`~ridebands.synthesis.methods`) on a :class:`DesignContext`;
:func:`verify_design` checks a closed loop on the caller's :class:`TimeDomainCheck`.

Designs an engineer could build (:mod:`~ridebands.synthesis.realistic`): the hardware
:class:`Actuator`, :class:`Sensors`, :class:`Payload` (from :mod:`ridebands.vehicles.hardware`),
:class:`ComfortWeights`; the plants
:func:`physical_plant`, :func:`comfort_plant`, :func:`hinf_plant`; the designs
:func:`design_h2` (ideal, comfort-weighted), :func:`design_h2_of`, :func:`design_hinf_of`,
:func:`design_robust`; :func:`output_feedback_loop`, :func:`payload_stability` (exact, by
the guardian map) and :func:`quadratic_stability`.

Preview (:mod:`~ridebands.synthesis.preview`): :func:`design_preview` (wheelbase and
look-ahead preview by the discrete Riccati equation on a distance-sampled delay line),
:func:`design_preview_bank` and :func:`simulate_preview` (exact τ(t) or a constant τ) in
:mod:`~ridebands.synthesis.preview_bank`, with the bank's Monte Carlo statistics.
"""

from . import norms, preview, preview_bank, realistic, riccati
from .context import DesignContext
from .designs import (
    DEFAULT_LQR_WEIGHTS,
    Design,
    design_ffhinf,
    design_hinf,
    design_lqr,
    state_feedback_loop,
)
from .details import DesignDetails
from .engine import OutputLimit, SynthesisInfo, h2syn, hinfsyn, lft
from .limits import PerformanceLimit, optimality, performance_limit
from .methods import IDEAL_METHODS, METHODS, REGISTRY, Method, design, method_options
from .norms import band_peak, h2_norm, hinf_norm, peak_gains
from .passive import design_passive_opt
from .plants import Constraints, limit_outputs, performance_outputs, suspension_plant
from .preview import PreviewDesign, design_preview
from .preview_bank import PreviewBank, design_preview_bank, simulate_preview
from .realistic import (
    Actuator,
    ComfortWeights,
    Payload,
    Sensors,
    comfort_plant,
    design_h2,
    design_h2_of,
    design_hinf_of,
    design_robust,
    hinf_plant,
    output_feedback_loop,
    payload_stability,
    physical_plant,
    quadratic_stability,
)
from .scheduled import ScheduledDesign, design_scheduled, scheduled_response
from .verify import TimeDomainCheck, check_limits, verify_design

__all__ = [
    "Actuator",
    "ComfortWeights",
    "Constraints",
    "DEFAULT_LQR_WEIGHTS",
    "Design",
    "DesignContext",
    "DesignDetails",
    "IDEAL_METHODS",
    "METHODS",
    "Method",
    "OutputLimit",
    "Payload",
    "PerformanceLimit",
    "PreviewBank",
    "PreviewDesign",
    "REGISTRY",
    "ScheduledDesign",
    "Sensors",
    "SynthesisInfo",
    "TimeDomainCheck",
    "band_peak",
    "check_limits",
    "comfort_plant",
    "design",
    "design_ffhinf",
    "design_h2",
    "design_passive_opt",
    "design_h2_of",
    "design_hinf",
    "design_hinf_of",
    "design_lqr",
    "design_preview",
    "design_preview_bank",
    "design_robust",
    "design_scheduled",
    "h2_norm",
    "h2syn",
    "hinf_norm",
    "hinf_plant",
    "hinfsyn",
    "lft",
    "method_options",
    "limit_outputs",
    "norms",
    "optimality",
    "output_feedback_loop",
    "payload_stability",
    "peak_gains",
    "performance_limit",
    "performance_outputs",
    "physical_plant",
    "preview",
    "preview_bank",
    "quadratic_stability",
    "realistic",
    "riccati",
    "scheduled_response",
    "simulate_preview",
    "state_feedback_loop",
    "suspension_plant",
    "verify_design",
]
