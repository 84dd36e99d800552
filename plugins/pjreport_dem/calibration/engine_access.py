"""Work-arounds for engine features the public :class:`Simulation` API lacks.

The calibration lab needs to change radii in place (radius expansion), change the
contact microparameters between stages (the paper uses kn = ks = 1e8 N/m, mu = 1 for
consolidation and 2e8 N/m, mu = 2 for loading) and switch a wall between fixed,
velocity and servo control.  The engine (``pjreport_dem.engine``, owned by the DEM
core) exposes none of these, so they are written here against its state arrays, in
this one module, and listed as engine change requests in ``docs/calibration.md``.
Every function invalidates the Verlet list where the geometry changes.
"""
from __future__ import annotations

import os

import numpy as np

from pjreport_dem.engine import state as S

#: numba threads for every run of the calibration lab: ``PJREPORT_DEM_THREADS`` if set,
#: else :func:`set_threads` (the lab: ``cpu_count // workers``, i.e. 1 thread in each of
#: 2 worker processes on 2 cores, 2 threads for a single process).  Measured on 518 discs
#: with the workqueue layer, load 5-6: 1 thread 1 600-2 200 steps/s, 2 threads 2 500-2 600;
#: the engine's OpenMP layer with a short spin is faster again on a quiet host
#: (docs/calibration.md section 9, item 7).
_ENV_THREADS = os.environ.get("PJREPORT_DEM_THREADS")
RUN_THREADS = int(_ENV_THREADS) if _ENV_THREADS else 1


def set_threads(n: int) -> None:
    """Threads for :func:`run` (ignored when ``PJREPORT_DEM_THREADS`` is set)."""
    global RUN_THREADS
    if not _ENV_THREADS:
        RUN_THREADS = max(1, int(n))


def threads_for(workers: int) -> int:
    """Threads per process when ``workers`` processes share the machine."""
    return max(1, (os.cpu_count() or 1) // max(1, workers))


def run(sim, n_steps: int) -> None:
    """``sim.run(n_steps)`` with the lab's thread count (:data:`RUN_THREADS`)."""
    sim.run(n_steps, threads=RUN_THREADS)


def scale_radii(sim, factor: float) -> None:
    """Radius expansion step: the engine's :meth:`Simulation.scale_radii` (density kept,
    clumps scale about their centroid, the Verlet list is rebuilt)."""
    sim.scale_radii(factor)


def set_contact_properties(sim, kn: float, ks: float, mu: float, walls_mu: float | None = 0.0) -> None:
    """Set disc-disc ``kn, ks, mu`` and the wall stiffnesses (smooth walls: ``mu_wall``).

    The linear model recomputes ``F_n = kn * overlap`` every step, so a stiffness change
    takes effect at once; shear springs keep their elongation.
    """
    p = sim.prm
    p[S.P_KN], p[S.P_KS], p[S.P_MU] = kn, ks, mu
    sim.W[:, S.W_KN] = kn
    sim.W[:, S.W_KS] = ks
    if walls_mu is not None:
        sim.W[:, S.W_MU] = walls_mu


def set_wall_velocity(sim, w: int, vx: float, vy: float) -> None:
    """Make wall ``w`` velocity-controlled with velocity ``(vx, vy)`` [m/s]."""
    sim.WI[w, S.WI_MODE] = S.WALL_VELOCITY
    sim.W[w, S.W_VX], sim.W[w, S.W_VY] = vx, vy


def set_wall_servo(sim, w: int, target_stress: float, vmax: float, gain: float = 0.8) -> None:
    """Make wall ``w`` servo-controlled to ``target_stress`` [Pa, compression +]."""
    sim.WI[w, S.WI_MODE] = S.WALL_SERVO
    sim.W[w, S.W_TARGET], sim.W[w, S.W_VMAX], sim.W[w, S.W_GAIN] = target_stress, vmax, gain
    sim.W[w, S.W_VX] = sim.W[w, S.W_VY] = 0.0


def freeze_wall(sim, w: int) -> None:
    set_wall_velocity(sim, w, 0.0, 0.0)


def unbalanced_force_ratio(sim) -> float:
    """Mean |net force| over particles / mean |contact force| (gravity-free runs).

    ``P.fx, P.fy`` hold the contact (and wall) force sum of the last step, i.e. the
    out-of-balance force when there is no body force.  0 means static equilibrium.
    Returns ``inf`` when there are no contacts.
    """
    P = sim.P
    c = sim.contacts()
    if len(c["fx"]) == 0:
        return float("inf")
    mean_contact = float(np.hypot(c["fx"], c["fy"]).mean())
    mean_net = float(np.hypot(P.fx, P.fy).mean())
    return mean_net / mean_contact if mean_contact > 0 else float("inf")
