"""The interactive 3D view: the plotly figure is the run, the page is offline and
draws in a real headless Chromium (Debian's package), and its slider moves it."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bundling_pde.cli import main
from bundling_pde.io import html_view
from bundling_pde.io.storage import load_run
from bundling_pde.model.operators import cell_centres
from bundling_pde.model.scene import Scene
from bundling_pde.solve.scene import solve_scene


@pytest.fixture(scope="module")
def pair_run(tmp_path_factory):
    """Bu = 30 pair from straight to its crossing (31 stored states)."""
    path = tmp_path_factory.mktemp("pair") / "pair.h5"
    solve_scene(
        Scene.two_filaments(30.0), 0.3, grid_points=32, interval=0.01, storage_path=path
    )
    stored = load_run(path)
    stored.storage.close()
    return path, stored


@pytest.fixture(scope="module")
def three_run(tmp_path_factory):
    """Three unequal filaments, the third reversed (Bu = -5)."""
    path = tmp_path_factory.mktemp("three") / "three.h5"
    scene = Scene([[0, -0.5], [0, 0.5], [0.9, 0.1]], [10.0, 10.0, -5.0])
    solve_scene(scene, 0.1, grid_points=32, interval=0.02, storage_path=path)
    return path


def test_figure_is_the_run(pair_run):
    """Every frame draws the stored state (in units of L), with its E_b marker."""
    path, stored = pair_run
    fig = html_view.plot_run_3d(path)
    eps_h = stored.scene.eps_h
    shown = fig.layout.meta["frame_indices"]
    assert shown == list(range(31))  # 31 states: none left out
    assert len(fig.frames) == 31
    s = cell_centres(32)
    energy = stored.bending_energy
    for frame, i in zip(fig.frames, shown, strict=True):
        assert list(frame.traces) == [0, 1, 2]
        for k in range(2):
            np.testing.assert_allclose(frame.data[k].x, eps_h * stored.positions[i, k, 0], rtol=1e-6, atol=1e-8)  # fmt: skip
            np.testing.assert_allclose(frame.data[k].y, eps_h * stored.positions[i, k, 1], rtol=1e-6, atol=1e-8)  # fmt: skip
        np.testing.assert_allclose(frame.data[2].x, stored.times[i])
        np.testing.assert_allclose(frame.data[2].y, energy[i])
    np.testing.assert_allclose(fig.data[0].z, s, rtol=1e-6)
    # the clamped bases and the full E_b(t) curves (log time: t = 0 left out)
    bases = [t for t in fig.data if t.name and t.name.startswith("base")]
    np.testing.assert_allclose([[b.x[0], b.y[0]] for b in bases], eps_h * stored.scene.bases)  # fmt: skip
    curves = [t for t in fig.data if t.name and t.name.startswith("E_b")]
    assert fig.layout.xaxis.type == "log"
    for k, curve in enumerate(curves):
        np.testing.assert_allclose(curve.x, stored.times[1:])
        np.testing.assert_allclose(curve.y, energy[1:, k])
    # fixed axes holding every state: the picture does not jump between frames
    x0, x1 = fig.layout.scene.xaxis.range
    y0, y1 = fig.layout.scene.yaxis.range
    assert x0 < eps_h * stored.positions[:, :, 0].min()
    assert x1 > eps_h * stored.positions[:, :, 0].max()
    assert y0 < eps_h * stored.positions[:, :, 1].min()
    assert y1 > eps_h * stored.positions[:, :, 1].max()
    assert tuple(fig.layout.scene.zaxis.range) == (0, 1)
    # slider: one step per frame, labelled with its time
    steps = fig.layout.sliders[0].steps
    assert [float(st.label) for st in steps] == pytest.approx(stored.times, rel=1e-2)
    assert [list(st.args[0]) for st in steps] == [[str(m)] for m in range(31)]
    title = fig.layout.title.text
    for part in ("2 filaments", "Bu = (30, 30)", "= 0.001", "= 0.1", "k = 3000", "q = 4", "n = 32"):  # fmt: skip
        assert part in title
    assert [t.name for t in fig.data[:2]] == ["filament 1, Bu = 30", "filament 2, Bu = 30"]  # fmt: skip


def test_true_proportions_and_stretch(pair_run):
    """True proportions: box edges in the ratio of the axis ranges; stretched: a
    cube, with the factor in the axis titles."""
    path, stored = pair_run
    fig = html_view.plot_run_3d(path)
    scene = fig.layout.scene
    width = scene.xaxis.range[1] - scene.xaxis.range[0]
    assert scene.yaxis.range[1] - scene.yaxis.range[0] == pytest.approx(width)
    ratio = scene.aspectratio
    assert ratio.x / ratio.z == pytest.approx(width / 1.0)  # z = s spans L
    assert ratio.y / ratio.z == pytest.approx(width)
    xy = stored.scene.eps_h * stored.positions  # units of L
    extent = max(np.ptp(xy[:, :, 0]), np.ptp(xy[:, :, 1]))
    assert extent < width < 1.2 * extent  # tight around every state
    assert scene.xaxis.title.text == "x / L"
    factor = fig.layout.meta["stretch"]
    assert factor == pytest.approx(1 / width)
    buttons = fig.layout.updatemenus[1].buttons
    assert [b.label for b in buttons] == ["true proportions", "stretch x, y"]
    view = buttons[1].args[0]
    assert view["scene.aspectratio"] == {"x": 1.0, "y": 1.0, "z": 1.0}
    assert f"stretched ×{factor:.3g}" in view["scene.xaxis.title.text"]
    assert f"stretched ×{factor:.3g}" in view["scene.yaxis.title.text"]
    assert buttons[0].args[0]["scene.aspectratio"] == {"x": width, "y": width, "z": 1.0}  # fmt: skip
    fig = html_view.plot_run_3d(path, stretched=True)
    assert fig.layout.scene.aspectratio.x == fig.layout.scene.aspectratio.z
    assert "stretched" in fig.layout.scene.xaxis.title.text


def test_reversed_filament_marked(three_run):
    """A negative Bu is named reversed and drawn dashed, its base an x."""
    fig = html_view.plot_run_3d(three_run)
    lines = fig.data[:3]
    assert [t.name for t in lines] == [
        "filament 1, Bu = 10",
        "filament 2, Bu = 10",
        "filament 3, Bu = -5 (reversed)",
    ]
    assert [t.line.dash for t in lines] == ["solid", "solid", "dash"]
    assert len({t.line.color for t in lines}) == 3
    bases = [t for t in fig.data if t.name and t.name.startswith("base")]
    assert [b.marker.symbol for b in bases] == ["circle", "circle", "x"]
    assert "Bu = (10, 10, -5)" in fig.layout.title.text


def test_decimation(pair_run):
    """At most max_frames states, first and last kept; the page says so."""
    path, stored = pair_run
    fig = html_view.plot_run_3d(path, max_frames=8)
    shown = fig.layout.meta["frame_indices"]
    assert len(fig.frames) == len(shown) == 8
    assert shown[0] == 0 and shown[-1] == 30 and np.all(np.diff(shown) > 0)
    assert "showing 8 of 31 stored states" in fig.layout.annotations[1].text
    full = html_view.plot_run_3d(path)
    assert "all 31 stored states" in full.layout.annotations[1].text
    # the rule: frames x filaments x points stays within the budget
    assert html_view.html_frame_count(10_000, 6, 256, 10_000) == (
        html_view.MAX_FRAME_POINTS // (6 * 256)
    )
    assert html_view.html_frame_count(2001, 2, 128, 240) == 240
    assert html_view.html_frame_count(5, 2, 128, 240) == 5
    with pytest.raises(ValueError, match="max_frames must be an integer >= 2"):
        html_view.plot_run_3d(path, max_frames=1)


def test_tuple_input(pair_run):
    """(scene, times, positions) gives the figure of the stored run."""
    path, stored = pair_run
    a = html_view.plot_run_3d(path, max_frames=5)
    b = html_view.plot_run_3d((stored.scene, stored.times, stored.positions), max_frames=5)  # fmt: skip
    assert a.to_json() == b.to_json()
    with pytest.raises(ValueError, match=r"positions must have shape \(times, 2, 2, n\)"):  # fmt: skip
        html_view.plot_run_3d((stored.scene, stored.times, stored.positions[:, :1]))
    with pytest.raises(ValueError, match="times must have one entry per stored state"):
        html_view.plot_run_3d((stored.scene, stored.times[:3], stored.positions))
    with pytest.raises(TypeError, match="tuple"):
        html_view.plot_run_3d((stored.scene, stored.times))
    with pytest.raises(ValueError, match="does not exist"):
        html_view.plot_run_3d(path.with_name("missing.h5"))


def test_page_is_self_contained(pair_run, tmp_path):
    """plotly.js is inside the page; no script is fetched from a network."""
    path, _ = pair_run
    page = html_view.write_html(path, tmp_path / "sub" / "view.html")
    text = page.read_text(encoding="utf-8")
    assert page.stat().st_size < 10e6
    assert not re.search(r"<script[^>]*\bsrc=", text)  # every script inline
    assert not re.search(r"""<link[^>]*href=["']?https?:""", text)
    assert "Plotly.newPlot" in text and "Plotly.addFrames" in text
    import plotly

    assert f"plotly.js v{plotly.__version__[:1]}" in text or "plotly.js v" in text
    assert text.count("<script") >= 2  # plotly.js itself and the figure


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_play_html(capsys, pair_run, tmp_path):
    """`play --html` writes the page into the play folder, or to the path given."""
    path, _ = pair_run
    code, out, err = run_cli(capsys, "play", path, "--html", "--out", tmp_path / "p")
    assert code == 0, err
    data = json.loads(out)
    assert Path(data["files"]["html"]) == tmp_path / "p" / "view.html"
    assert data["html_frames"] == 31
    assert data["html_bytes"] == (tmp_path / "p" / "view.html").stat().st_size
    assert "vtk" not in data["files"]
    code, out, _ = run_cli(capsys, "play", path, "--html", tmp_path / "page.html")
    assert code == 0 and json.loads(out)["files"]["html"] == str(tmp_path / "page.html")
    assert (tmp_path / "page.html").stat().st_size > 1e6
    # a folder for the page, a file for the VTK folder: one line, exit 2
    for opt, target, word in [("--html", tmp_path, "is a folder"), ("--vtk", tmp_path / "page.html", "is a file")]:  # fmt: skip
        code, out, err = run_cli(
            capsys, "play", path, opt, target, "--out", tmp_path / "q"
        )
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
        assert opt in err and word in err and str(target) in err


