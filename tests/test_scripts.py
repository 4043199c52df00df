"""Every script under ``scripts/`` runs, at reduced resolution, into a tmp folder.

Convention for scripts (checked here): the work happens in ``main(...)``, called
only under ``if __name__ == "__main__":``; ``main`` takes the keyword ``out`` (the
output folder) and returns its result; the module defines ``QUICK``, a dict of
keyword arguments of ``main`` for test resolution (a few seconds on one core, e.g.
``QUICK = {"grid_points": 32, "t_end": 1.0}``) at which its physical result still
holds. The test calls ``main(out=tmp_path, **QUICK)``. ``CALLS`` below stands in for
``QUICK`` of scripts that do not define it yet; ``CHECKS`` holds one physical fact
per script, checked on what ``main`` returns (a script without an entry is only
required to write a picture).
"""

from __future__ import annotations

import importlib.util
import inspect
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

SCRIPTS = ROOT / "scripts"
TESTED_ELSEWHERE: dict[str, str] = {}  # scripts whose run is checked in another test
CALLS: dict[str, dict] = {}  # QUICK of scripts that do not define it yet


def check_default_scene(result, out):
    """Bu = 30 from straight: the steady crossing, E_b ~ Bu, stored and drawn."""
    from bundling_pde.io.storage import load_run

    assert result["regime"] == "crossing"
    assert 25 < result["bending_energy"][0] < 40
    stored = load_run(out / "default_scene.h5")
    assert stored.bending_energy[-1] == pytest.approx(result["bending_energy"])


def check_two_filaments(result, out):
    """Fig. 6: bent at Bu = 2, crossing at 10 and 30, bundled at 45 and 60."""
    regimes = {bu: r["regime"] for bu, r in result.items()}
    assert regimes == {
        2.0: "bent",
        10.0: "crossing",
        30.0: "crossing",
        45.0: "bundled",
        60.0: "bundled",
    }
    energy = [result[bu]["bending_energy"][0] for bu in sorted(result)]
    assert np.all(np.diff(energy) > 0)  # E_b grows with Bu across the regimes
    assert (out / "two_filaments_dynamics.png").is_file()


def check_playback_demo(result, out):
    """Bu = 60 bundles; the movie and pictures come from the stored file."""
    assert result["regime_final"] == "bundled"
    assert result["bending_energy_final"][0] > 500  # bundled: E_b >> Bu
    assert result["min_distance_final"] < 0.1
    assert result["movie_frames"] == 8
    assert set(result["files"]) == {"snapshots", "bending_energy", "kymograph", "movie"}
    assert all(
        Path(f).parent == out / "playback_demo_play" for f in result["files"].values()
    )


def check_unbundling(result, out):
    """N = 2 at Bu = 50: reversing one motor unwraps far faster than bundling, and
    the pair separates (from contact to beyond 0.2 h0) before it had bundled."""
    r = result["N=2"]
    assert 0 < r["t_unbundle"] < r["t_bundle"] / 5
    start, end = r["distance_mixed"]
    assert start < 0.1 < 0.5 < end
    assert r["t_separate"] < r["t_bundle"]
    # the separated pair is deflected by ~4.8 h0 = 0.48 L: beyond small slopes
    # and Bu = 50 lies where the dropped twist term is not small (tau = 3.45 > 0.3)
    assert r["final"]["validity"]["verdict"] == (
        "outside small-slope assumption; twist-bend coupling neglected but not small"
    )
    assert r["final"]["validity"]["tau"] > 0.3
    assert r["final"]["validity"]["max_slope"] > 0.3


def check_n_filaments(result, out):
    """Fig. 10: the closest pair (1, 3) bundles first, then filament 2 with both."""
    ev = result["asymmetric"]["events"]
    assert ev["bundle 1-3"] < ev["bundle 1-2"] and ev["bundle 1-3"] < ev["bundle 2-3"]
    assert ev["cross 1-3"] < ev["cross 1-2"] and ev["cross 1-3"] < ev["cross 2-3"]


def check_nonlocal_experiments(result, out):
    """At h0/L = 0.1 (L = 180 mm) the nonlocal onset lies above the local one."""
    rows = {r["model"]: r for r in result}
    assert rows["nonlocal"]["bu_c"] > 1.1 * rows["local"]["bu_c"]


