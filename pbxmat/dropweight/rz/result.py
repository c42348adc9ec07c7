"""The r-z model's result: the sampled fields of the tablet, the contacts and the hammer, and
the histories of the monitored points A-G (docs/model.md section 9.1).

Point histories: element fields are interpolated bilinearly between element centroids at the
point's (r, z), clamped to the outer elements (A, C, E, G take the corner elements; B, D, F the
mean of two), the contact fields between the side nodes at the point's depth.  A point's
driver path is the interpolated element's full strain (all six components imposed:
``PointHistory.strain``); the wall points E, F, G get the contact shear |tau_wall| and the
sliding speed |v_z - v_sleeve| of the side for their sleeve-wall hot spot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.ledger import RZ_LEDGER_TERMS, ledger_from_samples
from pbxmat.dropweight.result import contact_end
from pbxmat.parameters import Parameters

if TYPE_CHECKING:
    from pbxmat.dropweight.points import PointHistory, PointSpec
    from pbxmat.dropweight.rz.contact import Contacts
    from pbxmat.dropweight.rz.mesh import RZMesh
    from pbxmat.dropweight.rz.solver import State

Array = NDArray[np.float64]
#: element fields sampled beside stress and strain (solver.SAMPLED_INFO order)
INFO_FIELDS = ("damage", "crack_radius", "T_bulk", "crack_type", "Y_M", "lock_ratio")
ENERGY_COLUMNS = ("KE_hammer", "KE_column", "E_el_pillars", "E_sleeve", "W_ve", "W_p", "W_cr",
                  "W_friction_wall", "W_contact", "W_friction_face", "W_tablet_stress")


def von_mises_of(sigma: Array) -> Array:
    """von Mises stress of stresses (..., 6) (Voigt, tensor shear) [Pa]."""
    p = sigma[..., :3].mean(axis=-1, keepdims=True)
    dev = sigma[..., :3] - p
    return np.sqrt(1.5 * np.maximum((dev**2).sum(-1) + 2.0 * (sigma[..., 3:] ** 2).sum(-1), 0.0))


@dataclass
class RZResult:
    """Sampled histories of one r-z run (SI; depth z down from the tablet's top face).

    Attributes
    ----------
    time : (nt,) [s]; hammer, energy, EK, velocity, contact_time, apparatus: as the protocol
    r_nodes (nr + 1,), z_nodes (nz + 1,) the tablet's node coordinates, rc (nr,), zc (nz,) its
        element centroids [m]
    sigma, eps : (nt, nz, nr, 6) element stress [Pa] and strain [-] (Voigt: rr, tt, zz, 0, rz,
        0; tensor shear)
    fields : (nt, nz, nr) per INFO_FIELDS: damage [-], crack_radius [m], T_bulk [K],
        crack_type [1-5], Y_M [Pa], lock_ratio [-] (the material's state terms, of the last
        material update), and pressure -tr(sigma)/3 [Pa] of the sampled stress
    wall : (nt, nz + 1) per side node: p_w [Pa], tau_wall [Pa] (signed with the tablet's
        sliding), slip [m/s] (|v_z - v_sleeve|), radius [m]
    face : (nt, 2, nr + 1) top and bottom face nodes: pressure, tau_face [Pa], slip [m/s]
    stats : numerical settings and counts
    """

    time: Array
    hammer: dict[str, Array]
    energy: dict[str, Array]
    EK: float
    velocity: float
    contact_time: float | None
    apparatus: Apparatus
    r_nodes: Array
    z_nodes: Array
    sigma: Array
    eps: Array
    fields: dict[str, Array]
    wall: dict[str, Array]
    face: dict[str, Array]
    run_stats: dict[str, Any] = field(default_factory=dict)
    model: str = "rz"

    @property
    def rc(self) -> Array:
        return 0.5 * (self.r_nodes[1:] + self.r_nodes[:-1])

    @property
    def zc(self) -> Array:
        return 0.5 * (self.z_nodes[1:] + self.z_nodes[:-1])

    @property
    def ledger_terms(self) -> tuple[str, ...]:
        return RZ_LEDGER_TERMS

    @property
    def stats(self) -> dict[str, Any]:
        return dict(self.run_stats)

    @classmethod
    def from_samples(cls, st: State, k: int, mesh: RZMesh, c: Contacts, app: Apparatus,
                     velocity: float, stats: dict[str, Any]) -> RZResult:
        """The result from the loop's first k samples."""
        from pbxmat.dropweight.rz.mesh import TABLET

        nr, nz = mesh.nr, mesh.nz
        tab = mesh.blocks[TABLET]
        times = st.s_time[:k].copy()
        force = st.s_hammer[:k, 0].copy()
        EK = app.impact_energy(velocity)
        raw = {name: st.s_energy[:k, q].copy() for q, name in enumerate(ENERGY_COLUMNS)}
        info = st.s_info[:k].reshape(k, nz, nr, len(INFO_FIELDS))
        fields = {name: info[..., q].copy() for q, name in enumerate(INFO_FIELDS)}
        sigma = st.s_sigma[:k].reshape(k, nz, nr, 6).copy()
        fields["pressure"] = -sigma[..., :3].mean(axis=-1)
        face = st.s_face[:k].reshape(k, 2, nr + 1, 3)
        return cls(
            time=times,
            hammer={"force": force, "velocity": st.s_hammer[:k, 1].copy(),
                    "displacement": st.s_hammer[:k, 2].copy()},
            energy=ledger_from_samples(times, raw, EK, RZ_LEDGER_TERMS), EK=EK,
            velocity=velocity,
            contact_time=contact_end(times, force, c.releases[:c.n_releases[0]]),
            apparatus=app, r_nodes=tab.r.copy(), z_nodes=tab.z.copy(),
            sigma=sigma,
            eps=st.s_eps[:k].reshape(k, nz, nr, 6).copy(), fields=fields,
            wall={name: st.s_wall[:k, :, q].copy()
                  for q, name in enumerate(("p_w", "tau_wall", "slip", "radius"))},
            face={name: face[..., q].copy() for q, name in enumerate(("pressure", "tau_face",
                                                                      "slip"))},
            run_stats=stats)

    def element_weights(self, r: float, z: float) -> list[tuple[int, int, float]]:
        """(iz, ir, weight) of the bilinear interpolation at (r, z) [m] between the element
        centroids, clamped to the outer elements."""
        from pbxmat.dropweight.points import interpolation_weights

        i, j, wj = interpolation_weights(r, self.rc)
        p, q, wq = interpolation_weights(z, self.zc)
        out = []
        for iz, wz in ((p, 1.0 - wq), (q, wq)):
            for ir, wr in ((i, 1.0 - wj), (j, wj)):
                if wz * wr > 0.0:
                    out.append((iz, ir, wz * wr))
        return out

    def at(self, values: Array, r: float, z: float) -> Array:
        """Element values (nt, nz, nr, ...) interpolated at (r, z) [m] -> (nt, ...)."""
        return sum(w * values[:, iz, ir] for iz, ir, w in self.element_weights(r, z))

    def point_history(self, name: str, spec: PointSpec, params: Parameters) -> PointHistory:
        """The point's history (module docstring)."""
        from pbxmat.dropweight.points import PointHistory, interpolation_weights, node_values

        app = self.apparatus
        r, z = spec.radius * app.R_tab, spec.depth * app.H_tab
        strain = self.at(self.eps, r, z)
        stress = self.at(self.sigma, r, z)
        wn = interpolation_weights(z, self.z_nodes)
        zero = np.zeros(self.time.size)
        tau_w = np.abs(node_values(self.wall["tau_wall"], wn)) if spec.on_wall else zero
        v_z = np.abs(node_values(self.wall["slip"], wn)) if spec.on_wall else zero
        return PointHistory(
            name=name, spec=spec, time=self.time, eps_zz=strain[:, 2].copy(),
            p_w=node_values(self.wall["p_w"], wn), tau=np.abs(stress[:, 4]), tau_wall=tau_w,
            v_z=v_z, pressure=-stress[:, :3].mean(axis=1), sigma_zz=stress[:, 2].copy(),
            von_mises=von_mises_of(stress), strain=strain, stress=stress)

    def write_model_outputs(self, directory: Path, interval: float,
                            marks: dict[str, float]) -> None:
        """fields.nc (the tablet's fields over time) and the field maps at 30, 50, 70, 90,
        150 us and at ``marks`` (``pbxmat.dropweight.rz.fields``)."""
        from pbxmat.dropweight.rz.fields import field_maps, write_fields

        write_fields(self, directory / "fields.nc", interval)
        field_maps(self, directory, marks)