# --- in a real browser ---------------------------------------------------------

CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="chromium is not installed (apt-get install chromium; .ci/run does)",
)
BLUE, ORANGE = (  # filaments 1 and 2 (matplotlib's first colours: blue, orange)
    np.array([int(c[i : i + 2], 16) for i in (1, 3, 5)])
    for c in html_view._colors()[:2]
)
WIDTH, HEIGHT = 1000, 700


def chromium(jobs: list[tuple[str, Path | None]], tmp_path: Path) -> list[str]:
    """Load each (url, screenshot or None) in headless Chromium, all at once, with
    every network request failing; return each DOM after the page settled (empty
    for a screenshot, which is written to its path)."""
    assert CHROMIUM is not None, "chromium must be installed in CI (.ci/run does)"
    procs = []
    for k, (url, screenshot) in enumerate(jobs):
        args = [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",  # WebGL in software
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--proxy-server=http://127.0.0.1:9",  # network off: nothing reachable
            "--host-resolver-rules=MAP * ~NOTFOUND",
            f"--user-data-dir={tmp_path / f'profile{k}'}",
            "--virtual-time-budget=4000",
            f"--window-size={WIDTH},{HEIGHT}",
            f"--screenshot={screenshot}" if screenshot else "--dump-dom",
            url,
        ]
        procs.append(
            subprocess.Popen(
                args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
            )
        )
    doms = []
    for proc in procs:
        out, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, err[-2000:]
        doms.append(out)
    return doms


