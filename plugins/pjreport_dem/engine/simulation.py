"""Public Python API of the DEM engine: :class:`Simulation`.

Python objects live only here; :meth:`Simulation.run` hands the structure-of-arrays
state to the compiled step loop (:func:`.integrate.run_steps`), which advances many
steps per call.
"""
from __future__ import annotations

import json
import math
from typing import Callable, Sequence

import numpy as np

from . import state as S
from .clumps import union_properties
from .errors import DEMBlowUpError, DEMInputError
from .integrate import run_steps

_MODELS = {"pfc": S.MODEL_PFC, "lammps": S.MODEL_LAMMPS}


class Simulation:
    """A 2D soft-disc DEM model (plane strain, unit thickness, SI units).

    Parameters
    ----------
    kn, ks : float
        Normal and shear contact stiffness of disc-disc contacts [N/m per m].
    mu : float
        Coulomb friction coefficient of disc-disc contacts.
    dt : float, optional
        Timestep [s]; default ``critical_timestep()`` at the first :meth:`run`.
    gravity : (gx, gy)
        Body acceleration [m/s^2]; default (0, -9.81).
    local_damping : float
        Cundall local non-viscous damping coefficient alpha (0 switches it off);
        default 0.7 (PFC).  Use 0 for dynamics and the LAMMPS comparison.
    beta_n, beta_s : float
        Viscous dashpots as ratios of critical damping (PFC), ``c = 2 beta sqrt(m_eff k)``.
    gamma_n, gamma_t : float
        Viscous dashpots LAMMPS-style, ``c = m_eff gamma`` [1/s].  Both forms add.
    model : "pfc" | "lammps"
        ``pfc``: lever arm and contact point at ``R - overlap/2``, shear spring rotated
        with the contact keeping its magnitude, slip test on the spring against
        ``mu k_n overlap``.  ``lammps``: exactly ``pair gran/hooke/history`` (full radius
        lever arm, projected history, Coulomb cap on spring + dashpot with the history
        rewrite).  See :mod:`.contact`.
    no_tension : bool, optional
        Clamp the total normal force at 0 (default True for pfc, False for lammps,
        which allows the dashpot to pull as LAMMPS does).
    skin : float, optional
        Verlet skin [m]; default 0.2 * smallest radius at the first run.
    overlap_bound, ke_bound : float
        Blow-up bounds: overlap / min radius (default 0.5) and total kinetic energy
        [J/m] (default inf; non-finite energy is always a blow-up).
    reorder_every : int
        Permute particles into cell order every this many list builds.
    n_blocks : int
        Fixed number of work blocks of the parallel passes (results are independent
        of the thread count because block sums are combined in a fixed order).
    """

    def __init__(self, kn: float, ks: float, mu: float, dt: float | None = None,
                 gravity: Sequence[float] = (0.0, -9.81), local_damping: float = 0.7,
                 beta_n: float = 0.0, beta_s: float = 0.0, gamma_n: float = 0.0,
                 gamma_t: float = 0.0, model: str = "pfc", no_tension: bool | None = None,
                 skin: float | None = None, overlap_bound: float = 0.5,
                 ke_bound: float = math.inf, reorder_every: int = 20, n_blocks: int = 64):
        if model not in _MODELS:
            raise DEMInputError(f"dem.model must be one of {sorted(_MODELS)}, got {model!r}")
        if kn <= 0 or ks < 0 or mu < 0:
            raise DEMInputError("dem contact: need kn > 0, ks >= 0, mu >= 0")
        self.prm = np.zeros(S.P_NCOL)
        self.ip = np.zeros(S.I_NCOL, np.int64)
        p, i = self.prm, self.ip
        p[S.P_DT] = dt if dt is not None else 0.0
        p[S.P_KN], p[S.P_KS], p[S.P_MU] = kn, ks, mu
        p[S.P_GN], p[S.P_GT], p[S.P_BN], p[S.P_BS] = gamma_n, gamma_t, beta_n, beta_s
        p[S.P_ALPHA] = local_damping
        p[S.P_GX], p[S.P_GY] = gravity
        p[S.P_SKIN] = skin if skin is not None else 0.0
        p[S.P_OVB], p[S.P_KEB] = overlap_bound, ke_bound
        i[S.I_MODEL] = _MODELS[model]
        i[S.I_NOTENSION] = int(no_tension if no_tension is not None else model == "pfc")
        i[S.I_REORDER_EVERY] = reorder_every
        i[S.I_SINCE_REORDER] = reorder_every  # reorder at the first build
        i[S.I_NBLK] = n_blocks
        self.P = S.empty_particles(0)
        self.C = S.empty_contacts(0, 64)
        self.WC = S.empty_wall_contacts(0, 64)
        self.W = np.zeros((0, S.W_NCOL))
        self.WI = np.zeros((0, S.WI_NCOL), np.int64)
        self.B = np.zeros((0, S.B_NCOL))
        self.BI = np.zeros(0, np.int64)
        self.BJ = np.zeros(0, np.int64)
        self.CL = np.zeros((0, S.C_NCOL))
        self.CPTR = np.zeros(1, np.int64)
        self.CIDX = np.zeros(0, np.int64)
        self._next_pid = 0

    # ------------------------------------------------------------------ properties
    model = property(lambda self: "lammps" if self.ip[S.I_MODEL] == S.MODEL_LAMMPS else "pfc")
    n_particles = property(lambda self: self.P.x.shape[0])
    n_walls = property(lambda self: self.W.shape[0])
    step = property(lambda self: int(self.ip[S.I_STEP]))
    time = property(lambda self: float(self.prm[S.P_TIME]))
    dt = property(lambda self: float(self.prm[S.P_DT]))
    skin = property(lambda self: float(self.prm[S.P_SKIN]))
    kinetic_energy = property(lambda self: float(self.prm[S.P_KE]),
                              doc="total kinetic energy after the last step [J/m]")
    n_rebuilds = property(lambda self: int(self.ip[S.I_NREBUILD]))

    def set_dt(self, dt: float) -> None:
        self.prm[S.P_DT] = dt

    def index_of(self, pid) -> np.ndarray:
        """Current array index of persistent particle id(s) ``pid``."""
        inv = np.empty(self._next_pid, np.int64)
        inv[self.P.pid] = np.arange(self.n_particles)
        return inv[np.asarray(pid)]

    def by_pid(self, name: str) -> np.ndarray:
        """A particle array (e.g. ``"x"``, ``"vx"``, ``"fx"``) ordered by persistent id."""
        a = getattr(self.P, name)
        out = np.empty_like(a)
        out[self.P.pid] = a
        return out

    # ------------------------------------------------------------------ building
    def _append(self, n: int) -> S.Particles:
        """Grow the particle arrays by ``n`` (rows appended, existing indices kept)."""
        n0 = self.n_particles
        newp = S.empty_particles(n)
        newp.pid[:] = np.arange(self._next_pid, self._next_pid + n)
        self._next_pid += n
        self.P = S.concat_particles(self.P, newp)
        last = self.C.ptr[n0]
        C = self.C._replace(ptr=np.concatenate([self.C.ptr, np.full(n, last)]),
                            tptr=np.concatenate([self.C.tptr, np.full(n, self.C.tptr[n0])]))
        self.C = C
        self.WC = self.WC._replace(ptr=np.concatenate([self.WC.ptr, np.full(n, self.WC.ptr[n0])]))
        self.CIDX = np.zeros(self.n_particles, np.int64)
        self.ip[S.I_VALID] = 0
        return self.P

    def add_discs(self, x, y, r, density, vx=0.0, vy=0.0, omega=0.0,
                  fixed=False, fix_rotation=False) -> np.ndarray:
        """Add discs; returns their persistent ids.

        Mass per unit thickness ``m = density*pi*r^2``, inertia ``I = m r^2/2``.
        ``vx, vy, omega`` are the velocities at ``t - dt/2`` (leapfrog).  ``fixed``
        discs move kinematically with their given velocity (forces ignored);
        ``fix_rotation`` locks the rotation (a sliding "block").
        """
        x = np.atleast_1d(np.asarray(x, float))
        n = x.size
        b = lambda v: np.broadcast_to(np.asarray(v, float), (n,))  # noqa: E731
        y, r, rho = b(y), b(r), b(density)
        if np.any(r <= 0) or np.any(rho <= 0):
            raise DEMInputError("add_discs: radius and density must be > 0")
        n0 = self.n_particles
        P = self._append(n)
        sl = slice(n0, n0 + n)
        P.x[sl], P.y[sl], P.r[sl] = x, y, r
        P.vx[sl], P.vy[sl], P.w[sl] = b(vx), b(vy), b(omega)
        m = rho * math.pi * r * r
        P.m[sl] = m
        P.inv_m[sl] = 1.0 / m
        P.I[sl] = 0.5 * m * r * r
        P.inv_I[sl] = np.where(np.broadcast_to(np.asarray(fix_rotation), (n,)), 0.0,
                               1.0 / P.I[sl])
        P.fixed[sl] = np.broadcast_to(np.asarray(fixed, np.int8), (n,))
        P.x0[sl], P.y0[sl] = x, y
        return P.pid[sl].copy()

    def add_wall(self, p0, p1, kind: str = "fixed", velocity=(0.0, 0.0),
                 target_stress: float = 0.0, gain: float = 0.8, vmax: float = math.inf,
                 kn: float | None = None, ks: float | None = None, mu: float | None = None,
                 gamma_n: float | None = None, gamma_t: float | None = None,
                 beta_n: float | None = None, beta_s: float | None = None,
                 length_walls: tuple[int, int] | None = None) -> int:
        """Add a rigid straight wall ``p0 -> p1``; particles belong on its left side.

        ``kind``: ``"fixed"``, ``"velocity"`` (moves with ``velocity``) or ``"servo"``
        (normal speed servo-controlled to ``target_stress`` [Pa], compression positive,
        gain ``gain``, speed cap ``vmax``; see :mod:`.walls`).  Contact parameters
        default to the disc-disc ones.  ``length_walls=(a, b)``: the servo force is
        ``target_stress`` times the distance between walls ``a`` and ``b`` along this
        wall (default: the segment length).  Returns the wall index.
        """
        kinds = {"fixed": S.WALL_FIXED, "velocity": S.WALL_VELOCITY, "servo": S.WALL_SERVO}
        if kind not in kinds:
            raise DEMInputError(f"add_wall: kind must be one of {sorted(kinds)}, got {kind!r}")
        if kind == "servo" and not (vmax > 0 and math.isfinite(vmax)):
            raise DEMInputError("add_wall: a servo wall needs a finite speed cap vmax > 0")
        row = np.zeros(S.W_NCOL)
        row[[S.W_P0X, S.W_P0Y]] = p0
        row[[S.W_P1X, S.W_P1Y]] = p1
        if np.hypot(*(np.subtract(p1, p0))) <= 0:
            raise DEMInputError("add_wall: p0 and p1 coincide")
        if kind != "fixed":
            row[[S.W_VX, S.W_VY]] = velocity
        p = self.prm
        row[S.W_TARGET], row[S.W_GAIN], row[S.W_VMAX] = target_stress, gain, vmax
        row[S.W_KN] = p[S.P_KN] if kn is None else kn
        row[S.W_KS] = p[S.P_KS] if ks is None else ks
        row[S.W_MU] = p[S.P_MU] if mu is None else mu
        row[S.W_GN] = p[S.P_GN] if gamma_n is None else gamma_n
        row[S.W_GT] = p[S.P_GT] if gamma_t is None else gamma_t
        row[S.W_BN] = p[S.P_BN] if beta_n is None else beta_n
        row[S.W_BS] = p[S.P_BS] if beta_s is None else beta_s
        row[S.W_REFX], row[S.W_REFY] = p0
        irow = np.array([kinds[kind], -1, -1, 0], np.int64)
        if length_walls is not None:
            irow[S.WI_LA], irow[S.WI_LB] = length_walls
        self.W = np.ascontiguousarray(np.vstack([self.W, row]))
        self.WI = np.ascontiguousarray(np.vstack([self.WI, irow]))
        self.ip[S.I_VALID] = 0
        return self.n_walls - 1

    def add_clump(self, x, y, r, density, vx=0.0, vy=0.0, omega=0.0) -> int:
        """Add a rigid clump of pebbles (discs, may overlap); returns the clump index.

        Mass and inertia come from the union area (see :mod:`.clumps`).
        """
        x, y, r = (np.asarray(v, float) for v in (x, y, r))
        area, xg, yg, jp = union_properties(x, y, r, density)
        M, Ic = density * area, density * jp
        c = self.CL.shape[0]
        n0 = self.n_particles
        P = self._append(len(x))
        sl = slice(n0, n0 + len(x))
        P.x[sl], P.y[sl], P.r[sl] = x, y, r
        P.ox[sl], P.oy[sl] = x - xg, y - yg
        P.vx[sl] = vx - omega * (y - yg)
        P.vy[sl] = vy + omega * (x - xg)
        P.w[sl] = omega
        P.m[sl], P.inv_m[sl], P.I[sl], P.inv_I[sl] = M, 1 / M, Ic, 1 / Ic
        P.body[sl] = c
        P.x0[sl], P.y0[sl] = x, y
        row = np.zeros(S.C_NCOL)
        row[[S.C_X, S.C_Y, S.C_VX, S.C_VY, S.C_W, S.C_M, S.C_I]] = xg, yg, vx, vy, omega, M, Ic
        self.CL = np.ascontiguousarray(np.vstack([self.CL, row]))
        self.CPTR = np.zeros(self.CL.shape[0] + 1, np.int64)
        return c

    def clump_state(self, c: int) -> dict:
        row = self.CL[c]
        return {k: float(row[getattr(S, "C_" + k.upper())])
                for k in ("x", "y", "vx", "vy", "w", "th", "m", "i", "fx", "fy", "tq")}

    def add_parallel_bond(self, pid_i: int, pid_j: int, kn: float, ks: float,
                          tensile_strength: float, cohesion: float,
                          friction_angle_deg: float = 0.0, radius_multiplier: float = 1.0,
                          moment_factor: float = 1.0) -> int:
        """Bond discs ``pid_i`` and ``pid_j`` with a parallel bond (see :mod:`.bonds`).

        ``kn, ks`` bond stiffness per area [Pa/m]; strengths in Pa; the bond radius is
        ``radius_multiplier * min(R_i, R_j)``; ``moment_factor`` is beta in
        ``sigma_max = F_n/A + beta |M| R_b/I``.  Returns the bond index.
        """
        i, j = (int(v) for v in self.index_of([pid_i, pid_j]))
        row = np.zeros(S.B_NCOL)
        row[S.B_RB] = radius_multiplier * min(self.P.r[i], self.P.r[j])
        row[S.B_KN], row[S.B_KS] = kn, ks
        row[S.B_TEN], row[S.B_COH] = tensile_strength, cohesion
        row[S.B_TANPHI] = math.tan(math.radians(friction_angle_deg))
        row[S.B_BETA] = moment_factor
        row[S.B_ACTIVE] = 1.0
        self.B = np.ascontiguousarray(np.vstack([self.B, row]))
        self.BI = np.append(self.BI, i).astype(np.int64)
        self.BJ = np.append(self.BJ, j).astype(np.int64)
        return self.B.shape[0] - 1

    def bond_state(self, b: int) -> dict:
        row = self.B[b]
        return {"fn": row[S.B_FN], "fs": row[S.B_FS], "moment": row[S.B_M],
                "active": bool(row[S.B_ACTIVE])}

    # ------------------------------------------------------------------ running
    def critical_timestep(self, safety: float = 0.8) -> float:
        from .timestep import critical_timestep
        return critical_timestep(self, safety)

    def _prepare(self) -> None:
        if self.prm[S.P_SKIN] <= 0.0:
            if self.n_particles == 0:
                raise DEMInputError("run: no particles")
            self.prm[S.P_SKIN] = 0.2 * float(self.P.r.min())
        if self.prm[S.P_DT] <= 0.0:
            self.prm[S.P_DT] = self.critical_timestep()

    def run(self, n_steps: int, chunk: int | None = None,
            progress: Callable[[int], None] | None = None, threads: int | None = None) -> None:
        """Advance ``n_steps`` steps (compiled loop; ``chunk`` steps per call when a
        ``progress(steps_done)`` callback is given).  Raises :class:`DEMBlowUpError`.

        ``threads``: numba threads for this run (default: 1 below 4000 particles, where
        thread wake-up costs more than it saves, else all).  Results do not depend on it.
        """
        self._prepare()
        import numba
        old = numba.get_num_threads()
        if threads is None:
            threads = 1 if self.n_particles < 4000 else numba.config.NUMBA_NUM_THREADS
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        try:
            self._run(n_steps, chunk, progress)
        finally:
            numba.set_num_threads(old)

    def _run(self, n_steps, chunk, progress):
        done = 0
        chunk = chunk or n_steps
        while done < n_steps:
            todo = min(chunk, n_steps - done)
            k = run_steps(self.P, self.C, self.WC, self.W, self.WI, self.B, self.BI, self.BJ,
                          self.CL, self.CPTR, self.CIDX, self.prm, self.ip, todo)
            done += k
            st = self.ip[S.I_STATUS]
            if st == S.ST_NEED_PAIRS:
                self._grow_pairs(int(self.ip[S.I_NEED]))
            elif st == S.ST_NEED_WALLS:
                self._grow_walls(int(self.ip[S.I_NEED]))
            elif st == S.ST_BLOWUP_KE:
                raise DEMBlowUpError("kinetic energy [J/m]", float(self.prm[S.P_FAILVAL]),
                                     float(self.prm[S.P_KEB]), int(self.ip[S.I_FAILSTEP]))
            elif st == S.ST_BLOWUP_OV:
                raise DEMBlowUpError("overlap / radius", float(self.prm[S.P_FAILVAL]),
                                     float(self.prm[S.P_OVB]), int(self.ip[S.I_FAILSTEP]))
            if progress is not None:
                progress(done)

    def _grow_pairs(self, need: int) -> None:
        cap = int(need * 1.3) + 64
        C = self.C
        self.C = C._replace(**{k: S.grow(getattr(C, k), cap)
                               for k in ("cj", "hx", "hy", "fcx", "fcy", "tqi", "tqj", "tidx")})

    def _grow_walls(self, need: int) -> None:
        cap = int(need * 1.3) + 64
        WC = self.WC
        self.WC = WC._replace(**{k: S.grow(getattr(WC, k), cap)
                                 for k in ("ww", "hx", "hy", "fx", "fy", "touch")})

    def reset_history(self) -> None:
        """Zero every tangential spring (disc-disc and disc-wall)."""
        self.C.hx[:] = 0.0
        self.C.hy[:] = 0.0
        self.WC.hx[:] = 0.0
        self.WC.hy[:] = 0.0

    # ------------------------------------------------------------------ output
    def contacts(self) -> dict:
        """Touching disc-disc contacts of the last step: indices ``i, j`` (normal from
        j to i), force on ``i`` ``(fx, fy)``, overlap, contact point ``(xc, yc)``."""
        n = self.n_particles
        npair = int(self.C.ptr[n])
        ci = np.repeat(np.arange(n), np.diff(self.C.ptr))
        cj = self.C.cj[:npair].astype(np.int64)
        P = self.P
        dx, dy = P.x[ci] - P.x[cj], P.y[ci] - P.y[cj]
        d = np.hypot(dx, dy)
        ov = P.r[ci] + P.r[cj] - d
        t = ov > 0
        ci, cj, dx, dy, d, ov = ci[t], cj[t], dx[t], dy[t], d[t], ov[t]
        nx, ny = dx / d, dy / d
        a = P.r[cj] - 0.5 * ov
        return {"i": ci, "j": cj, "fx": self.C.fcx[:npair][t], "fy": self.C.fcy[:npair][t],
                "overlap": ov, "nx": nx, "ny": ny,
                "xc": P.x[cj] + a * nx, "yc": P.y[cj] + a * ny,
                "hx": self.C.hx[:npair][t], "hy": self.C.hy[:npair][t]}

    def wall_contacts(self) -> dict:
        n = self.n_particles
        nwc = int(self.WC.ptr[n])
        ci = np.repeat(np.arange(n), np.diff(self.WC.ptr))
        t = self.WC.touch[:nwc] == 1
        return {"i": ci[t], "wall": self.WC.ww[:nwc][t].astype(np.int64),
                "fx": self.WC.fx[:nwc][t], "fy": self.WC.fy[:nwc][t]}

    def coordination_numbers(self, include_walls: bool = False) -> np.ndarray:
        """Number of touching contacts per particle (current index order)."""
        c = self.contacts()
        z = np.bincount(c["i"], minlength=self.n_particles) + np.bincount(c["j"], minlength=self.n_particles)
        if include_walls:
            z = z + np.bincount(self.wall_contacts()["i"], minlength=self.n_particles)
        return z

    def wall_force(self, w: int) -> np.ndarray:
        """Force the discs exert on wall ``w`` during the last step [N/m]."""
        return self.W[w, [S.W_FX, S.W_FY]].copy()

    def wall_stress(self, w: int) -> float:
        """Compression-positive normal stress on wall ``w`` [Pa] (servo length)."""
        return float(self.W[w, S.W_STRESS])

    def wall_velocity(self, w: int) -> np.ndarray:
        return self.W[w, [S.W_VX, S.W_VY]].copy()

    def wall_max_speed_seen(self, w: int) -> float:
        return float(self.W[w, S.W_VMAXSEEN])

    def wall_points(self, w: int) -> tuple[np.ndarray, np.ndarray]:
        return self.W[w, [S.W_P0X, S.W_P0Y]].copy(), self.W[w, [S.W_P1X, S.W_P1Y]].copy()

    def measure(self, circle) -> dict:
        """Porosity, coordination, stress tensor, strain rate in a measurement circle."""
        from .measure import measure
        return measure(self, circle)

    # ------------------------------------------------------------------ save / load
    def save(self, path) -> None:
        """Write the complete state (incl. histories, lists, bonds, clumps) to ``.npz``."""
        d = {}
        d.update(S.to_npz_dict("P", self.P))
        d.update(S.to_npz_dict("C", self.C))
        d.update(S.to_npz_dict("WC", self.WC))
        for k in ("W", "WI", "B", "BI", "BJ", "CL", "CPTR", "CIDX", "prm", "ip"):
            d[k] = getattr(self, k)
        d["meta"] = np.array(json.dumps({"format": "pjreport-dem-1", "next_pid": self._next_pid}))
        np.savez(path, **d)

    @classmethod
    def load(cls, path) -> "Simulation":
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            if meta.get("format") != "pjreport-dem-1":
                raise DEMInputError(f"{path}: not a pjreport DEM state file")
            sim = cls.__new__(cls)
            sim.P = S.from_npz_dict("P", S.Particles, f)
            sim.C = S.from_npz_dict("C", S.Contacts, f)
            sim.WC = S.from_npz_dict("WC", S.WallContacts, f)
            for k in ("W", "WI", "B", "BI", "BJ", "CL", "CPTR", "CIDX", "prm", "ip"):
                setattr(sim, k, np.ascontiguousarray(f[k]))
            sim._next_pid = int(meta["next_pid"])
        return sim
