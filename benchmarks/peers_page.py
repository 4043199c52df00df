"""The page ``docs/peers.md`` that ``bench_peers.py --write`` generates.

:func:`verdict` decides one entry of the goal (a cell, a tip error, a peer): PASS
when our cost is at most the peer's over the goal ratio (:data:`GOALS`), FAIL when it
is not or when ours does not reach the tip error, UNDECIDED when the cell's wall guard
cut its ladder short. :func:`goal_table` is the Markdown table of every entry,
:func:`write_page` the whole page: the command, the date, the git commit, the load
average before and after, the table, the summary and the raw lines of the run.
"""

from __future__ import annotations

import math
import os
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).parents[1]
PAGE = ROOT / "docs" / "peers.md"
GOALS = {"cvode fd-band": 1.5, "scipy bdf +jac": 2.0}
"""dict: the goal, peer -> smallest ratio (peer's cost over ours) that passes"""
PASS, FAIL, UNDECIDED = "PASS", "FAIL", "UNDECIDED"


def verdict(ours: float, other: float, goal: float, *, complete: bool = True) -> str:
    """PASS, FAIL or UNDECIDED for one entry.

    Args:
        ours (float): our cost at the tip error (NaN: not reached)
        other (float): the peer's cost (NaN: not reached within its step budget or
            the ladder, which ours then beats)
        goal (float): the smallest ratio ``other / ours`` that passes
        complete (bool): whether the cell's ladder ran to its end (`False`: the wall
            guard stopped it, and tighter runs could have changed either cost)
    """
    if not complete:
        return UNDECIDED
    if not math.isfinite(ours):
        return FAIL
    if not math.isfinite(other):
        return PASS
    return PASS if other / ours >= goal else FAIL


def _seconds(cost: float) -> str:
    return f"{cost:.3f} s" if math.isfinite(cost) else "not reached"


def _ratio(ours: float, other: float) -> str:
    if math.isfinite(ours) and math.isfinite(other):
        return f"{other / ours:.2f} ({other:.3f} s)"
    return _seconds(other)


def goal_table(results: list[dict], targets, peers) -> tuple[str, list[str]]:
    """The Markdown table (one row per cell and tip error: our cost, each peer's
    cost over ours, the verdict against :data:`GOALS`) and the list of verdicts."""
    head = ["cell", "tip error", "ours"]
    for peer in peers:
        head.append(f"{peer} / ours")
        if peer in GOALS:
            head.append(f">= {GOALS[peer]:g}")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    found = []
    for res in results:
        label = res["label"] + (" (wall guard hit)" if res["guard"] else "")
        for target in targets:
            ours = res["cost"]["ours"][target]
            row = [label, f"{target:.0e}", _seconds(ours)]
            for peer in peers:
                other = res["cost"][peer][target]
                row.append(_ratio(ours, other))
                if peer in GOALS:
                    found.append(
                        verdict(ours, other, GOALS[peer], complete=not res["guard"])
                    )
                    row.append(f"**{found[-1]}**")
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines), found


def summary(found: list[str]) -> str:
    """One sentence: how many entries pass, and whether the goal is met."""
    passed = found.count(PASS)
    met = "met" if found and passed == len(found) else "not met"
    undecided = found.count(UNDECIDED)
    extra = f", {undecided} undecided (wall guard)" if undecided else ""
    return f"{passed} of {len(found)} entries pass{extra}: the goal is **{met}**."


def _numbers(load: str) -> str:
    """``"load average: 1.00, 2.00, 3.00"`` -> ``"1.00, 2.00, 3.00"``."""
    return load.split(":", 1)[-1].strip()


def git_commit() -> str:
    """The checkout's commit, and whether tracked files differ from it."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
            text=True, check=True,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
            capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return head + (" with uncommitted changes to tracked files" if dirty else "")


METHOD = """\
Each cell is one scene on n = 128 points from the straight start to its end time.
Ours is the default path of a user, `solve_scene(scene, t_end, grid_points=128,
rtol=rtol, atol=rtol / 100)` (the package's default solver, engine and scheme when
the page was written, trackers at {interval}); the peers are SUNDIALS CVODE with its
own banded finite-difference Jacobian on our compiled rate (`cvode fd-band`), SciPy's
BDF with our sparse Jacobian (`scipy bdf +jac`) and our registration
`solver="cvode"` (CVODE with our Jacobian and the guard rails). Every contender runs
the same ladder of rtol (atol = rtol / 100), interleaved: at each rtol each contender
runs in turn, so that the load of the shared machine hits all alike. Its error is the
largest deviation of a filament tip from a tight reference run of the same
discretisation; its cost at a tip error E is the wall time of its fastest run that
reliably meets E (that run and every tighter one have error <= E; best of three for
runs under 0.5 s). A ratio is the peer's cost over ours: above 1 ours is faster. The
goal: at least {cvode:g} against `cvode fd-band` and {bdf:g} against `scipy bdf +jac`
in every cell at both tip errors. Which runs exist is bounded by steps, not by wall
time ({budgets}), so the rows are the same on a busy and an idle machine; only the
times move with the load. The scenes' dynamics use the repulsion prefactor k = 3000,
our calibration (the paper gives none)."""


def write_page(results: list[dict], meta: dict, lines: list[str]) -> Path:
    """Write :data:`PAGE` from the cells' `results`, the run's `meta` (command,
    start, loads, interval, budgets, ours, targets, peers) and its raw `lines`."""
    table, found = goal_table(results, meta["targets"], meta["peers"])
    stamp = time.strftime("%d %b %Y %H:%M UTC", time.gmtime())
    method = METHOD.format(
        interval=meta["interval"], budgets=meta["budgets"],
        cvode=GOALS["cvode fd-band"], bdf=GOALS["scipy bdf +jac"],
    )  # fmt: skip
    pypde = ["| cell | py-pde ScipySolver, rtol 1e-6 |", "|---|---|"]
    pypde += [f"| {res['label']} | {res['pypde']} |" for res in results]
    text = [
        "# Peers: the default solve against CVODE and SciPy BDF",
        "",
        "This page is generated: `python benchmarks/bench_peers.py --write` rewrites "
        "it (do not edit it by hand).",
        "",
        f"- command: `{meta['command']}`",
        f"- written: {stamp} (run started {meta['start']}, {meta['wall']:.0f} s wall)",
        f"- git commit: {git_commit()}",
        f"- machine: {os.cpu_count()} cores; load average (1, 5, 15 min) "
        f"{_numbers(meta['load_before'])} before the run, "
        f"{_numbers(meta['load_after'])} after it",
        f"- ours ran: {meta['ours']}",
        "",
        method,
        "",
        "## The goal, cell by cell",
        "",
        table,
        "",
        summary(found),
        "",
        "## py-pde's ScipySolver",
        "",
        "BDF with SciPy's dense finite-difference Jacobian, at rtol 1e-6 within "
        f"{meta['pypde_budget']} (not part of the goal):",
        "",
        *pypde,
        "",
        "## Raw output",
        "",
        "```text",
        *lines,
        "```",
        "",
    ]
    PAGE.write_text("\n".join(text))
    return PAGE
