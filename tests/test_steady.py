"""Steady filling of the silo against exact results."""

import math

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular import Mixture, ParameterError, presets
from tests.test_mixture import linear_general

L = 100.0


@pytest.mark.parametrize("exact", [True, False])
def test_identical_species_keep_the_feed(exact):
    mix = Mixture.canonical(41, 41, 41, 41, x0=0.4, dx12=0.0)
    for f0 in (0.2, 0.5, 0.9):
        p = fg.steady_fill(mix, L, f0, exact=exact)
        np.testing.assert_allclose(p.phi1, f0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(p.R1 / p.R, f0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("build", [presets.case_a, presets.case_b, presets.case_c, presets.case_d])
@pytest.mark.parametrize("exact", [True, False])
def test_swapping_labels_mirrors_profiles(build, exact):
    mix = build()
    a = fg.steady_fill(mix, L, 0.3, exact=exact)
    b = fg.steady_fill(mix.swapped(), L, 0.7, exact=exact)
    np.testing.assert_allclose(a.phi1, b.phi2, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.phi2, b.phi1, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.R1, b.R2, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-10)


@pytest.mark.parametrize("build", [presets.case_b, presets.case_c, presets.complete_segregation])
def test_R_is_w_x_over_v(build):
    p = fg.steady_fill(build(), L, 0.5, flux=2.5)
    np.testing.assert_allclose(p.R, 2.5 / L * p.x / 1.0, rtol=1e-15)
    np.testing.assert_allclose(p.R1 + p.R2, p.R, rtol=1e-14)


@pytest.mark.parametrize("build", [presets.case_a, presets.case_b, presets.case_c,
                                   presets.case_d, presets.complete_segregation])
def test_exact_profile_satisfies_the_steady_balance(build):
    """Gamma_a = -w phi_a from Mixture.exchange, and v dR_1/dx = w phi_1 (eqs. phi, dot_R)."""
    mix = build()
    p = fg.steady_fill(mix, L, 0.5, x=np.linspace(2.0, L, 4001))
    G1, G2 = mix.exchange(p.theta, p.phi1, p.R1, p.R2)
    np.testing.assert_allclose(G1, -p.w * p.phi1, rtol=0, atol=1e-13)
    np.testing.assert_allclose(G2, -p.w * p.phi2, rtol=0, atol=1e-13)
    # in integral form, v (R_1(x) - R_1(x_0)) = w int_x0^x phi_1: Simpson on 4001 points
    from scipy.integrate import cumulative_simpson
    integral = cumulative_simpson(p.phi1, x=p.x, initial=0.0)
    np.testing.assert_allclose(mix.v * (p.R1 - p.R1[0]), p.w * integral, rtol=0,
                               atol=1e-9 * p.w * L)


def test_leading_order_equals_eq_phii_with_constant_psi():
    """phi_1 = (1 + xi_12 R_2/(x_1 R_1 + x_2 R_2)) R_1/R and eq. theta, case C."""
    mix = presets.case_c()
    p = fg.steady_fill(mix, L, 0.5, exact=False)
    x1, x2 = mix.x1(p.theta), mix.x2(p.theta)
    xi = mix.gamma * mix.psi12(p.phi1) + mix.dx12
    phii = (1 + xi * p.R2 / (x1 * p.R1 + x2 * p.R2)) * p.R1 / p.R
    np.testing.assert_allclose(p.phi1, phii, rtol=1e-13)
    theta_eq = mix.theta1(p.phi2) * p.R1 / p.R + mix.theta2(p.phi1) * p.R2 / p.R
    np.testing.assert_allclose(p.theta, theta_eq, rtol=1e-13)


def test_leading_order_depends_on_x_over_L_only():
    mix = presets.case_b()
    a = fg.steady_fill(mix, 100.0, 0.5, exact=False)
    b = fg.steady_fill(mix, 250.0, 0.5, x=a.x * 2.5, exact=False)
    np.testing.assert_allclose(a.phi1, b.phi1, rtol=1e-9)


@pytest.mark.parametrize("build", [presets.case_b, presets.case_c])
def test_general_form_steady_equals_canonical(build):
    mix = build()
    x = np.linspace(5, L, 40)
    for exact in (True, False):
        a = fg.steady_fill(mix, L, 0.4, x=x, exact=exact)
        b = fg.steady_fill(linear_general(mix), L, 0.4, x=x, exact=exact)
        np.testing.assert_allclose(a.phi1, b.phi1, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-9)


def test_minimal_model_closed_form():
    m = 0.35
    mix = Mixture.minimal(44.0, 41.0, 46.0, 39.0, m=m)  # psi = 5 deg constant
    np.testing.assert_allclose(mix.psi12(np.linspace(0, 1, 5)), math.radians(5.0), atol=1e-15)
    eta = math.radians(5.0) / m
    assert fg.power_law_exponent(mix) == pytest.approx(eta, rel=1e-12)
    x = L * np.logspace(-8, 0, 200)
    p = fg.steady_fill(mix, L, 0.6, x=x, exact=False)
    f, phi1 = fg.minimal_model_profile(x, L, 0.6, eta)
    np.testing.assert_allclose(p.f, f, rtol=1e-9)
    np.testing.assert_allclose(p.phi1, phi1, rtol=1e-9)


def test_case_b_eta():
    assert fg.power_law_exponent(presets.case_b()) == pytest.approx(0.150, abs=5e-4)
    assert fg.power_law_exponent(presets.case_c()) == pytest.approx(0.29, abs=5e-3)


@pytest.mark.parametrize("build", [presets.case_b, presets.case_c])
def test_power_law_at_the_bottom(build):
    """Local exponent -> eta within 1% where f < 1e-3, and phi_1/f -> 1 + xi_12/x_2 (eq. fit)."""
    mix = build()
    eta = fg.power_law_exponent(mix)
    p = fg.steady_fill(mix, L, 0.5, x=L * np.logspace(-30, 0, 3001), exact=False)
    small = p.f < 1e-3
    assert small.sum() > 100  # the asymptote is reached only far below x = 1e-2 L
    local = fg.local_exponent(p)
    assert np.all(np.abs(local[small] / eta - 1) < 0.01)
    t22 = mix.angles[1]
    xi = mix.gamma * mix.psi12(0.0) + (mix.x1(t22) - mix.x2(t22))
    ratio = 1 + xi / mix.x2(t22)
    assert abs(p.phi1[0] / p.f[0] / ratio - 1) < 1e-3
    # a fit over the bottom of a real silo gives an effective exponent below eta
    eta_eff, _ = fg.fit_power_law(fg.steady_fill(mix, L, 0.5, exact=False), x_max=0.1 * L)
    assert 0.5 * eta < eta_eff < eta


def test_case_b_continuous_segregation():
    """phi_r(L) > phi_m(L) with equal feed; phi_r falls slowly along the slope."""
    p = fg.steady_fill(presets.case_b(), L, 0.5)
    assert p.phi1[-1] > p.phi2[-1]
    assert np.all(np.diff(p.phi1) > 0)  # phi_r grows towards the pour point
    # no sudden fall at L/2: the largest drop over 1% of the slope is small
    assert np.max(np.diff(p.phi1[p.x > 0.05 * L])) < 0.01
    # continuous, not complete: both species present down to x = 0.01 L
    lower = p.x >= 0.01 * L
    assert p.phi1[lower].min() > 0.1 and p.phi2[lower].min() > 0.1


def test_bad_input():
    mix = presets.case_b()
    with pytest.raises(ParameterError, match=r"^feed_fraction = 1.5"):
        fg.steady_fill(mix, L, 1.5)
    with pytest.raises(ParameterError, match=r"^length = -1"):
        fg.steady_fill(mix, -1, 0.5)
    with pytest.raises(ParameterError, match=r"^x = "):
        fg.steady_fill(mix, L, 0.5, x=[1.0, 200.0])


def test_power_law_when_species_2_vanishes_at_the_wall():
    """Case D (xi_12 < 0): R_2/R -> 0 at the wall and ln(R_1/R_2) has slope eta < 0 there."""
    mix = presets.case_d()
    eta = fg.power_law_exponent(mix)
    assert eta < 0
    p = fg.steady_fill(mix, L, 0.5, x=L * np.logspace(-40, 0, 2001), exact=False)
    assert p.R2[0] / p.R[0] < 1e-3
    slope = np.gradient(np.log(p.R1 / p.R2), np.log(p.x))
    deep = p.R2 / p.R < 1e-3
    assert np.all(np.abs(slope[deep] / eta - 1) < 0.01)
