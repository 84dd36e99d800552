"""Servo walls and the measured stress of a hydrostatically loaded square packing."""
import math

import numpy as np
import pytest

from pjreport_dem.engine import MeasurementCircle, Simulation

R, RHO, KN = 1e-3, 2650.0, 1e8
SIGMA = 1e5          # target stress [Pa]
VMAX = 0.05          # servo speed cap [m/s]


def square_box(nx=16, ny=14):
    """Square packing of touching equal discs in a box of 4 servo walls that just
    touch it: under hydrostatic load every contact carries 2 R sigma, so the local
    stress everywhere equals the wall stress.  (A hex packing in a box is not uniform:
    its shifted rows leave gaps at the side walls.)"""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    xs = (R + 2 * R * i).ravel()
    ys = (R + 2 * R * j).ravel()
    W = 2 * R * nx
    H = 2 * R * ny
    m = RHO * math.pi * R * R
    dt = 0.05 * math.pi * math.sqrt(m / 2 / KN)
    sim = Simulation(kn=KN, ks=KN / 2, mu=0.5, dt=dt, gravity=(0, 0), local_damping=0.7)
    sim.add_discs(xs, ys, R, RHO)
    e = 5 * R
    # frictionless walls: otherwise wall friction carries part of the load (silo effect)
    kw = dict(kind="servo", target_stress=SIGMA, vmax=VMAX, gain=0.5, mu=0.0)
    sim.add_wall((-e, 0), (W + e, 0), length_walls=(1, 3), **kw)      # 0 bottom, normal +y
    sim.add_wall((W, -e), (W, H + e), length_walls=(2, 0), **kw)      # 1 right,  normal -x
    sim.add_wall((W + e, H), (-e, H), length_walls=(1, 3), **kw)      # 2 top,    normal -y
    sim.add_wall((0, H + e), (0, -e), length_walls=(2, 0), **kw)      # 3 left,   normal +x
    return sim, W, H


@pytest.fixture(scope="module")
def loaded():
    sim, W, H = square_box()
    speeds = []
    for _ in range(40):
        sim.run(500)
        speeds.append(max(np.hypot(*sim.wall_velocity(w)) for w in range(4)))
    return sim, W, H, speeds


def test_servo_reaches_target_and_respects_cap(loaded):
    sim, W, H, speeds = loaded
    for w in range(4):
        assert abs(sim.wall_stress(w) / SIGMA - 1) < 5e-4
        assert sim.wall_max_speed_seen(w) <= VMAX * (1 + 1e-12)
    assert max(speeds) <= VMAX * (1 + 1e-12)
    # the cap was actually active while the walls closed in
    assert max(sim.wall_max_speed_seen(w) for w in range(4)) == pytest.approx(VMAX)


def test_hydrostatic_packing_measured_stress(loaded):
    sim, W, H, _ = loaded
    p0, _ = sim.wall_points(3)
    p1, _ = sim.wall_points(1)
    b0, _ = sim.wall_points(0)
    t0, _ = sim.wall_points(2)
    xc, yc = 0.5 * (p0[0] + p1[0]), 0.5 * (b0[1] + t0[1])
    res = sim.measure(MeasurementCircle(xc, yc, 0.3 * min(W, H)))
    s = res["stress"]
    assert s[0, 0] == pytest.approx(SIGMA, rel=0.01)      # compression positive
    assert s[1, 1] == pytest.approx(SIGMA, rel=0.01)
    assert abs(s[0, 1]) < 0.01 * SIGMA
    assert res["coordination"] == pytest.approx(4.0, abs=1e-12)
    assert abs(res["porosity"] - (1 - math.pi / 4)) < 2e-3
