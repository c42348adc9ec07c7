"""The r-z model's field outputs: fields.nc (netCDF, the tablet's fields over time) and PNG maps
over the tablet's r-z section at fixed times (docs/rz.md, "Outputs").

fields.nc is written with scipy's netCDF-3 writer: dimensions time, z (element centroids,
depth below the top face), r (element centroids) and z_node (the side nodes); variables in SI
with their units as attributes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from scipy.io import netcdf_file

from pbxmat.dropweight.run import decimate
from pbxmat.dropweight.rz.result import von_mises_of

if TYPE_CHECKING:
    from pbxmat.dropweight.rz.result import RZResult

#: the times of the field maps [s] (docs/model.md section 9.1)
MAP_TIMES = (30e-6, 50e-6, 70e-6, 90e-6, 150e-6)
US, MM, MPA = 1e6, 1e3, 1e-6


def element_fields(result: RZResult) -> dict[str, tuple[np.ndarray, str, str]]:
    """name -> ((nt, nz, nr) values, unit, description) of the tablet's mapped fields."""
    f = result.fields
    return {
        "pressure": (f["pressure"], "Pa", "pressure -tr(sigma)/3"),
        "von_mises": (von_mises_of(result.sigma), "Pa", "von Mises stress"),
        "sigma_rz": (result.sigma[..., 4], "Pa", "shear stress sigma_rz"),
        "damage": (f["damage"], "1", "microcrack damage c^3/(a_cr^3 + c^3)"),
        "crack_radius": (f["crack_radius"], "m", "dominant crack radius"),
        "T_bulk": (f["T_bulk"], "K", "bulk temperature"),
        "crack_type": (f["crack_type"], "1", "growth type of the dominant crack (1-5)"),
        "lock_ratio": (f["lock_ratio"], "1", "R_m / (-pbar) of the principal stresses"),
    }


def write_fields(result: RZResult, path: Path, interval: float) -> None:
    """fields.nc: the element fields and the side's contact fields every ``interval`` [s]."""
    keep = decimate(result.time, interval)
    with netcdf_file(path, "w") as nc:
        nc.title = "pbxmat r-z drop-weight model: tablet fields"
        nc.velocity_m_s = result.velocity
        nc.element_size_m = result.stats["element_size_m"]
        nc.createDimension("time", keep.size)
        nc.createDimension("z", result.zc.size)
        nc.createDimension("r", result.rc.size)
        nc.createDimension("z_node", result.z_nodes.size)
        for name, values, unit, doc in (("time", result.time[keep], "s", "time after impact"),
                                        ("z", result.zc, "m", "depth below the top face"),
                                        ("r", result.rc, "m", "radius"),
                                        ("z_node", result.z_nodes, "m", "side-node depth")):
            var = nc.createVariable(name, "d", (name,))
            var[:] = values
            var.units, var.long_name = unit, doc
        for name, (values, unit, doc) in element_fields(result).items():
            var = nc.createVariable(name, "d", ("time", "z", "r"))
            var[:] = values[keep]
            var.units, var.long_name = unit, doc
        for name, unit, doc in (("p_w", "Pa", "sleeve contact pressure"),
                                ("tau_wall", "Pa", "wall friction shear on the tablet"),
                                ("slip", "m/s", "axial sliding speed against the sleeve")):
            var = nc.createVariable(name, "d", ("time", "z_node"))
            var[:] = result.wall[name][keep]
            var.units, var.long_name = unit, doc


#: the panels of a field map: field, scale, label, colour map
PANELS = (("pressure", MPA, "pressure [MPa]", "viridis"),
          ("von_mises", MPA, "von Mises [MPa]", "magma"),
          ("damage", 1.0, "damage [-]", "cividis"),
          ("T_bulk", 1.0, "T_bulk [K]", "inferno"),
          ("crack_type", 1.0, "crack growth type (1-5)", "tab10"))


def field_maps(result: RZResult, directory: Path, marks: dict[str, float]) -> list[str]:
    """fields_<t>us.png at MAP_TIMES within the run and fields_<mark>.png at ``marks`` [s]:
    pressure, von Mises, damage, bulk temperature and crack type over the tablet's section
    (depth down); returns the file names."""
    fields = element_fields(result)
    times = {f"{t * US:03.0f}us": t for t in MAP_TIMES if t <= result.time[-1]}
    times.update({name.replace(" ", "_"): t for name, t in marks.items()})
    names = []
    r_edges, z_edges = result.r_nodes * MM, result.z_nodes * MM
    for label, t in times.items():
        k = int(np.argmin(np.abs(result.time - t)))
        fig = Figure(figsize=(3.2 * len(PANELS), 2.6))
        axes = fig.subplots(1, len(PANELS))
        for ax, (name, scale, title, cmap) in zip(axes, PANELS, strict=True):
            values = fields[name][0][k] * scale
            opts = {"vmin": 0.5, "vmax": 5.5} if name == "crack_type" else {}
            mesh = ax.pcolormesh(r_edges, z_edges, values, cmap=cmap, shading="flat", **opts)
            ax.set_ylim(z_edges[-1], z_edges[0])
            ax.set_aspect("equal")
            ax.set_xlabel("r [mm]")
            ax.set_title(title, fontsize=9)
            fig.colorbar(mesh, ax=ax, orientation="horizontal", pad=0.25)
        axes[0].set_ylabel("depth [mm]")
        fig.suptitle(f"r-z model, {result.velocity:g} m/s, t = {result.time[k] * US:.1f} us"
                     + ("" if label.endswith("us") else f" ({label.replace('_', ' ')})"),
                     fontsize=10)
        fig.tight_layout()
        name = f"fields_{label}.png"
        fig.savefig(directory / name, dpi=100)
        names.append(name)
    return names
