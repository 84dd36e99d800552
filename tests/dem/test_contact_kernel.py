"""Objectivity of the shear spring and energy of wall impacts."""
import math

import numpy as np
import pytest

from pjreport_dem.engine import Simulation
from pjreport_dem.engine.contact import linear_contact
from pjreport_dem.engine.state import MODEL_PFC


def test_rigidly_rotating_pair_keeps_shear_force():
    """Two overlapping discs rotating as one rigid body (angular velocity W about the
    pair centre, each disc spinning at W): no relative motion at the contact point,
    so |F_t| must stay constant while the contact normal turns through 2 turns."""
    r1, r2, ov = 1.0, 0.6, 0.02
    d = r1 + r2 - ov
    W, dt = 0.5, 0.01
    kn, ks, mu = 1e5, 4e4, 10.0
    # load the spring: h perpendicular to n
    phi = 0.3
    n = np.array([math.cos(phi), math.sin(phi)])
    h = np.array([-n[1], n[0]]) * 1e-3
    f0 = ks * np.linalg.norm(h)
    mags = []
    for k in range(int(4 * math.pi / (W * dt))):
        ang = phi + W * dt * (k + 1)
        nx, ny = math.cos(ang), math.sin(ang)
        # i at +d/2 n, j at -d/2 n: v_i - v_j = W x (d n) = W d (-ny, nx)
        vrx, vry = -W * d * ny, W * d * nx
        fx, fy, cross, hx, hy = linear_contact(nx, ny, ov, vrx, vry, W, W, r1 - ov / 2, r2 - ov / 2,
                                               h[0], h[1], kn, ks, mu, 0.0, 0.0, dt, MODEL_PFC, True)
        h = np.array([hx, hy])
        ft = np.array([fx, fy]) - (fx * nx + fy * ny) * np.array([nx, ny])
        mags.append(np.hypot(*ft))
        assert abs(hx * nx + hy * ny) < 1e-15  # spring stays in the tangent line
    mags = np.array(mags)
    assert np.max(np.abs(mags / f0 - 1)) < 1e-12


@pytest.mark.parametrize("model", ["pfc", "lammps"])
@pytest.mark.parametrize("spin", [0.0, 30.0, -30.0])
def test_grazing_wall_impacts_never_gain_energy(model, spin):
    R, rho, kn = 0.01, 1000.0, 1e6
    m = rho * math.pi * R * R
    dt = math.pi * math.sqrt(m / kn) / 50
    worst = -1.0
    for ang in np.linspace(1.0, 89.0, 23):
        a = math.radians(ang)  # angle between velocity and the wall
        v = 1.0
        kw = {"gamma_n": 50.0, "gamma_t": 25.0} if model == "lammps" else {"beta_n": 0.05, "beta_s": 0.05}
        sim = Simulation(kn=kn, ks=kn * 2 / 7, mu=0.4, dt=dt, gravity=(0, 0), local_damping=0.0,
                         model=model, **kw)
        sim.add_discs([0.0], [R + 0.001 * R], [R], rho, vx=v * math.cos(a), vy=-v * math.sin(a), omega=spin)
        sim.add_wall((-10.0, 0.0), (10.0, 0.0))
        e0 = 0.5 * m * v * v + 0.25 * m * R * R * spin * spin
        sim.run(int(0.0011 * R / (v * math.sin(a)) / dt) + 200)
        P = sim.P
        assert P.y[0] > R  # separated
        e1 = 0.5 * m * (P.vx[0] ** 2 + P.vy[0] ** 2) + 0.25 * m * R * R * P.w[0] ** 2
        worst = max(worst, (e1 - e0) / e0)
    assert worst <= 1e-12
