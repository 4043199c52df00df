"""The rules of ``benchmarks/bench_peers.py``: the cost at a tip error, PASS or FAIL
against the goal ratios, the generated page, and the step budgets that decide which
runs exist (so that its table does not depend on how busy the machine is)."""

from __future__ import annotations

import importlib
import math
import re
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
NAN = math.nan


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        yield importlib.import_module("bench_peers")
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_cost_at_takes_the_fastest_run_that_reliably_meets_the_target(bench):
    runs = [  # (rtol, wall, tip error), out of order
        (1e-4, 0.5, 2e-7),
        (1e-2, 0.1, 5e-7),  # a lucky loose run: 1e-3 misses 1e-6 again
        (1e-3, 0.3, 3e-6),
        (1e-5, 0.4, 1e-9),  # faster than the 1e-4 run (timing noise)
    ]
    assert bench.cost_at(runs, 1e-6) == 0.4  # from 1e-4 on every run meets it
    assert bench.cost_at(runs, 1e-8) == 0.4  # only the tightest run meets it
    assert math.isnan(bench.cost_at(runs, 1e-10))  # none does
    assert math.isnan(bench.cost_at([], 1e-6))
    assert math.isnan(bench.cost_at([(1e-6, 0.1, 1e-9), (1e-8, 0.2, 1e-5)], 1e-6))


def test_a_contender_settles_after_two_runs_below_a_tenth_of_the_targets(bench):
    assert not bench.settled([(1e-2, 0.1, 1e-12)])  # one lucky loose run
    assert bench.settled([(1e-2, 0.1, 1e-12), (1e-3, 0.2, 5e-10)])
    assert not bench.settled([(1e-2, 0.1, 1e-12), (1e-3, 0.2, 2e-9)])


def test_verdict_against_the_goal_ratio(bench):
    verdict = bench.peers_page.verdict
    assert verdict(1.0, 1.5, 1.5) == "PASS"  # at the goal
    assert verdict(1.0, 1.49, 1.5) == "FAIL"
    assert verdict(NAN, 0.1, 1.5) == "FAIL"  # ours does not reach the tip error
    assert verdict(NAN, NAN, 1.5) == "FAIL"
    assert verdict(1.0, NAN, 1.5) == "PASS"  # the peer does not, within its budget
    assert verdict(1.0, 9.0, 1.5, complete=False) == "UNDECIDED"  # wall guard


def _result(label, ours, cvode, bdf, *, guard=None):
    cost = {"ours": ours, "cvode fd-band": cvode, "scipy bdf +jac": bdf}
    cost['solver="cvode"'] = {1e-6: 1.0, 1e-8: NAN}
    return dict(label=label, cost=cost, pypde="t = 0.01 of 3", guard=guard)


def test_goal_table_and_summary(bench):
    page = bench.peers_page
    peers = [c for c in bench.CONTENDERS if c != bench.OURS]
    good = _result("good", {1e-6: 1.0, 1e-8: 2.0}, {1e-6: 2.0, 1e-8: NAN},
                   {1e-6: 2.0, 1e-8: 4.0})  # fmt: skip
    table, found = page.goal_table([good], bench.TARGETS, peers)
    assert found == ["PASS"] * 4 and page.summary(found).endswith("**met**.")
    assert "| good | 1e-06 | 1.000 s | 2.00 (2.000 s) | **PASS** |" in table
    slow = _result("slow", {1e-6: 1.0, 1e-8: NAN}, {1e-6: 1.2, 1e-8: 1.0},
                   {1e-6: 2.5, 1e-8: 1.0})  # fmt: skip
    cut = _result("cut", {1e-6: 1.0, 1e-8: 1.0}, {1e-6: 9.0, 1e-8: 9.0},
                  {1e-6: 9.0, 1e-8: 9.0}, guard="wall guard hit")  # fmt: skip
    table, found = page.goal_table([good, slow, cut], bench.TARGETS, peers)
    assert found[4:8] == ["FAIL", "PASS", "FAIL", "FAIL"]
    assert found[8:] == ["UNDECIDED"] * 4
    assert "| slow | 1e-08 | not reached | 1.000 s | **FAIL** |" in table
    assert "cut (wall guard hit)" in table
    assert page.summary(found) == (
        "5 of 12 entries pass, 4 undecided (wall guard): the goal is **not met**."
    )


def test_page_has_the_run_and_no_internal_references(bench, tmp_path, monkeypatch):
    page = bench.peers_page
    monkeypatch.setattr(page, "PAGE", tmp_path / "peers.md")
    result = _result("cell", {1e-6: 1.0, 1e-8: 2.0}, {1e-6: 1.0, 1e-8: 1.0},
                     {1e-6: 1.0, 1e-8: 1.0})  # fmt: skip
    meta = dict(
        command="python benchmarks/bench_peers.py --write", start="18:00 UTC",
        wall=12.0, load_before="load average: 1.00, 1.00, 1.00",
        load_after="load average: 2.00, 1.00, 1.00", ours="RosenbrockSolver",
        targets=bench.TARGETS, peers=[c for c in bench.CONTENDERS if c != "ours"],
        interval="0.05", budgets="ours: 10 step attempts",
        pypde_budget="5 rate evaluations",
    )  # fmt: skip
    text = page.write_page([result], meta, ["raw line one", "raw line two"]).read_text()
    for part in (meta["command"], "1.00, 1.00, 1.00 before", "2.00, 1.00, 1.00 after",
                 "raw line one", "ours: 10 step attempts", "git commit:",
                 "0 of 4 entries pass", "k = 3000"):  # fmt: skip
        assert part in text
    assert re.search(r"\b(issue|stop|item)s? #?\d+\b", text, re.I) is None


def test_step_budgets_end_runs_as_not_reached(bench, monkeypatch):
    """A spent budget is "not reached", the same on any machine; a sufficient one is
    not (CVODE's steps, SciPy's rate evaluations, our step attempts)."""
    scene = bench.Scene.two_filaments(30.0)
    problem = bench.Problem(scene, None, bench.make_pde(scene))
    tight = {name: 5 for name in bench.STEP_BUDGETS}
    monkeypatch.setattr(bench, "BUDGETS", tight)
    for name in ("ours", "cvode fd-band", "scipy bdf +jac", 'solver="cvode"'):
        with pytest.raises(bench.NotReached):
            bench.CONTENDERS[name](problem, 0.01, 1e-4)
    monkeypatch.setattr(bench, "BUDGETS", dict(bench.STEP_BUDGETS))
    first, _ = bench.run_cvode_band(problem, 0.01, 1e-4)
    again, _ = bench.run_cvode_band(problem, 0.01, 1e-4)
    assert (first == again).all()  # deterministic
    data, what = bench.run_scipy_bdf(problem, 0.01, 1e-4)
    assert data.shape == first.shape and "rate evaluations" in what
