"""The compiled engine of the Rosenbrock solver against the Python one."""

from __future__ import annotations

import signal

import numpy as np
import pytest
from conftest import slope

from bundling_pde.model import guards
from bundling_pde.model.base import protocol_value
from bundling_pde.model.factory import make_pde
from bundling_pde.model.jacobian_kernels import blocks_to_sparse
from bundling_pde.model.protocols import RotationProtocol
from bundling_pde.model.scene import Scene
from bundling_pde.numerics.band_lu import band_factor, band_solve
from bundling_pde.numerics.interrupt import StepMonitor
from bundling_pde.numerics.jit_cache import compile_count
from bundling_pde.solve.core import solve
from bundling_pde.solve.scene import solve_scene
from bundling_pde.solve.warmup import warm_up

PAIR = Scene.two_filaments(30.0)  # reduced: the ring model, one stored filament
THREE = Scene(bases=[(0.0, -0.5), (0.6, 0.3), (-0.4, 0.4)], bundling_number=30.0)


def run(eq, t_end, n=32, **kwargs):
    kwargs = dict(solver="rosenbrock", tracker=None, backend="numpy", **kwargs)
    kwargs.setdefault("engine", "compiled")
    kwargs.setdefault("scheme", "ros34pw2")  # the same scheme on both engines
    res, info = eq.solve(eq.get_initial_state(n), t_end, ret_info=True, **kwargs)
    return res.data, info["solver"]


@pytest.mark.parametrize(
    "scene",
    [PAIR, THREE, Scene(bases=[(0.0, 0.5), (0.0, -0.5)], bundling_number=[30.0, 20.0])],
)
@pytest.mark.parametrize("repulsion", [True, False])
def test_compiled_jacobian_equals_the_sparse_jacobian(scene, repulsion, rng):
    """Point blocks of the compiled Jacobian = the model's numpy Jacobian (1e-13)."""
    if not repulsion:
        scene = Scene(scene.bases, scene.bundling_number, repulsion=None)
    eq = make_pde(scene)
    state = eq.get_initial_state(16)
    data = state.data + 0.05 * rng.standard_normal(state.data.shape)
    rows, n = data.shape
    blocks = np.zeros((n, 7, rows, rows))
    bu = protocol_value(eq._bu_times, eq._bu_values, 0.0)
    eq._jacobian_kernel()(data, blocks, bu, *eq._kernel_args(n))
    ref = eq.jacobian(data, 0.0).toarray()
    ours = blocks_to_sparse(blocks).toarray()
    assert np.abs(ours - ref).max() <= 1e-13 * np.abs(ref).max()


def test_band_lu_with_pivoting_solves_a_band_system(rng):
    """A band matrix whose leading entries vanish needs row exchanges."""
    m, kl, ku = 40, 3, 2
    dense = np.zeros((m, m))
    for d in range(-kl, ku + 1):
        dense += np.diag(rng.standard_normal(m - abs(d)), d)
    dense[0, 0] = dense[5, 5] = 0.0
    lu = np.zeros((m, 2 * kl + ku + 1))
    for i, j in zip(*np.nonzero(dense), strict=True):
        lu[j, kl + ku + i - j] = dense[i, j]
    piv = np.zeros(m, dtype=np.int64)
    assert band_factor(lu, piv, kl, ku) == 0
    b = rng.standard_normal(m)
    x = b.copy()
    band_solve(lu, piv, kl, ku, x)
    np.testing.assert_allclose(dense @ x, b, atol=1e-10)


@pytest.mark.parametrize("scheme", ["ros34pw2", "rodas5p"])
@pytest.mark.parametrize("scene", [PAIR, THREE])
def test_compiled_fixed_steps_equal_the_python_steps(scene, scheme):
    """Same steps, same arithmetic: the two engines agree to round-off (the
    factorisations differ: our band LU in point-major order, LAPACK's after RCM)."""
    eq = make_pde(scene)
    kwargs = dict(dt=5e-4, adaptive=False, scheme=scheme)
    ours, info = run(eq, 0.025, engine="compiled", **kwargs)
    ref, ref_info = run(eq, 0.025, engine="python", **kwargs)
    assert info["engine"] == "compiled" and ref_info["engine"] == "python"
    assert info["steps"] == ref_info["steps"] == 50
    assert np.abs(ours - ref).max() < 1e-10 * np.abs(ref).max() < 1e-10


