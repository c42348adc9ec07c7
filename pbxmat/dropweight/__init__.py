"""Reduced-order 1D-axisymmetric drop-weight model (docs/model.md section 9) and its energy ledger
(section 10): a rigid hammer, elastic steel pillars, a tablet column of material cells inside an
elastic guide sleeve, and the monitored points A-G whose histories feed the single-element driver.
See docs/dropweight.md."""

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.column import ColumnResult, simulate_column
from pbxmat.dropweight.points import POINTS, PointHistory, extract_point_histories
from pbxmat.dropweight.run import DropWeightRun, run_dropweight, write_outputs
from pbxmat.material.elastic import ElasticTablet

__all__ = [
    "POINTS",
    "Apparatus",
    "ColumnResult",
    "DropWeightRun",
    "ElasticTablet",
    "PointHistory",
    "extract_point_histories",
    "run_dropweight",
    "simulate_column",
    "write_outputs",
]
