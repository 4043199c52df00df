"""Tests of the analytical models of the conformation instabilities."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from bundling_pde.analysis.asymptotics import (
    bundling_instability_estimate,
    log_factor,
    small_bu_coefficient,
    small_bu_shape,
    small_bu_tip_values,
    small_bu_x1,
    small_bu_x1_polynomial,
    small_bu_y2,
    small_bu_y2_polynomial,
)
from bundling_pde.analysis.tip_model import (
    tip_model_bundling_number,
    tip_model_critical,
    tip_model_distance,
    tip_model_x,
    tip_stiffnesses,
)
from bundling_pde.analysis.toy_model import (
    TOY_MODEL_CRITICAL_B,
    TOY_MODEL_CRITICAL_DISTANCE,
    toy_model_rate,
    toy_model_steady_states,
    toy_model_trajectory,
)

EPS_VALUES = [(1e-3, 0.1), (1e-2, 0.3), (1e-4, 0.05)]

# polynomials printed in the paper for eps_a = 1e-3, eps_h = 0.1 (coefficients of s^k)
PAPER_X1 = [0, 0, 3 / 8, -1 / 4, 1 / 16]
PAPER_Y2 = [0, 0, 13 / 160, -3 / 80, 0, 0, 1 / 320, -1 / 1120, 1 / 8960]


def _fd_derivatives(func, s: np.ndarray, h: float = 1e-2):
    """Central finite differences of orders 1 to 4 of `func` (no polynomial used)."""
    f = {k: func(s + k * h) for k in range(-2, 3)}
    d1 = (f[1] - f[-1]) / (2 * h)
    d2 = (f[1] - 2 * f[0] + f[-1]) / h**2
    d3 = (f[2] - 2 * f[1] + 2 * f[-1] - f[-2]) / (2 * h**3)
    d4 = (f[2] - 4 * f[1] + 6 * f[0] - 4 * f[-1] + f[-2]) / h**4
    return d1, d2, d3, d4


@pytest.mark.parametrize("eps_a, eps_h", [(1e-3, 0.1), (1e-2, 0.1), (1e-4, 0.3)])
def test_small_bu_coefficient_is_the_pde_tip_slope(eps_a, eps_h):
    """The O(Bu) tip of the steady PDE is x(1) = c Bu / 8 with the coefficient c of
    the small-Bu problem (3/2 for the paper's values): Newton on the reduced pair."""
    from bundling_pde.model.ring import RingPDE
    from bundling_pde.model.scene import Scene
    from bundling_pde.numerics.newton import newton_steady_state

    bu = 1e-3
    eq = RingPDE(Scene.two_filaments(bu, eps_a=eps_a, eps_h=eps_h, repulsion=None))
    state, _ = newton_steady_state(eq, eq.get_initial_state(64))
    tip_x = eq.filament_positions(state)[0, 0, -1]  # last cell centre, s = 1 - h/2
    c = small_bu_coefficient(eps_a=eps_a, eps_h=eps_h)
    s_last = 1 - 0.5 / 64
    expected = bu * c / 24 * (s_last**4 - 4 * s_last**3 + 6 * s_last**2)
    assert tip_x == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("eps_a, eps_h", EPS_VALUES)
def test_x1_y2_ode_and_boundary_conditions(eps_a, eps_h):
    """x1'''' = c, y2'''' = 2 c x1, clamped at s = 0 and free at s = 1."""
    c = small_bu_coefficient(eps_a=eps_a, eps_h=eps_h)
    x1 = small_bu_x1_polynomial(eps_a=eps_a, eps_h=eps_h)
    y2 = small_bu_y2_polynomial(eps_a=eps_a, eps_h=eps_h)
    s = np.linspace(0, 1, 51)

    np.testing.assert_allclose(x1.deriv(4)(s), c, rtol=1e-12)
    np.testing.assert_allclose(y2.deriv(4)(s), 2 * c * x1(s), rtol=1e-12, atol=1e-14)
    for poly in (x1, y2):
        assert poly(0.0) == pytest.approx(0, abs=1e-14)
        assert poly.deriv(1)(0.0) == pytest.approx(0, abs=1e-14)
        assert poly.deriv(2)(1.0) == pytest.approx(0, abs=1e-13)
        assert poly.deriv(3)(1.0) == pytest.approx(0, abs=1e-13)
        assert poly(1.0) > 0  # deflection away from the base position


@pytest.mark.parametrize("eps_a, eps_h", EPS_VALUES)
def test_x1_y2_finite_differences(eps_a, eps_h):
    """Same ODE and boundary conditions checked on function values only."""
    c = small_bu_coefficient(eps_a=eps_a, eps_h=eps_h)
    opts = {"eps_a": eps_a, "eps_h": eps_h}

    def x1(s):
        return small_bu_x1(s, **opts)

    def y2(s):
        return small_bu_y2(s, **opts)

    s = np.linspace(0.1, 0.9, 9)
    np.testing.assert_allclose(_fd_derivatives(x1, s)[3], c, rtol=1e-5)
    # truncation error h^2 y2^(6) / 6 ~ 1e-4 c^2 / 6 for h = 1e-2
    np.testing.assert_allclose(_fd_derivatives(y2, s)[3], 2 * c * x1(s), atol=1e-4)

    for func in (x1, y2):
        assert func(np.array(0.0)) == pytest.approx(0, abs=1e-14)
        # truncation errors are O(h^2) = 1e-6 for h = 1e-3
        d1, _, _, _ = _fd_derivatives(func, np.array(0.0), h=1e-3)
        assert d1 == pytest.approx(0, abs=1e-5)
        _, d2, d3, _ = _fd_derivatives(func, np.array(1.0), h=1e-3)
        assert d2 == pytest.approx(0, abs=1e-5)
        assert d3 == pytest.approx(0, abs=1e-5)


def test_small_bu_paper_polynomials():
    """At the default parameters x1 and y2 are the paper's Eqs. (x1) and `ytip`."""
    np.testing.assert_allclose(small_bu_x1_polynomial().coef, PAPER_X1, atol=1e-15)
    y2 = small_bu_y2_polynomial()
    np.testing.assert_allclose(y2.coef, PAPER_Y2, rtol=1e-12, atol=1e-16)
    s = np.linspace(0, 1, 21)
    np.testing.assert_allclose(small_bu_y2(s), Polynomial(PAPER_Y2)(s), atol=1e-15)
    # the paper's polynomial satisfies d4 y2 = 3 x1 itself
    np.testing.assert_allclose(
        Polynomial(PAPER_Y2).deriv(4)(s), 3 * Polynomial(PAPER_X1)(s), atol=1e-14
    )


def test_small_bu_general_scaling():
    """x1 scales with c and y2 with c^2 (same shape for all eps_a, eps_h)."""
    s = np.linspace(0, 1, 11)
    x1_ref = small_bu_x1(s) / 1.5
    y2_ref = small_bu_y2(s) / 1.5**2
    for eps_a, eps_h in EPS_VALUES[1:]:
        c = small_bu_coefficient(eps_a=eps_a, eps_h=eps_h)
        np.testing.assert_allclose(small_bu_x1(s, eps_a=eps_a, eps_h=eps_h) / c, x1_ref)
        y2 = small_bu_y2(s, eps_a=eps_a, eps_h=eps_h)
        np.testing.assert_allclose(y2 / c**2, y2_ref)
        # closed form for general c
        y2_closed = c**2 * (
            s**8 / 20160 - s**7 / 2520 + s**6 / 720 - s**3 / 60 + 13 * s**2 / 360
        )
        np.testing.assert_allclose(y2, y2_closed, atol=1e-15)


def test_small_bu_tip_values():
    """Tip values quoted in the section on the continuous model."""
    assert small_bu_x1(1.0) == pytest.approx(3 / 16, rel=1e-13)
    assert small_bu_y2(1.0) == pytest.approx(413 / 8960, rel=1e-13)
    bu = 0.7
    x, y, x4, y4 = small_bu_tip_values(bu)
    assert x == pytest.approx(3 * bu / 16, rel=1e-13)
    assert y == pytest.approx(-0.5 + 413 * bu**2 / 8960, rel=1e-13)
    assert x4 == pytest.approx(1.5 * bu, rel=1e-13)
    assert y4 == pytest.approx(9 * bu**2 / 16, rel=1e-13)


def test_small_bu_shape_base_and_residual():
    """The shape is anchored at (0, -1/2) and solves the steady equation to O(Bu^3)."""
    x, y = small_bu_shape(0.5, np.array([0.0]))
    assert x[0] == 0 and y[0] == -0.5

    s = np.linspace(0.05, 1, 20)
    x1 = small_bu_x1_polynomial()
    y2 = small_bu_y2_polynomial()

    def residual(bu):
        x, y = small_bu_shape(bu, s)
        d = 2 * np.hypot(x, y)
        lam = log_factor(d)
        res_x = lam * bu * x1.deriv(4)(s) - 2 * bu / d**2 * (-y)
        res_y = lam * bu**2 * y2.deriv(4)(s) - 2 * bu / d**2 * x
        return np.max(np.abs(res_x)), np.max(np.abs(res_y))

    rx1, ry1 = residual(0.02)
    rx2, ry2 = residual(0.01)
    assert rx1 / rx2 == pytest.approx(8, rel=0.05)  # x residual is O(Bu^3)
    assert ry1 / ry2 == pytest.approx(16, rel=0.05)  # y residual is O(Bu^4)


@pytest.mark.parametrize("B", [0.05, 0.2, 0.4, 0.49, 0.5])
def test_toy_model_steady_states(B):
    """Steady states make the rate vanish and satisfy B = d sqrt(1 - d^2)."""
    states = toy_model_steady_states(B)
    assert len(states) == (1 if B == 0.5 else 2)
    for x, y, d in states:
        assert d == pytest.approx(2 * math.hypot(x, y), rel=1e-12)
        assert B == pytest.approx(d * math.sqrt(1 - d**2), rel=1e-12)
        vx, vy = toy_model_rate(x, y, B)
        assert abs(vx) < 1e-12 and abs(vy) < 1e-12
        assert x > 0 and -0.5 < y < 0
    if len(states) == 2:
        assert states[0][2] > TOY_MODEL_CRITICAL_DISTANCE > states[1][2]


def test_toy_model_critical_point():
    """A single steady state at B = 1/2 with d = 1/sqrt(2), none above."""
    assert TOY_MODEL_CRITICAL_B == 0.5
    ((x, y, d),) = toy_model_steady_states(TOY_MODEL_CRITICAL_B)
    assert d == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert (x, y) == pytest.approx((0.25, -0.25), rel=1e-12)
    for B in [0.5 + 1e-9, 0.6, 2.0]:
        assert toy_model_steady_states(B) == []
    # B = d sqrt(1 - d^2) is maximal at d = 1/sqrt(2)
    ds = np.linspace(0, 1, 10001)
    i = np.argmax(ds * np.sqrt(1 - ds**2))
    assert ds[i] == pytest.approx(TOY_MODEL_CRITICAL_DISTANCE, abs=1e-4)


@pytest.mark.parametrize("B", [0.1, 0.3, 0.45])
def test_toy_model_stability(B):
    """The large-d branch is a stable node/focus, the small-d branch a saddle."""
    stable, unstable = toy_model_steady_states(B)
    h = 1e-7
    eigenvalues = []
    for x, y, _ in (stable, unstable):
        jac = np.empty((2, 2))
        for j, (dx, dy) in enumerate([(h, 0), (0, h)]):
            plus = toy_model_rate(x + dx, y + dy, B)
            minus = toy_model_rate(x - dx, y - dy, B)
            jac[:, j] = [(plus[k] - minus[k]) / (2 * h) for k in range(2)]
        eigenvalues.append(np.linalg.eigvals(jac))
    assert np.all(eigenvalues[0].real < 0)
    assert np.sort(eigenvalues[1].real)[0] < 0 < np.sort(eigenvalues[1].real)[1]


@pytest.mark.parametrize("B", [0.1, 0.3, 0.45, 0.49])
def test_toy_model_integration_converges(B):
    """Below B = 1/2 the cylinder relaxes from (0, -1/2) to the stable branch."""
    res = toy_model_trajectory(B, t_final=200)
    assert res.status == 0  # reached t_final without collapsing
    x, y, d = toy_model_steady_states(B)[0]
    assert res.y[:, -1] == pytest.approx([x, y], abs=1e-6)
    d_traj = 2 * np.hypot(res.y[0], res.y[1])
    assert d_traj.min() > TOY_MODEL_CRITICAL_DISTANCE - 1e-6


@pytest.mark.parametrize("B", [0.51, 0.6, 1.0])
def test_toy_model_integration_collapses(B):
    """Above B = 1/2 there is no steady state and the distance falls to zero (here
    to d = 0.05, a fourteenth of the critical distance; closer, the pair spins at
    B/d^2 and the integration only takes longer)."""
    res = toy_model_trajectory(B, t_final=200, d_min=5e-2)
    assert res.status == 1  # stopped by the collapse event
    assert len(res.t_events[0]) == 1
    d_event = 2 * np.hypot(*res.y_events[0][0])
    assert d_event == pytest.approx(5e-2, rel=1e-6)


@pytest.mark.parametrize("eps_a, eps_h", EPS_VALUES)
def test_tip_stiffnesses(eps_a, eps_h):
    """k_x = 8 and k_y = 5040/413, inferred from the small-Bu tip values."""
    k_x, k_y = tip_stiffnesses(eps_a=eps_a, eps_h=eps_h)
    assert k_x == pytest.approx(8, rel=1e-12)
    assert k_y == pytest.approx(5040 / 413, rel=1e-12)
    x, y, x4, y4 = small_bu_tip_values(0.3, eps_a=eps_a, eps_h=eps_h)
    assert x4 == pytest.approx(k_x * x, rel=1e-12)
    assert y4 == pytest.approx(k_y * (y + 0.5), rel=1e-12)


def test_tip_model_geometry_and_force_balance():
    """Eqs. `x`, `d` and both rows of Eq. `vectors` hold along the branch."""
    y = np.linspace(-0.499, -0.01, 200)
    x = tip_model_x(y)
    d = tip_model_distance(y)
    bu = tip_model_bundling_number(y)
    np.testing.assert_allclose(x**2, -630 / 413 * y * (y + 0.5), rtol=1e-12)
    np.testing.assert_allclose(d**2 / 4, -217 / 413 * y**2 - 315 / 413 * y, rtol=1e-12)
    assert np.all(x > 0) and np.all(bu > 0)
    lam = log_factor(d)
    rhs_x, rhs_y = 2 * bu / d**2 * (-y), 2 * bu / d**2 * x
    np.testing.assert_allclose(lam * 8 * x, rhs_x, rtol=1e-12)
    np.testing.assert_allclose(lam * 5040 / 413 * (y + 0.5), rhs_y, rtol=1e-12)


def test_tip_model_small_bu_limit():
    """Near y = -1/2 the tip model reproduces the small-Bu tip deflections."""
    for dy in [1e-4, 1e-6]:
        y = -0.5 + dy
        bu = float(tip_model_bundling_number(y))
        assert float(tip_model_x(y)) == pytest.approx(3 * bu / 16, rel=2e-3)
        assert dy == pytest.approx(413 / 8960 * bu**2, rel=2e-3)


def test_tip_model_critical():
    """Maximum Bu ~ 2 at (x, y) = (0.31, -0.23), d ~ 0.76 (Fig. 17).

    We find Bu_max = 1.9871 at x = 0.3073, y = -0.2254, d = 0.7621. The paper quotes
    two significant digits, so its rounding error is at most 0.005; we allow 0.02 for
    the location and 1.9 < Bu_max < 2.1 ("approximately 2").
    """
    bu_max, x, y, d = tip_model_critical()
    assert 1.9 < bu_max < 2.1
    assert bu_max == pytest.approx(1.98713, abs=1e-4)
    assert x == pytest.approx(0.31, abs=0.02)
    assert y == pytest.approx(-0.23, abs=0.02)
    assert d == pytest.approx(0.76, abs=0.02)
    # consistency with the branch and a true maximum over the whole interval
    assert x == pytest.approx(float(tip_model_x(y)), rel=1e-12)
    assert d == pytest.approx(2 * math.hypot(x, y), rel=1e-12)
    ys = np.linspace(-0.5, 0, 5001)[1:-1]
    assert np.all(tip_model_bundling_number(ys) <= bu_max + 1e-12)


def test_bundling_instability_estimate():
    """Crossing value 2.1 mapped to the full filament gives Bu ~ 42.5."""
    estimate = bundling_instability_estimate(2.1)
    assert estimate == pytest.approx(42.5, abs=0.1)
    assert bundling_instability_estimate() == estimate
    # the shorter, wider pair has the crossing value as its own Bundling number
    assert estimate * (2 / 3) ** 4 / 2**2 == pytest.approx(2.1, rel=1e-12)
    assert bundling_instability_estimate(
        1.0, length_ratio=0.5, spacing_ratio=1.0
    ) == pytest.approx(16)
