"""The column's nodes, masses, elements, compression-only contacts and wall friction (docs/model.md
section 9).

Nodes top to bottom: the rigid hammer (node 0), the upper pillar's nodes, the tablet's nodes,
the lower pillar's nodes; the rigid base is the pseudo-node BASE.  Pillars are linear elastic
bars with lumped masses; the tablet's cells push on their nodes with sigma_zz A_tab.  The
contacts (hammer/pillar, pillar/tablet, tablet/pillar, pillar/base) carry compression only: in
contact the two nodes move together; the pair separates when the contact force would turn
tensile and merges again, with conserved momentum, when the gap closes (rebound allowed).  The
sleeve's friction acts on the tablet nodes, implicitly (the tanh regularisation with v_ref =
1 cm/s is far too stiff for an explicit update).  Compiled kernels on a :class:`Chain`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.dropweight.friction import implicit_friction
from pbxmat.kernel_cache import internal

BASE = -1


class Chain(NamedTuple):
    """The column's layout and its contact state.

    m (n_nodes,) lumped masses [kg]; pairs (P, 2) contact pairs (upper node, lower node or
    BASE); contact (P,) bool; gap_ref (P,) opening at release [m]; releases (R,) the release
    times of pair 0 (the hammer) [s] and n_releases (1,); pillar_first (0 or 2,) first node of
    each pillar; ints (pillar_cells, first tablet node, tablet cells); k_p pillar element
    stiffness [N/m]; area A_tab [m^2].
    """

    m: np.ndarray
    pairs: np.ndarray
    contact: np.ndarray
    gap_ref: np.ndarray
    releases: np.ndarray
    n_releases: np.ndarray
    pillar_first: np.ndarray
    pillar_cells: int
    t0: int
    cells: int
    k_p: float
    area: float


def new_chain(M_hammer: float, rho_st: float, E_st: float, H_pillar: float, area: float,
              rho_tab: float, H_tab: float, cells: int, pillar_cells: int,
              max_releases: int = 100_000) -> Chain:
    """The chain of the apparatus with ``cells`` tablet cells and ``pillar_cells`` per pillar
    (0: rigid massless pillars, the hammer on the tablet and the tablet on the base)."""
    h = H_tab / cells
    h_p = H_pillar / pillar_cells if pillar_cells else 0.0
    sizes = [1]
    firsts = []
    if pillar_cells:
        firsts.append(1)
        sizes.append(pillar_cells + 1)
    t0 = sum(sizes)
    sizes.append(cells + 1)
    if pillar_cells:
        firsts.append(sum(sizes))
        sizes.append(pillar_cells + 1)
    m = np.zeros(sum(sizes))
    m[0] = M_hammer
    m_p = rho_st * area * h_p
    for f in firsts:
        m[f:f + pillar_cells] += 0.5 * m_p
        m[f + 1:f + pillar_cells + 1] += 0.5 * m_p
    m_t = rho_tab * area * h
    m[t0:t0 + cells] += 0.5 * m_t
    m[t0 + 1:t0 + cells + 1] += 0.5 * m_t
    tb = t0 + cells
    if pillar_cells:
        up, lo = firsts
        pairs = [(0, up), (up + pillar_cells, t0), (tb, lo), (lo + pillar_cells, BASE)]
    else:
        pairs = [(0, t0), (tb, BASE)]
    return Chain(m=m, pairs=np.array(pairs, dtype=np.int64),
                 contact=np.ones(len(pairs), dtype=np.bool_), gap_ref=np.zeros(len(pairs)),
                 releases=np.zeros(max_releases), n_releases=np.zeros(1, dtype=np.int64),
                 pillar_first=np.array(firsts, dtype=np.int64), pillar_cells=pillar_cells,
                 t0=t0, cells=cells, k_p=E_st * area / h_p if pillar_cells else 0.0, area=area)


@internal
def forces(c: Chain, w: np.ndarray, sigma_zz: np.ndarray, f: np.ndarray) -> None:
    """Nodal forces f [N] (downward positive) from pillar strains and tablet stresses."""
    f[:] = 0.0
    for first in c.pillar_first:
        for e in range(c.pillar_cells):
            sA = c.k_p * (w[first + e + 1] - w[first + e])
            f[first + e] += sA
            f[first + e + 1] -= sA
    for j in range(c.cells):
        sA = sigma_zz[j] * c.area
        f[c.t0 + j] += sA
        f[c.t0 + j + 1] -= sA


@njit(cache=True)
def gap(c: Chain, k: int, w: np.ndarray) -> float:
    """Opening of contact pair k [m] (the lower surface's displacement less the upper's)."""
    i, j = c.pairs[k, 0], c.pairs[k, 1]
    return (0.0 if j == BASE else w[j]) - w[i]


@internal
def accelerations(c: Chain, f: np.ndarray, w: np.ndarray, time: float, a: np.ndarray,
                  lam: np.ndarray) -> None:
    """Accelerations a [m/s^2] with the contact constraints, and the contact forces lam [N].

    A pair in contact moves together; it is released when the force it needs turns tensile.
    """
    m = c.m
    for n in range(a.size):
        a[n] = f[n] / m[n]
    for k in range(c.pairs.shape[0]):
        lam[k] = 0.0
        if not c.contact[k]:
            continue
        i, j = c.pairs[k, 0], c.pairs[k, 1]
        if j == BASE:
            force = f[i]
            if force >= 0.0:
                a[i] = 0.0
        else:
            force = (m[j] * f[i] - m[i] * f[j]) / (m[i] + m[j])
            if force >= 0.0:
                a[i] = a[j] = (f[i] + f[j]) / (m[i] + m[j])
        if force >= 0.0:
            lam[k] = force
        else:
            c.contact[k] = False
            c.gap_ref[k] = gap(c, k, w)
            if k == 0 and c.n_releases[0] < c.releases.size:
                c.releases[c.n_releases[0]] = time
                c.n_releases[0] += 1


@internal
def merge(c: Chain, k: int, v: np.ndarray) -> float:
    """Put pair k in contact with conserved momentum; return the kinetic energy lost [J]."""
    i, j = c.pairs[k, 0], c.pairs[k, 1]
    m = c.m
    c.contact[k] = True
    if j == BASE:
        lost = 0.5 * m[i] * v[i] ** 2
        v[i] = 0.0
    else:
        lost = 0.5 * m[i] * m[j] / (m[i] + m[j]) * (v[i] - v[j]) ** 2
        v[i] = v[j] = (m[i] * v[i] + m[j] * v[j]) / (m[i] + m[j])
    return lost


@internal
def close_gaps(c: Chain, w: np.ndarray, v: np.ndarray) -> tuple[float, bool]:
    """Merge the separated pairs whose gap has closed: (kinetic energy lost [J], any merged)."""
    lost = 0.0
    merged = False
    for k in range(c.pairs.shape[0]):
        if not c.contact[k] and gap(c, k, w) < c.gap_ref[k]:
            lost += merge(c, k, v)
            merged = True
    return lost, merged


@internal
def pillar_energy(c: Chain, w: np.ndarray) -> float:
    """Elastic energy of both pillars [J]."""
    energy = 0.0
    for first in c.pillar_first:
        for e in range(c.pillar_cells):
            dw = w[first + e + 1] - w[first + e]
            energy += 0.5 * c.k_p * dw * dw
    return energy


@internal
def wall_friction_step(c: Chain, v: np.ndarray, bound: np.ndarray, trib: np.ndarray,
                       v_ref: float, dt: float, tau_nodes: np.ndarray) -> tuple[float, bool]:
    """Apply the sleeve's friction over dt to the tablet nodes (updates v in place).

    ``bound`` is min(mu_wall p_w, cap) per cell [Pa]; a node's bound is the mean of its cells'
    and acts on its tributary side area ``trib`` [m^2].  A node merged with a pillar or the
    hammer moves with it (the pair's mass slides); a node on the base does not slide.  Fills
    the signed wall shear per node ``tau_nodes`` [Pa]; returns (the kinetic energy removed [J],
    converged).
    """
    n = c.cells + 1
    t0 = c.t0
    m_eff = c.m[t0:t0 + n].copy()
    free = np.ones(n, dtype=np.bool_)
    partner = np.full(2, -2, dtype=np.int64)  # -2: none
    for k in range(c.pairs.shape[0]):
        if not c.contact[k]:
            continue
        i, j = c.pairs[k, 0], c.pairs[k, 1]
        if j == t0:  # the node above the tablet's top
            partner[0] = i
        if i == t0 + c.cells:  # the node below the tablet's bottom
            partner[1] = j
    for e in range(2):
        end = 0 if e == 0 else n - 1
        if partner[e] == BASE:
            free[end] = False
        elif partner[e] >= 0:
            m_eff[end] += c.m[partner[e]]
    lost = 0.0
    for node in range(n):
        if node == 0:
            tb = bound[0]
        elif node == n - 1:
            tb = bound[n - 2]
        else:
            tb = 0.5 * (bound[node] + bound[node - 1])
        v_star = v[t0 + node]
        v_new = v_star
        if free[node]:
            v_new, ok = implicit_friction(v_star, dt * tb * trib[node] / m_eff[node], v_ref)
            if not ok:
                return lost, False
        v[t0 + node] = v_new
        lost += 0.5 * m_eff[node] * (v_star * v_star - v_new * v_new)
        tau_nodes[node] = tb * np.tanh(v_new / v_ref)
    for e in range(2):
        if partner[e] >= 0:
            v[partner[e]] = v[t0 + (0 if e == 0 else n - 1)]
    return lost, True
