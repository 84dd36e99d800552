"""O(N) contact detection: counting-sort cell grid, Verlet list (CSR), history transfer.

* Cell size ``>= 2 r_max + skin`` so every pair with ``d < R_i + R_j + skin`` lies in
  the same or an adjacent cell; pairs are found with the half stencil (own cell with a
  later slot, plus the 4 forward cells), so each pair is stored once, in the row of one
  of its particles.
* The list is valid while no particle has moved more than ``skin/2`` and no wall
  more than ``skin/2`` since the build (pairs: ``2*skin/2 = skin``; disc-wall
  candidates are kept for a gap ``< skin``: ``skin/2 + skin/2``).
* Every ``reorder_every`` builds the particle arrays are permuted into cell order
  (memory locality); the history is keyed by persistent ids (``pid``), never by slot.
* History transfer: old contacts with a non-zero shear spring are grouped by their
  smaller persistent id (a CSR over pids, O(N), no sort) with the partner pid and the
  spring oriented from the smaller to the larger pid; each new pair scans the 2-6
  entries of its smaller pid (disc-wall: grouped by pid, partner = wall index).
  Contacts absent from the new list are dropped.
* Periodic in x (``prm[P_PERL] > 0``): positions are never wrapped; the cell column
  uses the wrapped coordinate, the stencil wraps, every branch vector is the minimum
  image.  Needs at least 3 cell columns in the period (else ``ST_PERIOD_SMALL``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .contact import segment_closest
from .state import (I_LASTREBUILD, I_NEED, I_NPAIR, I_NREBUILD, I_NWC, I_REORDER_EVERY,
                    I_SINCE_REORDER, I_STEP, I_VALID, P_PERL, P_PERX0, P_SKIN, ST_NEED_PAIRS,
                    ST_NEED_WALLS, ST_OK, ST_PERIOD_SMALL, W_P0X, W_P0Y, W_P1X, W_P1Y, W_REFX, W_REFY)


@njit(cache=True, error_model="numpy")
def cell_sort(x, y, r, skin, px0, perl):
    """Counting sort of particles into a grid of cells at least ``2 r_max + skin`` wide.

    Returns ``(cell, start, order, ncx, ncy)``: cell id per particle, exclusive prefix
    sum of cell counts (``start[c]:start[c+1]`` are the slots of cell ``c``) and the
    particle index in each slot.  Periodic in x (``perl > 0``): the column of a
    particle is that of its wrapped coordinate ``px0 + (x - px0) mod perl``, with
    ``ncx = floor(perl / cs)`` columns of width ``perl / ncx >= cs``; ``ncx = -1`` is
    returned when fewer than 3 columns fit (the wrapped half stencil would then visit
    a cell pair twice).
    """
    n = x.shape[0]
    # explicit loops instead of ndarray.min/max: fewer overloads to compile
    xmin = xmax = ymin = ymax = 0.0
    rmax = 1.0
    if n:
        xmin = xmax = x[0]
        ymin = ymax = y[0]
        rmax = r[0]
    for i in range(n):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        ymin = min(ymin, y[i])
        ymax = max(ymax, y[i])
        rmax = max(rmax, r[i])
    cs = 2.0 * rmax + skin
    cell = np.empty(n, np.int64)
    if perl > 0.0:
        ncx = int(perl / cs)
        if ncx < 3:
            return cell, np.zeros(1, np.int64), np.empty(n, np.int64), -1, 0
        csy = cs
        ncy = int((ymax - ymin) / csy) + 1
        while ncx * ncy > 4 * n + 64:  # a far-away particle must not blow up the grid
            csy *= 1.5
            ncx = max(3, int(perl / csy))
            ncy = int((ymax - ymin) / csy) + 1
        invx = ncx / perl
        invy = 1.0 / csy
        xmin = px0
    else:
        ncx = int((xmax - xmin) / cs) + 1
        ncy = int((ymax - ymin) / cs) + 1
        while ncx * ncy > 4 * n + 64:  # a far-away particle must not blow up the grid
            cs *= 1.5
            ncx = int((xmax - xmin) / cs) + 1
            ncy = int((ymax - ymin) / cs) + 1
        invx = invy = 1.0 / cs
    nc = ncx * ncy
    start = np.zeros(nc + 1, np.int64)
    for i in range(n):
        xi = x[i] - xmin
        if perl > 0.0:
            xi -= perl * math.floor(xi / perl)
        cx = min(int(xi * invx), ncx - 1)
        cy = min(int((y[i] - ymin) * invy), ncy - 1)
        c = cy * ncx + cx
        cell[i] = c
        start[c + 1] += 1
    for c in range(nc):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return cell, start, order, ncx, ncy


@njit(cache=True, error_model="numpy")
def _pairs(x, y, r, body, skin, cell, start, order, slot, ncx, ncy, fill, counts, ptr, cj, perl):
    """Half-stencil pair search: count pairs per row (``fill`` False) or write them.
    A pair is kept when ``d < R_i + R_j + skin`` and the discs are not pebbles of one
    clump; row ``i`` lists its partners cell by cell (own cell with a later slot,
    then the 4 forward cells), slot by slot.  Periodic in x (``perl > 0``): the
    stencil wraps around the ``ncx >= 3`` columns (so no cell pair is visited twice)
    and ``dx`` is the minimum image ``dx - perl round(dx / perl)``.

    Serial on purpose: builds are rare (skin criterion) and a parallel version costs
    several seconds of first-call compile time.  Unsigned indices and particle ``i``'s
    data in locals (no wrap-around code, no per-candidate call): 12x faster than the
    former per-candidate ``_pair_ok`` call, same lists."""
    n = x.shape[0]
    one = np.uint64(1)
    for ii in range(n):
        i = np.uint64(ii)
        c = cell[i]
        cy = c // ncx
        cx = c - cy * ncx
        k = ptr[i]
        cnt = 0
        xi = x[i]
        yi = y[i]
        ri = r[i]
        bi = body[i]
        for q in range(5):
            if q == 0:
                ox, oy = 0, 0
            elif q == 1:
                ox, oy = 1, 0
            elif q == 2:
                ox, oy = -1, 1
            elif q == 3:
                ox, oy = 0, 1
            else:
                ox, oy = 1, 1
            ux = cx + ox
            uy = cy + oy
            if perl > 0.0:
                if ux < 0:
                    ux += ncx
                elif ux >= ncx:
                    ux -= ncx
            if ux < 0 or ux >= ncx or uy >= ncy:
                continue
            cc = np.uint64(uy * ncx + ux)
            s0 = start[cc]
            if q == 0:
                s0 = slot[i] + 1  # own cell: only later slots
            for s in range(s0, start[cc + one]):
                j = np.uint64(order[np.uint64(s)])
                if bi >= 0 and bi == body[j]:
                    continue  # pebbles of one clump
                dx = xi - x[j]
                if perl > 0.0:
                    dx -= perl * math.floor(dx / perl + 0.5)
                dy = yi - y[j]
                rc = ri + r[j] + skin
                if dx * dx + dy * dy < rc * rc:
                    if fill:
                        cj[k] = j
                        k += 1
                    else:
                        cnt += 1
        if not fill:
            counts[i] = cnt


@njit(cache=True, error_model="numpy")
def _walls(x, y, r, W, skin, fill, counts, ptr, ww):
    """Disc-wall candidates (gap < skin): count per particle, or write them."""
    n = x.shape[0]
    nw = W.shape[0]
    for i in range(n):
        k = ptr[i]
        cnt = 0
        for w in range(nw):
            cx, cy = segment_closest(x[i], y[i], W[w, W_P0X], W[w, W_P0Y], W[w, W_P1X], W[w, W_P1Y])
            dx = x[i] - cx
            dy = y[i] - cy
            rc = r[i] + skin
            if dx * dx + dy * dy < rc * rc:
                if fill:
                    ww[k] = w
                    k += 1
                else:
                    cnt += 1
        if not fill:
            counts[i] = cnt


@njit(cache=True, error_model="numpy")
def _perm_f(a, order, tmp):
    for q in range(order.shape[0]):
        tmp[q] = a[order[q]]
    for q in range(order.shape[0]):
        a[q] = tmp[q]


@njit(cache=True, error_model="numpy")
def _perm_i(a, order):
    tmp = a.copy()
    for q in range(order.shape[0]):
        a[q] = tmp[order[q]]


@njit(cache=True, error_model="numpy")
def permute_particles(P, order):
    """Permute every particle array so that new slot ``q`` holds old particle ``order[q]``."""
    tmp = np.empty(order.shape[0])
    _perm_f(P.x, order, tmp)
    _perm_f(P.y, order, tmp)
    _perm_f(P.vx, order, tmp)
    _perm_f(P.vy, order, tmp)
    _perm_f(P.w, order, tmp)
    _perm_f(P.th, order, tmp)
    _perm_f(P.fx, order, tmp)
    _perm_f(P.fy, order, tmp)
    _perm_f(P.tq, order, tmp)
    _perm_f(P.r, order, tmp)
    _perm_f(P.m, order, tmp)
    _perm_f(P.inv_m, order, tmp)
    _perm_f(P.I, order, tmp)
    _perm_f(P.inv_I, order, tmp)
    _perm_f(P.ox, order, tmp)
    _perm_f(P.oy, order, tmp)
    _perm_f(P.x0, order, tmp)
    _perm_f(P.y0, order, tmp)
    _perm_f(P.bfx, order, tmp)
    _perm_f(P.bfy, order, tmp)
    _perm_f(P.btq, order, tmp)
    _perm_f(P.mu, order, tmp)
    _perm_i(P.pid, order)
    _perm_i(P.body, order)
    _perm_i(P.fixed, order)


@njit(cache=True, error_model="numpy")
def _old_history(P, C, WC, npid):
    """Current contacts with a non-zero shear spring, grouped by pid (CSR over pids).

    Disc-disc: grouped by the smaller pid, partner = larger pid, spring oriented
    smaller -> larger.  Disc-wall: grouped by pid, partner = wall index.
    Returns (head, partner, hx, hy) for pairs, then the same for walls.
    """
    n = P.x.shape[0]
    pid = P.pid
    ph = np.zeros(npid + 1, np.int64)
    wh = np.zeros(npid + 1, np.int64)
    for i in range(n):
        for k in range(C.ptr[i], C.ptr[i + 1]):
            if C.hx[k] != 0.0 or C.hy[k] != 0.0:
                ph[min(pid[i], pid[C.cj[k]]) + 1] += 1
        for k in range(WC.ptr[i], WC.ptr[i + 1]):
            if WC.hx[k] != 0.0 or WC.hy[k] != 0.0:
                wh[pid[i] + 1] += 1
    for q in range(npid):
        ph[q + 1] += ph[q]
        wh[q + 1] += wh[q]
    pp = np.empty(ph[npid], np.int64)
    phx = np.empty(ph[npid])
    phy = np.empty(ph[npid])
    wp = np.empty(wh[npid], np.int64)
    whx = np.empty(wh[npid])
    why = np.empty(wh[npid])
    pf = ph.copy()
    wf = wh.copy()
    for i in range(n):
        for k in range(C.ptr[i], C.ptr[i + 1]):
            if C.hx[k] != 0.0 or C.hy[k] != 0.0:
                a = pid[i]
                b = pid[C.cj[k]]
                sgn = 1.0
                if a > b:
                    a, b = b, a
                    sgn = -1.0
                q = pf[a]
                pf[a] += 1
                pp[q] = b
                phx[q] = sgn * C.hx[k]
                phy[q] = sgn * C.hy[k]
        for k in range(WC.ptr[i], WC.ptr[i + 1]):
            if WC.hx[k] != 0.0 or WC.hy[k] != 0.0:
                q = wf[pid[i]]
                wf[pid[i]] += 1
                wp[q] = WC.ww[k]
                whx[q] = WC.hx[k]
                why[q] = WC.hy[k]
    return ph, pp, phx, phy, wh, wp, whx, why


@njit(cache=True, error_model="numpy")
def _restore(P, C, WC, ph, pp, phx, phy, wh, wp, whx, why):
    """Zero the new lists' per-contact data, then copy the springs found by pid."""
    n = P.x.shape[0]
    pid = P.pid
    for i in range(n):
        for k in range(C.ptr[i], C.ptr[i + 1]):
            C.hx[k] = 0.0
            C.hy[k] = 0.0
            C.fcx[k] = 0.0
            C.fcy[k] = 0.0
            C.tqi[k] = 0.0
            C.tqj[k] = 0.0
            a = pid[i]
            b = pid[C.cj[k]]
            sgn = 1.0
            if a > b:
                a, b = b, a
                sgn = -1.0
            for q in range(ph[a], ph[a + 1]):
                if pp[q] == b:
                    C.hx[k] = sgn * phx[q]
                    C.hy[k] = sgn * phy[q]
                    break
        for k in range(WC.ptr[i], WC.ptr[i + 1]):
            WC.hx[k] = 0.0
            WC.hy[k] = 0.0
            WC.fx[k] = 0.0
            WC.fy[k] = 0.0
            WC.touch[k] = 0
            a = pid[i]
            for q in range(wh[a], wh[a + 1]):
                if wp[q] == WC.ww[k]:
                    WC.hx[k] = whx[q]
                    WC.hy[k] = why[q]
                    break


