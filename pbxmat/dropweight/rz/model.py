"""The 2D axisymmetric r-z drop-weight model (docs/model.md section 9.1): setup, the time loop
in stretches, and its result.

``simulate_rz`` builds the mesh (``mesh``), the contacts (``contact``), the tablet's material
points (``pbxmat.material.update``) and runs the compiled loop (``solver``) in stretches of 1 %
of the duration, so that a progress callback can report the simulated time; it returns an
:class:`pbxmat.dropweight.rz.result.RZResult`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.column import MATERIAL_EVERY, MAX_DURATION, MAX_VELOCITY, check_range
from pbxmat.dropweight.rz.contact import Contacts, Friction
from pbxmat.dropweight.rz.element import KAPPA, step_limit_factor
from pbxmat.dropweight.rz.mesh import (
    ELEMENT_SIZE,
    LOWER,
    SLEEVE,
    TABLET,
    UPPER,
    RZMesh,
    build_mesh,
    face_areas,
    side_areas,
)
from pbxmat.dropweight.rz.result import RZResult
from pbxmat.dropweight.rz.solver import (
    ERR,
    ERR_TIME,
    ERR_WHERE,
    SAMPLES,
    STEPS,
    TIME,
    Setup,
    State,
    advance,
    new_state,
    start,
)
from pbxmat.errors import InputError, SolverError
from pbxmat.kernel_cache import CompileStep, compile_step
from pbxmat.kernel_status import FRICTION_FAILED, NODES_NON_FINITE, SAMPLES_FULL
from pbxmat.material.elastic import ElasticTablet
from pbxmat.material.model import MaterialModel
from pbxmat.material.state import STATE_SIZE
from pbxmat.material.update import (
    SUBSTEPS,
    UPDATES,
    Material,
    Points,
    make_material,
    new_points,
    raise_update_failure,
    start_points,
)
from pbxmat.parameters import Parameters

#: default sampling interval of the r-z histories [s] (the points read every 1 us)
RZ_SAMPLE_INTERVAL = 0.5e-6


def _adjacent(elements: np.ndarray, j: int) -> np.ndarray:
    """The elements of a row (k,) on either side of node j of that row (-1: none)."""
    return np.array([elements[j - 1] if j > 0 else -1,
                     elements[j] if j < elements.size else -1], dtype=np.int64)


def build_contacts(mesh: RZMesh, max_releases: int = 100_000) -> Contacts:
    """The contact layout of a mesh (``pbxmat.dropweight.rz.contact.Contacts``)."""
    tab = mesh.blocks[TABLET]
    rigid_pillars = UPPER not in mesh.blocks
    top, bottom = tab.nodes[0], tab.nodes[-1]
    if rigid_pillars:
        hammer = top.copy()
        base = [bottom]
        partners = np.full(2 * top.size, -1)
    else:
        hammer = mesh.blocks[UPPER].nodes[0].copy()
        base = [mesh.blocks[LOWER].nodes[-1]]
        partners = np.concatenate([mesh.blocks[UPPER].nodes[-1], mesh.blocks[LOWER].nodes[0]])
    if SLEEVE in mesh.blocks:
        sl = mesh.blocks[SLEEVE]
        base.append(sl.nodes[-1])
        sleeve_face = sl.nodes[:, 0].copy()
        face0, face_h = float(sl.z[0]), float(sl.z[1] - sl.z[0])
    else:
        sleeve_face = np.zeros(0, np.int64)
        face0, face_h = 0.0, 1.0
    base_nodes = np.concatenate(base)
    face_tab = np.concatenate([top, bottom])
    P = face_tab.size
    face_ham = np.full(P, -1)
    face_base = np.full(P, -1)
    if rigid_pillars:
        face_ham[:top.size] = np.arange(top.size)
        face_base[top.size:] = np.arange(bottom.size)
    el = tab.elements
    face_el = np.array([_adjacent(el[0], j) for j in range(top.size)]
                       + [_adjacent(el[-1], j) for j in range(bottom.size)])
    wall_nodes = tab.nodes[:, -1].copy()
    wall_el = np.array([_adjacent(el[:, -1], i) for i in range(wall_nodes.size)])
    W = wall_nodes.size
    area = face_areas(tab.r)
    return Contacts(
        hammer_nodes=hammer.astype(np.int64), base_nodes=base_nodes.astype(np.int64),
        face_tab=face_tab.astype(np.int64), face_partner=partners.astype(np.int64),
        face_top=np.arange(P) < top.size, face_area=np.concatenate([area, area]),
        face_el=face_el.astype(np.int64), face_base=face_base.astype(np.int64),
        face_ham=face_ham.astype(np.int64), wall_nodes=wall_nodes.astype(np.int64),
        wall_area=side_areas(float(tab.r[-1]), tab.z), wall_el=wall_el.astype(np.int64),
        sleeve_face=sleeve_face.astype(np.int64), R_wall=mesh.R_wall, face0=face0,
        face_h=face_h, ham_active=np.zeros(hammer.size, bool),
        base_active=np.ones(base_nodes.size, bool), face_active=partners >= 0,
        wall_active=np.full(W, mesh.R_wall <= float(tab.r[-1])),
        wall_seg=np.full(W, -1, np.int64), wall_xi=np.zeros(W), lam_ham=np.zeros(hammer.size),
        lam_base=np.zeros(base_nodes.size), lam_face=np.zeros(P), lam_wall=np.zeros(W),
        tau_face=np.zeros(P), tau_wall=np.zeros(W), slip_face=np.zeros(P), slip_wall=np.zeros(W),
        releases=np.zeros(max_releases), n_releases=np.zeros(1, np.int64))


def _arguments(params: Parameters, tablet: ElasticTablet | None, element_size: float,
               duration: float, rigid_pillars: bool, rigid_sleeve: bool, cfl: float,
               kappa: float, sample_interval: float, material_every: int,
               ) -> tuple[RZMesh, Setup, Contacts, Material, Points, State]:
    """The mesh and the arguments of the r-z kernels of a run, the tablet's points before
    ``start_points`` (the settings of ``simulate_rz``, checked there)."""
    app = Apparatus.from_params(params)
    clearance = float(params.apparatus.clearance)
    mesh = build_mesh(app, element_size, clearance, rigid_pillars=rigid_pillars,
                      rigid_sleeve=rigid_sleeve)
    rho = float(params.elastic.rho0)
    n_t = mesh.tablet.conn.shape[0]
    y0 = MaterialModel(params).initial_state(n_t) if tablet is None \
        else np.zeros((n_t, STATE_SIZE))
    ps = make_material(params, tablet)
    pts = new_points(y0)
    E, nu = app.E_st, app.nu_st
    lam_st = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu_st = E / (2 * (1 + nu))
    c_st = math.sqrt((lam_st + 2 * mu_st) / app.rho_st)
    st_els = mesh.steel
    dt_steel = (float(step_limit_factor(st_els.dr, st_els.dz, st_els.rc).min()) / c_st
                if st_els.conn.shape[0] else math.inf)
    fr = params.friction
    cs = Setup(X=mesh.X, m=mesh.masses(rho, app.rho_st), axis=mesh.X[:, 0] == 0.0,
               M=app.M_hammer, t_conn=mesh.tablet.conn, t_dr=mesh.tablet.dr,
               t_dz=mesh.tablet.dz, t_rc=mesh.tablet.rc, t_vol=mesh.tablet.vol,
               t_hg=mesh.tablet.hg, s_conn=st_els.conn, s_dr=st_els.dr, s_dz=st_els.dz,
               s_rc=st_els.rc, s_vol=st_els.vol, s_hg=st_els.hg, s_body=st_els.body,
               lam_st=lam_st, mu_st=mu_st, kappa=float(kappa),
               t_lim=step_limit_factor(mesh.tablet.dr, mesh.tablet.dz, mesh.tablet.rc),
               rho_tab=rho, dt_steel=dt_steel, cfl=float(cfl), duration=float(duration),
               sample_interval=float(sample_interval),
               friction=Friction(fr.mu_face, fr.mu_wall, fr.m_f,
                                 params.plasticity.alpha_p, fr.v_ref),
               every=int(material_every))
    contacts = build_contacts(mesh)
    # one sample per interval at most (a step records at most one)
    samples = int(duration / sample_interval) + 3
    st = new_state(mesh.n_nodes, n_t, contacts.wall_nodes.size, contacts.face_tab.size, samples)
    return mesh, cs, contacts, ps, pts, st


def _example_arguments(params: Parameters) -> tuple[Setup, Contacts, Material, Points, State]:
    """Arguments of the r-z kernels of the types ``simulate_rz`` passes them (the PBX tablet at
    1 mm elements for 10 us: the types do not depend on the settings)."""
    _, cs, contacts, ps, pts, st = _arguments(params, None, 1e-3, 10e-6, False, False, 0.8,
                                              KAPPA, RZ_SAMPLE_INTERVAL, MATERIAL_EVERY)
    return cs, contacts, ps, pts, st


def compile_plan(params: Parameters) -> tuple[tuple[CompileStep, ...],
                                               tuple[CompileStep, ...]]:
    """The r-z model's cold compile in two processes (``pbxmat.dropweight.warm_up``): the time
    loop ``advance`` in one, the start kernels ``start_points`` and ``start`` in the other
    (``warm_up`` adds the hot spots before and the points' kernels after), for the argument
    types ``simulate_rz`` passes them, without running them."""
    cs, contacts, ps, pts, st = _example_arguments(params)
    return ((compile_step("time loop", (advance, (cs, contacts, ps, pts, st, 1.0))),),
            (compile_step("start", (start_points, (ps, pts)),
                          (start, (cs, contacts, ps, pts, st, 1.0))),))


def simulate_rz(params: Parameters, velocity: float, tablet: ElasticTablet | None = None, *,
                element_size: float = ELEMENT_SIZE, duration: float = 300e-6,
                rigid_pillars: bool = False, rigid_sleeve: bool = False, cfl: float = 0.8,
                kappa: float = KAPPA, sample_interval: float = RZ_SAMPLE_INTERVAL,
                material_every: int = MATERIAL_EVERY,
                progress: Callable[[float], None] | None = None) -> RZResult:
    """Run the r-z drop-weight model from impact to ``duration`` (docs/model.md section 9.1).

    Parameters
    ----------
    params : Parameters
        Apparatus, steel, friction, the tablet's density and (unless ``tablet``) its material.
    velocity : float
        Hammer impact velocity [m/s], 0 < v <= MAX_VELOCITY.
    tablet : ElasticTablet, optional
        The linear-elastic tablet of the checks instead of the PBX model.
    element_size : float
        Tablet (and steel) element size [m], 0.05e-3 .. 1e-3 (R_tab and H_tab are divided
        into whole numbers of elements: 20 x 10 at the default 0.5 mm).
    duration : float
        Simulated time [s], 0 < duration <= 5e-3.
    rigid_pillars, rigid_sleeve : bool
        Replace the pillars (the hammer on the tablet, the tablet on the base) or the sleeve
        (a rigid wall at R_tab + g) by rigid bodies: the checks of docs/model.md section 9.1.
    cfl : float
        Time step as a fraction of the elements' stable step, 0 < cfl <= 1.
    kappa : float
        Hourglass coefficient, 0 <= kappa <= 2 (1: the selectively integrated element).
    sample_interval : float
        Interval of the stored histories [s] (the first step past each multiple).
    material_every : int
        Multirate tablet update, 1..64 (as the column's).
    progress : callable, optional
        Called with the simulated time [s] about every 1 % of the duration.

    Raises
    ------
    InputError
        A setting out of range.
    SolverError
        Where (time, element or node, variable) and why the loop stopped.
    """
    check_range("velocity", velocity, 0.0, MAX_VELOCITY, "m/s")
    check_range("duration", duration, 0.0, MAX_DURATION, "s")
    check_range("cfl", cfl, 0.0, 1.0, "-")
    check_range("sample_interval", sample_interval, 0.0, duration, "s")
    if not (isinstance(kappa, (int, float)) and 0.0 <= kappa <= 2.0):
        raise InputError(f"kappa = {kappa!r}: allowed 0 <= kappa <= 2 [-]")
    if not (isinstance(material_every, (int, np.integer)) and 1 <= material_every <= 64):
        raise InputError(f"material_every = {material_every!r}: allowed 1 <= material_every <= 64 "
                         "(integer)")
    mesh, cs, contacts, ps, pts, st = _arguments(
        params, tablet, element_size, duration, rigid_pillars, rigid_sleeve, cfl, kappa,
        sample_interval, material_every)
    start_points(ps, pts)
    start(cs, contacts, ps, pts, st, float(velocity))
    stretch = duration / 100.0
    while st.clock[TIME] < duration and st.clock[ERR] == 0.0:
        advance(cs, contacts, ps, pts, st, min(st.clock[TIME] + stretch, duration))
        if progress is not None and st.clock[ERR] == 0.0:
            progress(min(float(st.clock[TIME]), duration))
    _raise_failure(st, mesh)
    k = int(st.clock[SAMPLES])
    stats = {"model": "rz", "element_size_m": float(element_size),
             "tablet_elements": [mesh.nr, mesh.nz],
             "elements": int(mesh.tablet.conn.shape[0] + mesh.steel.conn.shape[0]),
             "nodes": int(mesh.n_nodes), "steps": int(st.clock[STEPS]),
             "substeps": int(pts.count[SUBSTEPS]), "material_updates": int(pts.count[UPDATES]),
             "hourglass_kappa": float(kappa), "rigid_pillars": bool(rigid_pillars),
             "rigid_sleeve": bool(rigid_sleeve)}
    return RZResult.from_samples(st, k, mesh, contacts, Apparatus.from_params(params),
                                 float(velocity), stats)


def _raise_failure(st: State, mesh: RZMesh) -> None:
    """The SolverError of a loop that stopped on a failure (code in st.clock)."""
    code = st.clock[ERR]
    if code == 0.0:
        return
    time = float(st.clock[ERR_TIME])
    if code == SAMPLES_FULL:
        raise SolverError("the time step grew beyond the sample buffer (the tablet's wave speed "
                          "collapsed)", time_s=time, point="rz model")
    if code == FRICTION_FAILED:
        raise SolverError("implicit friction update did not converge", time_s=time,
                          point="rz contacts", variable="node velocity")
    if code == NODES_NON_FINITE:
        raise SolverError("non-finite node velocity", time_s=time, point="rz mesh",
                          variable="velocity")
    e = int(st.clock[ERR_WHERE])
    try:
        raise_update_failure(np.array([code, e, time]), "rz tablet element")
    except SolverError as exc:
        rc, zc = mesh.tablet.rc[e], mesh.tablet.zc[e]
        raise SolverError(exc.why, time_s=exc.time_s,
                          point=f"{exc.point} (r = {rc * 1e3:.3g} mm, z = {zc * 1e3:.3g} mm)",
                          variable=exc.variable) from None
