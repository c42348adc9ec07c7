"""The structured r-z mesh of the drop-weight apparatus (docs/model.md section 9.1).

Coordinates: radius r >= 0 from the axis, depth z measured down from the tablet's top face
(the impact direction, as in the column).  Bodies, each a block of rectangular 4-node
elements in the reference configuration:

- upper pillar r in [0, R_tab], z in [-H_pillar, 0] (steel; absent with rigid pillars);
- tablet r in [0, R_tab], z in [0, H_tab] (the material model);
- lower pillar r in [0, R_tab], z in [H_tab, H_tab + H_pillar] (steel; absent with rigid
  pillars);
- guide sleeve r in [R_tab + g, R_sleeve_out], z in [Z_base - H_sleeve, Z_base] (steel, g the
  clearance; absent with a rigid sleeve), Z_base = H_tab + H_pillar the rigid base's plane.

The pillars share the tablet's radial node positions, so the faces are node-to-node contacts;
the sleeve's inner face is a node-to-segment contact.  Element nodes are numbered (r1, z1),
(r2, z1), (r2, z2), (r1, z2).  Masses are lumped with the one-point rule, a quarter of
rho 2 pi r_c A to each node, the weighting of the one-point internal forces
(``pbxmat.dropweight.rz.element``), so that a uniform stress accelerates every node of a
uniaxially strained column alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.limits import ELEMENT_SIZE, ELEMENT_SIZE_RANGE
from pbxmat.errors import InputError

__all__ = ["ELEMENT_SIZE", "ELEMENT_SIZE_RANGE"]
#: body codes of the elements
TABLET, UPPER, LOWER, SLEEVE = 0, 1, 2, 3
BODY_NAMES = ("tablet", "upper pillar", "lower pillar", "sleeve")


class Elements(NamedTuple):
    """A set of rectangular axisymmetric elements: conn (n, 4) node ids; dr, dz, rc, zc (n,)
    [m] sizes and centroid; vol (n,) 2 pi rc dr dz [m^3]; body (n,) body codes; hg (n, 2, 2)
    the hourglass stiffness per unit shear modulus [m^3] (``element.hourglass_stiffness``)."""

    conn: np.ndarray
    dr: np.ndarray
    dz: np.ndarray
    rc: np.ndarray
    zc: np.ndarray
    vol: np.ndarray
    body: np.ndarray
    hg: np.ndarray


@dataclass
class Block:
    """One body's structured grid: node ids (nz + 1, nr + 1) and element ids (nz, nr) into the
    mesh's arrays; r (nr + 1,) and z (nz + 1,) node coordinates [m]."""

    body: int
    nodes: np.ndarray
    elements: np.ndarray
    r: np.ndarray
    z: np.ndarray


@dataclass
class RZMesh:
    """The apparatus mesh.

    X (n_nodes, 2) reference (r, z) [m]; tablet and steel (Elements); blocks by body code;
    Z_base [m]; R_wall the sleeve's inner radius R_tab + g [m]; nr, nz the tablet's elements.
    """

    X: np.ndarray
    tablet: Elements
    steel: Elements
    blocks: dict[int, Block]
    Z_base: float
    R_wall: float
    nr: int
    nz: int

    @property
    def n_nodes(self) -> int:
        return self.X.shape[0]

    def masses(self, rho_tablet: float, rho_steel: float) -> np.ndarray:
        """Lumped nodal masses [kg]: a quarter of each element's rho 2 pi r_c A per node."""
        m = np.zeros(self.n_nodes)
        for els, rho in ((self.tablet, rho_tablet), (self.steel, rho_steel)):
            np.add.at(m, els.conn.ravel(), np.repeat(0.25 * rho * els.vol, 4))
        return m


def divisions(length: float, h: float) -> int:
    """The number of elements of size about h [m] along ``length`` [m] (at least 2)."""
    return max(2, int(round(length / h)))


def check_element_size(h: float) -> float:
    """``h`` [m] if it is a finite size inside ELEMENT_SIZE_RANGE, else one InputError line."""
    lo, hi = ELEMENT_SIZE_RANGE
    if not (isinstance(h, (int, float)) and math.isfinite(h) and lo <= h <= hi):
        raise InputError(f"element_size = {h!r}: allowed {lo:g} <= element_size <= {hi:g} [m]")
    return float(h)


def structured_block(body: int, r: np.ndarray, z: np.ndarray, X: list[np.ndarray],
                     first: int, first_element: int) -> Block:
    """A block of (r.size - 1) x (z.size - 1) elements on the grid r x z [m]; its node
    coordinates are appended to X, its ids start at ``first`` (nodes) and ``first_element``."""
    nr, nz = r.size - 1, z.size - 1
    rr, zz = np.meshgrid(r, z)
    X.append(np.column_stack([rr.ravel(), zz.ravel()]))
    nodes = first + np.arange((nz + 1) * (nr + 1)).reshape(nz + 1, nr + 1)
    elements = first_element + np.arange(nz * nr).reshape(nz, nr)
    return Block(body, nodes, elements, r, z)


