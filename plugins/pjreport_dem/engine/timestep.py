"""Timestep estimates.

* :func:`critical_timestep` (PFC style): per body and DOF
  ``dt_i = min(sqrt(m_i/k_tran), sqrt(I_i/k_rot))`` with ``k_tran`` the sum of
  ``max(k_n, k_s)`` over the body's touching contacts (disc and wall) and
  ``k_rot = sum k_s R_i^2``; a body without contacts counts one contact.  The result
  is ``safety * min_i dt_i`` (minimum, never the maximum).  This is a stability
  bound; for accurate collisions use ``contact_duration(...)/50``.
* :func:`contact_duration`: linear spring-dashpot contact time
  ``t_c = pi / (omega0 sqrt(1 - zeta^2))``, ``omega0 = sqrt(k/m_eff)``,
  ``zeta = c/(2 sqrt(k m_eff))``.
* :func:`restitution`: ``e = exp(-zeta pi / sqrt(1 - zeta^2))`` (contact ending at
  zero overlap, i.e. without the no-tension clamp).
"""
from __future__ import annotations

import math

import numpy as np

from . import state as S


def contact_duration(m_eff: float, k: float, c: float = 0.0) -> float:
    w0 = math.sqrt(k / m_eff)
    zeta = c / (2.0 * math.sqrt(k * m_eff))
    if zeta >= 1.0:
        return math.inf
    return math.pi / (w0 * math.sqrt(1.0 - zeta * zeta))


def restitution(zeta: float) -> float:
    return math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))


def zeta_for_restitution(e: float) -> float:
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le * le)


def critical_timestep(sim, safety: float = 0.8) -> float:
    P = sim.P
    n = sim.n_particles
    if n == 0:
        raise ValueError("critical_timestep: no particles")
    kn, ks = sim.prm[S.P_KN], sim.prm[S.P_KS]
    ncont = np.zeros(n)
    if sim.ip[S.I_VALID]:
        c = sim.contacts()
        ncont += np.bincount(c["i"], minlength=n) + np.bincount(c["j"], minlength=n)
        ncont += np.bincount(sim.wall_contacts()["i"], minlength=n)
    ncont = np.maximum(ncont, 1.0)
    kmax = max(kn, ks, float(sim.W[:, S.W_KN].max()) if sim.n_walls else 0.0)
    dt_t = np.sqrt(P.m / (ncont * kmax))
    with np.errstate(divide="ignore"):
        dt_r = np.where(P.inv_I > 0, np.sqrt(P.I / (ncont * max(ks, 1e-300) * P.r ** 2)), np.inf)
    return float(safety * min(dt_t.min(), dt_r.min()))
