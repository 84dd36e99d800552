"""Save/load bit identity, Verlet list correctness, blow-up error."""
import math

import numpy as np
import pytest

from pjreport.errors import NumericalError
from pjreport_dem.engine import DEMBlowUpError, Simulation
from pjreport_dem.engine import state as S


def gas(n=300, seed=0, clumps=True, bond=True, reorder_every=3):
    """Discs (+ clumps, a bond) bouncing in a box with gravity and friction."""
    rng = np.random.default_rng(seed)
    r0 = 1e-3
    side = int(math.sqrt(n)) + 1
    i, j = np.divmod(np.arange(n), side)
    x = (i + 0.5) * 3 * r0
    y = (j + 0.5) * 3 * r0 + 2 * r0
    r = rng.uniform(0.6, 1.0, n) * r0
    sim = Simulation(kn=1e6, ks=3e5, mu=0.4, beta_n=0.1, local_damping=0.0, dt=2e-6,
                     reorder_every=reorder_every)
    sim.add_discs(x, y, r, 2650.0, vx=rng.normal(0, 0.3, n), vy=rng.normal(0, 0.3, n),
                  omega=rng.normal(0, 50, n))
    L = side * 3 * r0
    sim.add_wall((0, 0), (L, 0))
    sim.add_wall((L, 0), (L, 1))
    sim.add_wall((0, 1), (0, 0))
    sim.add_wall((L + 0.01, 4 * L), (-0.01, 4 * L), kind="velocity", velocity=(0.0, -0.2))
    if clumps:
        for k in range(3):
            cx, cy = 0.3 * L + k * 0.2 * L, 1.3 * L
            sim.add_clump([cx, cx + 0.8 * r0, cx + 0.4 * r0], [cy, cy, cy + 0.7 * r0], [r0, 0.8 * r0, 0.7 * r0],
                          2650.0, vx=0.1, omega=3.0)
    if bond:
        pid = sim.add_discs([0.5 * L, 0.5 * L + 2 * r0], [1.6 * L, 1.6 * L], [r0, r0], 2650.0, vx=[0.1, -0.1])
        sim.add_parallel_bond(pid[0], pid[1], kn=1e11, ks=5e10, tensile_strength=1e9, cohesion=1e9)
    return sim


def arrays(sim):
    out = {}
    for pre, nt in (("P", sim.P), ("C", sim.C), ("WC", sim.WC)):
        for k, v in nt._asdict().items():
            out[f"{pre}.{k}"] = v
    for k in ("W", "WI", "B", "BI", "BJ", "CL", "CPTR", "CIDX", "prm", "ip"):
        out[k] = getattr(sim, k)
    return out


def save_load_continue(a, path):
    """Run ``a`` 600 steps, save, run 700 more; load the file and run the same 700:
    every array must be bit-identical.  Returns the loaded simulation."""
    a.run(600)
    a.save(path)
    a.run(700)
    b = Simulation.load(path)
    b.run(700)
    assert a.n_rebuilds > 10 and b.step == a.step
    A, B = arrays(a), arrays(b)
    assert A.keys() == B.keys()
    for k in A:
        assert A[k].dtype == B[k].dtype and A[k].shape == B[k].shape, k
        assert np.array_equal(A[k].view(np.uint8), B[k].view(np.uint8)), k
    return b


def test_save_load_continue_is_bit_identical(tmp_path):
    a = gas()
    save_load_continue(a, tmp_path / "s.npz")
    assert np.count_nonzero(a.C.hx) > 0  # histories were live


def test_results_do_not_depend_on_thread_count():
    a, b = gas(seed=2), gas(seed=2)
    a.run(400, threads=1)
    b.run(400, threads=2)
    for k, v in arrays(a).items():
        assert np.array_equal(v, arrays(b)[k]), k