def element_set(blocks: list[Block], X: np.ndarray) -> Elements:
    """The Elements of some blocks on the node coordinates X (n, 2) [m]."""
    from pbxmat.dropweight.rz.element import hourglass_stiffness

    conn, body = [], []
    for b in blocks:
        n = b.nodes
        c = np.stack([n[:-1, :-1], n[:-1, 1:], n[1:, 1:], n[1:, :-1]], axis=-1).reshape(-1, 4)
        conn.append(c)
        body.append(np.full(c.shape[0], b.body))
    conn_a = np.concatenate(conn) if conn else np.zeros((0, 4), dtype=np.int64)
    r1, r2 = X[conn_a[:, 0], 0], X[conn_a[:, 1], 0]
    z1, z2 = X[conn_a[:, 0], 1], X[conn_a[:, 3], 1]
    dr, dz = r2 - r1, z2 - z1
    rc, zc = 0.5 * (r1 + r2), 0.5 * (z1 + z2)
    hg = np.array([hourglass_stiffness(a, b, c)
                   for a, b, c in zip(dr, dz, rc, strict=True)]).reshape(-1, 2, 2)
    return Elements(conn=conn_a.astype(np.int64), dr=dr, dz=dz, rc=rc, zc=zc,
                    vol=2.0 * math.pi * rc * dr * dz,
                    body=np.concatenate(body) if body else np.zeros(0, np.int64), hg=hg)


def build_mesh(app: Apparatus, element_size: float, clearance: float, *,
               rigid_pillars: bool = False, rigid_sleeve: bool = False,
               steel_size: float | None = None) -> RZMesh:
    """The mesh of the apparatus (module docstring) with tablet elements of about
    ``element_size`` [m] (R_tab and H_tab divided into whole numbers of elements) and steel
    elements of about ``steel_size`` [m] (default: the tablet's; the pillars always share the
    tablet's radial divisions)."""
    h = check_element_size(element_size)
    hs = h if steel_size is None else check_element_size(steel_size)
    R, H, Hp = app.R_tab, app.H_tab, app.H_pillar
    nr, nz = divisions(R, h), divisions(H, h)
    r_t = np.linspace(0.0, R, nr + 1)
    X: list[np.ndarray] = []
    blocks: list[Block] = []
    count = 0
    counts = [0, 0]  # tablet, steel elements

    def add(body: int, r: np.ndarray, z: np.ndarray) -> None:
        nonlocal count
        steel = body != TABLET
        b = structured_block(body, r, z, X, count, counts[steel])
        count += b.nodes.size
        counts[steel] += b.elements.size
        blocks.append(b)

    add(TABLET, r_t, np.linspace(0.0, H, nz + 1))
    if not rigid_pillars:
        nzp = divisions(Hp, hs)
        add(UPPER, r_t, np.linspace(-Hp, 0.0, nzp + 1))
        add(LOWER, r_t, np.linspace(H, H + Hp, nzp + 1))
    Z_base = H + Hp if not rigid_pillars else H
    R_wall = R + clearance
    if not rigid_sleeve:
        if not app.R_sleeve_out > R_wall:
            raise InputError(f"apparatus.clearance = {clearance!r}: the sleeve's inner radius "
                             f"R_tab + clearance must stay below R_sleeve_out = "
                             f"{app.R_sleeve_out!r} [m]")
        n_sr = divisions(app.R_sleeve_out - R_wall, hs)
        n_sz = divisions(app.H_sleeve, hs)
        add(SLEEVE, np.linspace(R_wall, app.R_sleeve_out, n_sr + 1),
            np.linspace(Z_base - app.H_sleeve, Z_base, n_sz + 1))
    Xa = np.concatenate(X)
    tab = [b for b in blocks if b.body == TABLET]
    steel = [b for b in blocks if b.body != TABLET]
    return RZMesh(X=Xa, tablet=element_set(tab, Xa), steel=element_set(steel, Xa),
                  blocks={b.body: b for b in blocks}, Z_base=Z_base, R_wall=R_wall, nr=nr,
                  nz=nz)


def face_areas(r: np.ndarray) -> np.ndarray:
    """Tributary areas of the nodes at radii r (k + 1,) [m] of a flat face [m^2]: half of each
    adjacent annulus edge's one-point area 2 pi r_c dr (the weighting of the masses)."""
    edge = 2.0 * math.pi * 0.5 * (r[1:] + r[:-1]) * np.diff(r)
    out = np.zeros(r.size)
    out[:-1] += 0.5 * edge
    out[1:] += 0.5 * edge
    return out


def side_areas(radius: float, z: np.ndarray) -> np.ndarray:
    """Tributary areas of the nodes at depths z (k + 1,) [m] of a cylindrical face of radius
    ``radius`` [m^2]."""
    edge = 2.0 * math.pi * radius * np.diff(z)
    out = np.zeros(z.size)
    out[:-1] += 0.5 * edge
    out[1:] += 0.5 * edge
    return out
