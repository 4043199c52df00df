"""The record of the stored figures of the gallery: ``docs/figures/manifest.json``.

The docs show stored figures (no script runs when they are built). Each entry of the
manifest names its figure file(s), the script that draws it, the command that
regenerates it and a short list of the library modules it depends on, with the
sha256 of every one of these files. ``tests/test_docs.py`` fails as soon as one of
them changes without the figure being regenerated and recorded again::

    python -m docs.manifest check            # stale entries, exit status 1 if any
    python -m docs.manifest update KEY ...   # record KEY's files as they are now
    python -m docs.manifest page3d RUN.h5    # the 3D page of the gallery from a run
    python -m docs.manifest rename OLD NEW   # a dependency moved without changing

``update`` is run after the regenerated figure has been copied over the stored one.
``rename`` is for a module that was moved or split without a change of behaviour: it
replaces the path OLD by NEW (one or more paths) in every entry and records only
their hashes, so the figures' other files are still checked.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "docs" / "figures" / "manifest.json"
PAGE_3D = ROOT / "docs" / "_static" / "html_view.html"


def sha256(path: str) -> str:
    """The sha256 of the file `path` (relative to the repository)."""
    return hashlib.sha256((ROOT / path).read_bytes()).hexdigest()


def load() -> dict:
    """The manifest: key -> figures, script, command, depends, sha256."""
    return json.loads(MANIFEST.read_text())


def tracked(entry: dict) -> list[str]:
    """Every file of an entry whose hash is recorded: figures, script, depends."""
    script = [entry["script"]] if entry["script"] else []
    return list(entry["figures"]) + script + list(entry["depends"])


def stale(entry: dict) -> list[str]:
    """The files of `entry` that are missing or changed since it was recorded."""
    out = []
    for path in tracked(entry):
        if not (ROOT / path).is_file():
            out.append(f"{path}: missing")
        elif entry["sha256"].get(path) != sha256(path):
            out.append(f"{path}: changed")
    return out


def update(keys: list[str]) -> None:
    """Record the current hashes of the entries `keys`."""
    data = load()
    for key in keys:
        if key not in data:
            raise SystemExit(f"manifest: no entry {key!r}; entries: {sorted(data)}")
        entry = data[key]
        entry["sha256"] = {path: sha256(path) for path in tracked(entry)}
    MANIFEST.write_text(json.dumps(data, indent=1) + "\n")


def rename(old: str, new: list[str]) -> list[str]:
    """Replace the dependency `old` by the paths `new` in every entry; the keys of
    the entries changed."""
    data, changed = load(), []
    for key, entry in data.items():
        if old in entry["depends"]:
            k = entry["depends"].index(old)
            entry["depends"][k : k + 1] = [p for p in new if p not in entry["depends"]]
            entry["sha256"].pop(old, None)
            entry["sha256"].update({path: sha256(path) for path in new})
            changed.append(key)
    MANIFEST.write_text(json.dumps(data, indent=1) + "\n")
    return changed


def write_page_3d(run_file: str, path: Path = PAGE_3D) -> Path:
    """The gallery's 3D page: :func:`bundling_pde.io.html_view.write_html` of
    `run_file`, with the inlined plotly.js replaced by the copy the docs ship in
    ``_static`` (the page stays offline and small)."""
    from bundling_pde.io.html_view import write_html

    write_html(run_file, path)
    page = path.read_text()
    inline = re.compile(
        r'<script(?: type="text/javascript")?>/\*\*\s*\* plotly\.js.*?</script>', re.S
    )
    page, count = inline.subn('<script src="plotly.min.js"></script>', page, count=1)
    if count != 1:
        raise SystemExit("page3d: no inlined plotly.js found in the page")
    path.write_text(page)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m docs.manifest", description=__doc__.splitlines()[0]
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("check", help="list stale entries")
    p_update = sub.add_parser("update", help="record the entries' files as they are")
    p_update.add_argument("keys", nargs="+")
    p_page = sub.add_parser("page3d", help="the gallery's 3D page from a run file")
    p_page.add_argument("run_file")
    p_rename = sub.add_parser("rename", help="a dependency moved, unchanged")
    p_rename.add_argument("old")
    p_rename.add_argument("new", nargs="+")
    args = parser.parse_args(argv)
    if args.command == "update":
        update(args.keys)
    elif args.command == "rename":
        print(" ".join(rename(args.old, args.new)))
    elif args.command == "page3d":
        print(write_page_3d(args.run_file))
    else:
        problems = {key: stale(entry) for key, entry in load().items()}
        for key, files in problems.items():
            for line in files:
                print(f"{key}: {line}")
        return 1 if any(problems.values()) else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