@pytest.mark.parametrize("scheme", ["ros34pw2", "rodas5p"])
def test_compiled_adaptive_run_takes_the_python_steps(scheme):
    eq = make_pde(THREE)
    ours, info = run(eq, 0.2, rtol=1e-6, atol=1e-8, scheme=scheme)
    ref, ref_info = run(eq, 0.2, rtol=1e-6, atol=1e-8, engine="python", scheme=scheme)
    assert info["engine"] == "compiled"
    for key in ("steps", "steps_rejected", "jacobian_evaluations", "lu_factorizations"):
        assert info[key] == ref_info[key], key
    assert np.abs(ours - ref).max() < 1e-8


def test_compiled_temporal_order_is_three():
    """Fixed steps against a run at an eighth of the smallest step: slope 3."""
    eq = make_pde(Scene.two_filaments(2.0))
    ref, _ = run(eq, 0.2, dt=0.2 / 512, adaptive=False)
    dts = [0.2 / 8, 0.2 / 16, 0.2 / 32, 0.2 / 64]
    errors = [np.abs(run(eq, 0.2, dt=dt, adaptive=False)[0] - ref).max() for dt in dts]
    assert 2.7 < slope(dts, errors) < 3.4


def test_compiled_stable_far_above_explicit_limit():
    """dt = 0.02 at n = 64 is 1e5 times the explicit limit h^4/80: the fixed steps
    stay close to a tight adaptive run."""
    eq = make_pde(Scene.two_filaments(2.0))
    fixed, info = run(eq, 1.0, n=64, dt=0.02, adaptive=False)
    ref, _ = run(eq, 1.0, n=64, rtol=1e-8, atol=1e-10)
    assert info["engine"] == "compiled" and info["steps"] == 50
    assert 0.02 / ((1 / 64) ** 4 / 80) > 1e4
    assert np.abs(fixed - ref).max() < 1e-2


def test_step_budget_stops_at_that_step():
    eq = make_pde(THREE)
    monitor = StepMonitor(max_steps=45)
    sol = solve(
        eq, eq.get_initial_state(32), 1.0, monitor=monitor, rtol=1e-6, engine="auto"
    )
    assert sol.stop_reason == "max_steps" and 0 < sol.t < 1.0
    info = sol.info["solver"]
    assert info["engine"] == "compiled"
    assert monitor.steps == 45 == info["steps"] + info["steps_rejected"]


def test_sigint_ends_the_compiled_run_at_a_step():
    """A SIGINT taken inside the run (the progress callback at the 20th attempt calls
    the handler the monitor installed, as the interpreter would on the signal; no
    signal is sent to the test process) ends it cleanly with the reason, before the
    end time."""
    eq = make_pde(THREE)

    def progress(t, dt, steps):
        if steps >= 20:
            signal.getsignal(signal.SIGINT)(signal.SIGINT, None)

    monitor = StepMonitor(progress=progress, progress_every=0.0)
    with monitor.catch_signals():
        sol = solve(eq, eq.get_initial_state(32), 2.0, monitor=monitor, engine="auto")
    assert sol.stop_reason == "SIGINT" and 0 < sol.t < 2.0
    assert monitor.steps < 20 + 32  # within one chunk of attempts


@pytest.mark.parametrize("reduce", [None, False])
def test_compiled_engine_stops_at_contact_with_the_guard_message(reduce):
    """Bu = 60 without repulsion squeezes the pair to one radius: both engines stop
    with the same ContactError (same arclength, same time)."""
    eq = make_pde(Scene.two_filaments(60.0, repulsion=None), reduce=reduce)
    messages = []
    for engine in ("compiled", "python"):
        with pytest.raises(guards.ContactError, match="filaments 1 and 2 touch") as err:
            run(eq, 1.0, engine=engine)
        messages.append(str(err.value))
    assert messages[0] == messages[1]


def test_crossing_in_a_fixed_step_gives_the_guard_message():
    """Fixed steps of 0.02 at Bu = 30 let the pair pass through each other: both
    engines stop with the same CrossingError (pair, arclength, time; the closest
    approach differs in the third digit: the fixed steps amplify round-off)."""
    eq = make_pde(PAIR)
    messages = []
    for engine in ("compiled", "python"):
        with pytest.raises(guards.CrossingError, match="passed through") as err:
            run(eq, 1.0, n=64, dt=0.02, adaptive=False, engine=engine)
        messages.append(str(err.value).split("passing")[0])
    assert messages[0] == messages[1]


