"""Laterally periodic boundaries in x (``Simulation.set_periodic_x``).

Hand values: a linear contact of overlap ``ov`` pushes with ``kn ov`` along the branch;
on a periodic row of touching discs every disc has its lattice neighbours across the
seam too; in static equilibrium a horizontal cut over the whole period carries the
weight of the discs above it (no side wall can take any of it).
"""
import math

import numpy as np
import pytest

from pjreport_dem.engine import DEMInputError, MeasurementCircle, Simulation
from pjreport_dem.engine import state as S

from test_state import save_load_continue


def test_contact_across_the_seam_equals_the_interior_pair():
    """Period [0, 1): discs at a and 1 - a touch across the seam exactly as discs at
    0.5 -+ a do (dyadic positions: both branches are 2a = 1/64 exactly)."""
    a, r, kn = 2.0 ** -7, 0.008, 1e6
    sim = Simulation(kn=kn, ks=kn, mu=0.5, dt=1e-6, gravity=(0.0, 0.0), local_damping=0.0)
    sim.add_discs([a, 1.0 - a, 0.5 - a, 0.5 + a], [0.1, 0.1, 0.5, 0.5], r, 2650.0)
    sim.set_periodic_x(0.0, 1.0)
    sim.run(1)
    ov = 2 * r - 2 * a
    fx = sim.P.fx[np.argsort(sim.P.pid)]
    assert fx[0] == pytest.approx(kn * ov, rel=1e-12)   # pushed away from its image at -a
    assert fx[1] == pytest.approx(-kn * ov, rel=1e-12)
    assert fx[0] == fx[3] and fx[1] == fx[2]            # bit-identical to the interior pair
    c = sim.contacts()
    assert len(c["i"]) == 2 and np.allclose(np.abs(c["lx"]), 2 * a, rtol=0, atol=1e-8)
    # without the period the seam pair does not touch
    flat = Simulation(kn=kn, ks=kn, mu=0.5, dt=1e-6, gravity=(0.0, 0.0), local_damping=0.0)
    flat.add_discs([a, 1.0 - a, 0.5 - a, 0.5 + a], [0.1, 0.1, 0.5, 0.5], r, 2650.0)
    flat.run(1)
    assert flat.P.fx[np.argsort(flat.P.pid)][0] == 0.0 and len(flat.contacts()["i"]) == 1


def _lattice(ncol, nrow, hexagonal, r=1e-3, squeeze=1e-3):
    """Touching discs (centre spacing 2 r (1 - squeeze)), ``ncol`` per row, spanning the
    period exactly; hexagonal rows are shifted by half a spacing."""
    s = 2 * r * (1 - squeeze)
    dy = s * math.sqrt(3) / 2 if hexagonal else s
    j, i = np.divmod(np.arange(ncol * nrow), ncol)
    x = (i + (0.5 * (j % 2) if hexagonal else 0.0)) * s + 0.3 * s
    sim = Simulation(kn=1e6, ks=1e6, mu=0.5, dt=1e-7, gravity=(0.0, 0.0), local_damping=0.0)
    sim.add_discs(x, j * dy + 0.01, r, 2650.0)
    sim.set_periodic_x(0.0, ncol * s)
    return sim


@pytest.mark.parametrize("hexagonal", [False, True])
@pytest.mark.parametrize("ncol", [4, 10])
def test_periodic_lattice_coordination_without_duplicates(ncol, hexagonal):
    """Square: every disc has 2 neighbours in its row (one across the seam for the end
    discs) + 1 or 2 vertical; hexagonal: 2 in the row + 2 per neighbouring row.
    ncol = 4 gives 3 cell columns, the smallest grid the wrapped stencil allows."""
    nrow = 5
    sim = _lattice(ncol, nrow, hexagonal)
    sim.run(1)
    c = sim.contacts()
    pid = sim.P.pid
    pairs = {(min(pid[i], pid[j]), max(pid[i], pid[j])) for i, j in zip(c["i"], c["j"])}
    assert len(pairs) == len(c["i"])                    # no pair stored twice
    per_row = 2 if hexagonal else 1
    assert len(pairs) == ncol * nrow + per_row * ncol * (nrow - 1)
    z = sim.coordination_numbers()
    inner = 6 if hexagonal else 4
    edge = 4 if hexagonal else 3
    row = np.divmod(np.argsort(np.argsort(pid)), ncol)[0]
    assert np.all(z[(row > 0) & (row < nrow - 1)] == inner)
    assert np.all(z[(row == 0) | (row == nrow - 1)] == edge)
    assert np.all(np.abs(c["lx"]) < 2.1e-3)             # minimum images, not L - s