def _run_forked_child(queue):
    c = gas(seed=2)
    c.run(400, threads=2)
    queue.put(arrays(c))


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_child_forked_after_parallel_runs_and_matches():
    """GNU OpenMP cannot run a parallel region in a child forked after the parent ran
    one (numba terminates the child with SIGTERM): the engine runs such a child on the
    serial driver, with the same result bit for bit."""
    import multiprocessing as mp

    import numba

    a = gas(seed=2)
    a.run(400, threads=2)  # the parent runs the parallel passes first
    if numba.threading_layer() != "omp":  # the engine's first choice (docs/dem.md, Threads)
        pytest.skip(f"numba chose the {numba.threading_layer()} layer (no libgomp here)")
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    p = ctx.Process(target=_run_forked_child, args=(queue,))
    p.start()
    child = queue.get(timeout=60)
    p.join(30)
    assert p.exitcode == 0
    for k, v in arrays(a).items():
        assert np.array_equal(v, child[k]), k


def test_verlet_list_holds_every_contact():
    """After every step the list's touching set equals a brute-force O(N^2) search,
    and every pair closer than R_i + R_j + skin - (displacements since the build)
    is in the list."""
    sim = gas(seed=1, clumps=False, bond=False)
    for _ in range(120):
        sim.run(5)
        P = sim.P
        n = sim.n_particles
        pos = np.stack([P.x, P.y], 1)
        d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
        rs = P.r[:, None] + P.r[None]
        iu = np.triu_indices(n, 1)
        brute = {(int(i), int(j)) for i, j in zip(*iu) if d[i, j] < rs[i, j]}
        ptr, cj = sim.C.ptr, sim.C.cj
        listed = set()
        for i in range(n):
            for k in range(ptr[i], ptr[i + 1]):
                listed.add((min(i, int(cj[k])), max(i, int(cj[k]))))
        touching = {p for p in listed if d[p] < rs[p]}
        assert touching == brute
        disp = np.hypot(P.x - P.x0, P.y - P.y0)
        assert disp.max() <= 0.5 * sim.skin + 1e-15 or sim.ip[S.I_VALID] == 0
        # the criterion's guarantee: close pairs are listed
        slack = sim.skin - disp[iu[0]] - disp[iu[1]]
        need = {(int(i), int(j)) for i, j, s in zip(*iu, slack) if d[i, j] < rs[i, j] + s}
        if sim.ip[S.I_VALID]:
            assert need <= listed


def test_blow_up_raises_numerical_error():
    # dt = t_c/4 and a fast approach: the overlap passes half a radius
    sim = Simulation(kn=1e6, ks=1e6, mu=0.5, dt=5e-5, gravity=(0, 0), local_damping=0.0)
    sim.add_discs([0.0, 2.05e-3], [0.0, 0.0], [1e-3, 1e-3], 2650.0, vx=[5.0, -5.0])
    with pytest.raises(DEMBlowUpError) as ei:
        sim.run(100)
    e = ei.value
    assert isinstance(e, NumericalError) and e.exit_code == 5
    assert "overlap" in e.message and f"step {e.step}" in e.message and e.value > e.bound == 0.5


def test_kinetic_energy_bound():
    sim = Simulation(kn=1e6, ks=1e6, mu=0.5, dt=1e-6, gravity=(0, -9.81), ke_bound=1e-3)
    sim.add_discs([0.0], [0.0], [1e-3], 2650.0, vy=-1.0)
    with pytest.raises(DEMBlowUpError, match="kinetic energy"):
        sim.run(10)


def test_critical_timestep():
    sim = Simulation(kn=1e6, ks=2e5, mu=0.5)
    sim.add_discs([0.0, 5.0], [0.0, 0.0], [1e-3, 2e-3], 2650.0)
    m = 2650 * math.pi * 1e-6
    assert sim.critical_timestep(safety=1.0) == pytest.approx(math.sqrt(m / 1e6))
    assert sim.critical_timestep() == pytest.approx(0.8 * math.sqrt(m / 1e6))
