"""Sensitivity criteria: stimulation energy, energy ledger shares, pressure jump, Tc verdict and
the critical impact velocity (docs/model.md section 10).  Imports pbxmat; pbxmat never imports
this."""

from criteria.critical_velocity import (
    BracketError,
    CriticalVelocityResult,
    Evaluation,
    critical_velocity,
    planned_evaluations,
)
from criteria.energy import drop_height, ledger_groups, stimulation_energy
from criteria.pressure_jump import pressure_jump_time
from criteria.verdict import (
    PointSignals,
    PointVerdict,
    TabletVerdict,
    assess,
    point_verdict,
    tablet_verdict,
)

__all__ = [
    "BracketError",
    "CriticalVelocityResult",
    "Evaluation",
    "PointSignals",
    "PointVerdict",
    "TabletVerdict",
    "assess",
    "critical_velocity",
    "drop_height",
    "ledger_groups",
    "planned_evaluations",
    "point_verdict",
    "pressure_jump_time",
    "stimulation_energy",
    "tablet_verdict",
]
