"""Measurement circles: lens areas and porosity of regular packings."""
import math

import numpy as np
import pytest

from pjreport_dem.engine import MeasurementCircle, Simulation, lens_area


def test_lens_area_limits_and_symmetry():
    assert lens_area(1.0, 1.0, 2.0) == 0.0
    assert lens_area(1.0, 0.5, 0.3) == pytest.approx(math.pi * 0.25)
    # equal circles at d: 2 r^2 acos(d/2r) - (d/2) sqrt(4 r^2 - d^2)
    d = 0.7
    exact = 2 * math.acos(d / 2) - d / 2 * math.sqrt(4 - d * d)
    assert lens_area(1.0, 1.0, d) == pytest.approx(exact, rel=1e-13)
    # small circle with its centre past the chord (d1 < 0 branch, atan2)
    assert lens_area(2.0, 0.5, 1.8) == pytest.approx(lens_area(0.5, 2.0, 1.8), rel=1e-13)
    # monotone in d
    a = lens_area(2.0, 0.5, np.linspace(1.4, 2.6, 50))
    assert np.all(np.diff(a) <= 0)


def _sim_with(x, y, r):
    sim = Simulation(kn=1e6, ks=1e6, mu=0.5, dt=1e-6, gravity=(0, 0))
    sim.add_discs(x, y, r, 1000.0)
    sim.run(1)
    return sim


@pytest.mark.parametrize("kind,expected", [("hex", 1 - math.pi / (2 * math.sqrt(3))),
                                           ("square", 1 - math.pi / 4)])
def test_regular_packing_porosity(kind, expected):
    r, n = 1.0, 120
    if kind == "square":
        i, j = np.meshgrid(np.arange(n), np.arange(n))
        x, y = 2 * r * i.ravel(), 2 * r * j.ravel()
    else:
        i, j = np.meshgrid(np.arange(n), np.arange(int(n * 1.2)))
        x = (2 * i + (j % 2)).ravel() * r
        y = (j * math.sqrt(3)).ravel() * r
    sim = _sim_with(x, y, np.full(x.size, r))
    c = MeasurementCircle(float(np.median(x)) + 0.37, float(np.median(y)) + 0.21, 50.0 * r)
    res = sim.measure(c)
    assert expected == pytest.approx({"hex": 0.0931, "square": 0.2146}[kind], abs=5e-5)
    assert abs(res["porosity"] - expected) < 1e-3


def test_overlap_correction():
    """Two overlapping discs fully inside: material area = union area."""
    sim = _sim_with([0.0, 1.5], [0.0, 0.0], [1.0, 1.0])
    res = sim.measure(MeasurementCircle(0.75, 0.0, 10.0))
    union = 2 * math.pi - lens_area(1.0, 1.0, 1.5)
    assert res["porosity"] == pytest.approx(1 - union / (math.pi * 100), rel=1e-9)
    assert res["coordination"] == 1.0
