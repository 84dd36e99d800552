"""Free fall and static weight (dem.md s. 11)."""
import math

import numpy as np

from pjreport_dem.engine import Simulation


def test_free_fall_exact():
    g, dt, v0 = -9.81, 1e-4, 0.7
    sim = Simulation(kn=1e6, ks=1e6, mu=0.5, dt=dt, gravity=(0.0, g), local_damping=0.0)
    # leapfrog: the stored velocity is v(t - dt/2)
    sim.add_discs([0.0], [1.0], [0.01], 1000.0, vy=v0 - g * dt / 2)
    n = 2000
    sim.run(n)
    t = n * dt
    y_exact = 1.0 + v0 * t + 0.5 * g * t * t
    v_exact = v0 + g * (t - dt / 2)
    assert abs(sim.P.y[0] - y_exact) / abs(y_exact) < 1e-10
    assert abs(sim.P.vy[0] - v_exact) / abs(v_exact) < 1e-10


def test_settled_column_floor_reaction_equals_weight():
    rng = np.random.default_rng(3)
    r0, rho = 1e-3, 2650.0
    ncol, nrow = 6, 8
    j, i = np.divmod(np.arange(ncol * nrow), ncol)
    x = (i + 0.5 * (j % 2)) * 2 * r0 + 1.05 * r0
    y = j * math.sqrt(3) * r0 + 1.05 * r0
    r = rng.uniform(0.8, 1.0, x.size) * r0
    width = (ncol + 0.5) * 2 * r0 + 1.1 * r0
    # viscous dashpots settle a pile cleanly; local damping leaves free rolling undamped
    sim = Simulation(kn=1e6, ks=3e5, mu=0.5, local_damping=0.0, beta_n=0.5, beta_s=0.5, dt=2e-6)
    sim.add_discs(x, y, r, rho)
    sim.add_wall((0, 0), (width, 0))                       # floor
    sim.add_wall((width, 0), (width, 1), mu=0.0)           # frictionless sides
    sim.add_wall((0, 1), (0, 0), mu=0.0)
    sim.run(100000)
    weight = sim.P.m.sum() * 9.81
    assert sim.kinetic_energy < 1e-12 * weight
    assert abs(-sim.wall_force(0)[1] - weight) / weight < 1e-4
