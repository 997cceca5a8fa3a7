"""derivlab.Design: weights against exact rational least squares and scipy's savgol_coeffs,
and the theory the design reports (noise gain, CRB, delay, bias)."""
from fractions import Fraction
from math import factorial

import numpy as np
import pytest
from scipy.signal import savgol_coeffs

import derivlab


def exact_weights(n, order, deriv, pos):
    """h^T = c^T (V^T V)^-1 V^T in exact rational arithmetic, samples at 0..n (ts = 1),
    evaluated at sample position `pos` (a Fraction): eq. (5), (6), (12)."""
    m = order + 1
    v = [[Fraction(k) ** i for i in range(m)] for k in range(n + 1)]
    normal = [[sum(v[k][a] * v[k][b] for k in range(n + 1)) for b in range(m)] for a in range(m)]
    c = [Fraction(0)] * m
    for i in range(deriv, m):
        c[i] = Fraction(factorial(i), factorial(i - deriv)) * pos ** (i - deriv)
    # Solve normal * z = c (Gauss-Jordan, exact); then h_k = sum_i z_i v[k][i].
    a = [row[:] + [c[r]] for r, row in enumerate(normal)]
    for col in range(m):
        piv = next(r for r in range(col, m) if a[r][col] != 0)
        a[col], a[piv] = a[piv], a[col]
        p = a[col][col]
        a[col] = [x / p for x in a[col]]
        for r in range(m):
            if r != col and a[r][col] != 0:
                f = a[r][col]
                a[r] = [x - f * y for x, y in zip(a[r], a[col])]
    z = [a[r][m] for r in range(m)]
    return [sum(z[i] * v[k][i] for i in range(m)) for k in range(n + 1)]


SMALL = [(n, order, deriv) for n in (2, 3, 6, 11) for order in range(0, 5)
         for deriv in range(0, order + 1) if n >= order]


@pytest.mark.parametrize("n,order,deriv", SMALL)
@pytest.mark.parametrize("at", ["end", "center", "oldest+1"])
def test_weights_equal_exact_rational_least_squares(n, order, deriv, at):
    ts = 1.0
    pos = {"end": Fraction(n), "center": Fraction(n, 2), "oldest+1": Fraction(1)}[at]
    at_arg = {"end": "end", "center": "center", "oldest+1": 1.0}[at]
    d = derivlab.Design(n=n, ts=ts, deriv=deriv, order=order, at=at_arg)
    exact = exact_weights(n, order, deriv, pos)
    scale = max(abs(float(x)) for x in exact)
    np.testing.assert_allclose(d.weights, [float(x) for x in exact], rtol=0, atol=1e-12 * scale)
    # eq. (7): the variance gain is the sum of the squared weights, exactly.
    assert d.noise_gain == pytest.approx(float(sum(x * x for x in exact)), rel=1e-11)


@pytest.mark.parametrize("ts", [1e-3, 0.25])
def test_weights_scale_with_ts_to_the_minus_deriv(ts):
    for deriv in range(0, 4):
        d1 = derivlab.Design(n=8, ts=1.0, deriv=deriv, order=3)
        dt = derivlab.Design(n=8, ts=ts, deriv=deriv, order=3)
        np.testing.assert_allclose(dt.weights, d1.weights / ts ** deriv, rtol=1e-10)


# scipy is a peer, not the truth (the exact rational test above is): its least squares loses
# digits as n and M grow (measured here, relative to the largest weight: 4e-13 at n = 50, M = 2;
# 1e-9 at n = 50, M = 4; 7e-8 at n = 250, M = 4), so the tolerance grows with both.
def scipy_tolerance(n, order):
    return 1e-10 if order <= 2 else (1e-8 if n <= 50 else 1e-6)


GRID = [(n, order, deriv) for n in (4, 10, 25, 50, 250) for order in range(1, 5)
        for deriv in range(0, order + 1) if n >= order]


