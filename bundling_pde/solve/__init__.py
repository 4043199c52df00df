"""Solving: :func:`~bundling_pde.solve.core.solve` for any PDE (solver, monitor,
budgets, signals, trackers, storage) and :func:`~bundling_pde.solve.scene.solve_scene`
on top of it for a scene."""
