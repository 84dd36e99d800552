"""Clumps (union mass properties, rigid motion, static weight) and parallel bonds."""
import math

import numpy as np
import pytest

from pjreport_dem.engine import Simulation, lens_area
from pjreport_dem.engine.clumps import union_properties


def test_union_properties():
    r, d = 1.0, 1.2
    area, xg, yg, jp = union_properties([0.0, d], [0.0, 0.0], [r, r], 1.0)
    exact = 2 * math.pi * r * r - lens_area(r, r, d)
    assert area == pytest.approx(exact, rel=1e-4)
    assert xg == pytest.approx(d / 2, abs=1e-6) and abs(yg) < 1e-6
    # coincident pebbles: one disc, J = pi r^4 / 2
    area, xg, yg, jp = union_properties([0.0, 0.0], [0.0, 0.0], [r, r], 1.0)
    assert area == pytest.approx(math.pi, rel=1e-4)
    assert jp == pytest.approx(math.pi / 2, rel=1e-4)


def test_clump_moves_rigidly_and_rests_on_floor():
    r0 = 1e-3
    sim = Simulation(kn=1e6, ks=3e5, mu=0.5, local_damping=0.7, dt=2e-6)
    xs, ys, rs = [0.0, 1.2 * r0, 0.6 * r0], [2 * r0, 2 * r0, 2.9 * r0], [r0, 0.9 * r0, 0.8 * r0]
    c = sim.add_clump(xs, ys, rs, 2650.0, omega=5.0)
    sim.add_wall((-1, 0), (1, 0))
    d0 = np.hypot(np.subtract.outer(xs, xs), np.subtract.outer(ys, ys))
    sim.run(50000)
    P = sim.P
    d1 = np.hypot(np.subtract.outer(P.x, P.x), np.subtract.outer(P.y, P.y))
    assert np.allclose(np.sort(d1.ravel()), np.sort(d0.ravel()), rtol=0, atol=1e-15)
    st = sim.clump_state(c)
    weight = st["m"] * 9.81
    area = union_properties(xs, ys, rs, 1.0)[0]
    assert st["m"] == pytest.approx(2650.0 * area)
    assert abs(-sim.wall_force(0)[1] - weight) / weight < 1e-4


def test_parallel_bond_tension_and_break():
    """Two bonded discs pulled apart at constant speed: F_n = kn A v t until
    sigma = F_n/A reaches the tensile strength, then the bond breaks."""
    r0, v = 1e-3, 0.01
    kn, ten, dt = 1e12, 2e6, 1e-7
    sim = Simulation(kn=1e6, ks=3e5, mu=0.5, dt=dt, gravity=(0, 0), local_damping=0.0)
    a = sim.add_discs([0.0], [0.0], [r0], 2650.0, fixed=True)
    b = sim.add_discs([2 * r0], [0.0], [r0], 2650.0, vx=v, fixed=True)
    sim.add_parallel_bond(a[0], b[0], kn=kn, ks=kn / 2, tensile_strength=ten, cohesion=1e12)
    A = 2 * r0
    sim.run(10)
    st = sim.bond_state(0)
    assert st["active"] and st["fn"] == pytest.approx(kn * A * v * 10 * dt, rel=1e-9)
    # the pull on the discs is the bond tension
    assert sim.by_pid("fx")[0] == pytest.approx(st["fn"], rel=1e-12)
    n_break = ten / (kn * v * dt)          # steps to reach the strength
    sim.run(int(n_break) - 12)
    assert sim.bond_state(0)["active"]
    sim.run(3)
    assert not sim.bond_state(0)["active"] and sim.bond_state(0)["fn"] == 0.0
