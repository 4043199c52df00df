"""The disk cache of the compiled kernels (numerics/jit_cache.py): every combination
of terms has its own entry, loaded in fresh processes in either order gives the rates
of the uncached (pure Python) kernels, and an edit of a term is never served from an
old entry. The progress note measures its pace after the first step."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bundling_pde.model import terms as tm
from bundling_pde.model.full import pair_rate_kernel
from bundling_pde.model.nonlocal_kernels import pair_kernel
from bundling_pde.numerics import interrupt, jit_cache
from bundling_pde.numerics.interrupt import StepMonitor
from bundling_pde.numerics.jit_cache import _CheckedFile, cached_jit, composition_key

from ..conftest import ROOT

# One script for every process: the rates of each named combination, in the order
# given, as JSON. Local pair kernels (every subset of the three pair terms), two local
# Jacobian kernels and two nonlocal pair kernels with the same signatures each (the
# combinations a key that ignores the terms would confuse).
SCRIPT = r"""
import itertools, json, math, sys
import numpy as np
from bundling_pde.model import terms as tm
from bundling_pde.model.full import pair_rate_kernel
from bundling_pde.model.jacobian_kernels import pair_jacobian_kernel
from bundling_pde.model.nonlocal_kernels import pair_kernel
from bundling_pde.model.nonlocal_model import _coefficients
from bundling_pde.model.operators import cell_centres, clamped_free_operators

N = 8
P = {"rotlet": (), "stokeslet": (math.log(1e-3), math.log(0.1)), "repulsion": (7.5e-3, 4.0)}
TERMS = (tm.ROTLET, tm.STOKESLET, tm.REPULSION)
s = cell_centres(N)
data = np.array([0.3 * s**2, -0.5 + 0.1 * s, 0.2 * s**3, 0.5 - 0.2 * s**2])
bases = np.array([[0.0, -0.5], [0.0, 0.5]])
bu = np.array([1.5, 0.7])
bands = clamped_free_operators(N).d4_bands

def local(names, jac):
    terms = tuple(t for t in TERMS if t.name in names)
    params = tuple(P[t.name] for t in terms)
    if jac:
        out = np.zeros((N, 7, 4, 4))
        pair_jacobian_kernel(terms)(data, out, bu, bands, bases, params)
    else:
        out = np.zeros_like(data)
        pair_rate_kernel(terms)(data, out, bu, bands, bases, params)
    return out

def nonlocal_(rotlet):
    out = np.zeros((2, N))
    kernel = pair_kernel(rotlet, "nonlocal", False)
    no_jac = (np.zeros((1, 2, 2)), np.zeros((1, 1, 1, 1)), np.zeros((1, 1, 1, 1)))
    kernel(data[:2], data[2:], data[2:] - 0.1, s, _coefficients(1.5, 1e-3, 0.1),
           *np.polynomial.legendre.leggauss(4), 4.0 / N, out, *no_jac)
    return out

result = {}
for case in json.loads(sys.argv[1]):
    kind, arg = case.split(":")
    if kind == "nonlocal":
        out = nonlocal_(arg)
    else:
        out = local(arg.split("+") if arg else (), kind == "jacobian")
    result[case] = out.ravel().tolist()
