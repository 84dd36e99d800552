"""Two-disc normal collision against the linear spring-dashpot solution (dem.md s. 11)."""
import math

import numpy as np
import pytest

from pjreport_dem.engine import Simulation, contact_duration, restitution, zeta_for_restitution

R, RHO, KN = 1e-3, 2650.0, 1e6
M = RHO * math.pi * R * R
MEFF = M / 2


def collide(model, dt_frac=50, e_target=0.8, v=0.1, **kw):
    """Head-on collision; returns (duration by interpolated zero-gap crossings,
    rebound/impact velocity ratio, energy before, energy after, t_c)."""
    zeta = zeta_for_restitution(e_target) if e_target < 1 else 0.0
    w0 = math.sqrt(KN / MEFF)
    if model == "lammps":
        kw.setdefault("gamma_n", 2 * zeta * w0)
    else:
        kw.setdefault("beta_n", zeta)
    tc = contact_duration(MEFF, KN, 2 * zeta * math.sqrt(KN * MEFF))
    dt = tc / dt_frac
    kw.setdefault("no_tension", False)
    sim = Simulation(kn=KN, ks=0.0, mu=0.0, dt=dt, gravity=(0, 0), local_damping=0.0,
                     model=model, **kw)
    gap0 = 0.2 * R
    sim.add_discs([0.0, 2 * R + gap0], [0.0, 0.0], [R, R], RHO, vx=[v / 2, -v / 2])
    e0 = 0.5 * M * (v / 2) ** 2 * 2
    t, gaps = [], []
    for k in range(int((gap0 / v) / dt) + 3 * dt_frac):
        sim.run(1)
        x = sim.by_pid("x")
        t.append(sim.time)
        gaps.append(x[1] - x[0] - 2 * R)
    gaps = np.array(gaps)
    t = np.array(t)
    neg = np.nonzero(gaps < 0)[0]
    a, b = neg[0], neg[-1]
    t_in = t[a - 1] + (t[a] - t[a - 1]) * gaps[a - 1] / (gaps[a - 1] - gaps[a])
    t_out = t[b] + (t[b + 1] - t[b]) * (-gaps[b]) / (gaps[b + 1] - gaps[b])
    vx = sim.by_pid("vx")
    e1 = 0.5 * M * (vx ** 2).sum()
    return t_out - t_in, (vx[1] - vx[0]) / v, e0, e1, tc


@pytest.mark.parametrize("model", ["pfc", "lammps"])
def test_duration_and_restitution(model):
    dur, ratio, _, _, tc = collide(model, e_target=0.8)
    e = restitution(zeta_for_restitution(0.8))
    assert e == pytest.approx(0.8, rel=1e-12)
    # issue acceptance: duration and restitution to 1 % at dt = t_c/50
    assert abs(dur / tc - 1) < 0.01
    assert abs(ratio / e - 1) < 0.01
    # the dashpot sees the half-step velocity, an O(dt) lag: at t_c/500 e is good to 1e-3
    dur, ratio, _, _, tc = collide(model, dt_frac=500, e_target=0.8)
    assert abs(dur / tc - 1) < 1e-3
    assert abs(ratio - 0.8) < 1e-3


def test_undamped_frictionless_energy_conserved():
    # at t_c/50 the leapfrog error from the force kink at first touch is ~9e-6 (phase
    # dependent); 1e-6 needs t_c/200 or finer (measured ~5e-8)
    dur, ratio, e0, e1, tc = collide("pfc", e_target=1.0)
    assert abs(dur / tc - 1) < 0.01
    assert abs(e1 - e0) / e0 < 2e-5
    for model in ("pfc", "lammps"):
        dur, ratio, e0, e1, tc = collide(model, dt_frac=250, e_target=1.0)
        assert abs(e1 - e0) / e0 < 1e-6
        assert abs(ratio - 1.0) < 1e-6


def test_no_tension_clamp_only_dissipates_less():
    """With the no-tension clamp the contact ends at F_n = 0 before the overlap
    vanishes: the rebound is at least as fast as the unclamped spring-dashpot's."""
    sim_ratio = collide("pfc", e_target=0.5, no_tension=True)[1]
    free_ratio = collide("pfc", e_target=0.5, no_tension=False)[1]
    assert free_ratio == pytest.approx(0.5, rel=0.02)  # O(dt) dashpot lag at t_c/50
    assert 0.5 < sim_ratio < 1.0
