"""Linear contact law kernels (PFC "linear" and LAMMPS ``gran/hooke/history`` parity).

One kernel serves disc-disc and disc-wall contacts (a wall is a body of infinite
mass and radius, lever arm 0, velocity ``v_wall``).  Geometry of a contact between
body ``i`` and body ``j``:

* ``n`` unit normal from ``j`` to ``i``; overlap ``ov = R_i + R_j - |x_i - x_j| > 0``.
* relative velocity of ``i`` w.r.t. ``j``: ``v_r = v_i - v_j``; ``v_n = v_r . n``
  (> 0: separating).
* tangential relative velocity at the contact point, 2D (omega along +z):
  ``v_t = v_r - v_n n + (w_i a_i + w_j a_j) (n_y, -n_x)`` where ``a`` is the lever arm:
  PFC model ``a = R - ov/2`` (contact point ``x_c = x_j + (R_j - ov/2) n``),
  LAMMPS model ``a = R`` (full radius, as gran/hooke/history).

Normal force on ``i`` (along ``+n``): ``F_n = k_n ov - c_n v_n`` with the viscous
coefficient ``c_n = m_eff gamma_n + 2 beta_n sqrt(m_eff k_n)`` (LAMMPS-style
``gamma_n`` [1/s] and/or PFC ratio to critical ``beta_n``), ``m_eff = m_i m_j/(m_i+m_j)``
(``m_i`` for a wall).  With ``no_tension`` the total ``F_n`` is clamped at 0.

Tangential force on ``i``: ``F_s = -k_s h - c_s v_t`` with the shear spring ``h``
(incremental history, ``h += v_t dt``):

* PFC: the old ``h`` is first rotated into the current tangent line keeping its
  magnitude, then incremented.  Slip if ``|k_s h| > mu k_n ov``: ``h`` is scaled back
  to the Coulomb limit and the shear dashpot is inactive while sliding.
* LAMMPS: ``h += v_t dt`` then its normal component is removed (projection); the
  Coulomb cap applies to spring + dashpot against ``mu |F_n|`` (total normal force),
  with the history rewrite
  ``h = q (h + c_s v_t/k_s) - c_s v_t/k_s``, ``q = mu|F_n|/|F_s|``.

Torques: ``T_i = -a_i (n x F_s)``, ``T_j = -a_j (n x F_s)`` with
``n x F = n_x F_y - n_y F_x`` (counter-clockwise positive).
"""
from __future__ import annotations

import math

from numba import njit

from .state import MODEL_LAMMPS


@njit(cache=True, error_model="numpy")
def damping_coeff(meff, k, gamma, beta):
    """Viscous coefficient ``c = m_eff*gamma + 2*beta*sqrt(m_eff*k)`` [N s/m per m]."""
    c = meff * gamma
    if beta > 0.0:
        c += 2.0 * beta * math.sqrt(meff * k)
    return c


@njit(cache=True, error_model="numpy", inline="always")
def linear_contact(nx, ny, ov, vrx, vry, wi, wj, ai, aj, hx, hy,
                   kn, ks, mu, cn, ct, dt, model, no_tension):
    """Force of the linear contact law (see module docstring for equations and signs).

    Returns ``(fx, fy, cross, hx, hy)``: force on ``i``, ``n x F_s`` (torque on ``i`` is
    ``-a_i*cross``, on ``j`` ``-a_j*cross``) and the updated shear spring ``h``.
    """
    vn = vrx * nx + vry * ny
    wr = wi * ai + wj * aj
    vtx = vrx - vn * nx + wr * ny
    vty = vry - vn * ny - wr * nx
    fn_spring = kn * ov
    fn = fn_spring - cn * vn
    if no_tension and fn < 0.0:
        fn = 0.0
    if model == MODEL_LAMMPS:
        hx += vtx * dt
        hy += vty * dt
        shrmag2 = hx * hx + hy * hy
        rsht = hx * nx + hy * ny
        hx -= rsht * nx
        hy -= rsht * ny
        fsx = -(ks * hx + ct * vtx)
        fsy = -(ks * hy + ct * vty)
        fs2 = fsx * fsx + fsy * fsy
        fmax = mu * abs(fn)
        if fs2 > fmax * fmax:
            if shrmag2 != 0.0:
                q = fmax / math.sqrt(fs2)
                cdk = ct / ks if ks > 0.0 else 0.0
                hx = q * (hx + cdk * vtx) - cdk * vtx
                hy = q * (hy + cdk * vty) - cdk * vty
                fsx *= q
                fsy *= q
            else:
                fsx = 0.0
                fsy = 0.0
    else:
        h2 = hx * hx + hy * hy
        if h2 > 0.0:
            p = hx * nx + hy * ny
            px = hx - p * nx
            py = hy - p * ny
            p2 = px * px + py * py
            if p2 > 0.0:
                s = math.sqrt(h2 / p2)
                hx = px * s
                hy = py * s
            else:
                hx = 0.0
                hy = 0.0
        hx += vtx * dt
        hy += vty * dt
        fsx = -ks * hx
        fsy = -ks * hy
        fs2 = fsx * fsx + fsy * fsy
        fmax = mu * fn_spring
        if fs2 > fmax * fmax:
            q = fmax / math.sqrt(fs2)
            fsx *= q
            fsy *= q
            hx *= q
            hy *= q
        else:
            fsx -= ct * vtx
            fsy -= ct * vty
    cross = nx * fsy - ny * fsx
    return fn * nx + fsx, fn * ny + fsy, cross, hx, hy


@njit(cache=True, error_model="numpy")
def sgn(v):
    """Sign of v (0 for 0), as used by local damping."""
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, error_model="numpy")
def segment_closest(px, py, x0, y0, x1, y1):
    """Closest point of segment (x0,y0)-(x1,y1) to (px,py); returns (cx, cy)."""
    ex = x1 - x0
    ey = y1 - y0
    l2 = ex * ex + ey * ey
    t = 0.0
    if l2 > 0.0:
        t = ((px - x0) * ex + (py - y0) * ey) / l2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    return x0 + t * ex, y0 + t * ey