def check_nonlocal_regimes(result, out):
    """Bu = 2 is bent in both models, with less bending energy in the nonlocal one."""
    loc, nonloc = result[("local", 2.0)], result[("nonlocal", 2.0)]
    assert loc["regime"] == nonloc["regime"] == "bent"
    assert nonloc["bending_energy"][0] < 0.9 * loc["bending_energy"][0]


def check_scene_schematic(result, out):
    """Fig. 8 drawn from its scene file: six bases on the circle of diameter h0, each
    turning at Bu_j = Bu_N / (N - 1) = 8; Fig. 2: the pair one h0 apart."""
    ring, pair = result["ring"], result["pair"]
    assert np.allclose(np.hypot(*ring.bases.T), 0.5)
    assert np.allclose(ring.bundling_number, 8.0)
    assert np.hypot(*(pair.bases[1] - pair.bases[0])) == pytest.approx(1.0)
    assert (out / "scene_ring.png").stat().st_size > 0


def check_ansatz_shapes(result, out):
    """Fig. 14: the ansatz follows the numerical shape closely at Bu = 1 (to 0.3% of
    h0) and less well at Bu = 2, nearer the fold."""
    assert result[1.0]["x_error"] < 3e-3 and result[1.0]["y_error"] < 3e-3
    assert result[2.0]["x_error"] > result[1.0]["x_error"]
    assert 0.7 < result[1.0]["critical"][0] < 0.8  # closest approach near s = 3/4


def check_toy_model(result, out):
    """Fig. 16: the force balance B = d sqrt(1 - d^2) peaks at B = 1/2, d = 1/sqrt 2;
    from rest the cylinders settle below it and collapse above it."""
    assert result["b_max"] == pytest.approx(0.5, abs=1e-4)
    assert result["d_at_max"] == pytest.approx(2**-0.5, abs=5e-3)
    assert result["residual_shown"] < 1e-12  # the drawn state is steady
    assert result["fates"] == {0.3: "steady", 0.45: "steady", 0.55: "collapse"}


def check_plot_unbundling_study(result, out):
    """The study's reversal (two opposite reversed, test resolution): the table
    marks a separation exactly when the closest reversed / co-rotating distance
    passed 0.2 h0, and the figure and its table are written."""
    (row,) = result
    assert row["status"] == "done" and row["reversed"] == [1, 4]
    passed = row["distance_max"] > 0.2
    assert (row["t_separate"] is not None) == passed
    if passed:
        assert 0 < row["t_separate"] <= row["t"]
    assert (out / "unbundling.png").stat().st_size > 0
    assert "two opposite" in (out / "unbundling.md").read_text()


def check_tip_model(result, out):
    """Fig. 17: the tip model's largest Bu is about 2 (1.99)."""
    assert result["bu_max"] == pytest.approx(1.99, abs=0.01)


def check_asymptotics(result, out):
    """Fig. 13a: the O(Bu) shape is close at Bu = 1 and drifts by Bu = 2."""
    assert result[1.0]["x_error"] < 0.02 < result[2.0]["x_error"]


def check_hysteresis(result, out):
    """Fig. 7 at test resolution: the weakly bent branch folds at 2.1 going up, the
    crossing one at 1.5 coming down."""
    assert [round(b, 1) for b in result["folds"]] == [2.1, 1.5]


def check_experiments(result, out):
    """Figs. 19-20: the predicted critical omega_0 is proportional to h0^2."""
    x = result["h0"] ** 2
    for omega in result["omega_19"]:
        slope, intercept = np.polyfit(x, omega, 1)
        fit = slope * x + intercept
        r2 = 1 - np.sum((omega - fit) ** 2) / np.sum((omega - omega.mean()) ** 2)
        assert slope > 0 and r2 > 0.999
        assert abs(intercept) < 1e-6 * omega.max()  # proportional, not only linear


def check_plot_hysteresis_study(result, out):
    """Fig. 7 from its study: raising Bu crosses between 2 and 2.5, lowering it
    returns to bent below that (hysteresis)."""
    assert result["up"] == [2.25]
    assert len(result["down"]) == 1 and result["down"][0] < result["up"][0]


def check_plot_fig19_inset(result, out):
    """The local fold near the paper's 2.15 band; the nonlocal one over 20 % higher."""
    (_, local), (_, nonlocal_) = result["local"][0], result["nonlocal"][0]
    assert 1.95 < local < 2.35
    assert nonlocal_ > 1.2 * local


def check_plot_error_map(result, out):
    """The nonlocal model raises the crossing onset by more than 20 % at eps_h = 0.1."""
    assert result[("nonlocal", 0.001, 0.1)] > 0.2


