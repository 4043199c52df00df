r"""Steady states by Newton's method on the PDE's sparse Jacobian.

A steady state solves :math:`f(\mathbf{r}) = 0` for the right-hand side :math:`f` of
the PDE. Newton's method,

.. math::
    J(\mathbf{r}_k)\, \delta = -f(\mathbf{r}_k), \qquad
    \mathbf{r}_{k+1} = \mathbf{r}_k + \lambda_k \delta,

uses the analytic Jacobian (sparse, or a dense array;
:func:`~bundling_pde.numerics.linsolve.solve_linear`); the step length :math:`\lambda_k` is halved until
the residual decreases (a simple backtracking line search).

.. autosummary::
   :nosignatures:

   newton_solve
   residual_target
   round_off_floor
   newton_steady_state
   SteadyStateNotFound
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
from scipy import sparse

from .linsolve import solve_linear

_logger = logging.getLogger(__name__)


def round_off_floor(n: int, scale: float = 1.0) -> float:
    r"""Round-off floor of a fourth-order difference operator on `n` points,
    :math:`16\,\epsilon_{\rm mach}\,n^4\,\max(1, |\mathbf{r}|)`, for positions of
    size `scale`: no residual of the right-hand side can be trusted below it."""
    return 16 * np.finfo(float).eps * n**4 * max(1.0, float(scale))


def residual_target(tol: float, n: int, scale: float = 1.0) -> float:
    """A residual tolerance `tol` raised to four times :func:`round_off_floor`, so
    that steady-state tests and Newton stopping rules stay above round-off."""
    return max(float(tol), 4 * round_off_floor(n, scale))


class SteadyStateNotFound(RuntimeError):
    """Newton's method did not converge."""


def newton_solve(
    residual: Callable[[np.ndarray], np.ndarray],
    jacobian: Callable[[np.ndarray], sparse.spmatrix | np.ndarray],
    y0: np.ndarray,
    *,
    target: float,
    xtol: float | None = None,
    max_iter: int = 50,
    max_halvings: int = 30,
    accept: Callable[[np.ndarray, np.ndarray, float], bool] | None = None,
    context: str = "",
) -> tuple[np.ndarray, float, int]:
    r"""Newton's method with backtracking on :math:`f(\mathbf y) = 0`.

    Each iteration solves :math:`J \delta = -f` and halves the step until the
    residual :math:`\max|f|` decreases.

    Args:
        residual: :math:`f` of a flat array
        jacobian: :math:`J = \partial f/\partial \mathbf y` of a flat array, sparse
            or a dense array
        y0: the starting point (not modified)
        target (float): residual accepted as converged
        xtol (float or None): `None` stops as soon as the residual is below `target`;
            a number iterates on until the update is below `xtol` times the size of
            the state (then the residual must be below `target`)
        max_iter (int): iterations before giving up
        max_halvings (int): backtracking halvings per iteration; 0 takes every full
            Newton step (a corrector close to its solution, whose residual may grow
            before it converges)
        accept: ``accept(y, delta, residual)`` after each step ``y = y_old + delta``:
            True stops with `y` as converged (e.g. an update at round-off with the
            residual at its round-off floor, above `target`)
        context (str): appended to error messages (e.g. " at Bu = 2")

    Returns:
        (y, residual, iterations)

    Raises:
        SteadyStateNotFound: if it does not converge; the message says how far it got
    """
    y = np.array(y0, dtype=float)
    f = residual(y)
    res = float(np.abs(f).max())
    for it in range(1, max_iter + 1):
        if xtol is None and res < target:
            return y, res, it - 1
        delta = solve_linear(jacobian(y), -f)
        if not np.all(np.isfinite(delta)):
            raise SteadyStateNotFound(f"singular Jacobian at iteration {it}{context}")
        if xtol is not None and np.abs(delta).max() < xtol * max(1.0, np.abs(y).max()):
            break  # converged: the Newton update is at round-off
        step = _line_search(residual, y, delta, res, max_halvings)
        if step is None:
            if res < target:
                break  # at the round-off floor of the residual
            raise SteadyStateNotFound(
                f"no decrease of the residual ({res:.3g}) at iteration {it}{context}"
            )
        if accept is not None and accept(step[0], step[0] - y, step[2]):
            return step[0], step[2], it
        y, f, res = step
    else:
        if xtol is not None or res >= target:
            raise SteadyStateNotFound(
                f"residual {res:.3g} after {max_iter} iterations (target "
                f"{target:.3g}){context}"
            )
        return y, res, max_iter
    if res > target:
        raise SteadyStateNotFound(
            f"converged to a residual {res:.3g} above {target:.3g}{context}"
        )
    return y, res, it


def _line_search(residual, y, delta, res, max_halvings):
    """(y, f, max|f|) of the first of the steps `delta`, `delta/2`, ... (at most
    `max_halvings` of them) that decreases the residual `res`, or None; with
    `max_halvings` = 0 the full step whenever its residual is finite."""
    if max_halvings == 0:
        f_try = residual(y + delta)
        res_try = float(np.abs(f_try).max())
        return (y + delta, f_try, res_try) if np.isfinite(res_try) else None
    lam = 1.0
    for _ in range(max_halvings):
        y_try = y + lam * delta
        f_try = residual(y_try)
        res_try = float(np.abs(f_try).max())
        if np.isfinite(res_try) and res_try < res:
            return y_try, f_try, res_try
        lam /= 2
    return None


def newton_steady_state(
    eq,
    state,
    *,
    tol: float = 1e-8,
    xtol: float = 1e-11,
    max_iter: int = 50,
    max_halvings: int = 30,
):
    r"""Solve ``eq``'s steady equation starting from `state` (not modified).

    Args:
        eq (:class:`~bundling_pde.model.base.FilamentPDE`): the PDE
        state: the starting state
        tol (float): largest residual max |f| accepted; raised to four times the
            round-off floor of the grid (:func:`residual_target`)
        xtol (float): converged once the Newton update is below `xtol` times the
            size of the state
        max_iter (int): Newton iterations before giving up
        max_halvings (int): backtracking halvings per iteration

    Returns:
        (state, info): the steady state and a dict with ``iterations``, ``residual``

    Raises:
        SteadyStateNotFound: if it does not converge; the message says how far it got
    """
    shape = state.data.shape
    y0 = np.asarray(state.data, dtype=float).reshape(-1)
    y, res, iterations = newton_solve(
        lambda v: eq.rate_array(v.reshape(shape), 0.0).reshape(-1),
        lambda v: eq.jacobian(v.reshape(shape)),
        y0,
        target=residual_target(tol, shape[-1], float(np.abs(y0).max())),
        xtol=xtol,
        max_iter=max_iter,
        max_halvings=max_halvings,
    )
    _logger.info(
        "steady state after %d Newton iterations, residual %.3g", iterations, res
    )
    out = state.copy()
    out.data[:] = y.reshape(shape)
    return out, {"iterations": iterations, "residual": res}
