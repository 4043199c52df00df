"""Tests of the dimensional Bundling number against the paper's experiments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bundling_pde.analysis import dimensional as dim

# filament L = 180 mm, a = 0.44 mm of Fig. 19 at the smallest separation
PARAMS = {"E": 1e9, "a": 0.44e-3, "L": 0.18, "h0": 10e-3, "mu": 12.8}
PARAMS_SP = {k: PARAMS[k] for k in ("E", "a", "L", "mu")}


def bu(**changes):
    """Bundling number of PARAMS at omega_0 = 1 rad/s, with some values changed."""
    return dim.bundling_number(**({"omega_0": 1.0} | PARAMS | changes))


def test_round_trip():
    """critical_rotation_rate inverts bundling_number, also for arrays and signs."""
    omega = np.array([-3.0, 0.0, 0.2, 1.5, 40.0])
    h0 = np.linspace(10e-3, 20e-3, 5)
    params = PARAMS | {"h0": h0}
    b = dim.bundling_number(omega_0=omega, **params)
    np.testing.assert_allclose(dim.critical_rotation_rate(b, **params), omega)
    assert dim.critical_rotation_rate(bu(), **PARAMS) == pytest.approx(1.0)


def test_scalings():
    """Bu scales as in Eq. Bu-dimensional."""
    assert bu(omega_0=3.7) / bu() == pytest.approx(3.7)
    assert bu(omega_0=-2.0) / bu() == pytest.approx(-2.0)
    assert bu(h0=15e-3) / bu() == pytest.approx((10 / 15) ** 2)
    assert bu(E=3e9) / bu() == pytest.approx(1 / 3)
    assert bu(mu=1.0) / bu() == pytest.approx(1 / 12.8)
    a, L1, L2 = PARAMS["a"], 0.18, 0.14
    expected = (L2**4 / math.log(L2 / a)) / (L1**4 / math.log(L1 / a))
    assert bu(L=L2) / bu(L=L1) == pytest.approx(expected)
    # xi_perp a^2 / A with A ~ a^4 gives Bu ~ 1 / (a^2 ln(L/a))
    a2 = 0.35e-3
    expected = (a / a2) ** 2 * math.log(L1 / a) / math.log(L1 / a2)
    assert bu(a=a2) / bu() == pytest.approx(expected)


def test_sperm_number_identity():
    """Bu = eps_a^2 Sp^4 / eps_h^2 (equation after eq:Bu)."""
    for omega in [0.3, 1.0, 7.0]:
        sp = dim.sperm_number(omega_0=omega, **PARAMS_SP)
        eps_a = dim.eps_a(PARAMS["a"], PARAMS["L"])
        eps_h = dim.eps_h(PARAMS["h0"], PARAMS["L"])
        assert eps_a == pytest.approx(0.44 / 180)
        assert eps_h == pytest.approx(10 / 180)
        assert bu(omega_0=omega) == pytest.approx(eps_a**2 * sp**4 / eps_h**2)
    sp_neg = dim.sperm_number(omega_0=-1.0, **PARAMS_SP)
    assert sp_neg == pytest.approx(-dim.sperm_number(omega_0=1.0, **PARAMS_SP))


def test_hand_computed_value():
    """Bu for L = 180 mm, a = 0.44 mm, h0 = 10 mm, omega_0 = 1 rad/s by hand."""
    A = 1e9 * 3.141592653589793 * 0.00044**4 / 4  # bending modulus, N m^2
    xi = 4 * 3.141592653589793 * 12.8 / math.log(0.18 / 0.00044)  # Pa s
    expected = xi * 1.0 * 0.00044**2 * 0.18**4 / (0.01**2 * A)
    assert dim.bending_modulus(1e9, 0.44e-3) == pytest.approx(A)
    assert A == pytest.approx(2.9438e-5, rel=1e-4)
    assert dim.perpendicular_drag(12.8, 0.44e-3, 0.18) == pytest.approx(xi)
    assert bu() == pytest.approx(expected)
    assert expected == pytest.approx(1.8465, rel=1e-4)


def test_experimental_regime():
    """At Bu_c = 2.15 the paper's filaments cross at omega_0 ~ 1 rad/s with Re << 1."""
    mat = {"E": dim.E_POLYSTYRENE, "mu": dim.MU_SILICONE_OIL}
    for s in dim.PAPER_FILAMENT_SETS:
        omega = dim.critical_rotation_rate(
            dim.BU_CRITICAL_EXPERIMENT, a=s.a, L=s.L, h0=10e-3, **mat
        )
        assert 0.05 < omega < 20
        # highest rates are reached at the largest separation still valid
        h0_max = min(dim.H0_RANGE[1], dim.EPS_H_VALIDITY * s.L)
        omega_max = dim.critical_rotation_rate(
            dim.BU_CRITICAL_EXPERIMENT, a=s.a, L=s.L, h0=h0_max, **mat
        )
        assert omega < omega_max < 20
        re = dim.reynolds_number(
            rho=dim.RHO_SILICONE_OIL, a=s.a, omega_0=omega_max, mu=mat["mu"]
        )
        assert re < 1e-3
    omega_20 = dim.critical_rotation_rate(
        2.14, a=dim.FIG20_A, L=np.array(dim.FIG20_L_RANGE), h0=dim.FIG20_H0, **mat
    )
    assert np.all((0.05 < omega_20) & (omega_20 < 20))
    assert omega_20[0] > omega_20[1]  # shorter filaments need faster rotation


@pytest.mark.parametrize(
    "name, value",
    [
        ("a", -1.0),
        ("a", 0.5),  # longer than L
        ("L", 0.0),
        ("h0", math.nan),
        ("h0", 1.0),  # larger than L
        ("E", -1e9),
        ("mu", math.inf),
        ("omega_0", math.nan),
    ],
)
def test_bad_input(name, value):
    """Invalid parameters raise a ValueError naming the parameter."""
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        bu(**{name: value})


def test_bad_input_messages():
    """Error messages state the allowed range and the offending value."""
    msg = "a must be a positive length in metres smaller than L, got -1"
    with pytest.raises(ValueError, match=msg):
        dim.eps_a(-1, 0.18)
    with pytest.raises(ValueError, match="h0 must .* smaller than L, got 0.2"):
        dim.eps_h(np.array([0.01, 0.2]), 0.18)
    with pytest.raises(ValueError, match="^bu must be"):
        dim.critical_rotation_rate(math.inf, **PARAMS)
    with pytest.raises(ValueError, match="^rho must be"):
        dim.reynolds_number(rho=0, a=1e-3, omega_0=1, mu=1)
