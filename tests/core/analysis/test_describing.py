"""Closed-form describing functions against python-control's numeric ones and physics."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from core.analysis import DescribingFunctionError, HardCompensationOffset, SoftCompensationOffset

B_L, B_U = -1.20, 1.05  # nominal dead-zone edges, V
C = B_L - B_U


def numeric_n(nl, amplitudes, num_points=20001):
    """python-control's numeric first harmonic of the static map (closed form bypassed)."""
    df = ct.describing_function(nl, amplitudes, num_points=num_points, try_method=False)
    return np.asarray(df)


def residue(theta_deg, theta_p, theta_hat, band=None):
    """-(spring + compensation), built from the physics, in the DF sign convention."""
    spring = np.where(theta_deg > theta_p, -B_U, -B_L)
    if band is None:
        comp = np.where(theta_deg > theta_hat, B_U, B_L)
    else:
        lo, hi = band
        comp = np.interp(theta_deg, [lo, hi], [B_L, B_U])
    return -(spring + comp)


@pytest.mark.parametrize("offset", [0.5, -0.5, 0.25, -1.0])
@pytest.mark.parametrize("centre", ["true", "estimate"])
def test_hard_closed_form_matches_numeric(offset, centre):
    nl = HardCompensationOffset(B_L, B_U, offset, centre)
    amps = abs(offset) * np.logspace(-1.5, 1.0, 14)  # both regions, up to 10 |OF|
    closed = nl.gain(amps)
    numeric = numeric_n(nl, amps)
    # a1 = 0 (static, single-valued map): what remains is the rectangle rule's error at
    # the pulse's two edges, at most |c|·dθ/π per edge and period half
    dtheta = 2 * math.pi / 20001
    assert np.all(np.abs(numeric.imag) * amps <= 4 * abs(C) * dtheta / math.pi)
    np.testing.assert_allclose(numeric.real, closed, rtol=0.01)
    # python-control uses the closed form when allowed to
    np.testing.assert_allclose(ct.describing_function(nl, amps).real, closed, rtol=1e-12)


def test_hard_regions_against_textbook_limits():
    of = 0.5
    nl = HardCompensationOffset(B_L, B_U, of)
    small = np.array([0.01, 0.1, 0.5])
    # A <= |OF|: a half-wave relay of height |c|: b1 = 2|c|/pi
    np.testing.assert_allclose(nl.gain(small), 2 * abs(C) / (math.pi * small), rtol=1e-12)
    # A >> |OF|: 1 - cos(phi_F) ~ OF^2 / (2 A^2)
    big = np.array([50.0, 200.0])
    np.testing.assert_allclose(nl.gain(big), abs(C) * of**2 / (math.pi * big**3), rtol=1e-3)
    assert np.all(np.diff(nl.gain(np.logspace(-3, 2, 200))) < 0)  # monotone decreasing
    est = HardCompensationOffset(B_L, B_U, of, "estimate")
    np.testing.assert_allclose(est.gain(small), -nl.gain(small))


@pytest.mark.parametrize(("theta_p", "theta_hat"), [(17.5, 18.0), (17.5, 17.0)])
def test_hard_static_map_is_the_physical_residue(theta_p, theta_hat):
    theta = np.linspace(15.0, 20.0, 2001) + 1.234e-4  # avoid landing on an edge
    expected = residue(theta, theta_p, theta_hat)
    true_c = HardCompensationOffset(B_L, B_U, theta_hat - theta_p, "true")
    est_c = HardCompensationOffset(B_L, B_U, theta_hat - theta_p, "estimate")
    np.testing.assert_allclose(true_c.output_v(theta - theta_p), expected, atol=1e-12)
    np.testing.assert_allclose(est_c.output_v(theta - theta_hat), expected, atol=1e-12)
    assert [true_c(x) for x in theta[:50] - theta_p] == list(true_c.output_v(theta[:50] - theta_p))


