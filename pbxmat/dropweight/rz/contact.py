"""Contacts of the r-z model: compression only, with capped, regularised Coulomb friction
(docs/model.md section 9, "The r-z model: element, hourglass control and contact").

Kinematic constraints on the lumped masses, three kinds:

- the rigid hammer on a face (the upper pillar's top, or the tablet's with rigid pillars): each
  node in contact moves axially with the hammer (one group: the hammer and its nodes);
- node to node on the pillar faces (the pillars share the tablet's radial nodes; their relative
  radial slip stays a fraction of an element) and node to plane on the rigid base;
- node to segment between the tablet's side nodes and the sleeve's inner face (the tablet slides
  axially along it by up to about an element), or a rigid wall at R_tab + g.

A contact in force is an exact constraint: the pair (group) moves together in the normal
direction, with the accelerations that keep its relative normal acceleration zero; it is
released when the force that needs turns tensile.  A separated pair whose trial position
penetrates at the next step is closed by a momentum-conserving impulse (the kinetic energy it
removes is W_contact), and the node-to-segment gap, which drifts as the node slides along a
deforming face, is projected back to zero every step the same way.  Friction acts on the
relative tangential velocity after each step, implicitly (``implicit_friction``, the column's
law tanh(v / v_ref) with the bound min(mu p, m_f (Y_M + alpha_p <p>) / sqrt(3)) of the tablet
element beside the node).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pbxmat.dropweight.friction import implicit_friction, shear_cap
from pbxmat.kernel_cache import internal

#: z-partner kinds of a tablet face node: none, a steel pillar node, the hammer group, the base
NO_PARTNER, PILLAR, HAMMER, BASE = 0, 1, 2, 3
#: Gauss-Seidel sweeps of the node-to-segment constraints and their tolerance [m, N relative]
SWEEPS, GAP_TOL, FORCE_RTOL = 60, 1e-13, 1e-12


class Contacts(NamedTuple):
    """The contact layout (constant) and state (arrays updated in place).

    Layout: hammer_nodes (k,); base_nodes (b,); face_tab (P,) the tablet's face nodes (top face
    first), face_partner (P,) the pillar node across (-1 with rigid pillars), face_top (P,)
    bool, face_area (P,) [m^2], face_el (P, 2) the adjacent tablet elements (-1: none),
    face_base and face_ham (P,) the index of the face node among base_nodes or hammer_nodes
    (-1: not one; with rigid pillars the tablet's faces are those contacts);
    wall_nodes (W,) the tablet's side nodes top to bottom, wall_area (W,) [m^2], wall_el (W, 2);
    sleeve_face (S,) the sleeve's inner-face nodes by depth (empty: a rigid wall), R_wall [m],
    face0 the first sleeve-face node's reference depth [m] and face_h its spacing [m].

    State: ham_active (k,), base_active (b,), face_active (P,) (pillar pairs only), wall_active
    (W,) bool; wall_seg (W,) int and wall_xi (W,) the sleeve segment and its weight; the normal
    forces [N] lam_ham (k,), lam_base (b,), lam_face (P,) (whichever constraint holds the
    face node), lam_wall (W,); the friction tractions on the tablet [Pa] tau_face (P,),
    tau_wall (W,), the sliding speeds [m/s] slip_face (P,), slip_wall (W,); releases (R,) the
    hammer's release times [s] and n_releases (1,).
    """

    hammer_nodes: np.ndarray
    base_nodes: np.ndarray
    face_tab: np.ndarray
    face_partner: np.ndarray
    face_top: np.ndarray
    face_area: np.ndarray
    face_el: np.ndarray
    face_base: np.ndarray
    face_ham: np.ndarray
    wall_nodes: np.ndarray
    wall_area: np.ndarray
    wall_el: np.ndarray
    sleeve_face: np.ndarray
    R_wall: float
    face0: float
    face_h: float
    ham_active: np.ndarray
    base_active: np.ndarray
    face_active: np.ndarray
    wall_active: np.ndarray
    wall_seg: np.ndarray
    wall_xi: np.ndarray
    lam_ham: np.ndarray
    lam_base: np.ndarray
    lam_face: np.ndarray
    lam_wall: np.ndarray
    tau_face: np.ndarray
    tau_wall: np.ndarray
    slip_face: np.ndarray
    slip_wall: np.ndarray
    releases: np.ndarray
    n_releases: np.ndarray


class Friction(NamedTuple):
    """Friction constants: mu_face, mu_wall, m_f, alpha_p [-], v_ref [m/s]."""

    mu_face: float
    mu_wall: float
    m_f: float
    alpha_p: float
    v_ref: float


# -- positions: close new contacts and remove the drift of those in force ------------------------
@internal
def _hammer_position(c: Contacts, m: np.ndarray, M: float, u: np.ndarray, v: np.ndarray,
                     ham: np.ndarray, dt: float) -> None:
    """The hammer group's common axial position: the mass-weighted mean of the hammer's and
    its nodes' trial positions, over the nodes in force and those the hammer would
    penetrate (a node lies at or below the hammer face: u_z >= u_h)."""
    nodes = c.hammer_nodes
    include = c.ham_active.copy()
    for _ in range(nodes.size + 1):
        num = M * ham[0]
        den = M
        for i in range(nodes.size):
            if include[i]:
                num += m[nodes[i]] * u[nodes[i], 1]
                den += m[nodes[i]]
        target = num / den
        grew = False
        for i in range(nodes.size):
            if not include[i] and u[nodes[i], 1] < target:
                include[i] = True
                grew = True
        if not grew:
            break
    if den == M:
        return
    for i in range(nodes.size):
        if include[i]:
            n = nodes[i]
            v[n, 1] += (target - u[n, 1]) / dt
            u[n, 1] = target
            c.ham_active[i] = True
    ham[1] += (target - ham[0]) / dt
    ham[0] = target


@internal
def wall_segment(c: Contacts, X: np.ndarray, u: np.ndarray, w: int) -> tuple[int, int, float]:
    """The sleeve-face segment (k, k + 1) under tablet side node w and the weight xi of k + 1,
    from the current depths (the search starts at the last segment)."""
    face = c.sleeve_face
    s = c.wall_nodes[w]
    zs = X[s, 1] + u[s, 1]
    k = c.wall_seg[w]
    if k < 0:
        k = int((X[s, 1] - c.face0) / c.face_h)
    k = min(max(k, 0), face.size - 2)
    for _ in range(face.size):
        if k > 0 and zs < X[face[k], 1] + u[face[k], 1]:
            k -= 1
        elif k < face.size - 2 and zs > X[face[k + 1], 1] + u[face[k + 1], 1]:
            k += 1
        else:
            break
    z1 = X[face[k], 1] + u[face[k], 1]
    z2 = X[face[k + 1], 1] + u[face[k + 1], 1]
    xi = min(max((zs - z1) / (z2 - z1), 0.0), 1.0)
    c.wall_seg[w] = k
    c.wall_xi[w] = xi
    return face[k], face[k + 1], xi


@internal
def _wall_gap(c: Contacts, X: np.ndarray, m: np.ndarray, u: np.ndarray,
              w: int) -> tuple[float, float, int, int, float]:
    """(penetration r_s - r_wall [m], the constraint's inverse mass [1/kg], the segment's
    nodes (-1 for a rigid wall) and xi) of side node w."""
    s = c.wall_nodes[w]
    rs = X[s, 0] + u[s, 0]
    if c.sleeve_face.size == 0:
        return rs - c.R_wall, 1.0 / m[s], -1, -1, 0.0
    k1, k2, xi = wall_segment(c, X, u, w)
    rw = (1.0 - xi) * (X[k1, 0] + u[k1, 0]) + xi * (X[k2, 0] + u[k2, 0])
    inv = 1.0 / m[s] + (1.0 - xi) ** 2 / m[k1] + xi**2 / m[k2]
    return rs - rw, inv, k1, k2, xi


@internal
def _wall_impulse(c: Contacts, m: np.ndarray, x: np.ndarray, w: int, k1: int, k2: int,
                  xi: float, J: float) -> None:
    """Apply a radial impulse J (in the units of x times mass) pushing side node w inward and
    the sleeve face outward."""
    s = c.wall_nodes[w]
    x[s, 0] -= J / m[s]
    if k1 >= 0:
        x[k1, 0] += (1.0 - xi) * J / m[k1]
        x[k2, 0] += xi * J / m[k2]


@internal
def project_positions(c: Contacts, X: np.ndarray, m: np.ndarray, M: float, u: np.ndarray,
                      v: np.ndarray, ham: np.ndarray, dt: float) -> None:
    """Close the trial positions u (n, 2) onto every contact in force or penetrated (module
    docstring), with the matching change of the half-step velocities v and the hammer's
    (ham: u, v); new contacts come into force."""
    if c.hammer_nodes.size:
        _hammer_position(c, m, M, u, v, ham, dt)
    for p in range(c.face_tab.size):
        j = c.face_partner[p]
        if j < 0:
            continue
        t = c.face_tab[p]
        up, lo = (j, t) if c.face_top[p] else (t, j)
        if c.face_active[p] or u[lo, 1] < u[up, 1]:
            mean = (m[up] * u[up, 1] + m[lo] * u[lo, 1]) / (m[up] + m[lo])
            for n in (up, lo):
                v[n, 1] += (mean - u[n, 1]) / dt
                u[n, 1] = mean
            c.face_active[p] = True
    for i in range(c.base_nodes.size):
        n = c.base_nodes[i]
        if c.base_active[i] or u[n, 1] > 0.0:
            v[n, 1] -= u[n, 1] / dt
            u[n, 1] = 0.0
            c.base_active[i] = True
    for _ in range(SWEEPS):
        worst = 0.0
        for w in range(c.wall_nodes.size):
            pen, inv, k1, k2, xi = _wall_gap(c, X, m, u, w)
            if c.wall_active[w] or pen > 0.0:
                J = pen / inv
                _wall_impulse(c, m, u, w, k1, k2, xi, J)
                _wall_impulse(c, m, v, w, k1, k2, xi, J / dt)
                c.wall_active[w] = True
                worst = max(worst, abs(pen))
        if worst <= GAP_TOL or c.sleeve_face.size == 0:
            break


# -- accelerations: the contact forces that keep the contacts in force -------------------------
@internal
def constrain_accelerations(c: Contacts, m: np.ndarray, M: float, f: np.ndarray,
                            a: np.ndarray, ham: np.ndarray, time: float) -> None:
    """Accelerations a (n, 2) from the forces f with the contacts in force, their normal forces
    (lam_*, compression positive) and the hammer's acceleration ham[2] and contact force ham[3];
    a contact whose force would be tensile is released."""
    nodes = c.hammer_nodes
    had = False
    for i in range(nodes.size):
        had = had or c.ham_active[i]
    ham[2] = 0.0
    ham[3] = 0.0
    for _ in range(nodes.size + 1):
        num = 0.0
        den = M
        for i in range(nodes.size):
            if c.ham_active[i]:
                num += f[nodes[i], 1]
                den += m[nodes[i]]
        common = num / den
        released = False
        for i in range(nodes.size):
            c.lam_ham[i] = 0.0
            if c.ham_active[i]:
                lam = m[nodes[i]] * common - f[nodes[i], 1]
                if lam < 0.0:
                    c.ham_active[i] = False
                    released = True
                else:
                    c.lam_ham[i] = lam
        if not released:
            break
    any_active = False
    for i in range(nodes.size):
        if c.ham_active[i]:
            any_active = True
            a[nodes[i], 1] = common
            ham[3] += c.lam_ham[i]
    if any_active:
        ham[2] = common
    elif had and c.n_releases[0] < c.releases.size:
        c.releases[c.n_releases[0]] = time
        c.n_releases[0] += 1
    for p in range(c.face_tab.size):
        j = c.face_partner[p]
        if j < 0 or not c.face_active[p]:
            continue
        t = c.face_tab[p]
        up, lo = (j, t) if c.face_top[p] else (t, j)
        lam = (m[lo] * f[up, 1] - m[up] * f[lo, 1]) / (m[up] + m[lo])
        if lam >= 0.0:
            a[up, 1] = a[lo, 1] = (f[up, 1] + f[lo, 1]) / (m[up] + m[lo])
        else:
            c.face_active[p] = False
    for i in range(c.base_nodes.size):
        c.lam_base[i] = 0.0
        if c.base_active[i]:
            n = c.base_nodes[i]
            if f[n, 1] >= 0.0:
                a[n, 1] = 0.0
                c.lam_base[i] = f[n, 1]
            else:
                c.base_active[i] = False
    _face_normal_forces(c, m, f)
    _wall_forces(c, m, a)


@internal
def _face_normal_forces(c: Contacts, m: np.ndarray, f: np.ndarray) -> None:
    """lam_face: the normal force on each tablet face node from whichever contact holds it."""
    for p in range(c.face_tab.size):
        c.lam_face[p] = 0.0
        j = c.face_partner[p]
        if j >= 0:
            if c.face_active[p]:
                t = c.face_tab[p]
                up, lo = (j, t) if c.face_top[p] else (t, j)
                c.lam_face[p] = (m[lo] * f[up, 1] - m[up] * f[lo, 1]) / (m[up] + m[lo])
        elif c.face_ham[p] >= 0:
            c.lam_face[p] = c.lam_ham[c.face_ham[p]]
        elif c.face_base[p] >= 0:
            c.lam_face[p] = c.lam_base[c.face_base[p]]


@internal
def _wall_forces(c: Contacts, m: np.ndarray, a: np.ndarray) -> None:
    """Projected Gauss-Seidel for the side nodes' radial contact forces lam_wall >= 0 (warm
    started): relative radial acceleration zero where in force; released where zero."""
    W = c.wall_nodes.size
    rigid = c.sleeve_face.size == 0
    k1s = np.empty(W, np.int64)
    k2s = np.empty(W, np.int64)
    for w in range(W):
        s = c.wall_nodes[w]
        if rigid:
            k1s[w] = k2s[w] = -1
        else:
            k = c.wall_seg[w]
            k1s[w] = c.sleeve_face[k]
            k2s[w] = c.sleeve_face[k + 1]
        if not c.wall_active[w]:
            c.lam_wall[w] = 0.0
        elif c.lam_wall[w] > 0.0:
            _wall_impulse(c, m, a, w, k1s[w], k2s[w], c.wall_xi[w], c.lam_wall[w])
    scale = 0.0
    for _ in range(SWEEPS):
        change = 0.0
        for w in range(W):
            if not c.wall_active[w]:
                continue
            s = c.wall_nodes[w]
            xi = c.wall_xi[w]
            k1, k2 = k1s[w], k2s[w]
            res = a[s, 0]
            inv = 1.0 / m[s]
            if k1 >= 0:
                res -= (1.0 - xi) * a[k1, 0] + xi * a[k2, 0]
                inv += (1.0 - xi) ** 2 / m[k1] + xi**2 / m[k2]
            lam = max(0.0, c.lam_wall[w] + res / inv)
            d = lam - c.lam_wall[w]
            if d != 0.0:
                _wall_impulse(c, m, a, w, k1, k2, xi, d)
                c.lam_wall[w] = lam
            change = max(change, abs(d))
            scale = max(scale, lam)
        if rigid or change <= FORCE_RTOL * scale:
            break
    for w in range(W):
        if c.wall_active[w] and c.lam_wall[w] <= 0.0:
            c.wall_active[w] = False


@internal
def project_wall_velocities(c: Contacts, m: np.ndarray, v: np.ndarray) -> None:
    """Make the relative radial velocity of every side node in force zero (Gauss-Seidel)."""
    rigid = c.sleeve_face.size == 0
    for _ in range(SWEEPS):
        worst = 0.0
        for w in range(c.wall_nodes.size):
            if not c.wall_active[w]:
                continue
            s = c.wall_nodes[w]
            xi = c.wall_xi[w]
            rel = v[s, 0]
            inv = 1.0 / m[s]
            k1 = k2 = -1
            if not rigid:
                k1 = c.sleeve_face[c.wall_seg[w]]
                k2 = c.sleeve_face[c.wall_seg[w] + 1]
                rel -= (1.0 - xi) * v[k1, 0] + xi * v[k2, 0]
                inv += (1.0 - xi) ** 2 / m[k1] + xi**2 / m[k2]
            _wall_impulse(c, m, v, w, k1, k2, xi, rel / inv)
            worst = max(worst, abs(rel))
        if rigid or worst <= 1e-12:
            break


# -- friction ------------------------------------------------------------------------------------
@internal
def _cap(info: np.ndarray, els: np.ndarray, fr: Friction, i_ym: int, i_p: int) -> float:
    """Mean friction cap m_f (Y_M + alpha_p <p>) / sqrt(3) [Pa] of the listed tablet elements."""
    total = 0.0
    count = 0
    for e in els:
        if e >= 0:
            total += shear_cap(info[e, i_ym], info[e, i_p], fr.alpha_p, fr.m_f)
            count += 1
    return total / count


@internal
def _kinetic(m: np.ndarray, v: np.ndarray, n: int, d: int) -> float:
    return 0.5 * m[n] * v[n, d] * v[n, d]


@internal
def face_friction(c: Contacts, fr: Friction, m: np.ndarray, X: np.ndarray, v: np.ndarray,
                  info: np.ndarray, i_ym: int, i_p: int, dt: float) -> tuple[float, bool]:
    """Face friction over dt on the tablet's face nodes against the pillar (or a rigid) face:
    (the kinetic energy removed [J], converged)."""
    lost = 0.0
    for p in range(c.face_tab.size):
        c.tau_face[p] = 0.0
        c.slip_face[p] = 0.0
        t = c.face_tab[p]
        if X[t, 0] == 0.0 or c.lam_face[p] <= 0.0 or fr.mu_face == 0.0:
            continue
        j = c.face_partner[p]
        bound = min(fr.mu_face * c.lam_face[p],
                    _cap(info, c.face_el[p], fr, i_ym, i_p) * c.face_area[p])
        rel = v[t, 0] - (v[j, 0] if j >= 0 else 0.0)
        inv = 1.0 / m[t] + (1.0 / m[j] if j >= 0 else 0.0)
        before = _kinetic(m, v, t, 0) + (_kinetic(m, v, j, 0) if j >= 0 else 0.0)
        new, ok = implicit_friction(rel, dt * bound * inv, fr.v_ref)
        if not ok:
            return lost, False
        J = (rel - new) / inv
        v[t, 0] -= J / m[t]
        if j >= 0:
            v[j, 0] += J / m[j]
        lost += before - _kinetic(m, v, t, 0) - (_kinetic(m, v, j, 0) if j >= 0 else 0.0)
        c.tau_face[p] = J / (dt * c.face_area[p])
        c.slip_face[p] = abs(new)
    return lost, True


@internal
def _z_group(c: Contacts, m: np.ndarray, M: float, w: int) -> tuple[int, int, float]:
    """The axial group of side node w: (kind, index, its mass [kg], inf on the base)."""
    s = c.wall_nodes[w]
    for p in range(c.face_tab.size):
        if c.face_tab[p] != s:
            continue
        j = c.face_partner[p]
        if j >= 0 and c.face_active[p]:
            return PILLAR, p, m[s] + m[j]
        h = c.face_ham[p]
        if h >= 0 and c.ham_active[h]:
            total = M
            for i in range(c.hammer_nodes.size):
                if c.ham_active[i]:
                    total += m[c.hammer_nodes[i]]
            return HAMMER, h, total
        b = c.face_base[p]
        if b >= 0 and c.base_active[b]:
            return BASE, b, np.inf
    return NO_PARTNER, -1, m[s]


@internal
def wall_friction(c: Contacts, fr: Friction, m: np.ndarray, M: float, v: np.ndarray,
                  ham: np.ndarray, info: np.ndarray, i_ym: int, i_p: int,
                  dt: float) -> tuple[float, bool]:
    """Wall friction over dt on the tablet's side nodes against the sleeve (their axial groups
    slide together): (the kinetic energy removed [J], converged)."""
    lost = 0.0
    rigid = c.sleeve_face.size == 0
    for w in range(c.wall_nodes.size):
        c.tau_wall[w] = 0.0
        s = c.wall_nodes[w]
        xi = c.wall_xi[w]
        k1 = k2 = -1
        v_wall = 0.0
        inv_wall = 0.0
        if not rigid:
            k1 = c.sleeve_face[c.wall_seg[w]]
            k2 = c.sleeve_face[c.wall_seg[w] + 1]
            v_wall = (1.0 - xi) * v[k1, 1] + xi * v[k2, 1]
            inv_wall = (1.0 - xi) ** 2 / m[k1] + xi**2 / m[k2]
        kind, index, m_group = _z_group(c, m, M, w)
        rel = v[s, 1] - v_wall
        c.slip_wall[w] = abs(rel)
        if not c.wall_active[w] or c.lam_wall[w] <= 0.0 or fr.mu_wall == 0.0:
            continue
        inv = 1.0 / m_group + inv_wall
        if inv == 0.0:
            continue
        bound = min(fr.mu_wall * c.lam_wall[w],
                    _cap(info, c.wall_el[w], fr, i_ym, i_p) * c.wall_area[w])
        new, ok = implicit_friction(rel, dt * bound * inv, fr.v_ref)
        if not ok:
            return lost, False
        J = (rel - new) / inv
        dv = -J / m_group
        before = 0.0
        after = 0.0
        if kind == PILLAR:
            j = c.face_partner[index]
            for n in (s, j):
                before += _kinetic(m, v, n, 1)
                v[n, 1] += dv
                after += _kinetic(m, v, n, 1)
        elif kind == HAMMER:
            before += 0.5 * M * ham[1] ** 2
            ham[1] += dv
            after += 0.5 * M * ham[1] ** 2
            for i in range(c.hammer_nodes.size):
                if c.ham_active[i]:
                    n = c.hammer_nodes[i]
                    before += _kinetic(m, v, n, 1)
                    v[n, 1] += dv
                    after += _kinetic(m, v, n, 1)
        elif kind == NO_PARTNER:
            before += _kinetic(m, v, s, 1)
            v[s, 1] += dv
            after += _kinetic(m, v, s, 1)
        if k1 >= 0:
            for n, share in ((k1, 1.0 - xi), (k2, xi)):
                before += _kinetic(m, v, n, 1)
                v[n, 1] += share * J / m[n]
                after += _kinetic(m, v, n, 1)
        lost += before - after
        c.tau_wall[w] = J / (dt * c.wall_area[w])
        c.slip_wall[w] = abs(new)
    return lost, True
