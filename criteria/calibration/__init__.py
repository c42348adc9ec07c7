"""Calibration to targets: one parameter set fitted to material-point and drop-weight targets
at once (docs/calibration.md).

``targets``: the targets file and each target's violation; ``quantities``: what each target
measures and the runs that measure it; ``levers``: the parameters moved and their ranges;
``search``: the design of experiments, the local optimiser and the staged evaluation on the
shared executor; ``report``: the outputs.  It lives in criteria/ because its targets include
drop-weight verdicts (criteria); the curve fitting of ``pbxmat calibrate DATA`` needs only the
material-point driver and stays in pbxmat.calibration.
"""

from criteria.calibration.levers import Lever, LeverBox, check_levers, read_levers
from criteria.calibration.quantities import QUANTITIES, Measurement
from criteria.calibration.search import (
    CalibrationResult,
    Candidate,
    SearchSettings,
    calibrate_to_targets,
)
from criteria.calibration.targets import Assessment, Band, Target, TargetSet, load_targets

__all__ = [
    "QUANTITIES", "Assessment", "Band", "CalibrationResult", "Candidate", "Lever", "LeverBox",
    "Measurement", "SearchSettings", "Target", "TargetSet", "calibrate_to_targets",
    "check_levers", "load_targets", "read_levers",
]
