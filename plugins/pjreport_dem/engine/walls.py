"""Rigid straight walls: fixed, velocity-controlled and servo-controlled.

A wall is the segment ``p0 -> p1``; it translates rigidly with velocity ``v``.  Its
inward unit normal is the left normal of ``p0 -> p1``: ``n = (-(y1-y0), x1-x0)/L``
(walk a box counter-clockwise and the particles are on your left).  Disc-wall
contacts use the disc kernel of :mod:`.contact` with the wall as a body of infinite
mass and radius: the contact normal is ``(x_disc - x_closest)/|.|``, so the wall acts
from either side, and ``m_eff`` is the disc mass.

Wall force ``F_w`` = sum of the forces the discs exert on the wall.  Wall stress
(compression positive) ``sigma_w = -(F_w . n)/L_s`` where the servo length ``L_s``
is the segment length, or the distance between two reference walls measured along
this wall's tangent (e.g. the current height of a biaxial specimen for a lateral
wall), or a fixed length given to the wall (``stress_length``: the period of a
laterally periodic model, whose horizontal walls overhang the period).

Servo control (PFC): target force ``F_t = sigma_target * L_s`` each step; normal
speed ``v_n = G (e + k_i int e dt)``, force error ``e = F_t - (-F_w . n)``, with
``G = a / (K_c dt)``, ``K_c`` the sum of the normal stiffnesses of the wall's active
contacts (one contact's stiffness when it has none, so an unloaded wall approaches at
the capped speed), gain ``a`` (0.8 by default), optional integral gain ``k_i`` [1/s] (0 by default: pure proportional
control; the integral stops growing while the speed cap is active, so it does not
wind up) and ``|v_n| <= v_max``.  ``v_n > 0`` moves the wall along ``+n``, into the
specimen.  The tangential velocity component is kept as set by the user.
"""
from __future__ import annotations

import math

from numba import njit

from .state import (W_FX, W_FY, W_GAIN, W_INTEG, W_KC, W_KI, W_KN, W_LENGTH, W_LFIX, W_P0X, W_P0Y,
                    W_P1X, W_P1Y, W_REFX, W_REFY, W_STRESS, W_TARGET, W_VMAX, W_VMAXSEEN,
                    W_VX, W_VY, WALL_SERVO, WI_LA, WI_LB, WI_MODE, WI_NC)


@njit(cache=True, error_model="numpy")
def wall_frame(W, w):
    """Unit tangent (tx, ty), inward normal (nx, ny) and length of wall ``w``."""
    ex = W[w, W_P1X] - W[w, W_P0X]
    ey = W[w, W_P1Y] - W[w, W_P0Y]
    L = math.sqrt(ex * ex + ey * ey)
    tx = ex / L
    ty = ey / L
    return tx, ty, -ty, tx, L


@njit(cache=True, error_model="numpy")
def servo_length(W, WI, w):
    """The length ``L_s`` of the wall stress: fixed (``W_LFIX > 0``, e.g. the period of a
    laterally periodic model for a wall overhanging it), the distance between the two
    ``length_walls``, or the segment length."""
    if W[w, W_LFIX] > 0.0:
        return W[w, W_LFIX]
    tx, ty, nx, ny, L = wall_frame(W, w)
    a = WI[w, WI_LA]
    b = WI[w, WI_LB]
    if a >= 0 and b >= 0:
        return abs((W[a, W_P0X] - W[b, W_P0X]) * tx + (W[a, W_P0Y] - W[b, W_P0Y]) * ty)
    return L


@njit(cache=True, error_model="numpy")
def update_walls(W, WI, WC, n_wc, dt):
    """Reduce disc-wall contact forces onto the walls, run the servos, move the walls.

    Returns the largest wall displacement since the last list build.
    """
    nw = W.shape[0]
    for w in range(nw):
        W[w, W_FX] = 0.0
        W[w, W_FY] = 0.0
        W[w, W_KC] = 0.0
        WI[w, WI_NC] = 0
    for k in range(n_wc):
        if WC.touch[k]:
            w = WC.ww[k]
            W[w, W_FX] -= WC.fx[k]  # the wall receives the opposite of the disc force
            W[w, W_FY] -= WC.fy[k]
            W[w, W_KC] += W[w, W_KN]
            WI[w, WI_NC] += 1
    dmax = 0.0
    for w in range(nw):
        tx, ty, nx, ny, L = wall_frame(W, w)
        Ls = servo_length(W, WI, w)
        W[w, W_LENGTH] = Ls
        fn_on_wall = W[w, W_FX] * nx + W[w, W_FY] * ny
        W[w, W_STRESS] = -fn_on_wall / Ls if Ls > 0.0 else 0.0
        if WI[w, WI_MODE] == WALL_SERVO:
            kc = W[w, W_KC]
            if kc <= 0.0:
                kc = W[w, W_KN]
            G = W[w, W_GAIN] / (kc * dt)
            err = W[w, W_TARGET] * Ls + fn_on_wall
            vn = G * err
            vmax = W[w, W_VMAX]
            ki = W[w, W_KI]
            if ki > 0.0:
                # integral term; conditional integration (no wind-up at the speed cap)
                integ = W[w, W_INTEG] + err * dt
                vn = G * (err + ki * integ)
                if abs(vn) <= vmax:
                    W[w, W_INTEG] = integ
                else:
                    vn = G * (err + ki * W[w, W_INTEG])
            if vn > vmax:
                vn = vmax
            elif vn < -vmax:
                vn = -vmax
            vt = W[w, W_VX] * tx + W[w, W_VY] * ty
            W[w, W_VX] = vt * tx + vn * nx
            W[w, W_VY] = vt * ty + vn * ny
            if abs(vn) > W[w, W_VMAXSEEN]:
                W[w, W_VMAXSEEN] = abs(vn)
        W[w, W_P0X] += W[w, W_VX] * dt
        W[w, W_P0Y] += W[w, W_VY] * dt
        W[w, W_P1X] += W[w, W_VX] * dt
        W[w, W_P1Y] += W[w, W_VY] * dt
        ddx = W[w, W_P0X] - W[w, W_REFX]
        ddy = W[w, W_P0Y] - W[w, W_REFY]
        d = math.sqrt(ddx * ddx + ddy * ddy)
        if d > dmax:
            dmax = d
    return dmax
