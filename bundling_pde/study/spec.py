"""A study file: a task, a scene, the task's options and the grid of cases.

The file is TOML::

    task = "steady"                        # steady | continue | run | reverse | sweep
    scene = "../scenes/two_filaments.toml" # relative to the study file, or [scene]
    [options]                              # the task's options
    grid_points = 64
    [grid]                                 # every combination is one case
    bu = [1.0, 2.0, 3.0]
    eps_h = [0.05, 0.1]

Instead of a path, an inline ``[scene]`` table in scene-file form (``eps_a``,
``[[scene.filament]]`` or ``[scene.ring]``, ``[scene.repulsion]``, ...) may be given.
Keys and values are checked when the file is read; every error is a ValueError
naming the key and what it allows (see :mod:`~bundling_pde.study.options` and
:mod:`~bundling_pde.study.grid`).

.. autosummary::
   :nosignatures:

   Study
   load_study
   parse_study
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..model.scene import Scene
from .grid import Case, check_key, expand_cases, flatten_keys
from .options import TASK_OPTIONS, check_options

STUDY_KEYS = ("task", "scene", "options", "grid", "variant", "description")
"""tuple: the top-level keys of a study file"""


@dataclass
class Study:
    """A parsed, checked study.

    Attributes:
        task (str): a key of :data:`~bundling_pde.study.options.TASK_OPTIONS`
        scene (dict): the scene in scene-file form
        options (dict): the task's options, defaults filled in
        grid (dict): grid key -> list of values
        variants (list of dict): the ``[[variant]]`` tables
        cases (list of :class:`~bundling_pde.study.grid.Case`)
        source (Path or None): the study file
    """

    task: str
    scene: dict
    options: dict
    grid: dict
    variants: list = field(default_factory=list)
    cases: list[Case] = field(default_factory=list)
    source: Path | None = None

    @property
    def grid_keys(self) -> list[str]:
        """list of str: the columns that identify a case (``variant`` first)"""
        return (["variant"] if self.variants else []) + list(self.grid)


def load_study(path: str | Path, *, overrides: dict | None = None) -> Study:
    """Read and check a study file (a scene path in it is relative to the file).

    Args:
        path: the study file
        overrides (dict or None): changes to the file (e.g. a quick trial at a
            coarser grid): ``options`` and ``grid`` entries replace those of the
            file key by key (grid keys dotted); ``task``, ``scene`` and ``variant``
            replace the file's
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"study file {path}: not UTF-8 text ({err.reason})") from None
    except OSError as err:
        raise ValueError(
            f"study file {path}: cannot be read ({err.strerror})"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"study file {path}: not valid TOML ({err})") from None
    if overrides:
        data = _override(data, overrides)
    try:
        study = parse_study(data, base_dir=path.parent)
    except ValueError as err:
        raise ValueError(f"study file {path}: {err}") from None
    study.source = path
    return study


def _override(data: dict, overrides: dict) -> dict:
    """`data` with `overrides` applied (see :func:`load_study`)."""
    out = dict(data)
    for key, value in overrides.items():
        if key == "options":
            out["options"] = {**data.get("options", {}), **value}
        elif key == "grid":
            out["grid"] = {**flatten_keys(data.get("grid", {})), **value}
        else:
            out[key] = value
    return out


def parse_study(data: dict[str, Any], *, base_dir: str | Path = ".") -> Study:
    """Check the dictionary of a study file and expand its cases.

    Args:
        data (dict): the parsed TOML
        base_dir: folder a scene path is relative to

    Raises:
        ValueError: naming the key and the allowed values
    """
    unknown = sorted(set(data) - set(STUDY_KEYS))
    if unknown:
        raise ValueError(f"unknown key(s) {unknown}; allowed: {list(STUDY_KEYS)}")
    task = data.get("task")
    if task not in TASK_OPTIONS:
        raise ValueError(f"task must be one of {sorted(TASK_OPTIONS)}, got {task!r}")
    scene = _scene_dict(data.get("scene"), Path(base_dir))
    options = check_options(task, data.get("options", {}))
    grid = _grid(task, data.get("grid", {}))
    variants = _variants(task, data.get("variant", []))
    cases = expand_cases(task, scene, options, grid, variants)
    return Study(task, scene, options, grid, variants, cases)


def _scene_dict(scene, base_dir: Path) -> dict:
    """The scene table: read from a path, or inline; checked by building it."""
    if isinstance(scene, str):
        path = base_dir / scene
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise ValueError(f"scene = {scene!r}: cannot read {path} ({err})") from None
    elif isinstance(scene, dict):
        data = scene
    else:
        raise ValueError(
            "scene must be a scene file path (relative to the study file) or a "
            f"[scene] table, got {scene!r}"
        )
    try:
        Scene.from_dict(data)
    except (ValueError, TypeError) as err:
        raise ValueError(f"scene: {err}") from None
    return data


def _grid(task: str, grid) -> dict[str, list]:
    """The grid table as dotted key -> non-empty list of values."""
    if not isinstance(grid, dict):
        raise ValueError(f"grid: must be a table of lists of values, got {grid!r}")
    grid = flatten_keys(grid)
    for key, values in grid.items():
        check_key(task, key)
        if not isinstance(values, list) or not values:
            raise ValueError(
                f"grid.{key} must be a non-empty list of values, got {values!r}"
            )
        if key == "variant":
            raise ValueError("grid: 'variant' is reserved for [[variant]] names")
    return grid


def _variants(task: str, variants) -> list[dict]:
    """The ``[[variant]]`` tables: a unique ``name`` and single grid values."""
    if not isinstance(variants, list):
        raise ValueError("variant: must be [[variant]] tables")
    names = set()
    out = []
    for k, var in enumerate(variants, start=1):
        if not isinstance(var, dict) or not isinstance(var.get("name"), str):
            raise ValueError(f'variant {k}: needs name = "..."')
        if var["name"] in names:
            raise ValueError(f"variant {k}: name {var['name']!r} is used twice")
        names.add(var["name"])
        flat = flatten_keys(var)
        for key in flat:
            if key != "name":
                check_key(task, key, where=f"variant {var['name']!r}")
        out.append(flat)
    return out