@pytest.mark.parametrize("n,order,deriv", GRID)
def test_weights_equal_scipy_savgol_coeffs(n, order, deriv):
    ts = 1e-3
    positions = {"end": n, 0.0: 0}
    if n % 2 == 0:
        positions["center"] = n // 2
    for at, pos in positions.items():
        d = derivlab.Design(n=n, ts=ts, deriv=deriv, order=order, at=at)
        # use="dot": oldest sample first, applied as a dot product with the window (use="conv"
        # reverses the order, and so flips the sign of odd derivatives of a symmetric design).
        ref = savgol_coeffs(n + 1, order, deriv=deriv, delta=ts, pos=pos, use="dot")
        scale = np.max(np.abs(ref))
        np.testing.assert_allclose(d.weights, ref, rtol=0, atol=scipy_tolerance(n, order) * scale,
                                   err_msg=f"at={at}")


@pytest.mark.parametrize("n,order,deriv", [(20, 1, 1), (40, 2, 1), (40, 2, 2), (60, 3, 1)])
def test_theory(n, order, deriv):
    ts = 0.01
    d = derivlab.Design(n=n, ts=ts, deriv=deriv, order=order)
    w = d.weights
    assert d.noise_gain == pytest.approx(float(np.sum(w * w)), rel=1e-12)
    # Least squares is efficient under white Gaussian noise: the CRB (eq. (16)-(17), from the
    # Fisher information) equals the exact variance gain; eq. (28) approximates it.
    assert d.crb_gain == pytest.approx(d.noise_gain, rel=1e-9)
    assert d.noise_gain_approx == pytest.approx(d.noise_gain, rel=0.5)
    assert d.predicted_std(0.3) == pytest.approx(0.3 * np.sqrt(d.noise_gain), rel=1e-12)
    # Theorem 1: delay T/2 for M = j at the newest sample, none for M >= j+1.
    assert d.delay_s == pytest.approx(n * ts / 2 if order == deriv else 0.0, abs=1e-15)
    # Bias: for x(t) = t^(M+1)/(M+1)! the estimate minus the truth is bias_per_unit.
    t = np.arange(n + 1) * ts
    x = t ** (order + 1) / factorial(order + 1)
    truth = t[-1] ** (order + 1 - deriv) / factorial(order + 1 - deriv)
    assert float(w @ x) - truth == pytest.approx(d.bias_per_unit, rel=1e-6, abs=1e-12)


def test_defaults_and_attributes():
    d = derivlab.Design(n=10, ts=0.5, deriv=2)
    assert (d.n, d.ts, d.deriv, d.order, d.window_s, d.at) == (10, 0.5, 2, 2, 5.0, "end")
    assert d.weights.shape == (11,)
    assert derivlab.__version__.count(".") == 2


@pytest.mark.parametrize("kwargs,needle", [
    (dict(n=10, ts=0.01, deriv=2, order=1), "order"),
    (dict(n=10, ts=0.01, deriv=1, order=7), "order"),
    (dict(n=10, ts=0.0), "ts_s"),
    (dict(n=10, ts=float("nan")), "ts_s"),
    (dict(n=1, ts=0.01, order=3), "n"),
    (dict(n=10, ts=0.01, at=0.5), "at"),
    (dict(n=10, ts=0.01, at=-0.01), "at"),
    (dict(n=10, ts=0.01, at="middle"), "middle"),
])
def test_bad_design_raises_value_error_naming_the_field(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        derivlab.Design(**kwargs)


@pytest.mark.parametrize("n,order,deriv", [(4, 1, 1), (30, 2, 1), (250, 3, 1), (250, 2, 0), (1000, 2, 2)])
def test_filter_is_numpy_convolve_with_the_weights(n, order, deriv):
    rng = np.random.default_rng(n)
    y = 50.0 + np.sin(np.arange(4000) * 0.01) + 0.01 * rng.standard_normal(4000)
    d = derivlab.Design(n=n, ts=1e-3, deriv=deriv, order=order)
    taps = d.weights[::-1]
    ref = np.convolve(y, taps, "valid")
    scale = np.convolve(np.abs(y), np.abs(taps), "valid")  # the FIR's rounding scale
    for method in (None, "direct", "moments"):
        out = d.filter(y, method=method)
        assert out.shape == y.shape
        assert np.all(np.isnan(out[:n]))
        assert np.max(np.abs(out[n:] - ref) / scale) < 1e-10, method


def test_filter_refuses_an_unknown_method():
    with pytest.raises(ValueError, match="fast"):
        derivlab.Design(n=10, ts=1e-3).filter(np.zeros(20), method="fast")