print(json.dumps(result))
"""

CASES = [
    "rate:",
    "rate:rotlet",
    "rate:stokeslet",
    "rate:repulsion",
    "rate:rotlet+stokeslet",
    "rate:rotlet+repulsion",
    "rate:stokeslet+repulsion",
    "rate:rotlet+stokeslet+repulsion",
    "jacobian:rotlet+stokeslet",
    "jacobian:rotlet+repulsion",
    "jacobian:stokeslet+repulsion",
    "jacobian:rotlet+stokeslet+repulsion",
    "nonlocal:off",
    "nonlocal:nonlocal",
]


def _run(cases, root=ROOT, disable_jit=False) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("NUMBA_DISABLE_JIT", None)
    if disable_jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps(cases)],
        env=env,
        cwd=root,
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    return {k: np.array(v) for k, v in json.loads(out.stdout).items()}


def test_each_combination_has_its_own_key():
    """Two combinations with one signature get different keys; one combination
    built twice the same key; a closure value the key cannot name is refused."""
    keys = {
        names: pair_rate_kernel(terms)._cache._bundling_key
        for names, terms in (
            ("rotlet+stokeslet", (tm.ROTLET, tm.STOKESLET)),
            ("rotlet+repulsion", (tm.ROTLET, tm.REPULSION)),
        )
    }
    assert len(set(keys.values())) == 2
    assert composition_key(pair_kernel("off", "nonlocal", False).py_func) != (
        composition_key(pair_kernel("nonlocal", "nonlocal", False).py_func)
    )
    # a chain nests closures of one code: the inner ones are walked too
    three = (tm.ROTLET.rate, tm.STOKESLET.rate, tm.REPULSION.rate)
    other = (tm.ROTLET.rate, tm.STOKESLET.rate, tm.RING_STOKESLET.rate)
    assert composition_key(tm.chain(three)) != composition_key(tm.chain(other))
    again = tm.chain((tm.ROTLET.rate, tm.STOKESLET.rate))
    assert composition_key(again) == composition_key(
        tm.chain((tm.ROTLET.rate, tm.STOKESLET.rate))
    )
    table = np.ones(3)
    with pytest.raises(TypeError, match="ndarray"):
        cached_jit(lambda x: x + table[0])


def test_every_kernel_of_the_package_is_compiled_by_cached_jit():
    """No ``numba.njit`` / ``numba.jit`` outside jit_cache.py: a kernel compiled
    with numba's own cache would be keyed without its composition and sources."""
    pattern = re.compile(
        r"\b(nb|numba)\.(njit|jit)\b|^from numba import .*\bn?jit\b", re.M
    )
    offenders = [
        str(path.relative_to(ROOT))
        for path in sorted((ROOT / "bundling_pde").rglob("*.py"))
        if path.name != "jit_cache.py" and pattern.search(path.read_text())
    ]
    assert offenders == [], f"use numerics.jit_cache.cached_jit in {offenders}"


def test_a_data_file_saved_for_another_key_is_refused(tmp_path):
    """The outcome of two processes saving two entries of one function at once:
    the index names, for key b, the data file of key a; it is not loaded."""
    cache_file = _CheckedFile(str(tmp_path), "kernel", ("stamp", 1))
    cache_file.save("key a", "code of a")
    assert cache_file.load("key a") == "code of a"
    index = cache_file._load_index()
    index["key b"] = index["key a"]
    cache_file._save_index(index)
    assert cache_file.load("key b") is None
    assert cache_file.load("key a") == "code of a"


@pytest.mark.slow
def test_cached_kernels_are_those_of_their_terms_in_either_order():
    """Every combination in two fresh processes (one order, then the other; the
    second loads what the first compiled) against the same kernels uncompiled."""
    reference = _run(CASES, disable_jit=True)
    forward = _run(CASES)
    backward = _run(CASES[::-1])
    for case in CASES:
        scale = np.abs(reference[case]).max() + 1e-300
        for got in (forward[case], backward[case]):
            np.testing.assert_allclose(got, reference[case], rtol=0, atol=1e-12 * scale)
    # the combinations do differ, so a swapped kernel would have been seen
    assert not np.allclose(reference["nonlocal:off"], reference["nonlocal:nonlocal"])
    assert not np.allclose(
        reference["jacobian:rotlet+stokeslet"], reference["jacobian:rotlet+repulsion"]
    )


