"""Friction and rolling: sliding-then-rolling disc, incline slip / no-slip limits."""
import math

import numpy as np
import pytest

from pjreport_dem.engine import Simulation

R, RHO, KN = 0.01, 1000.0, 1e6
M = RHO * math.pi * R * R
G = 9.81


def disc_on_floor(mu, gravity=(0.0, -G), vx=0.0, fix_rotation=False, model="pfc"):
    w0 = math.sqrt(KN / M)
    dt = math.pi / w0 / 50
    sim = Simulation(kn=KN, ks=KN, mu=mu, dt=dt, gravity=gravity, local_damping=0.0,
                     beta_n=0.3, beta_s=0.3, model=model)
    gn = -gravity[1]
    sim.add_discs([0.0], [R - M * gn / KN], [R], RHO, vx=vx, fix_rotation=fix_rotation)
    sim.add_wall((-100.0, 0.0), (100.0, 0.0))
    return sim


@pytest.mark.parametrize("model", ["pfc", "lammps"])
def test_sliding_then_rolling(model):
    mu, v0 = 0.3, 1.0
    sim = disc_on_floor(mu, vx=v0, model=model)
    t_star = v0 / (3 * mu * G)
    n = int(2 * t_star / sim.dt)
    t, v, slip = [], [], []
    for _ in range(n // 50):
        sim.run(50)
        t.append(sim.time)
        v.append(sim.P.vx[0])
        # velocity of the contact point relative to the floor (pure rolling -> 0)
        a = R if model == "lammps" else R - 0.5 * (R - sim.P.y[0])
        slip.append(sim.P.vx[0] + sim.P.w[0] * a)
    t, v, slip = map(np.array, (t, v, slip))
    # sliding phase: decelerates at mu g
    k = np.searchsorted(t, 0.5 * t_star)
    assert v[k] == pytest.approx(v0 - mu * G * t[k], rel=2e-3)
    # rolling starts at t* = v0/(3 mu g): first time the slip velocity is ~0
    t_roll = t[np.nonzero(np.abs(slip) < 1e-3 * v0)[0][0]]
    assert t_roll == pytest.approx(t_star, rel=0.02)
    # then rolls at 2 v0 / 3 without slip (omega negative = clockwise for +x rolling)
    late = t > 1.5 * t_star
    assert np.mean(v[late]) == pytest.approx(2 * v0 / 3, rel=2e-3)
    assert np.max(np.abs(slip[late])) < 2e-3 * v0
    assert sim.P.w[0] < 0


def run_incline(theta, mu, fix_rotation, T=0.2):
    """Returns (displacement at T, acceleration from the velocity slope over [T/5, T]);
    the slope excludes the start-up transient of the shear spring."""
    g = (G * math.sin(theta), -G * math.cos(theta))
    sim = disc_on_floor(mu, gravity=g, fix_rotation=fix_rotation)
    sim.run(int(0.2 * T / sim.dt))
    t1, v1 = sim.time, sim.P.vx[0]
    sim.run(int(0.8 * T / sim.dt))
    return sim.P.x[0], (sim.P.vx[0] - v1) / (sim.time - t1)


@pytest.mark.parametrize("ratio,expect", [(2.0, "roll"), (4.0, "slip")])
def test_incline_disc(ratio, expect):
    """A disc rolls without slip iff tan(theta) <= 3 mu, a = (2/3) g sin(theta);
    else it slides with a = g (sin - mu cos)."""
    mu = 0.1
    theta = math.atan(ratio * mu)
    x, acc = run_incline(theta, mu, False)
    a = (2 / 3) * G * math.sin(theta) if expect == "roll" else G * (math.sin(theta) - mu * math.cos(theta))
    assert acc == pytest.approx(a, rel=1e-3)


@pytest.mark.parametrize("ratio", [0.8, 1.2])
def test_incline_block(ratio):
    """A non-rotating block slides iff tan(theta) > mu, a = g (sin - mu cos)."""
    mu = 0.3
    theta = math.atan(ratio * mu)
    x, acc = run_incline(theta, mu, True)
    if ratio < 1:
        # sticks: only the elastic shear deflection m g sin / k_s
        assert abs(x) < 2 * M * G * math.sin(theta) / KN
        assert abs(acc) < 1e-6
    else:
        a = G * (math.sin(theta) - mu * math.cos(theta))
        assert acc == pytest.approx(a, rel=1e-3)