def pixels(png: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(png) as im:
        return np.asarray(im.convert("RGB"), dtype=float)


def near(img: np.ndarray, color: np.ndarray, tol: float = 60) -> np.ndarray:
    return np.linalg.norm(img - color, axis=-1) < tol


@needs_chromium
@pytest.mark.slow
def test_page_in_chromium(pair_run, tmp_path):
    """Offline, the page draws both filaments in WebGL; the slider (frame in the
    address) moves the picture from the straight start to the crossing."""
    path, stored = pair_run
    page = html_view.write_html(path, tmp_path / "view.html")
    url = page.resolve().as_uri()
    last = len(stored.times) - 1

    shots = {k: tmp_path / f"frame{k}.png" for k in (0, last)}
    dom, *_ = chromium(
        [(f"{url}#frame={last}&stretch=1", None)]
        + [(f"{url}#frame={k}&stretch=1", shot) for k, shot in shots.items()],
        tmp_path,
    )
    assert 'data-ready="1"' in dom  # the frame was animated to, without errors
    shown = re.sub(r"<script\b.*?</script>", "", dom, flags=re.DOTALL)
    assert "<canvas" in shown and "WebGL is not supported" not in shown
    # the slider's label shows the time of the frame chosen
    assert f">t / T_b = {stored.times[last]:.3g}<" in shown

    first, end = pixels(shots[0]), pixels(shots[last])
    assert first.shape == (HEIGHT, WIDTH, 3)
    scene = (slice(int(0.08 * HEIGHT), int(0.75 * HEIGHT)), slice(0, int(0.56 * WIDTH)))
    for img in (first, end):
        area = img[scene]
        assert area.std() > 10  # not blank
        # both filaments are drawn in the 3D scene (WebGL), not only the 2D panel
        assert near(area, BLUE).sum() > 300 and near(area, ORANGE).sum() > 300
    # the picture moved: the filament pixels of the two frames barely overlap
    a, b = near(first[scene], BLUE), near(end[scene], BLUE)
    overlap = (a & b).sum() / min(a.sum(), b.sum())
    assert overlap < 0.5
    # straight at t = 0: filament 1 is a thin vertical line; crossed at the end it
    # spans more columns of the picture
    cols = [np.ptp(np.nonzero(m)[1]) for m in (a, b)]
    assert cols[1] > 1.5 * cols[0]
