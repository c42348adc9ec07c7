"""The drop-weight models and their energy ledger (docs/model.md sections 9, 9.1, 10): the
reduced-order 1D-axisymmetric column (a rigid hammer, elastic steel pillars, a tablet column of
material cells inside an elastic guide sleeve) and the 2D axisymmetric r-z model
(``pbxmat.dropweight.rz``), both behind one result contract (``result.DropWeightResult``), and
the monitored points A-G whose histories feed the single-element driver.  See
docs/dropweight.md and docs/rz.md.

The names below are imported on first use, so that a light submodule (``limits``) does not
load the whole model.
"""

from importlib import import_module
from typing import Any

#: public name -> the module that defines it (a submodule of this package, or a full name)
_SOURCES = {
    "Apparatus": "apparatus",
    "ColumnResult": "column",
    "simulate_column": "column",
    "DropWeightResult": "result",
    "ElasticTablet": "pbxmat.material.elastic",
    "POINTS": "points",
    "PointHistory": "points",
    "extract_point_histories": "points",
    "DropWeightRun": "run",
    "run_dropweight": "run",
    "write_outputs": "run",
}

__all__ = sorted(_SOURCES)


def __getattr__(name: str) -> Any:
    if name not in _SOURCES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    source = _SOURCES[name]
    module = import_module(source if "." in source else f"{__name__}.{source}")
    value = getattr(module, name)
    globals()[name] = value
    return value