def check_plot_regime_map(result, out):
    """Bent at Bu = 1, crossing at 3 for the local pair; the nonlocal pair at
    eps_h = 0.2 is still bent at Bu = 3 (its onset is higher)."""
    local = {(x, y): r for x, y, r in result["pair_local"]}
    nonlocal_ = {(x, y): r for x, y, r in result["pair_nonlocal"]}
    assert local[(1.0, 0.1)] == "bent" and local[(3.0, 0.2)] == "crossing"
    assert nonlocal_[(3.0, 0.2)] == "bent"


CHECKS = {
    "plot_hysteresis_study": check_plot_hysteresis_study,
    "plot_fig19_inset": check_plot_fig19_inset,
    "plot_error_map": check_plot_error_map,
    "plot_regime_map": check_plot_regime_map,
    "tip_model": check_tip_model,
    "asymptotics": check_asymptotics,
    "hysteresis": check_hysteresis,
    "experiments": check_experiments,
    "nonlocal_experiments": check_nonlocal_experiments,
    "nonlocal_regimes": check_nonlocal_regimes,
    "ansatz_shapes": check_ansatz_shapes,
    "toy_model": check_toy_model,
    "plot_unbundling_study": check_plot_unbundling_study,
    "scene_schematic": check_scene_schematic,
    "n_filaments": check_n_filaments,
    "unbundling": check_unbundling,
    "default_scene": check_default_scene,
    "two_filaments": check_two_filaments,
    "playback_demo": check_playback_demo,
}


