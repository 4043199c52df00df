"""Order of accuracy of the clamped-free fourth difference (measured as slopes)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import slope
from scipy import sparse

from bundling_pde.model.operators import cell_centres, clamped_free_operators

BETA1 = 1.8751040687119611  # first clamped-free beam root, lambda_1 = BETA1**4
GRIDS = [32, 64, 128, 256]


def beam_mode(s):
    """First clamped-free mode: satisfies u(0)=u'(0)=0, u''(1)=u'''(1)=0."""
    b = BETA1
    sig = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
    return np.cosh(b * s) - np.cos(b * s) - sig * (np.sinh(b * s) - np.sin(b * s))


def grid(n):
    return cell_centres(n)


def test_truncation_error_second_order_in_every_row():
    """Local error max over all rows (boundary rows included) falls like h^2."""
    errors = []
    for n in GRIDS:
        s = grid(n)
        op = clamped_free_operators(n)
        te = op.fourth_derivative(beam_mode(s), 0.0) - BETA1**4 * beam_mode(s)
        errors.append(np.abs(te).max())
    assert slope(GRIDS, errors) < -1.9


def test_solution_error_second_order():
    """Solving D u = f for the manufactured beam mode converges at second order."""
    errors = []
    for n in GRIDS:
        s = grid(n)
        op = clamped_free_operators(n)
        u = np.linalg.solve(op.d4.toarray(), BETA1**4 * beam_mode(s))
        errors.append(np.abs(u - beam_mode(s)).max())
    assert slope(GRIDS, errors) < -1.9
    assert errors[-1] < 1e-5


def test_quartic_reproduced_and_tip_extrapolated():
    """x1 = s^4/16 - s^3/4 + 3 s^2/8 solves d4 x = 3/2 with the four end conditions:
    the quintic ghost closure reproduces it to round-off, with x(1) = 3/16."""
    n = 40
    s = grid(n)
    op = clamped_free_operators(n)
    exact = s**4 / 16 - s**3 / 4 + 3 * s**2 / 8
    x = np.linalg.solve(op.d4.toarray(), np.full(n, 1.5))
    np.testing.assert_allclose(x, exact, atol=1e-10)
    assert op.tip_value(x) == pytest.approx(3 / 16, abs=1e-10)


def test_clamped_value_and_second_difference():
    """A constant equal to the clamped value has zero derivatives; d2 is 2nd order."""
    errors = []
    for n in GRIDS:
        s = grid(n)
        op = clamped_free_operators(n)
        assert np.abs(op.fourth_derivative(np.full(n, 0.7), 0.7)).max() < 1e-4
        u = beam_mode(s) + 0.3
        b = BETA1
        sig = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
        exact = b**2 * (
            np.cosh(b * s) + np.cos(b * s) - sig * (np.sinh(b * s) + np.sin(b * s))
        )
        errors.append(np.abs(op.second_derivative(u, 0.3) - exact).max())
    assert slope(GRIDS, errors) < -1.9


def test_spectrum_real_positive_and_converging():
    """Eigenvalues are real and positive; lambda_1 -> 1.8751^4 at second order."""
    errs = []
    for n in GRIDS[:3]:
        ev = np.linalg.eigvals(clamped_free_operators(n).d4.toarray())
        assert np.abs(ev.imag).max() < 1e-6 * np.abs(ev.real).max()
        assert ev.real.min() > 0
        errs.append(abs(np.sort(ev.real)[0] - BETA1**4))
    assert slope(GRIDS[:3], errs) < -1.9


def test_bad_grid_size():
    with pytest.raises(ValueError, match="grid_points"):
        clamped_free_operators(4)


@pytest.mark.parametrize("n", [8, 9, 33, 128])
def test_sparse_construction_equals_dense_reference(n):
    """The sparse build gives exactly the matrices of the dense ghost extension."""
    from bundling_pde.model.operators import CLOSURE_POINTS, _ghost_weights

    h = 1.0 / n
    ext = np.zeros((n + 4, n))
    ext[2 : n + 2] = np.eye(n)
    idx, w = _ghost_weights(n, "clamped", CLOSURE_POINTS)
    ext[1, idx], ext[0, idx] = w[0, 1:], w[1, 1:]
    idx, w = _ghost_weights(n, "free", CLOSURE_POINTS)
    ext[n + 2, idx], ext[n + 3, idx] = w[0, 1:], w[1, 1:]
    s4 = sparse.diags(np.array([1.0, -4, 6, -4, 1]) / h**4, range(5), shape=(n, n + 4))
    s2 = sparse.diags(np.array([1.0, -2, 1]) / h**2, range(1, 4), shape=(n, n + 4))
    d4, d2 = np.asarray(s4 @ ext), np.asarray(s2 @ ext)
    d4[np.abs(d4) < 1e-12 * np.abs(d4).max()] = 0.0
    ops = clamped_free_operators(n)
    np.testing.assert_array_equal(ops.d4.toarray(), d4)
    np.testing.assert_array_equal(ops.d2.toarray(), d2)
    for k in range(7):  # bands: column k is the diagonal k - 3
        diag = np.diagonal(d4, k - 3)
        rows = np.arange(max(0, 3 - k), max(0, 3 - k) + len(diag))
        np.testing.assert_array_equal(ops.d4_bands[rows, k], diag)
