"""Figures of a drop-weight run (PNG): hammer force, energy, point histories (any model), and
the column's z-t maps."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from pbxmat.dropweight.column import ColumnResult
from pbxmat.dropweight.points import LINES, PointHistory
from pbxmat.dropweight.result import DropWeightResult

US, MM, MPA = 1e6, 1e3, 1e-6


def _zt_map(column: ColumnResult, field: str, scale: float, label: str, path: Path) -> None:
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    mesh = ax.pcolormesh(column.time * US, column.z0_cells * MM, column.cells[field].T * scale,
                         shading="nearest", cmap="viridis")
    ax.invert_yaxis()
    ax.set_xlabel("time [us]")
    ax.set_ylabel("depth below top face [mm]")
    fig.colorbar(mesh, ax=ax, label=label)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def zt_maps(column: ColumnResult, directory: Path) -> None:
    """The column's z-t maps of pressure and damage."""
    _zt_map(column, "pressure", MPA, "pressure [MPa]", directory / "column_pressure_zt.png")
    _zt_map(column, "damage", 1.0, "damage [-]", directory / "column_damage_zt.png")


def run_figures(column: DropWeightResult, histories: dict[str, PointHistory],
                directory: Path) -> None:
    """Hammer force and velocity, the energy ledger and the points' loading, of either model."""
    fig = Figure(figsize=(7, 5))
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(column.time * US, column.hammer["force"] * 1e-3)
    ax[0].set_ylabel("hammer force [kN]")
    ax[1].plot(column.time * US, column.hammer["velocity"])
    ax[1].set_ylabel("hammer velocity [m/s]")
    ax[1].set_xlabel("time [us]")
    fig.tight_layout()
    fig.savefig(directory / "hammer.png", dpi=110)

    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    e = column.energy
    terms = column.ledger_terms
    ax.stackplot(column.time * US, *[e[k] for k in terms], labels=terms)
    ax.axhline(column.EK, color="k", ls="--", label="EK")
    ax.set_xlabel("time [us]")
    ax.set_ylabel("energy [J]")
    ax.legend(fontsize=7, loc="lower right", ncol=2)
    fig.tight_layout()
    fig.savefig(directory / "energy.png", dpi=110)

    fig = Figure(figsize=(7, 7))
    ax = fig.subplots(3, 1, sharex=True)
    for name, h in histories.items():
        ax[0].plot(h.time * US, h.pressure * MPA, label=name)
        ax[1].plot(h.time * US, h.p_w * MPA, label=name)
        ax[2].plot(h.time * US, h.tau * MPA, label=name)
    ax[0].set_ylabel(f"{column.model} pressure [MPa]")
    ax[1].set_ylabel("sleeve pressure p_w [MPa]")
    ax[2].set_ylabel("imposed shear [MPa]")
    ax[2].set_xlabel("time [us]")
    ax[0].legend(ncol=7, fontsize=7)
    fig.tight_layout()
    fig.savefig(directory / "points_loading.png", dpi=110)


def point_figures(points: dict[str, Any], directory: Path) -> None:
    """Driver histories along L1 and L2: pressure and von Mises; damage, crack size and growth
    type (1 tension ... 4 shear friction, 5 self-locking); crack, void and (on L2) sleeve-wall
    hot-spot temperatures; bulk temperature and reaction fraction."""
    panels = [
        ("pressure_von_mises", [("pressure [Pa]", MPA, "pressure [MPa]"),
                                ("von_mises [Pa]", MPA, "von Mises [MPa]")]),
        ("damage_crack", [("damage [-]", 1.0, "damage [-]"),
                          ("crack_radius [m]", MM, "crack radius [mm]"),
                          ("crack_type [-]", 1.0, "crack growth type (docs/model.md section 3)")]),
        ("hotspot_temperature", [("T_crack [K]", 1.0, "T_crack [K]"),
                                 ("T_void [K]", 1.0, "T_void [K]"),
                                 ("T_wall [K]", 1.0, "T_wall [K]")]),
        ("bulk_reaction", [("T_bulk [K]", 1.0, "T_bulk [K]"),
                           ("reaction_fraction [-]", 1.0, "reaction fraction [-]")]),
    ]
    columns = set().union(*(p.history.columns for p in points.values()))
    for stem, wanted in panels:
        rows = [row for row in wanted if row[0] in columns]  # the driver may lack hot spots
        if not rows:
            continue
        fig = Figure(figsize=(10, 3 * len(rows)))
        ax = fig.subplots(len(rows), 2, sharex=True, squeeze=False)
        for col, line in enumerate(("L1", "L2")):
            for name in LINES[line]:
                hist = points[name].history
                t = hist["time [s]"].to_numpy() * US
                for row, (key, scale, label) in enumerate(rows):
                    ax[row, col].set_ylabel(label)
                    if key in hist:  # T_wall only on the wall (E, F, G)
                        ax[row, col].plot(t, np.asarray(hist[key]) * scale, label=name)
                    if key == "crack_type [-]":
                        ax[row, col].set_yticks(range(1, 6))
            for a in ax[:, col]:
                if not a.lines:
                    a.text(0.5, 0.5, f"no sleeve wall on {line}", transform=a.transAxes,
                           ha="center", va="center", color="grey")
            ax[0, col].set_title(line)
            ax[0, col].legend(fontsize=8)
            ax[-1, col].set_xlabel("time [us]")
        fig.tight_layout()
        fig.savefig(directory / f"points_{stem}.png", dpi=110)


#: the points of the crack-friction figure: the boundary line L2 and the axis' bottom C
FRICTION_POINTS = ("E", "F", "G", "C")


def crack_friction_figure(points: dict[str, Any], path: Path) -> None:
    """crack_friction.png: at E, F, G and C, over time, the lock ratio R_m / (-pbar) against
    its threshold mu / S (a closed crack slides above it), the faces' sliding speed, the friction
    flux into one face and the crack hot-spot temperature (docs/hotspots.md)."""
    names = [n for n in FRICTION_POINTS if n in points]
    rows = (("lock", "lock ratio / threshold [-]"), ("sliding_speed [m/s]", "sliding speed [m/s]"),
            ("face_flux [W/m^2]", "face flux [MW/m^2]"), ("T_crack [K]", "T_crack [K]"))
    fig = Figure(figsize=(3.3 * len(names), 9))
    ax = fig.subplots(len(rows), len(names), sharex=True, squeeze=False)
    for col, name in enumerate(names):
        hist = points[name].history
        t = hist["time [s]"].to_numpy() * US
        for row, (key, label) in enumerate(rows):
            a = ax[row, col]
            if key == "lock" and "lock_ratio [-]" in hist:
                a.plot(t, hist["lock_ratio [-]"], label="R_m / (-pbar)")
                a.plot(t, hist["lock_threshold [-]"], "k--", label="mu / S")
                a.set_ylim(0.0, 1.0)
            elif key in hist:
                scale = 1e-6 if key.startswith("face_flux") else 1.0
                a.plot(t, hist[key].to_numpy() * scale)
            if col == 0:
                a.set_ylabel(label)
        ax[0, col].set_title(f"point {name}")
        ax[-1, col].set_xlabel("time [us]")
    if ax[0, 0].lines:
        ax[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
