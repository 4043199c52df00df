"""Generic pseudo-arclength continuation (numerics/continuation.py) on toy folds with
known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bundling_pde.numerics.continuation import (
    ContinuationProblem,
    StepControl,
    continue_curve,
    correct,
    tangent,
)
from bundling_pde.numerics.newton import SteadyStateNotFound, newton_solve

PARABOLA = ContinuationProblem(  # f = u^2 - p: one fold at (u, p) = (0, 0)
    residual=lambda u, p: u**2 - p,
    jacobian=lambda u, p: np.diag(2 * u),
    derivative_p=lambda u, p: -np.ones(1),
)
CUBIC = ContinuationProblem(  # f = u^3 - u - p: folds at p = -+2/(3 sqrt 3)
    residual=lambda u, p: u**3 - u - p,
    jacobian=lambda u, p: np.diag(3 * u**2 - 1),
    derivative_p=lambda u, p: -np.ones(1),
)
TIGHT = StepControl(tol=1e-12)


def test_parabola_folds_at_the_origin():
    curve = continue_curve(
        PARABOLA, [1.2], 1.0, (-1.0, 1.0), settings=TIGHT, direction=-1
    )
    assert len(curve.folds) == 1
    _, fold = curve.folds[0]
    assert abs(fold[0]) < 1e-8 and abs(fold[1]) < 1e-8
    points = np.array(curve.points)
    assert np.abs(points[:, 0] ** 2 - points[:, 1]).max() < 1e-12  # all on the curve
    # round the fold onto the other branch, up to the bound
    assert curve.points[-1] == pytest.approx([-1.0, 1.0], abs=1e-12)
    assert curve.stop_reason == "reached p = 1"


def test_cubic_folds_both_ways():
    curve = continue_curve(CUBIC, [-1.5], -1.0, (-1.0, 1.0), settings=TIGHT, name="Bu")
    folds = [z for _, z in curve.folds]
    p_fold, u_fold = 2 / (3 * math.sqrt(3)), 1 / math.sqrt(3)
    assert len(folds) == 2
    assert abs(folds[0][1] - p_fold) < 1e-8 and abs(folds[0][0] + u_fold) < 1e-8
    assert abs(folds[1][1] + p_fold) < 1e-8 and abs(folds[1][0] - u_fold) < 1e-8
    # fold indices: the points between them are the unstable middle branch |u| < u_fold
    (i1, _), (i2, _) = curve.folds
    middle = np.array(curve.points[i1 + 1 : i2 + 1])[:, 0]
    assert (np.abs(middle) < u_fold).all()
    assert curve.points[-1][1] == 1.0 and curve.points[-1][0] > 1
    assert curve.stop_reason == "reached Bu = 1"


def test_max_folds_stops_after_the_first_fold():
    settings = StepControl(tol=1e-12, max_folds=1)
    curve = continue_curve(CUBIC, [-1.5], -1.0, (-1.0, 1.0), settings=settings)
    assert len(curve.folds) == 1 and curve.stop_reason == "1 fold(s) found"


def test_weighted_system_of_two_unknowns():
    """u0^2 = p, u1 = 2 u0: the fold stays at p = 0 with any weight of the unknowns."""
    problem = ContinuationProblem(
        residual=lambda u, p: np.array([u[0] ** 2 - p, u[1] - 2 * u[0]]),
        jacobian=lambda u, p: np.array([[2 * u[0], 0.0], [-2.0, 1.0]]),
        derivative_p=lambda u, p: np.array([-1.0, 0.0]),
        weight=0.5,
    )
    curve = continue_curve(
        problem, [1.0, 1.0], 1.0, (-1, 1), settings=TIGHT, direction=-1
    )
    ((_, fold),) = curve.folds
    assert np.abs(fold).max() < 1e-8


def test_tangent_and_corrector():
    z = np.array([1.0, 1.0])  # on the parabola
    t = tangent(PARABOLA, z, np.array([0.0, 1.0]))
    assert 2 * t[0] - t[1] == pytest.approx(0.0, abs=1e-14)  # F_u t_u + F_p t_p = 0
    assert PARABOLA.norm(t) == pytest.approx(1.0) and t[1] > 0  # unit, along t_prev
    z_pred = z + 0.1 * t + np.array([0.02, -0.03])  # off the curve
    z_new, iterations = correct(PARABOLA, z_pred, t, tol=1e-13)
    assert z_new[0] ** 2 - z_new[1] == pytest.approx(0.0, abs=1e-13)
    assert PARABOLA.dot(t, z_new - z_pred) == pytest.approx(0.0, abs=1e-14)
    assert 1 <= iterations <= 5


def test_bad_step_control():
    with pytest.raises(ValueError, match="step_min <= step <= step_max"):
        StepControl(step=2.0, step_max=1.0)
    with pytest.raises(ValueError, match="step must be a positive finite number"):
        StepControl(step=math.nan)
    with pytest.raises(ValueError, match="step_min must be a positive finite number"):
        StepControl(step_min=-1.0)


def test_newton_full_steps_versus_backtracking():
    """arctan(y) = 0 from y = 1.5: full Newton steps diverge, backtracking converges."""
    residual = np.arctan
    jacobian = lambda y: np.diag(1 / (1 + y**2))  # noqa: E731
    y, res, _ = newton_solve(residual, jacobian, np.array([1.5]), target=1e-12)
    assert abs(y[0]) < 1e-12 and res < 1e-12
    with pytest.raises(SteadyStateNotFound, match="after 6 iterations"):
        newton_solve(
            residual,
            jacobian,
            np.array([1.5]),
            target=1e-12,
            max_iter=6,
            max_halvings=0,
        )


def test_newton_accept_rule_stops_early():
    seen = []

    def accept(y, delta, res):
        seen.append(res)
        return res < 1e-3

    y, res, iterations = newton_solve(
        lambda y: y**2 - 2,
        lambda y: np.diag(2 * y),
        np.array([1.0]),
        target=1e-15,
        accept=accept,
    )
    assert res < 1e-3 and res > 1e-15  # stopped by the rule, before the target
    assert iterations == len(seen) and y[0] == pytest.approx(math.sqrt(2), rel=1e-3)


def _parabola_with_jacobian_error(exact: bool) -> ContinuationProblem:
    """f = u^2 - p with the Jacobian 2u + 0.02: singular at u = -0.01, p = 1e-4,
    not at the fold (0, 0); `exact` is what the problem claims."""
    return ContinuationProblem(
        residual=lambda u, p: u**2 - p,
        jacobian=lambda u, p: np.diag(2 * u + 0.02),
        derivative_p=lambda u, p: -np.ones(1),
        exact_jacobian=exact,
    )


def test_approximate_jacobian_tangents_refined_by_differences_find_the_true_fold():
    # with the approximate Jacobian taken as exact, t_p vanishes where it is
    # singular and the fold lands at (-0.01, 1e-4); refined, at the true fold (0, 0)
    wrong, right = (
        continue_curve(
            _parabola_with_jacobian_error(exact),
            [1.2],
            1.0,
            (-1.0, 1.0),
            direction=-1,
        )
        for exact in (True, False)
    )
    assert len(wrong.folds) == 1
    assert wrong.folds[0][1] == pytest.approx([-0.01, 1e-4], abs=1e-6)
    assert len(right.folds) == 1 and np.abs(right.folds[0][1]).max() < 1e-8
    assert right.stop_reason == "reached p = 1"
    # the refined tangent is the curve's, (1, 2u) / norm, here at u = 0.5
    z = np.array([0.5, 0.25])
    t = tangent(_parabola_with_jacobian_error(False), z, np.array([1.0, 1.0]))
    assert t == pytest.approx(np.array([1.0, 1.0]) / math.sqrt(2), abs=1e-6)
