"""Active-suspension synthesis with cvxpy LMIs solved by Clarabel (docs/control.md).

* :func:`plant` and :class:`Constraints` — the generalized plant and its hard limits;
* :func:`design_lqr` — LQR as the H2 LMI (checked against ``control.lqr``);
* :func:`design_hinf` — entire-frequency H∞ with the constraints;
* :func:`design_ffhinf` — finite-frequency H∞ on a band (generalized KYP, real gain);
* :func:`design_scheduled` — FF-H∞ gains per speed on the band tracked there, scheduled.

Every design is verified independently of its certificate (:func:`verify`) and returned as a
:class:`Design`, or a :class:`ridebands.DesignError` is raised.
"""

from .design import METHODS, design
from .hinf import design_ffhinf, design_hinf
from .lmi import Design, band_peak, closed_loop, hinf_norm, verify
from .lqr import design_lqr
from .plant import Constraints, plant
from .scheduled import ScheduledDesign, band_at_speed, design_scheduled, tracked_band

__all__ = [
    "Constraints",
    "Design",
    "ScheduledDesign",
    "METHODS",
    "band_at_speed",
    "band_peak",
    "closed_loop",
    "design",
    "design_ffhinf",
    "design_hinf",
    "design_lqr",
    "design_scheduled",
    "hinf_norm",
    "plant",
    "tracked_band",
    "verify",
]
