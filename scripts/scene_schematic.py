"""Paper Figs. 2 (label ``geo``) and 8 (``Multi``): the set-up drawn from a scene.

Fig. 2: the symmetric pair of ``scenes/two_filaments.toml`` (bases h0 apart, length
L = h0/eps_h, clamped and rotated at s = 0). Fig. 8: six filaments evenly on the
circle of diameter h0 (``Scene.ring``), Bu_N = 40. Both are drawn by
:func:`bundling_pde.io.plotting.show_scene` from a scene file, as a user would see their
own scene before running it. Writes ``output/scene_pair.png`` and
``output/scene_ring.png``.

Run: ``python scripts/scene_schematic.py``
"""

from __future__ import annotations

from pathlib import Path

from bundling_pde.io.plotting import show_scene
from bundling_pde.model.scene import Scene

OUT = Path(__file__).parents[1] / "output"
PAIR = Path(__file__).parents[1] / "scenes" / "two_filaments.toml"
QUICK: dict = {}


def main(num_filaments: int = 6, out: Path = OUT) -> dict:
    """Draw both schematics; return the scenes drawn (the ring's scene file is
    written beside its picture)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ring = Scene.ring(num_filaments, 40.0, ring_number=True)
    ring_file = out / "scene_ring.toml"
    ring_file.write_text(ring.to_toml())
    show_scene(PAIR, out / "scene_pair.png")
    show_scene(ring_file, out / "scene_ring.png")
    return {"pair": Scene.from_file(PAIR), "ring": Scene.from_file(ring_file)}


if __name__ == "__main__":
    for name, scene in main().items():
        print(f"{name}: N = {scene.num_filaments}, Bu_j = {scene.bundling_number}")
