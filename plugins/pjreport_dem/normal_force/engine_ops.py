"""State-array operations the DEM section model needs and the public ``Simulation`` API lacks.

(Excavation uses the engine's ``Simulation.remove_particles``, which keeps the shear
springs of the surviving contacts; the lining's friction ``set_particle_friction`` /
``add_discs(mu=...)``.)

Written against the engine's structure-of-arrays state (``pjreport_dem.engine.state``),
in this one module, like ``calibration/engine_access.py``; candidates for the engine's
API (engine change requests in docs/dem-backend.md):

* :func:`set_density` -- change disc densities in place (effective unit weights).
* :func:`set_velocity` -- kinematic (rigid-body) motion of a set of fixed discs.
"""
from __future__ import annotations

import numpy as np

from pjreport_dem.engine import state as S


def set_density(sim, rho) -> None:
    """Set the density of every free disc (array in current index order); clumps follow
    through their pebbles' first member (pebbles of one clump share ``rho``)."""
    P = sim.P
    rho = np.broadcast_to(np.asarray(rho, float), P.r.shape)
    single = P.body < 0
    m = rho * np.pi * P.r ** 2
    P.m[single] = m[single]
    P.inv_m[single] = 1.0 / m[single]
    I = 0.5 * m * P.r ** 2
    rot = single & (P.inv_I > 0)
    P.I[single] = I[single]
    P.inv_I[rot] = 1.0 / I[rot]
    if sim.CL.shape[0]:
        peb = np.flatnonzero(P.body >= 0)
        for c in np.unique(P.body[peb]):
            members = peb[P.body[peb] == c]
            f = rho[members[0]] / _clump_density(sim, c, members)
            sim.CL[c, S.C_M] *= f
            sim.CL[c, S.C_I] *= f
            P.m[members] = sim.CL[c, S.C_M]
            P.inv_m[members] = 1.0 / sim.CL[c, S.C_M]
            P.I[members] = sim.CL[c, S.C_I]
            P.inv_I[members] = 1.0 / sim.CL[c, S.C_I]


def _clump_density(sim, c, members) -> float:
    """Current density of clump ``c`` (its mass over the union area, recomputed)."""
    from pjreport_dem.engine.clumps import union_properties

    P = sim.P
    area, *_ = union_properties(P.x[members], P.y[members], P.r[members], 1.0)
    return float(sim.CL[c, S.C_M] / area)


def set_velocity(sim, pids, vx: float, vy: float) -> None:
    """Velocity of the fixed (kinematic) discs ``pids``; they move ``x += v dt``."""
    idx = sim.index_of(pids)
    sim.P.vx[idx] = vx
    sim.P.vy[idx] = vy