def load_script(path: Path):
    """Import a script by path (its ``__main__`` block does not run)."""
    spec = importlib.util.spec_from_file_location(f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def quick_arguments(name: str, module) -> dict | None:
    """The test-resolution arguments of a script: its QUICK, else CALLS[name]."""
    quick = getattr(module, "QUICK", None)
    if quick is None:
        quick = CALLS.get(name)
    return None if quick is None else dict(quick)


def script_paths():
    return sorted(p for p in SCRIPTS.glob("*.py") if not p.name.startswith("_"))


@pytest.mark.parametrize("path", script_paths(), ids=lambda p: p.stem)
def test_script_follows_convention(path):
    """A guarded ``main`` taking ``out``, and QUICK arguments it accepts."""
    assert 'if __name__ == "__main__":' in path.read_text(), (
        f"{path.name}: put the work behind if __name__ == '__main__'"
    )
    module = load_script(path)
    main = getattr(module, "main", None)
    assert callable(main), f"{path.name} has no main(...)"
    params = inspect.signature(main).parameters
    assert "out" in params, f"{path.name}: main must accept the keyword `out`"
    if path.stem in TESTED_ELSEWHERE:
        return
    quick = quick_arguments(path.stem, module)
    assert quick is not None, (
        f"{path.name}: define QUICK = {{...}}, the keyword arguments of main for "
        "test resolution (a few seconds), see tests/test_scripts.py"
    )
    assert set(quick) <= set(params) - {"out"}, (
        f"{path.name}: QUICK names {sorted(set(quick) - set(params))}, not "
        "arguments of main"
    )


@pytest.mark.parametrize("path", script_paths(), ids=lambda p: p.stem)
def test_script_runs(path, tmp_path):
    """Run ``main`` at reduced resolution into tmp_path; check its physical fact."""
    name = path.stem
    if name in TESTED_ELSEWHERE:
        pytest.skip(f"run in {TESTED_ELSEWHERE[name]}")
    module = load_script(path)
    quick = quick_arguments(name, module)
    if quick is None:  # reported by test_script_follows_convention
        pytest.skip(f"{path.name} defines no QUICK arguments")
    result = module.main(out=tmp_path, **quick)
    pictures = [p for p in tmp_path.rglob("*") if p.suffix in {".png", ".mp4", ".gif"}]
    assert pictures and all(p.stat().st_size > 0 for p in pictures)
    if name in CHECKS:
        CHECKS[name](result, tmp_path)


@pytest.mark.slow
def test_two_filaments_nonlocal(tmp_path):
    """``--model nonlocal`` of Figs. 4-6: the nonlocal pair is weakly bent at Bu = 2
    and, unlike the local one, not bundled at Bu = 45 and 60 (still crossing), with
    E_b growing with Bu; its figures get the suffix ``_nonlocal`` and the local figure
    of the same folder is left byte-identical."""
    module = load_script(SCRIPTS / "two_filaments.py")
    local = tmp_path / "two_filaments_dynamics.png"
    local.write_bytes(b"the local figure")
    result = module.main(out=tmp_path, model="nonlocal", grid_points=64, t_end=1.0)
    assert {r["hydrodynamics_model"] for r in result.values()} == {"nonlocal"}
    regimes = {bu: r["regime"] for bu, r in result.items()}
    assert regimes == {
        2.0: "bent",
        10.0: "crossing",
        30.0: "crossing",
        45.0: "crossing",
        60.0: "crossing",
    }
    energy = [result[bu]["bending_energy"][0] for bu in sorted(result)]
    assert np.all(np.diff(energy) > 0)
    assert local.read_bytes() == b"the local figure"
    names = {p.name for p in tmp_path.glob("*.png")} - {local.name}
    assert names == {
        f"two_filaments_{kind}_nonlocal.png"
        for kind in ("dynamics", "energy", "steady")
    }


@pytest.mark.slow
def test_n_filaments_nonlocal(tmp_path):
    """``--model nonlocal`` of Fig. 9, the N = 3 ring (solved in full, n = 64): all
    three pairs cross at the same time by t = 0.05 and the three filaments keep equal
    bending energies (the full solve keeps the ring's symmetry); the figure is
    ``n_filaments_nonlocal.png``."""
    module = load_script(SCRIPTS / "n_filaments.py")
    result = module.main(
        out=tmp_path, model="nonlocal", grid_points=64, t_end=0.05, cases=("N = 3",)
    )
    ring = result["N = 3"]
    crossed = {ring["events"][f"cross {pair}"] for pair in ("1-3", "1-2", "2-3")}
    assert len(crossed) == 1 and 0 < crossed.pop() < 0.05
    assert ring["final"]["regime"] == "crossing"
    assert ring["final"]["hydrodynamics_model"] == "nonlocal"
    energy = np.array(ring["final"]["bending_energy"])
    assert np.ptp(energy) < 1e-8 * energy.mean() and energy.mean() > 1
    assert [p.name for p in tmp_path.glob("*.png")] == ["n_filaments_nonlocal.png"]
    with pytest.raises(ValueError, match=r"^cases must be among \['N = 3', "):
        module.main(out=tmp_path, cases=("N = 4",))


TWIST_EXEMPT = {  # scripts that build a scene but solve the paper's ansatz, not the PDE
    "ansatz_shapes": "the bundling ansatz (analysis/ansatz)",
    "ansatz_stability": "the linearised ansatz of Fig. 15 (no twist term, docs/twist.md)",
    "asymptotics": "the bundling ansatz (analysis/ansatz)",
    "scene_schematic": "draws the scenes, solves nothing",
}


@pytest.mark.parametrize("path", script_paths(), ids=lambda p: p.stem)
def test_script_solving_the_model_has_twist(path):
    """Every script that solves a scene takes ``twist`` (off by default) in ``main``
    and ``--twist`` on its command line (issue 30, docs/twist.md)."""
    text = path.read_text()
    if "Scene" not in text or path.stem in TWIST_EXEMPT:
        return
    params = inspect.signature(load_script(path).main).parameters
    assert "twist" in params and params["twist"].default is False, path.name
    assert '"--twist"' in text, f"{path.name}: add parser.add_argument('--twist')"


@pytest.mark.slow
def test_default_scene_with_twist_bundles(tmp_path):
    """``--twist`` of the default scene: with the twist-bend term the pair at Bu = 30
    bundles from straight (the paper's model crosses, check_default_scene), its
    validity block says the term was on (tau = Bu eps_h^2 ln(1/eps_a) = 2.07), and
    the files get the suffix ``_twist``. On n = 64: on n = 32 the search ends at its
    step budget without a steady state (under-resolved), its regime then depends on
    where it stopped."""
    module = load_script(SCRIPTS / "default_scene.py")
    result = module.main(out=tmp_path, grid_points=64, twist=True)
    assert result["residual"] < 1e-5  # steady (steady_state's tol)
    assert result["regime"] == "bundled"
    assert result["validity"]["twist"] is True
    assert result["validity"]["tau"] == pytest.approx(30 * 0.01 * np.log(1e3))
    assert "twist-bend" not in result["validity"]["verdict"]
    names = {p.name for p in tmp_path.iterdir()}
    assert {"default_scene_twist.h5", "default_scene_twist.png"} <= names