@njit(cache=True, error_model="numpy")
def build_lists(P, C, WC, W, BI, BJ, CPTR, CIDX, prm, ip):
    """Rebuild the Verlet list, the disc-wall candidate list and the clump CSR.

    Returns ``ST_OK`` or ``ST_NEED_PAIRS`` / ``ST_NEED_WALLS`` with ``ip[I_NEED]`` set
    to the required capacity (nothing is modified in that case).
    """
    n = P.x.shape[0]
    nw = W.shape[0]
    skin = prm[P_SKIN]
    perl = prm[P_PERL]
    cell, start, order, ncx, ncy = cell_sort(P.x, P.y, P.r, skin, prm[P_PERX0], perl)
    if ncx < 0:
        return ST_PERIOD_SMALL
    slot = np.empty(n, np.int64)
    for q in range(n):
        slot[order[q]] = q
    counts = np.empty(n, np.int64)
    dummy = np.zeros(1, np.int32)
    # np.bool_ flags, not literal True/False: one compiled variant of _pairs and _walls
    count, write = np.bool_(False), np.bool_(True)
    _pairs(P.x, P.y, P.r, P.body, skin, cell, start, order, slot, ncx, ncy, count, counts,
           np.zeros(n, np.int64), dummy, perl)
    npair = 0
    for i in range(n):
        npair += counts[i]
    if npair > C.cj.shape[0]:
        ip[I_NEED] = npair
        return ST_NEED_PAIRS
    wcounts = np.zeros(n, np.int64)
    if nw > 0:
        _walls(P.x, P.y, P.r, W, skin, count, wcounts, wcounts, WC.ww)
    nwc = 0
    for i in range(n):
        nwc += wcounts[i]
    if nwc > WC.ww.shape[0]:
        ip[I_NEED] = nwc
        return ST_NEED_WALLS

    npid = np.int64(1)  # not the literal 1: a Literal[int] argument compiles a 2nd variant
    if n > 0:
        for i in range(n):
            npid = max(npid, P.pid[i] + 1)
    ph, pp, phx, phy, wh, wp, whx, why = _old_history(P, C, WC, npid)

    # periodic reorder into cell order (locality of the j accesses)
    reorder = ip[I_SINCE_REORDER] >= ip[I_REORDER_EVERY]
    if reorder and n > 0:
        permute_particles(P, order)
        inv = np.empty(n, np.int64)
        for q in range(n):
            inv[order[q]] = q
        for b in range(BI.shape[0]):
            BI[b] = inv[BI[b]]
            BJ[b] = inv[BJ[b]]
        cell2 = np.empty(n, np.int64)
        counts2 = np.empty(n, np.int64)
        wcounts2 = np.empty(n, np.int64)
        for q in range(n):
            cell2[q] = cell[order[q]]
            counts2[q] = counts[order[q]]
            wcounts2[q] = wcounts[order[q]]
            order[q] = q
            slot[q] = q
        cell = cell2
        counts = counts2
        wcounts = wcounts2
        ip[I_SINCE_REORDER] = 0
    else:
        ip[I_SINCE_REORDER] += 1

    ptr = C.ptr
    ptr[0] = 0
    for i in range(n):
        ptr[i + 1] = ptr[i] + counts[i]
    _pairs(P.x, P.y, P.r, P.body, skin, cell, start, order, slot, ncx, ncy, write, counts, ptr, C.cj,
           perl)
    # transpose CSR: contacts in which particle i is the partner j (serial: deterministic)
    tptr = C.tptr
    tptr[:] = 0
    for k in range(npair):
        tptr[C.cj[k] + 1] += 1
    for i in range(n):
        tptr[i + 1] += tptr[i]
    fill = tptr[:-1].copy()
    for k in range(npair):
        j = C.cj[k]
        C.tidx[fill[j]] = k
        fill[j] += 1

    wptr = WC.ptr
    wptr[0] = 0
    for i in range(n):
        wptr[i + 1] = wptr[i] + wcounts[i]
    if nw > 0:
        _walls(P.x, P.y, P.r, W, skin, write, wcounts, wptr, WC.ww)
    _restore(P, C, WC, ph, pp, phx, phy, wh, wp, whx, why)

    # clump membership CSR
    ncl = CPTR.shape[0] - 1
    if ncl > 0:
        CPTR[:] = 0
        for i in range(n):
            if P.body[i] >= 0:
                CPTR[P.body[i] + 1] += 1
        for c in range(ncl):
            CPTR[c + 1] += CPTR[c]
        cf = CPTR[:-1].copy()
        for i in range(n):
            b = P.body[i]
            if b >= 0:
                CIDX[cf[b]] = i
                cf[b] += 1

    x0 = P.x0
    y0 = P.y0
    for i in range(n):  # explicit loops: slice assignment drags in shape-error string code
        x0[i] = P.x[i]
        y0[i] = P.y[i]
    for w in range(nw):
        W[w, W_REFX] = W[w, W_P0X]
        W[w, W_REFY] = W[w, W_P0Y]
    ip[I_NPAIR] = npair
    ip[I_NWC] = nwc
    ip[I_NREBUILD] += 1
    ip[I_LASTREBUILD] = ip[I_STEP]
    ip[I_VALID] = 1
    return ST_OK
