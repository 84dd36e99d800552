"""Measurement circles (PFC style): porosity, coordination, stress, strain rate.

For a circle of centre ``x_m`` and radius ``R_m`` (area ``A_m = pi R_m^2``):

* **Porosity** (Ji et al. 2019, Eq. 6-7): ``n = 1 - A_mat / A_m`` with
  ``A_mat = sum_p lens(p, circle) - sum_c lens(c)``: every disc contributes its exact
  intersection with the circle (``pi R^2`` when fully inside), and the overlap lens
  of every disc-disc contact (and of overlapping pebbles of one clump) whose contact
  point lies inside the circle is subtracted once.
* **Lens area** of circles ``R1, R2`` at distance ``d``:
  ``d1 = (d^2 + R1^2 - R2^2)/(2d)``, ``d2 = d - d1``, ``h = sqrt(R1^2 - d1^2)``,
  ``A = R1^2 atan2(h, d1) - d1 h + R2^2 atan2(h, d2) - d2 h`` (``atan2`` because ``d1``
  or ``d2`` is negative when a small circle's centre is past the chord); ``A = 0``
  for ``d >= R1 + R2`` and ``pi min(R)^2`` for ``d <= |R1 - R2|``.
* **Coordination** ``C_n = sum of touching contacts (discs and walls) of the discs
  whose centre is inside / number of those discs``.
* **Stress**, compression positive (soil mechanics), Love-Weber with clipped
  branch vectors::

      sigma_ij = (1/A_m) sum_c f_i l_j (|l inside the circle| / |l|)

  ``f`` the contact force on disc 1 from disc 2 and ``l = x_1 - x_2`` (for a disc-wall
  contact: force on the disc, ``l = x_disc - x_contact``); a compressive contact has
  ``f . l > 0``.  Clipping each branch segment to the circle makes the estimate the
  boundary traction integral of the contact network, exact in equilibrium (a
  centroid-in-circle selection carries a particle-count sampling error of several
  percent for circles of ~10 radii).  Symmetrised; bond forces not included.  The
  legacy PFC2D particle form ``-(1-n)/sum A_p sum_p sum_c (x_c - x_p) (x) f`` is returned
  as ``stress_particle``.
* **Periodic in x** (``Simulation.set_periodic_x``): each disc, contact point and
  branch is taken as its image nearest the circle (branch vectors are minimum images).
* **Strain rate**: least-squares velocity gradient
  ``alpha = (sum v~ (x) x~)(sum x~ (x) x~)^-1`` over the discs inside
  (``v~ = v - mean v``, ``x~ = x - mean x``); strain rate ``(alpha + alpha^T)/2``
  (extension positive; velocities are the stored half-step values).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import state as S


@dataclass(frozen=True)
class MeasurementCircle:
    x: float
    y: float
    radius: float

    @property
    def area(self) -> float:
        return float(np.pi * self.radius ** 2)


def lens_area(r1, r2, d):
    """Intersection area of two circles (vectorised; see module docstring)."""
    r1, r2, d = np.broadcast_arrays(np.asarray(r1, float), np.asarray(r2, float),
                                    np.asarray(d, float))
    out = np.zeros(r1.shape)
    full = d <= np.abs(r1 - r2)
    out[full] = np.pi * np.minimum(r1, r2)[full] ** 2
    part = (~full) & (d < r1 + r2)
    if np.any(part):
        a, b, dd = r1[part], r2[part], d[part]
        d1 = (dd * dd + a * a - b * b) / (2 * dd)
        d2 = dd - d1
        h = np.sqrt(np.maximum(a * a - d1 * d1, 0.0))
        out[part] = a * a * np.arctan2(h, d1) - d1 * h + b * b * np.arctan2(h, d2) - d2 * h
    return out


def _wall_contact_geometry(sim, wc):
    P, W = sim.P, sim.W
    i, w = wc["i"], wc["wall"]
    p0 = W[w][:, [S.W_P0X, S.W_P0Y]]
    p1 = W[w][:, [S.W_P1X, S.W_P1Y]]
    e = p1 - p0
    pos = np.stack([P.x[i], P.y[i]], axis=1)
    t = np.clip(np.einsum("ij,ij->i", pos - p0, e) / np.einsum("ij,ij->i", e, e), 0, 1)
    c = p0 + t[:, None] * e
    dvec = pos - c
    d = np.linalg.norm(dvec, axis=1)
    ov = P.r[i] - d
    n = dvec / d[:, None]
    xc = pos - (P.r[i] - 0.5 * ov)[:, None] * n
    return xc


def _inside_fraction(ax, ay, bx, by, cx, cy, R):
    """Fraction of each segment a->b inside the circle (c, R) (vectorised)."""
    dx, dy = bx - ax, by - ay
    fx, fy = ax - cx, ay - cy
    a = dx * dx + dy * dy
    b = 2 * (dx * fx + dy * fy)
    c = fx * fx + fy * fy - R * R
    disc = b * b - 4 * a * c
    out = np.zeros(np.shape(ax))
    ok = (disc > 0) & (a > 0)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(ok, (-b - sq) / (2 * a), 0.0)
        t2 = np.where(ok, (-b + sq) / (2 * a), 0.0)
    out[ok] = np.clip(np.minimum(t2, 1.0) - np.maximum(t1, 0.0), 0.0, 1.0)[ok]
    return out


def measure(sim, circle: MeasurementCircle) -> dict:
    """Measure porosity, coordination, stress (compression +) and strain rate."""
    P = sim.P
    xm, ym, R = circle.x, circle.y, circle.radius
    periodic = sim.periodic_x is not None
    # x of every disc as the image nearest the circle (periodic in x), else as stored
    px = xm + sim.min_image(P.x - xm) if periodic else P.x
    dist = np.hypot(px - xm, P.y - ym)
    inside = dist < R
    a_mat = lens_area(P.r, R, dist).sum()
    c = sim.contacts()
    cin = np.hypot(sim.min_image(c["xc"] - xm), c["yc"] - ym) < R
    d = np.hypot(c["lx"], c["ly"])
    a_mat -= lens_area(P.r[c["i"]][cin], P.r[c["j"]][cin], d[cin]).sum()
    # overlapping pebbles of one clump (no contacts between them)
    for cl in range(sim.CL.shape[0]):
        idx = np.nonzero(P.body == cl)[0]
        for a in range(len(idx)):
            for b in range(a + 1, len(idx)):
                i, j = idx[a], idx[b]
                dd = np.hypot(P.x[i] - P.x[j], P.y[i] - P.y[j])
                if dd < P.r[i] + P.r[j]:
                    ov = P.r[i] + P.r[j] - dd
                    s = (P.r[j] - 0.5 * ov) / dd
                    xc, yc = px[j] + s * (px[i] - px[j]), P.y[j] + s * (P.y[i] - P.y[j])
                    if np.hypot(xc - xm, yc - ym) < R:
                        a_mat -= float(lens_area(P.r[i], P.r[j], dd))
    porosity = 1.0 - a_mat / circle.area

    wc = sim.wall_contacts()
    n_in = int(inside.sum())
    zc = (inside[c["i"]].sum() + inside[c["j"]].sum() + inside[wc["i"]].sum())
    coordination = zc / n_in if n_in else float("nan")

    # Love-Weber stress over the discs inside, compression positive
    s = np.zeros((2, 2))
    fi = np.stack([c["fx"], c["fy"]], axis=1)
    xc = np.stack([c["xc"], c["yc"]], axis=1)
    for side, sign in ((c["i"], 1.0), (c["j"], -1.0)):
        m = inside[side]
        br = xc[m] - np.stack([P.x[side][m], P.y[side][m]], axis=1)
        br[:, 0] = sim.min_image(br[:, 0])
        s += np.einsum("ki,kj->ij", br, sign * fi[m])
    if len(wc["i"]):
        m = inside[wc["i"]]
        wxc = _wall_contact_geometry(sim, wc)[m]
        br = wxc - np.stack([P.x[wc["i"]][m], P.y[wc["i"]][m]], axis=1)
        fw = np.stack([wc["fx"][m], wc["fy"][m]], axis=1)
        s += np.einsum("ki,kj->ij", br, fw)
    a_p = np.pi * (P.r[inside] ** 2).sum()
    stress_p = -(1.0 - porosity) / a_p * s if a_p > 0 else np.full((2, 2), np.nan)
    stress_p = 0.5 * (stress_p + stress_p.T)

    # clipped-branch Love-Weber (compression positive)
    i, j = c["i"], c["j"]
    xi = px[j] + c["lx"] if periodic else P.x[i]  # the image of disc i next to disc j
    frac = _inside_fraction(px[j], P.y[j], xi, P.y[i], xm, ym, R)
    l = np.stack([c["lx"], c["ly"]], axis=1)
    stress = np.einsum("k,ki,kj->ij", frac, fi, l)
    if len(wc["i"]):
        wxc = _wall_contact_geometry(sim, wc)
        k = wc["i"]
        shift = px[k] - P.x[k]  # the disc's image next to the circle (0 unless periodic)
        frac = _inside_fraction(wxc[:, 0] + shift, wxc[:, 1], px[k], P.y[k], xm, ym, R)
        l = np.stack([P.x[k], P.y[k]], axis=1) - wxc
        fw = np.stack([wc["fx"], wc["fy"]], axis=1)
        stress = stress + np.einsum("k,ki,kj->ij", frac, fw, l)
    stress = stress / circle.area
    stress = 0.5 * (stress + stress.T)

    strain_rate = np.full((2, 2), np.nan)
    if n_in >= 3:
        X = np.stack([px[inside], P.y[inside]], axis=1)
        V = np.stack([P.vx[inside], P.vy[inside]], axis=1)
        Xt, Vt = X - X.mean(0), V - V.mean(0)
        A = Vt.T @ Xt
        B = Xt.T @ Xt
        alpha = A @ np.linalg.inv(B)
        strain_rate = 0.5 * (alpha + alpha.T)
    return {"porosity": float(porosity), "coordination": float(coordination),
            "stress": stress, "stress_particle": stress_p, "strain_rate": strain_rate, "n_inside": n_in,
            "sign_convention": "stress compression positive; strain rate extension positive"}
