"""Wall and face friction of the tablet, capped by the shear strength (MODEL.md 9).

tau_wall acts on the tablet's side against the steel sleeve and opposes its axial sliding;
tau_face(r) acts on the pillar faces and opposes radial flow.  Both are capped by
m_f Y_M / sqrt(3).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

SQRT3 = math.sqrt(3.0)


def shear_cap(Y_M: ArrayLike, m_f: float) -> NDArray[np.float64]:
    """Friction cap m_f Y_M / sqrt(3) [Pa] from the matrix yield strength Y_M [Pa] (MODEL.md 9)."""
    return m_f * np.asarray(Y_M, dtype=float) / SQRT3


def wall_shear_bound(p_w: ArrayLike, Y_M: ArrayLike, mu_wall: float,
                     m_f: float) -> NDArray[np.float64]:
    """Magnitude of the sliding wall friction min(mu_wall p_w, m_f Y_M/sqrt(3)) [Pa] (MODEL.md 9).

    Parameters
    ----------
    p_w : array_like
        Sleeve contact pressure [Pa] (>= 0).
    Y_M : array_like
        Matrix yield strength [Pa] (inf: no cap).
    mu_wall, m_f : float
        Wall friction coefficient and cap fraction [-].
    """
    return np.minimum(mu_wall * np.asarray(p_w, dtype=float), shear_cap(Y_M, m_f))


def tau_wall(p_w: ArrayLike, Y_M: ArrayLike, v_z: ArrayLike, mu_wall: float, m_f: float,
             v_ref: float) -> NDArray[np.float64]:
    """Regularised wall friction shear [Pa] (MODEL.md 9).

    tau_wall = min(mu_wall p_w, m_f Y_M/sqrt(3)) tanh(v_z / v_ref), with the sign of the side's
    axial sliding speed v_z [m/s]; the traction on the tablet is -tau_wall (it opposes sliding).
    """
    bound = wall_shear_bound(p_w, Y_M, mu_wall, m_f)
    return bound * np.tanh(np.asarray(v_z, dtype=float) / v_ref)


def tau_face(sigma_zz: ArrayLike, r: float, R_tab: float, Y_M: ArrayLike, mu_face: float,
             m_f: float) -> NDArray[np.float64]:
    """Face friction shear magnitude at radius r [Pa] (MODEL.md 9).

    tau_face(r) = min(mu_face |sigma_zz| r / R_tab, m_f Y_M / sqrt(3)), with sigma_zz [Pa] the
    axial stress of the end cell at that face and 0 <= r <= R_tab [m].
    """
    s = np.abs(np.asarray(sigma_zz, dtype=float))
    return np.minimum(mu_face * s * (r / R_tab), shear_cap(Y_M, m_f))


def face_friction_power(sigma_zz: float, eps_rr_dot: float, R_tab: float, Y_M: float,
                        mu_face: float, m_f: float) -> float:
    """Power dissipated by face friction on one tablet face [W] (MODEL.md 9, 10).

    The tablet's radial flow speed on the face is |r eps_rr_dot| (homogeneous radial strain rate
    eps_rr_dot [1/s]) against a radially rigid pillar face, so

        P = integral_0^R tau_face(r) |r eps_rr_dot| 2 pi r dr
          = 2 pi |eps_rr_dot| [ mu_face |sigma_zz| r1^4 / (4 R) + tau_c (R^3 - r1^3) / 3 ],

    with tau_c the cap and r1 = min(R, tau_c R / (mu_face |sigma_zz|)) where the cap starts.
    Scalar arguments only (one face per call); the powers of r1 use ``np.power`` (Python's
    ``**`` can differ from it in the last bit).
    """
    cap = float(shear_cap(Y_M, m_f))
    slope = mu_face * abs(sigma_zz) / R_tab
    if slope * R_tab > cap:
        r1 = cap / slope
        tail = cap * (R_tab**3 - float(np.power(r1, 3))) / 3.0
    else:
        r1, tail = R_tab, 0.0
    return 2.0 * math.pi * abs(eps_rr_dot) * (slope * float(np.power(r1, 4)) / 4.0 + tail)
