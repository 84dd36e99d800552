"""Parallel bonds (Potyondy & Cundall 2004, PFC "linearpbond" style, 2D, t = 1).

A bond between discs ``i`` and ``j`` is an elastic beam of radius
``R_b = lambda * min(R_i, R_j)`` acting in parallel with the linear contact (which
may slip).  Section: ``A = 2 R_b``, ``I_b = (2/3) R_b^3``.  Normal ``n`` from ``j`` to
``i``, tangent ``t = (-n_y, n_x)``, lever arms ``a = R - ov/2`` as the PFC contact.
Incremental update each step (bond forces start at zero when the bond is made):

* ``dF_n = kb_n A (v_r . n) dt``  -- bond normal force, **tension positive**;
* ``dF_s = -kb_s A v_t dt``      -- shear force on ``i`` along ``t``, with
  ``v_t = v_r . t - (w_i a_i + w_j a_j)``;
* ``dM   = -kb_n I_b (w_i - w_j) dt`` -- moment on ``i``.

Force on ``i``: ``-F_n n + F_s t`` (``j`` gets the opposite); torque on ``i``:
``-a_i F_s + M``, on ``j``: ``-a_j F_s - M``.

Strength: ``sigma_max = F_n/A + beta |M| R_b / I_b``; tension break if
``sigma_max > sigma_c``.  ``tau_max = |F_s|/A``; shear break if
``tau_max > c - (F_n/A) tan(phi_b)``.  A broken bond carries nothing afterwards.
"""
from __future__ import annotations

import math

from numba import njit

from .state import (B_ACTIVE, B_BETA, B_COH, B_FN, B_FS, B_KN, B_KS, B_M, B_RB,
                    B_TANPHI, B_TEN)


@njit(cache=True, error_model="numpy")
def bond_forces(P, B, BI, BJ, dt, perl):
    """Update all bonds and write their forces into ``P.bfx, P.bfy, P.btq`` (serial).
    ``perl > 0``: periodic in x, the branch ``x_i - x_j`` is the minimum image."""
    nb = B.shape[0]
    for b in range(nb):
        P.bfx[BI[b]] = 0.0
        P.bfy[BI[b]] = 0.0
        P.btq[BI[b]] = 0.0
        P.bfx[BJ[b]] = 0.0
        P.bfy[BJ[b]] = 0.0
        P.btq[BJ[b]] = 0.0
    nbroken = 0
    for b in range(nb):
        if B[b, B_ACTIVE] == 0.0:
            continue
        i = BI[b]
        j = BJ[b]
        dx = P.x[i] - P.x[j]
        if perl > 0.0:
            dx -= perl * math.floor(dx / perl + 0.5)
        dy = P.y[i] - P.y[j]
        d = math.sqrt(dx * dx + dy * dy)
        nx = dx / d
        ny = dy / d
        tx = -ny
        ty = nx
        ov = P.r[i] + P.r[j] - d
        ai = P.r[i] - 0.5 * ov
        aj = P.r[j] - 0.5 * ov
        vrx = P.vx[i] - P.vx[j]
        vry = P.vy[i] - P.vy[j]
        vn = vrx * nx + vry * ny
        vt = vrx * tx + vry * ty - (P.w[i] * ai + P.w[j] * aj)
        rb = B[b, B_RB]
        A = 2.0 * rb
        Ib = 2.0 / 3.0 * rb * rb * rb
        B[b, B_FN] += B[b, B_KN] * A * vn * dt
        B[b, B_FS] -= B[b, B_KS] * A * vt * dt
        B[b, B_M] -= B[b, B_KN] * Ib * (P.w[i] - P.w[j]) * dt
        fn = B[b, B_FN]
        fs = B[b, B_FS]
        mm = B[b, B_M]
        sig = fn / A + B[b, B_BETA] * abs(mm) * rb / Ib
        tau = abs(fs) / A
        if sig > B[b, B_TEN] or tau > B[b, B_COH] - fn / A * B[b, B_TANPHI]:
            B[b, B_ACTIVE] = 0.0
            B[b, B_FN] = 0.0
            B[b, B_FS] = 0.0
            B[b, B_M] = 0.0
            nbroken += 1
            continue
        fx = -fn * nx + fs * tx
        fy = -fn * ny + fs * ty
        P.bfx[i] += fx
        P.bfy[i] += fy
        P.btq[i] += -ai * fs + mm
        P.bfx[j] -= fx
        P.bfy[j] -= fy
        P.btq[j] += -aj * fs - mm
    return nbroken
