"""The result contract of a drop-weight model (docs/dropweight.md, "Models").

Both models, the 1D column (``pbxmat.dropweight.column``) and the 2D axisymmetric r-z model
(``pbxmat.dropweight.rz``), return an object with this interface; the point histories, the
summary, the shared figures, criteria/ and the campaign read nothing else.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.parameters import Parameters

if TYPE_CHECKING:
    from pbxmat.dropweight.points import PointHistory, PointSpec

Array = NDArray[np.float64]


class DropWeightResult(Protocol):
    """Sampled histories of one drop-weight run (SI units).

    Attributes
    ----------
    model : "column" or "rz"
    time : (nt,) sample times [s]
    hammer : force [N] (compression positive), velocity [m/s], displacement [m] (nt,) each
    energy : the ledger rows (``pbxmat.dropweight.ledger.ledger_from_samples``)
    ledger_terms : the ledger terms that sum to EK
    EK : initial hammer energy [J]; velocity : impact velocity [m/s]
    contact_time : end of the main contact pulse [s] (None while still in contact)
    apparatus : the Apparatus
    stats : the model's numerical settings and counts (JSON-ready; the summary's keys)
    """

    model: str
    time: Array
    hammer: dict[str, Array]
    energy: dict[str, Array]
    EK: float
    velocity: float
    contact_time: float | None
    apparatus: Apparatus

    @property
    def ledger_terms(self) -> tuple[str, ...]: ...

    @property
    def stats(self) -> dict[str, Any]: ...

    def point_history(self, name: str, spec: PointSpec, params: Parameters) -> PointHistory:
        """The loading history of monitored point ``name`` at ``spec`` (docs/model.md
        section 9)."""
        ...

    def write_model_outputs(self, directory: Path, interval: float,
                            marks: dict[str, float]) -> None:
        """Write the model's own tables and figures into ``directory`` (decimated to
        ``interval`` [s]; ``marks`` names extra times [s] to show, e.g. the first ignition)."""
        ...


def contact_end(times: Array, force: Array, releases: Array) -> float | None:
    """First release of the hammer after its peak force [s], None if it never comes."""
    t_peak = times[int(np.argmax(force))]
    later = releases[releases > t_peak]
    return float(later[0]) if later.size else None
