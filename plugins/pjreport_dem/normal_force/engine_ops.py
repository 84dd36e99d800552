"""State-array operations the DEM section model needs and the public ``Simulation`` API lacks.

Written against the engine's structure-of-arrays state (``pjreport_dem.engine.state``),
in this one module, like ``calibration/engine_access.py``; candidates for the engine's
API (engine change requests in docs/dem-backend.md):

* :func:`remove_particles` -- delete discs and whole clumps (excavation) **keeping the
  shear springs** of every surviving contact: the surviving rows of the Verlet list
  are compacted into a consistent CSR before the next list build, whose history
  transfer (by persistent particle id) then restores them.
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


def remove_particles(sim, remove_mask: np.ndarray) -> int:
    """Delete the discs where ``remove_mask`` (current index order) is true.

    A clump is removed whole when any of its pebbles is marked. Persistent ids of the
    survivors are unchanged; their contact springs (disc-disc and disc-wall) survive.
    Returns the number of discs removed.
    """
    if sim.B.shape[0]:
        raise ValueError("remove_particles: bonded assemblies are not supported")
    P = sim.P
    n = P.x.shape[0]
    remove = np.asarray(remove_mask, bool).copy()
    if sim.CL.shape[0]:
        gone_clumps = np.unique(P.body[remove & (P.body >= 0)])
        remove |= np.isin(P.body, gone_clumps) & (P.body >= 0)
    else:
        gone_clumps = np.zeros(0, np.int64)
    keep = ~remove
    if keep.all():
        return 0
    new_index = np.full(n, -1, np.int64)
    new_index[keep] = np.arange(int(keep.sum()))

    # ---- disc-disc springs: compact the rows of surviving pairs into a consistent CSR
    C = sim.C
    npair = int(C.ptr[n])
    ci = np.repeat(np.arange(n), np.diff(C.ptr[: n + 1]))
    cj = C.cj[:npair].astype(np.int64)
    ok = keep[ci] & keep[cj]
    ni, nj = new_index[ci[ok]], new_index[cj[ok]]
    order = np.argsort(ni, kind="stable")
    nkeep = int(keep.sum())
    cap = max(C.cj.shape[0], 64)
    ptr = np.zeros(nkeep + 1, np.int64)
    np.add.at(ptr, ni + 1, 1)
    ptr = np.cumsum(ptr)
    newC = S.empty_contacts(nkeep, cap)
    newC.ptr[:] = ptr
    m = int(ok.sum())
    newC.cj[:m] = nj[order]
    newC.hx[:m] = C.hx[:npair][ok][order]
    newC.hy[:m] = C.hy[:npair][ok][order]

    # ---- disc-wall springs
    WC = sim.WC
    nwc = int(WC.ptr[n])
    wi = np.repeat(np.arange(n), np.diff(WC.ptr[: n + 1]))
    okw = keep[wi]
    nwi = new_index[wi[okw]]
    worder = np.argsort(nwi, kind="stable")
    wptr = np.zeros(nkeep + 1, np.int64)
    np.add.at(wptr, nwi + 1, 1)
    wptr = np.cumsum(wptr)
    newWC = S.empty_wall_contacts(nkeep, max(WC.ww.shape[0], 64))
    newWC.ptr[:] = wptr
    mw = int(okw.sum())
    newWC.ww[:mw] = WC.ww[:nwc][okw][worder]
    newWC.hx[:mw] = WC.hx[:nwc][okw][worder]
    newWC.hy[:mw] = WC.hy[:nwc][okw][worder]

    # ---- particles, clumps
    newP = S.Particles(*[np.ascontiguousarray(a[keep]) for a in P])
    if sim.CL.shape[0]:
        kept_clumps = np.setdiff1d(np.arange(sim.CL.shape[0]), gone_clumps)
        remap = np.full(sim.CL.shape[0], -1, np.int64)
        remap[kept_clumps] = np.arange(kept_clumps.size)
        b = newP.body
        b[b >= 0] = remap[b[b >= 0]]
        sim.CL = np.ascontiguousarray(sim.CL[kept_clumps])
        sim.CPTR = np.zeros(sim.CL.shape[0] + 1, np.int64)
    sim.P, sim.C, sim.WC = newP, newC, newWC
    sim.CIDX = np.zeros(nkeep, np.int64)
    sim.ip[S.I_VALID] = 0
    return int(remove.sum())
