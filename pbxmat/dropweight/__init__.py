"""The drop-weight models and their energy ledger (docs/model.md sections 9, 9.1, 10): the
reduced-order 1D-axisymmetric column (a rigid hammer, elastic steel pillars, a tablet column of
material cells inside an elastic guide sleeve) and the 2D axisymmetric r-z model
(``pbxmat.dropweight.rz``), both behind one result contract (``result.DropWeightResult``), and
the monitored points A-G whose histories feed the single-element driver.  See
docs/dropweight.md and docs/rz.md."""

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.column import ColumnResult, simulate_column
from pbxmat.dropweight.points import POINTS, PointHistory, extract_point_histories
from pbxmat.dropweight.result import DropWeightResult
from pbxmat.dropweight.run import DropWeightRun, run_dropweight, write_outputs
from pbxmat.material.elastic import ElasticTablet

__all__ = [
    "POINTS",
    "Apparatus",
    "ColumnResult",
    "DropWeightResult",
    "DropWeightRun",
    "ElasticTablet",
    "PointHistory",
    "extract_point_histories",
    "run_dropweight",
    "simulate_column",
    "write_outputs",
]