def test_engine_choice():
    """auto (the default): compiled for the local models on the numpy backend with
    the banded factorisation, Python for the nonlocal one, for another factorisation
    and on py-pde's numba backend; a bad engine, or compiled where it cannot run, is
    refused with the reason."""
    eq = make_pde(PAIR)
    with pytest.raises(ValueError, match="engine must be one of"):
        run(eq, 0.01, engine="numba")
    for method in ("splu", "dense", "hessenberg"):
        with pytest.raises(ValueError, match=f"not with linear_solver='{method}'"):
            run(eq, 0.01, engine="compiled", linear_solver=method)
        info = run(eq, 1e-3, engine="auto", linear_solver=method)[1]
        assert info["engine"] == "python" and info["linear_solver"] == method
    assert run(eq, 1e-3, engine="auto")[1]["engine"] == "compiled"
    assert run(eq, 1e-3, engine="auto", linear_solver="banded")[1]["engine"] == (
        "compiled"
    )
    assert run(eq, 1e-3, engine="python")[1]["engine"] == "python"
    default = solve(eq, eq.get_initial_state(32), 1e-3, interval=1e-3)
    assert default.info["solver"]["engine"] == "compiled"
    on_numba = eq.solve(
        eq.get_initial_state(32), 1e-3, solver="rosenbrock", ret_info=True
    )  # py-pde's backend "auto": numba
    assert on_numba[1]["solver"]["engine"] == "python"
    nonlocal_eq = make_pde(Scene.two_filaments(2.0, hydrodynamics_model="nonlocal"))
    assert run(nonlocal_eq, 1e-3, n=16, engine="auto")[1]["engine"] == "python"
    with pytest.raises(ValueError, match="Nonlocal(Ring)?PDE has no compiled rate"):
        run(nonlocal_eq, 1e-3, n=16, engine="compiled")


STEP = RotationProtocol([0.0, 0.1], [[30.0, 30.0], [30.0, -30.0]])  # one reverses


@pytest.mark.parametrize(
    ("scene", "options"),
    [
        (PAIR, {}),
        (Scene.two_filaments([30.0, 20.0]), {}),
        (PAIR, {"protocol": STEP}),
        (Scene.ring(3, 20.0), {"reduce": False}),
    ],
    ids=["reduced pair", "full pair 30/20", "Bu step", "ring of 3 full"],
)
def test_default_solve_is_the_compiled_engine_with_the_python_result(scene, options):
    """The default solve_scene of a local scene runs the compiled engine and gives
    the Python loop's steps and result: the same arithmetic, the factorisations
    differing in round-off (our band LU in point-major order, LAPACK's after RCM),
    carried through about a hundred adaptive steps."""
    ours = solve_scene(scene, 0.3, grid_points=32, **options)
    scheme = ours.info["solver"]["scheme"]  # Rodas5P at the default rtol 1e-4
    ref = solve_scene(
        scene, 0.3, grid_points=32, engine="python", scheme=scheme, **options
    )
    info, ref_info = ours.info["solver"], ref.info["solver"]
    assert info["engine"] == "compiled" and ref_info["engine"] == "python"
    assert scheme == "rodas5p"
    assert info["linear_solver"] == "banded (compiled)"
    for key in ("steps", "steps_rejected", "jacobian_evaluations"):
        assert info[key] == ref_info[key], key
    scale = np.abs(ref.positions).max()
    assert np.abs(ours.positions - ref.positions).max() < 1e-10 * scale


@pytest.mark.parametrize("model", ["nonlocal", "exact"])
def test_default_solve_of_the_other_models_is_the_python_loop(model):
    scene = Scene.two_filaments(2.0, hydrodynamics_model=model)
    run = solve_scene(scene, 1e-3, grid_points=16)
    assert run.info["solver"]["engine"] == "python" and run.t == pytest.approx(1e-3)


def test_after_the_warm_up_no_local_scene_compiles():
    """warm_up runs the compiled engine on every combination of pair terms; after
    it the default solve of other local scenes (more filaments, the twist-bend
    term, a protocol, terms switched off) compiles no kernel: their loops are those
    already in the cache."""
    report = warm_up()
    assert len(report) == 8
    assert {r["engine"] for r in report.values()} == {"compiled"}
    before = compile_count()
    for scene, options in [
        (Scene.ring(3, 20.0), {}),
        (THREE, {}),
        (Scene.two_filaments(30.0, twist=True), {}),
        (Scene(THREE.bases, 30.0, repulsion=None, bending_coupling=False), {}),
        (PAIR, {"protocol": STEP}),
    ]:
        run = solve_scene(scene, 1e-3, grid_points=16, **options)
        assert run.info["solver"]["engine"] == "compiled"
    assert compile_count() == before
