"""E50, peak/residual, Mohr-Coulomb and loading patterns on synthetic data with known answers."""
import math

import numpy as np
import pytest

from pjreport_dem.calibration import biaxial as B


def hyperbolic_curve(e_i=120e6, q_ult=800e3, n=4001, eps_max=0.05):
    """Kondner hyperbola q = eps / (1/E_i + eps/q_ult), then a drop to a plateau."""
    eps = np.linspace(0.0, eps_max, n)
    q = eps / (1.0 / e_i + eps / q_ult)
    return eps, q


def test_e50_on_linear_then_flat_curve():
    # q = E eps up to q_peak: E50 = E exactly
    eps = np.linspace(0, 0.03, 301)
    q = np.minimum(70e6 * eps, 700e3)
    assert B.e50(eps, q) == pytest.approx(70e6, rel=1e-9)


def test_e50_on_hyperbola_matches_closed_form():
    eps, q = hyperbolic_curve()
    q_peak = q.max()
    # invert the hyperbola at q_peak / 2: eps50 = 1 / (E_i (2 / q_peak - 1 / q_ult))
    eps50 = 1.0 / (120e6 * (2.0 / q_peak - 1.0 / 800e3))
    assert B.e50(eps, q) == pytest.approx(0.5 * q_peak / eps50, rel=1e-4)


def test_e50_uses_first_crossing_and_start_offsets():
    eps = np.array([0.0, 0.001, 0.002, 0.003, 0.004, 0.005])
    q = np.array([10e3, 60e3, 110e3, 210e3, 150e3, 90e3])   # q0 = 10 kPa offset
    # relative q: 0, 50, 100, 200, ...; half peak = 100 kPa reached at eps = 0.002
    assert B.e50(eps, q) == pytest.approx(100e3 / 0.002)


def test_peak_and_residual():
    eps = np.linspace(0, 0.10, 1001)
    q = np.where(eps < 0.02, 500e3 * eps / 0.02, 500e3 - 200e3 * np.minimum((eps - 0.02) / 0.03, 1))
    q_peak, eps_peak, q_res = B.peak_and_residual(eps, q, window=0.01)
    assert q_peak == pytest.approx(500e3)
    assert eps_peak == pytest.approx(0.02, abs=1e-4)
    assert q_res == pytest.approx(300e3)


@pytest.mark.parametrize("phi, c", [(38.0, 0.0), (30.0, 20e3)])
def test_mohr_coulomb_fit_on_known_circles(phi, c):
    sp = math.sin(math.radians(phi))
    s3 = np.array([100e3, 150e3, 200e3, 250e3, 400e3])
    # failure: t = c cos(phi) + s sin(phi) with s = s3 + t -> t = (c cos + s3 sin) / (1 - sin)
    t = (c * math.cos(math.radians(phi)) + s3 * sp) / (1.0 - sp)
    s1 = s3 + 2 * t
    fit = B.mohr_coulomb_fit(s3, s1, cohesionless=(c == 0.0))
    assert fit["phi_deg"] == pytest.approx(phi, abs=1e-9)
    assert fit["cohesion"] == pytest.approx(c, abs=1e-6)
    if c == 0.0:
        assert fit["per_circle_phi_deg"] == pytest.approx([phi] * 5)


def test_mohr_coulomb_cohesionless_fit_of_noisy_circles_is_least_squares():
    s3 = np.array([100e3, 200e3, 400e3])
    s1 = np.array([420e3, 830e3, 1700e3])
    fit = B.mohr_coulomb_fit(s3, s1)
    s, t = (s1 + s3) / 2, (s1 - s3) / 2
    assert math.sin(math.radians(fit["phi_deg"])) == pytest.approx(np.dot(s, t) / np.dot(s, s))


@pytest.mark.parametrize("pattern", B.LOADING_PATTERNS)
def test_loading_patterns_start_at_zero_reach_target_and_hold(pattern):
    v = [B.loading_velocity(pattern, k, 10000, 0.01) for k in (0, 5000, 10000, 20000)]
    assert v[0] == pytest.approx(0.0)
    assert v[2] == pytest.approx(0.01) and v[3] == pytest.approx(0.01)
    expected_mid = {"constant": 0.5, "decreased": math.sqrt(0.5), "increased": 0.25, "varying": 0.5}
    assert v[1] == pytest.approx(0.01 * expected_mid[pattern])


def test_varying_pattern_acceleration_is_table5_form():
    # a = A_a (1 + sin(2 pi s - pi/2)): zero at both ends, maximum at mid-ramp
    n, vt = 10000, 1.0
    v = np.array([B.loading_velocity("varying", k, n, vt) for k in range(n + 1)])
    a = np.diff(v)
    assert a[0] == pytest.approx(0.0, abs=1e-7) and a[-1] == pytest.approx(0.0, abs=1e-7)
    assert int(np.argmax(a)) == pytest.approx(n // 2, abs=1)
    with pytest.raises(ValueError):
        B.loading_velocity("sawtooth", 1, 10, 1.0)


def test_inertial_number():
    # 0.2 /s, d = 9 mm, rho = 2000 kg/m3, p = 100 kPa
    assert B.inertial_number(0.2, 0.009, 2000.0, 100e3) == pytest.approx(0.2 * 0.009 * math.sqrt(0.02))


def test_strain_rate_for_inertial_number_inverts_it():
    rate = B.strain_rate_for_inertial_number(1.3e-4, 0.009, 2000.0, 100e3)
    assert B.inertial_number(rate, 0.009, 2000.0, 100e3) == pytest.approx(1.3e-4)
    # same I: the rate grows as sqrt(sigma3)
    assert B.strain_rate_for_inertial_number(1.3e-4, 0.009, 2000.0, 400e3) == pytest.approx(2 * rate)