@pytest.mark.parametrize(
    ("offset", "half_width"), [(0.5, 1.0), (-0.5, 1.0), (0.0, 0.8), (0.3, 0.4), (-0.1, 2.0)]
)
def test_soft_closed_form_matches_numeric_in_all_regions(offset, half_width):
    nl = SoftCompensationOffset.from_offset(B_L, B_U, offset, half_width)
    near, far = sorted([-nl.band_low_deg, nl.band_high_deg])
    amps = np.concatenate(
        [
            np.linspace(0.05, 1.0, 4) * near,  # region 1
            near + np.linspace(0.1, 0.9, 4) * (far - near),  # region 2
            far * np.array([1.05, 1.5, 3.0, 10.0]),  # region 3
        ]
    )
    closed = nl.gain(amps)
    numeric = numeric_n(nl, amps, num_points=4001)
    np.testing.assert_allclose(numeric.real, closed, rtol=0.01)
    assert np.all(closed > 0)
    # region 1 formula of Appendix B (correct there): -2c/(pi A) - k
    k = nl.slope_v_per_deg
    np.testing.assert_allclose(closed[:4], -2 * C / (math.pi * amps[:4]) - k, rtol=1e-12)


def test_soft_static_map_is_the_physical_residue():
    theta_p, theta_hat, w = 17.5, 18.0, 1.0
    nl = SoftCompensationOffset.from_offset(B_L, B_U, theta_hat - theta_p, w)
    theta = np.linspace(15.0, 21.0, 3001) + 1.234e-4
    expected = residue(theta, theta_p, theta_hat, band=(theta_hat - w, theta_hat + w))
    np.testing.assert_allclose(nl.output_v(theta - theta_p), expected, atol=1e-12)
    assert nl.slope_v_per_deg == pytest.approx((B_U - B_L) / (2 * w))


def test_soft_is_continuous_and_symmetric_in_the_offset_sign():
    a = SoftCompensationOffset.from_offset(B_L, B_U, 0.4, 1.0)
    b = SoftCompensationOffset.from_offset(B_L, B_U, -0.4, 1.0)
    amps = np.logspace(-2, 1.5, 500)
    np.testing.assert_allclose(a.gain(amps), b.gain(amps), rtol=1e-12)
    for edge in (0.6, 1.4):  # region boundaries
        lo, hi = a.gain(np.array([edge * (1 - 1e-9), edge * (1 + 1e-9)]))
        assert lo == pytest.approx(hi, rel=1e-6)


def test_soft_zero_offset_is_odd():
    nl = SoftCompensationOffset.from_offset(B_L, B_U, 0.0, 0.8)
    x = np.linspace(-1.0, 1.0, 401) + 1e-4
    np.testing.assert_allclose(nl.output_v(-x), -nl.output_v(x), atol=1e-12)


def test_thesis_appendix_b_middle_region_formula_is_a_slip():
    """Appendix B's middle-region N misses the numeric first harmonic by far."""
    nl = SoftCompensationOffset.from_offset(B_L, B_U, -0.5, 1.0)  # |l| = 0.5, u = 1.5
    k = nl.slope_v_per_deg
    amps = np.array([0.6, 1.0, 1.4])
    phi_l = np.arcsin(0.5 / amps)
    printed = -2 * C / (math.pi * amps) - k / 2 * phi_l + k / (2 * math.pi) * np.sin(2 * phi_l)
    numeric = numeric_n(nl, amps, num_points=4001).real
    np.testing.assert_allclose(nl.gain(amps), numeric, rtol=0.01)
    assert np.all(np.abs(printed / numeric - 1) > 0.2)


def test_bad_parameters_are_refused():
    with pytest.raises(DescribingFunctionError, match="b_l_v"):
        HardCompensationOffset(1.0, -1.0, 0.5)
    with pytest.raises(DescribingFunctionError, match="offset_deg"):
        HardCompensationOffset(B_L, B_U, 0.0)
    with pytest.raises(DescribingFunctionError, match="centre"):
        HardCompensationOffset(B_L, B_U, 0.5, "middle")  # type: ignore[arg-type]
    with pytest.raises(DescribingFunctionError, match="offset_deg"):
        SoftCompensationOffset.from_offset(B_L, B_U, 1.5, 1.0)
    with pytest.raises(DescribingFunctionError, match="band_low_deg"):
        SoftCompensationOffset(B_L, B_U, 0.2, 1.0)
    with pytest.raises(DescribingFunctionError, match="amplitude_deg"):
        HardCompensationOffset(B_L, B_U, 0.5).gain([0.1, -1.0])
    assert issubclass(DescribingFunctionError, ValueError)
