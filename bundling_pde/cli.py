"""The ``bundling-pde`` command line: run, steady (and more, see ``--help``).

Every subcommand reads a TOML scene file (format in :mod:`bundling_pde.scene`) and
prints one JSON object on stdout. A bad scene file or option prints one line naming the
parameter on stderr and exits with status 2, without a traceback.

Examples::

    bundling-pde run scene.toml --t-end 2 --out run.h5
    bundling-pde steady scene.toml --grid-points 128 --bu 30
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

EXIT_USAGE = 2
"""int: exit status for a bad scene file or option"""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, like every other bad input
        raise _UsageError(message)


class _UsageError(Exception):
    pass


def _positive_int(name: str, minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer >= {minimum}, got {text!r}"
            ) from None
        if value < minimum:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer >= {minimum}, got {value}"
            )
        return value

    return parse


def _finite(name: str, *, positive: bool = False):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value) or (positive and value <= 0):
            kind = "a positive number" if positive else "a finite number"
            raise argparse.ArgumentTypeError(f"{name} must be {kind}, got {text!r}")
        return value

    return parse


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bundling-pde``."""
    parser = _Parser(prog="bundling-pde", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(p):
        p.add_argument("scene", help="TOML scene file")
        p.add_argument(
            "--grid-points",
            type=_positive_int("--grid-points", 8),
            default=128,
            help="grid points along the arclength (default 128)",
        )
        p.add_argument(
            "--bu",
            type=_finite("--bu"),
            default=None,
            help="set every filament's Bundling number to this value",
        )
        p.add_argument(
            "--rtol",
            type=_finite("--rtol", positive=True),
            default=1e-4,
            help="relative tolerance of the time stepper (default 1e-4)",
        )

    p_run = sub.add_parser("run", help="run a scene and store its trajectory")
    common(p_run)
    p_run.add_argument("--t-end", type=_finite("--t-end", positive=True), required=True)
    p_run.add_argument("--out", default=None, help="HDF5 file for the trajectory")
    p_run.add_argument(
        "--interval",
        type=_finite("--interval", positive=True),
        default=0.05,
        help="storage and tracker interval in simulation time (default 0.05)",
    )
    p_run.add_argument("--progress", action="store_true", help="show a progress bar")

    p_steady = sub.add_parser("steady", help="steady state from the straight start")
    common(p_steady)
    p_steady.add_argument(
        "--t-max",
        type=_finite("--t-max", positive=True),
        default=50.0,
        help="give up after this simulation time (default 50)",
    )
    p_steady.add_argument(
        "--tol",
        type=_finite("--tol", positive=True),
        default=1e-5,
        help="residual max |dr/dt| of a steady state (default 1e-5)",
    )
    p_cont = sub.add_parser(
        "continue",
        help="continue steady states in Bu, find folds (JSON: folds, branch)",
    )
    common(p_cont)
    p_cont.add_argument(
        "--to",
        type=_finite("--to", positive=True),
        required=True,
        dest="bu_max",
        help="continue until the first filament's Bu reaches this value",
    )

    p_play = sub.add_parser("play", help="pictures and a movie from a stored run")
    p_play.add_argument("run_file", help="HDF5 file written by `bundling-pde run`")
    p_play.add_argument("--out", default=None, help="folder for the pictures")
    p_play.add_argument("--movie", action="store_true", help="also write a movie")
    p_play.add_argument(
        "--html",
        nargs="?",
        const="",
        default=None,
        metavar="PATH",
        help="also write an interactive 3D page (default: view.html in the folder)",
    )
    p_play.add_argument(
        "--vtk",
        nargs="?",
        const="",
        default=None,
        metavar="DIR",
        help="also write a ParaView time series, .vtp + .pvd (default: vtk/ in it)",
    )
    return parser


def _load_scene(args):
    from .scene import Scene

    scene = Scene.from_file(args.scene)
    if args.bu is not None:
        scene = scene.with_bundling_number(args.bu)
    return scene


def _cmd_run(args) -> dict:
    from .run import solve_scene

    scene = _load_scene(args)
    run = solve_scene(
        scene,
        args.t_end,
        grid_points=args.grid_points,
        storage_path=args.out,
        interval=args.interval,
        progress=args.progress,
        rtol=args.rtol,
        atol=args.rtol / 100,
    )
    out = run.summary()
    if args.out:
        out["out"] = str(args.out)
    return out


def _cmd_steady(args) -> dict:
    from .run import steady_state

    scene = _load_scene(args)
    run = steady_state(
        scene,
        grid_points=args.grid_points,
        t_max=args.t_max,
        tol=args.tol,
        rtol=args.rtol,
        atol=args.rtol / 100,
    )
    out = run.summary()
    out["steady"] = bool(run.steady.reached)
    return out


def _cmd_continue(args) -> dict:
    from .continuation import cli_continue

    return cli_continue(_load_scene(args), args)


def _cmd_play(args) -> dict:
    from .playback import cli_play

    result = cli_play(args)
    if args.html is not None or args.vtk is not None:
        from .html_view import cli_views

        result = cli_views(args, result)
    return result


COMMANDS = {
    "run": _cmd_run,
    "steady": _cmd_steady,
    "continue": _cmd_continue,
    "play": _cmd_play,
}
"""dict: subcommand name -> function(args) returning the JSON summary"""


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``bundling-pde``; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        result = COMMANDS[args.command](args)
    except _UsageError as err:
        print(f"bundling-pde: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as err:
        print(f"bundling-pde: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except RuntimeError as err:  # e.g. SolverInstability: the run went unstable
        print(f"bundling-pde: run failed: {err}", file=sys.stderr)
        return 1
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
