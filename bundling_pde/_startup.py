"""Signals during the start-up of the ``bundling-pde`` command.

Importing the package (py-pde, numba, SciPy) takes a second or two before
:func:`bundling_pde.cli.main` installs its own handlers. When the running program is
the ``bundling-pde`` command, SIGINT and SIGTERM in that window end it at once with one
stderr line and the status 128 + the signal number, instead of a traceback from inside
an import. A Python session that imports the package keeps its own handlers.
"""

from __future__ import annotations

import os
import signal
import sys


def _stop(signum, frame) -> None:  # pragma: no cover - runs in the command only
    name = signal.Signals(signum).name
    os.write(2, f"bundling-pde: interrupted ({name}) during start-up\n".encode())
    os._exit(128 + signum)


if sys.argv and os.path.basename(sys.argv[0]) == "bundling-pde":
    for _signal in (signal.SIGINT, signal.SIGTERM):
        signal.signal(_signal, _stop)
