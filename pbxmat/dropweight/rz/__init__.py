"""The 2D axisymmetric r-z drop-weight model (docs/model.md section 9.1): mesh, element,
contacts, the compiled time loop (the tablet elements advance with pbxmat.material.update),
its result and fields."""

from pbxmat.dropweight.rz.model import RZ_SAMPLE_INTERVAL, simulate_rz
from pbxmat.dropweight.rz.result import RZResult

__all__ = ["RZ_SAMPLE_INTERVAL", "RZResult", "simulate_rz"]