@pytest.mark.slow
def test_an_edited_term_is_compiled_again(tmp_path):
    """A copy of the package; the rotlet doubled in terms.py only (the kernel's own
    file untouched, which numba's own cache would take as unchanged): the next
    process runs the new rotlet, not the entry the first one wrote."""
    shutil.copytree(
        ROOT / "bundling_pde",
        tmp_path / "bundling_pde",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    terms_py = tmp_path / "bundling_pde" / "model" / "terms.py"
    first = _run(["rate:", "rate:rotlet"], tmp_path)
    bending, before = first["rate:"], first["rate:rotlet"]
    source = terms_py.read_text()
    old = "return -dy / d2, dx / d2"
    assert source.count(old) == 1
    terms_py.write_text(source.replace(old, "return -2.0 * dy / d2, 2.0 * dx / d2"))
    after = _run(["rate:rotlet"], tmp_path)["rate:rotlet"]
    # rate = -d4 r + rotlet: the rotlet part doubled
    np.testing.assert_allclose(after - bending, 2 * (before - bending), rtol=1e-12)
    assert np.abs(before - bending).max() > 0.1
    cache = list((tmp_path / "bundling_pde" / "model" / "__pycache__").glob("*.nbi"))
    assert any("pair_rate_kernel" in p.name for p in cache)


def test_progress_note_paces_after_the_first_step(monkeypatch, caplog):
    """A first step of 28 s (compiling), then steps of 1 ms: no prediction of days;
    a run that compiled says so; a slow pace is predicted only after two steps and
    the note says what it measured."""
    # compiles before a run are not this run's: no note for them
    assert jit_cache.compile_note(jit_cache.compile_count()) is None
    clock = [0.0]
    monkeypatch.setattr(interrupt.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(
        interrupt, "compile_note", lambda since: "compiling kernels, once"
    )
    monitor = StepMonitor()
    monitor.t_end = 50.0
    monitor.start(0.0)
    with caplog.at_level("WARNING", logger="bundling_pde"):
        clock[0] = 28.0
        monitor(1e-6, 5e-6)  # the first step, with the compilation
        for k in range(2, 200):
            clock[0] += 1e-3
            monitor(k * 1e-2, 1e-2)
    notes = [r.getMessage() for r in caplog.records]
    assert notes == ["compiling kernels, once"]
    # a slow run: 1 s per step of 1e-3 after a fast first step
    caplog.clear()
    clock[0] = 0.0
    monkeypatch.setattr(interrupt, "compile_note", lambda since: None)
    monitor = StepMonitor()
    monitor.notice_after = 0.5
    monitor.t_end = 50.0
    monitor.start(0.0)
    with caplog.at_level("WARNING", logger="bundling_pde"):
        for k in range(1, 15):
            clock[0] += 1.0
            monitor(k * 1e-3, 1e-3)
            if k <= 2:
                assert not caplog.records  # no prediction before two more steps
    (note,) = [r.getMessage() for r in caplog.records]
    assert "at this pace about" in note and "steps after the first" in note


def test_progress_note_ignores_the_pace_of_replayed_chunks(monkeypatch, caplog):
    """The compiled engine reports its attempts in chunks of 32, at once after each:
    after 28 s of compiling, the replay of the first chunk (0.1 ms an attempt, steps
    doubling from 2e-6) would predict 2e-4 s * 50 / 1.2e-5 = 14 min, more than five
    times the 28 s so far; the pace is measured over a tenth of
    `notice_after` of wall time instead, across chunks (50 ms each): the run that
    compiled says so, and nothing predicts a slow run that is fast."""
    clock = [0.0]
    monkeypatch.setattr(interrupt.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(
        interrupt, "compile_note", lambda since: "compiling kernels, once"
    )
    monitor = StepMonitor()
    monitor.t_end = 50.0
    monitor.start(0.0)
    t, dt = 0.0, 1e-6
    with caplog.at_level("WARNING", logger="bundling_pde"):
        clock[0] = 28.0
        for _ in range(30):
            for _ in range(32):
                dt = min(1e-2, 2 * dt)
                t += dt
                clock[0] += 1e-4
                monitor(t, dt)
            clock[0] += 0.05
    assert [r.getMessage() for r in caplog.records] == ["compiling kernels, once"]