def test_period_shorter_than_three_cells_is_refused():
    with pytest.raises(DEMInputError, match="3 cells"):
        _lattice(3, 2, False)
    sim = _lattice(4, 2, False)
    sim.scale_radii(1.3)                                 # grown past 3 cells: refused at the build
    with pytest.raises(DEMInputError, match="3 cells"):
        sim.run(1)


def _periodic_gas(seed=0, clump=True, bond=True, n=260):
    """Discs between a floor and a lid (overhanging the period), periodic in x, with a
    clump and a bond straddling the seam."""
    rng = np.random.default_rng(seed)
    r0, L = 1e-3, 0.04
    side = 16
    i, j = np.divmod(np.arange(n), side)
    x = (j + 0.5) * L / side
    y = (i + 0.5) * 3 * r0 + 2 * r0
    sim = Simulation(kn=1e6, ks=3e5, mu=0.4, beta_n=0.1, local_damping=0.0, dt=2e-6,
                     reorder_every=3)
    sim.add_discs(x, y, rng.uniform(0.6, 1.0, n) * r0, 2650.0, vx=rng.normal(0, 0.3, n),
                  vy=rng.normal(0, 0.3, n), omega=rng.normal(0, 50, n))
    sim.add_wall((-0.01, 0.0), (L + 0.01, 0.0), stress_length=L)
    sim.add_wall((L + 0.01, 0.1), (-0.01, 0.1), kind="velocity", velocity=(0.0, -0.2))
    if clump:
        cy = 0.07
        sim.add_clump([-0.4 * r0, 0.4 * r0, 0.0], [cy, cy, cy + 0.7 * r0], [r0, 0.8 * r0, 0.7 * r0],
                      2650.0, vx=0.1, omega=3.0)
    if bond:
        pid = sim.add_discs([L - r0, r0], [0.08, 0.08], [r0, r0], 2650.0, vx=[0.1, -0.1])
        sim.add_parallel_bond(pid[0], pid[1], kn=1e11, ks=5e10, tensile_strength=1e9, cohesion=1e9)
    sim.set_periodic_x(0.0, L)
    return sim


def test_periodic_verlet_list_holds_every_minimum_image_contact():
    """After every 5 steps the list's touching set equals a brute-force O(N^2) search
    with minimum-image distances, and no pair is listed twice."""
    sim = _periodic_gas(seed=1, clump=False, bond=False)
    L = sim.periodic_x[1]
    crossed = 0
    for _ in range(300):
        sim.run(5)
        P = sim.P
        n = sim.n_particles
        dx = P.x[:, None] - P.x[None]
        dx -= L * np.floor(dx / L + 0.5)
        d = np.hypot(dx, P.y[:, None] - P.y[None])
        rs = P.r[:, None] + P.r[None]
        iu = np.triu_indices(n, 1)
        brute = {(int(i), int(j)) for i, j in zip(*iu) if d[i, j] < rs[i, j]}
        ptr, cj = sim.C.ptr, sim.C.cj
        listed = [(min(i, int(cj[k])), max(i, int(cj[k]))) for i in range(n) for k in range(ptr[i], ptr[i + 1])]
        assert len(set(listed)) == len(listed)
        assert {p for p in listed if d[p] < rs[p]} == brute
        crossed += sum(1 for p in brute if abs(P.x[p[0]] - P.x[p[1]]) > L / 2)
    assert crossed > 0                                   # contacts across the seam were tested
    assert np.any(sim.P.x < 0.0) or np.any(sim.P.x > L)  # discs drifted past the seam (unwrapped)


