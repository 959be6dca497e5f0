"""B-spline basis against scipy's independent implementation, and the derivative-coefficient map."""

import numpy as np
import pytest
from scipy.interpolate import BSpline as ScipyBSpline

from motionopt.motion.spline import BSpline


@pytest.mark.parametrize("degree,n", [(1, 4), (2, 5), (3, 4), (3, 9), (3, 15), (4, 12)])
def test_basis_matches_scipy(degree, n):
    spline = BSpline(degree, n)
    coef = np.random.default_rng(degree * 100 + n).normal(size=n)
    ref = ScipyBSpline(spline.knots, coef, degree)
    s = np.linspace(0.0, 1.0, 257)
    for d in range(min(degree, 2) + 1):
        ours = spline.basis(s, d) @ coef
        theirs = ref.derivative(d)(s) if d else ref(s)
        scale = max(1.0, np.abs(theirs).max())
        assert np.abs(ours - theirs).max() <= 1e-11 * scale, f"derivative {d}"


def test_partition_of_unity_and_clamping():
    spline = BSpline(3, 9)
    s = np.linspace(0, 1, 101)
    B = spline.basis(s)
    assert np.allclose(B.sum(axis=1), 1.0, atol=1e-14)
    assert B.min() >= 0.0
    coef = np.arange(9.0) ** 2
    assert spline.basis([0.0]) @ coef == pytest.approx(coef[0])
    assert spline.basis([1.0]) @ coef == pytest.approx(coef[-1])


def test_derivative_coefficients_bound_the_derivative():
    """Convex hull: the derivative spline stays within its coefficients' range."""
    spline = BSpline(3, 9)
    coef = np.random.default_rng(1).normal(size=9)
    dcoef = spline.derivative_matrix(1) @ coef
    qs = spline.basis(np.linspace(0, 1, 2001), 1) @ coef
    assert qs.max() <= dcoef.max() + 1e-12 and qs.min() >= dcoef.min() - 1e-12
    # the derivative spline of degree p-1 on the inner knots reproduces the derivative exactly
    inner = ScipyBSpline(spline.knots[1:-1], dcoef, 2)
    s = np.linspace(0, 1, 101)
    assert np.allclose(inner(s), spline.basis(s, 1) @ coef, atol=1e-11)


def test_rejects_too_few_coefficients():
    with pytest.raises(ValueError, match="coefficients"):
        BSpline(3, 3)


def test_fit_reproduces_a_spline():
    spline = BSpline(3, 7)
    coef = np.random.default_rng(2).normal(size=7)
    s = np.linspace(0, 1, 50)
    assert np.allclose(spline.fit(s, spline.basis(s) @ coef), coef, atol=1e-10)