def test_periodic_settled_column_carries_its_weight_over_the_period():
    """Floor reaction = weight (1e-4); a horizontal cut at mid-height over the full
    period carries the weight of the discs above it (1 %): sum over the contacts whose
    branch crosses the cut of the vertical force on the upper disc, per period."""
    rng = np.random.default_rng(3)
    r0, rho, ncol, nrow = 1e-3, 2650.0, 8, 12
    s = 2.02 * r0
    j, i = np.divmod(np.arange(ncol * nrow), ncol)
    x = (i + 0.5 * (j % 2)) * s
    y = j * math.sqrt(3) * r0 * 1.02 + 1.05 * r0
    L = ncol * s
    # local damping too: on the free periodic surface a disc rocks in its hollow by
    # rolling, which the dashpots do not damp
    sim = Simulation(kn=1e6, ks=3e5, mu=0.5, local_damping=0.7, beta_n=0.5, beta_s=0.5, dt=2e-6)
    sim.add_discs(x, y, rng.uniform(0.8, 1.0, x.size) * r0, rho)
    floor = sim.add_wall((-2 * r0, 0.0), (L + 2 * r0, 0.0), stress_length=L)
    sim.set_periodic_x(0.0, L)
    sim.run(120000)
    P = sim.P
    weight = P.m.sum() * 9.81
    assert sim.kinetic_energy < 1e-12 * weight
    assert abs(-sim.wall_force(floor)[1] - weight) / weight < 1e-4
    assert sim.wall_stress(floor) == pytest.approx(weight / L, rel=1e-4)
    c = sim.contacts()
    ycut = 0.5 * (P.y.min() + P.y.max())
    yi, yj = P.y[c["i"]], P.y[c["j"]]
    up_i = (yi > ycut) & (yj <= ycut)
    up_j = (yj > ycut) & (yi <= ycut)
    carried = (c["fy"][up_i].sum() - c["fy"][up_j].sum()) / L
    above = P.m[P.y > ycut].sum() * 9.81 / L
    assert carried == pytest.approx(above, rel=0.01)
    assert np.sum(up_i | up_j) > ncol                   # the cut crosses the whole period
    # a measurement circle on the seam equals the same circle one period on
    a = sim.measure(MeasurementCircle(0.0, ycut, 3 * r0))
    b = sim.measure(MeasurementCircle(L, ycut, 3 * r0))
    assert a["n_inside"] == b["n_inside"] > 3
    assert np.allclose(a["stress"], b["stress"], rtol=1e-9, atol=1e-9 * np.abs(a["stress"]).max())
    assert a["porosity"] == pytest.approx(b["porosity"], abs=1e-12)
    assert a["stress"][1, 1] > 0.5 * above


def test_periodic_save_load_continue_is_bit_identical(tmp_path):
    a = _periodic_gas()
    b = save_load_continue(a, tmp_path / "s.npz")
    assert b.periodic_x == a.periodic_x == (0.0, 0.04)
    assert np.count_nonzero(a.C.hx) > 0
    assert a.bond_state(0)["active"] and abs(a.bond_state(0)["fn"]) > 0   # the seam bond works


def test_state_file_without_periodic_slots_loads_non_periodic(tmp_path):
    a = _periodic_gas(clump=False, bond=False)
    a.set_periodic_x(0.0, None)
    a.run(50)
    a.save(tmp_path / "s.npz")
    with np.load(tmp_path / "s.npz") as f:
        d = dict(f)
    d["prm"] = d["prm"][:18]                      # the layout before the periodic slots
    d["W"] = d["W"][:, :26]                       # and before the stress-length column
    np.savez(tmp_path / "old.npz", **d)
    b = Simulation.load(tmp_path / "old.npz")
    assert b.periodic_x is None and b.prm.shape == (S.P_NCOL,) and b.W.shape[1] == S.W_NCOL
    a.run(100)
    b.run(100)
    assert np.array_equal(a.P.x, b.P.x) and np.array_equal(a.C.hx, b.C.hx)
